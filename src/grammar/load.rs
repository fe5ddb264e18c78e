//! From `.cfg` text to a validated [`Grammar`]: a [`Loader`] runs one pass per concern
//! (declarations, inputs, non-terminals, alternatives, start and reachability, subsets and cut
//! types, productivity, templates), collecting every error with its span.

use super::resolve::Resolver;
use super::{
    Alt, ConstRange, Grammar, GrammarError, InputDecl, Rhs, Rule, Template, MAX_TREE_HEIGHT,
};
use crate::ir::Operation;
use crate::syntax::expr::check_nesting;
use crate::syntax::{CfgParser, Collector, Diagnostics, Rule as PestRule, Span, SynExpr};
use pest::iterators::Pair;
use pest::Parser;
use std::collections::HashMap;
use std::path::Path;

mod input_block;

/// Parses and validates grammar source read from `path`.
pub fn parse_grammar(source: &str, path: &Path) -> Result<Grammar, GrammarError> {
    parse_grammar_with(source, path, None)
}

/// Like [`parse_grammar`], with every template `include(...)` read from `include` instead.
pub fn parse_grammar_with(
    source: &str,
    path: &Path,
    include: Option<&Path>,
) -> Result<Grammar, GrammarError> {
    Loader::new(source, path, include).load()
}

/// A production row as written, before its symbols are resolved.
struct RawRule<'a> {
    lhs: Pair<'a, PestRule>,
    subset: u32,
    alts: Vec<Pair<'a, PestRule>>,
}

/// The file's declarations, sorted by kind.
#[derive(Default)]
struct Declarations<'a> {
    name: Option<String>,
    start: Option<Pair<'a, PestRule>>,
    select: Vec<(u32, Span)>,
    crossover: Vec<Pair<'a, PestRule>>,
    inputs: Vec<Pair<'a, PestRule>>,
    rules: Vec<RawRule<'a>>,
    templates: Vec<Pair<'a, PestRule>>,
}

/// One grammar file being loaded: its text, where includes come from, and the errors so far.
pub struct Loader<'s> {
    source: &'s str,
    path: &'s Path,
    include: Option<&'s Path>,
    diag: Collector<'s>,
}

impl<'s> Loader<'s> {
    pub fn new(source: &'s str, path: &'s Path, include: Option<&'s Path>) -> Loader<'s> {
        Loader {
            source,
            path,
            include,
            diag: Diagnostics::collector(source, path),
        }
    }

    /// Runs every pass; the grammar, or every error found.
    pub fn load(mut self) -> Result<Grammar, GrammarError> {
        if let Err(d) = check_nesting(self.source, self.path) {
            return Err(GrammarError::Invalid(d.into()));
        }
        let file = match CfgParser::parse(PestRule::cfg_file, self.source) {
            Ok(mut p) => p.next().expect("cfg_file"),
            Err(e) => {
                self.diag.syntax(e);
                return Err(GrammarError::Invalid(self.diag.into_diagnostics()));
            }
        };
        let decls = self.declarations(file);
        let inputs = self.inputs(&decls.inputs);
        let nonterminals = self.nonterminals(&decls.rules, &inputs);
        let mut grammar = Grammar {
            name: decls.name.clone().unwrap_or_else(|| {
                self.path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "grammar".into())
            }),
            path: self.path.to_path_buf(),
            hash: 0,
            nonterminals,
            start: 0,
            inputs,
            rules: Vec::new(),
            alts: Vec::new(),
            templates: Vec::new(),
            default_subsets: Vec::new(),
            crossover_types: Vec::new(),
        };
        self.alternatives(&decls.rules, &mut grammar);
        if decls.rules.is_empty() {
            self.diag.error(
                Span {
                    start: 0,
                    end: self.source.len().min(1),
                },
                "the grammar has no rules (write them inside `subset N { ... }`)",
            );
            return Err(GrammarError::Invalid(self.diag.into_diagnostics()));
        }
        grammar.start = self.start(decls.start.as_ref(), &grammar);
        self.reachability(&decls.rules, &grammar);
        grammar.default_subsets = self.default_subsets(&decls.select, &grammar);
        grammar.crossover_types = self.crossover_types(&decls.crossover, &grammar);
        self.productivity(&grammar);
        grammar.hash = canonical_hash(&grammar);
        // Templates resolve against the finished grammar only.
        if self.diag.is_empty() {
            grammar.templates = self.templates(decls.templates, &grammar);
        }
        self.diag.finish().map_err(GrammarError::Invalid)?;
        Ok(grammar)
    }

    /// Pass 1: sorts the file's items by kind.
    fn declarations(&mut self, file: Pair<'s, PestRule>) -> Declarations<'s> {
        let mut d = Declarations::default();
        for item in file.into_inner() {
            match item.as_rule() {
                PestRule::grammar_decl => {
                    let id = item.into_inner().next().expect("ident");
                    if d.name.is_some() {
                        self.diag
                            .error(Span::of(&id.as_span()), "the grammar is named twice");
                    }
                    d.name = Some(id.as_str().to_string());
                }
                PestRule::start_decl => {
                    let id = item.into_inner().next().expect("ident");
                    if d.start.is_some() {
                        self.diag
                            .error(Span::of(&id.as_span()), "a second start symbol");
                    }
                    d.start = Some(id);
                }
                PestRule::select_decl => {
                    for i in item.into_inner() {
                        match i.as_str().parse::<u32>() {
                            Ok(n) => d.select.push((n, Span::of(&i.as_span()))),
                            Err(_) => self
                                .diag
                                .error(Span::of(&i.as_span()), "subset number too large"),
                        }
                    }
                }
                PestRule::crossover_decl => d.crossover.extend(item.into_inner()),
                PestRule::inputs_block => d.inputs.extend(item.into_inner()),
                PestRule::subset_block => self.subset_block(item, &mut d.rules),
                PestRule::template_decl => d.templates.push(item),
                PestRule::EOI => {}
                r => unreachable!("unexpected item {r:?}"),
            }
        }
        d
    }

    fn subset_block(&mut self, block: Pair<'s, PestRule>, rules: &mut Vec<RawRule<'s>>) {
        let mut it = block.into_inner();
        let num = it.next().expect("int");
        let subset = num.as_str().parse::<u32>().unwrap_or_else(|_| {
            self.diag
                .error(Span::of(&num.as_span()), "subset number too large");
            0
        });
        for rule in it {
            let mut parts = rule.into_inner();
            let lhs = parts.next().expect("lhs");
            rules.push(RawRule {
                lhs,
                subset,
                alts: parts
                    .filter(|p| p.as_rule() == PestRule::alternative)
                    .collect(),
            });
        }
    }

    /// Pass 3: non-terminals are the left sides, in order of first appearance.
    fn nonterminals(&mut self, rules: &[RawRule<'s>], inputs: &[InputDecl]) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for r in rules {
            let n = r.lhs.as_str();
            if !out.iter().any(|x| x == n) {
                if inputs.iter().any(|i| i.name == n || i.id() == n) {
                    self.diag.error(
                        Span::of(&r.lhs.as_span()),
                        format!("`{n}` is an input terminal and cannot have rules"),
                    );
                }
                out.push(n.to_string());
            }
        }
        out
    }

    /// Pass 4: rules and their alternatives, duplicates rejected.
    fn alternatives(&mut self, rules: &[RawRule<'s>], g: &mut Grammar) {
        let mut seen: HashMap<(usize, Rhs), Span> = HashMap::new();
        for r in rules {
            let lhs = g.nt(r.lhs.as_str()).expect("lhs collected");
            let rule_idx = g.rules.len();
            let mut alt_ids = Vec::new();
            for alt in &r.alts {
                for (rhs, span) in self.alternative(alt, g) {
                    if let Some(first) = seen.get(&(lhs, rhs.clone())) {
                        let line = self.diag.line_of(first.start);
                        self.diag.error(
                            span,
                            format!("duplicate production (first given on line {line})"),
                        );
                        continue;
                    }
                    seen.insert((lhs, rhs.clone()), span);
                    alt_ids.push(g.alts.len());
                    g.alts.push(Alt {
                        lhs,
                        rhs,
                        rule: rule_idx,
                        span,
                    });
                }
            }
            g.rules.push(Rule {
                lhs,
                subset: r.subset,
                alts: alt_ids,
                span: Span::of(&r.lhs.as_span()),
            });
        }
    }

    /// The right sides one written alternative stands for (an input range is several).
    fn alternative(&mut self, alt: &Pair<'s, PestRule>, g: &Grammar) -> Vec<(Rhs, Span)> {
        let span = Span::of(&alt.as_span());
        let inner: Vec<Pair<PestRule>> = alt.clone().into_inner().collect();
        if inner.len() == 1 && inner[0].as_rule() == PestRule::input_range {
            self.input_range(&inner[0], span, g)
        } else if inner.len() == 1 && inner[0].as_rule() == PestRule::random_const {
            let bounds: Vec<f64> = inner[0]
                .clone()
                .into_inner()
                .map(|n| crate::syntax::parse_number(n.as_str()).unwrap_or(f64::NAN))
                .collect();
            match ConstRange::new(bounds[0], bounds[1]) {
                Some(r) => vec![(Rhs::Random(r), span)],
                None => {
                    self.diag.error(
                        span,
                        "an evolved constant needs finite bounds, the lower first (`const(-1, 1)`)",
                    );
                    vec![]
                }
            }
        } else if inner.len() == 1 {
            let s = inner[0].as_str();
            if let Some(i) = g.input(s) {
                vec![(Rhs::Input(i), span)]
            } else if let Some(nt) = g.nt(s) {
                vec![(Rhs::Chain(nt), span)]
            } else {
                let msg = if Operation::from_name(s).is_some() {
                    format!("operation `{s}` needs its arguments")
                } else {
                    format!("undefined non-terminal or input `{s}`")
                };
                self.diag.error(span, msg);
                vec![]
            }
        } else {
            self.operation(&inner, span, g).into_iter().collect()
        }
    }

    /// `in1..in6`: one alternative per declared input in the range.
    fn input_range(
        &mut self,
        range: &Pair<'s, PestRule>,
        span: Span,
        g: &Grammar,
    ) -> Vec<(Rhs, Span)> {
        let mut ends = range.clone().into_inner();
        let (a, b) = (ends.next().expect("a"), ends.next().expect("b"));
        let k_of = |p: &Pair<PestRule>| g.input(p.as_str()).map(|i| g.inputs[i].k);
        match (k_of(&a), k_of(&b)) {
            (Some(ka), Some(kb)) if ka <= kb => {
                let mut out = Vec::new();
                for k in ka..=kb {
                    match g.inputs.iter().position(|i| i.k == k) {
                        Some(i) => out.push((Rhs::Input(i), span)),
                        None => self.diag.error(
                            span,
                            format!("the range includes in{k}, which is not declared"),
                        ),
                    }
                }
                out
            }
            (Some(_), Some(_)) => {
                self.diag
                    .error(span, "an input range must go upwards (`in1..in6`)");
                vec![]
            }
            (None, _) => {
                self.diag.error(
                    Span::of(&a.as_span()),
                    format!("unknown input `{}`", a.as_str()),
                );
                vec![]
            }
            (_, None) => {
                self.diag.error(
                    Span::of(&b.as_span()),
                    format!("unknown input `{}`", b.as_str()),
                );
                vec![]
            }
        }
    }

    /// `op A B ...`: a Table 4 operation over non-terminals.
    fn operation(
        &mut self,
        symbols: &[Pair<'s, PestRule>],
        span: Span,
        g: &Grammar,
    ) -> Option<(Rhs, Span)> {
        let op_pair = &symbols[0];
        let op_span = Span::of(&op_pair.as_span());
        let Some(op) = Operation::from_name(op_pair.as_str()) else {
            self.diag.error(
                op_span,
                format!(
                    "unknown operation `{}` (Table 4 has {})",
                    op_pair.as_str(),
                    Operation::ALL.map(|(n, _)| n).join(", ")
                ),
            );
            return None;
        };
        if op.arity() != symbols.len() - 1 {
            self.diag.error(
                op_span,
                format!(
                    "`{}` takes {} argument{}, not {}",
                    op.name(),
                    op.arity(),
                    if op.arity() == 1 { "" } else { "s" },
                    symbols.len() - 1
                ),
            );
            return None;
        }
        let mut args = Vec::new();
        for a in &symbols[1..] {
            let s = a.as_str();
            match g.nt(s) {
                Some(nt) => args.push(nt),
                None if g.input(s).is_some() => self.diag.error(
                    Span::of(&a.as_span()),
                    format!(
                        "`{s}` is an input: operation arguments are non-terminals \
                         (write a rule `R ::= {s}`)"
                    ),
                ),
                None => self.diag.error(
                    Span::of(&a.as_span()),
                    format!("undefined non-terminal `{s}`"),
                ),
            }
        }
        (args.len() == op.arity()).then_some((Rhs::Op { op, args }, span))
    }

    /// Pass 5a: the start symbol (the first left side when none is declared).
    fn start(&mut self, start: Option<&Pair<'s, PestRule>>, g: &Grammar) -> usize {
        let Some(p) = start else { return 0 };
        g.nt(p.as_str()).unwrap_or_else(|| {
            self.diag.error(
                Span::of(&p.as_span()),
                format!("start symbol `{}` has no rules", p.as_str()),
            );
            0
        })
    }

    /// Pass 5b: every non-terminal must be reachable from the start symbol.
    fn reachability(&mut self, rules: &[RawRule<'s>], g: &Grammar) {
        let mut reach = vec![false; g.nonterminals.len()];
        reach[g.start] = true;
        let mut stack = vec![g.start];
        while let Some(nt) = stack.pop() {
            for a in g.alts.iter().filter(|a| a.lhs == nt) {
                for &c in a.rhs.children() {
                    if !reach[c] {
                        reach[c] = true;
                        stack.push(c);
                    }
                }
            }
        }
        for (nt, name) in g.nonterminals.iter().enumerate() {
            if !reach[nt] {
                let first = rules.iter().find(|r| r.lhs.as_str() == name).expect("lhs");
                self.diag.error(
                    Span::of(&first.lhs.as_span()),
                    format!(
                        "non-terminal `{name}` is unreachable from the start symbol `{}`",
                        g.nonterminals[g.start]
                    ),
                );
            }
        }
    }

    /// Pass 6a: `select 1, 2;`, or every subset of the file.
    fn default_subsets(&mut self, select: &[(u32, Span)], g: &Grammar) -> Vec<u32> {
        if select.is_empty() {
            return g.subsets();
        }
        for (n, span) in select {
            if !g.rules.iter().any(|r| r.subset == *n) {
                self.diag
                    .error(*span, format!("no rules are in subset {n}"));
            }
        }
        select.iter().map(|(n, _)| *n).collect()
    }

    /// Pass 6b: `crossover R;`, or every non-terminal but the start symbol (the thesis cuts
    /// only at R).
    fn crossover_types(&mut self, crossover: &[Pair<'s, PestRule>], g: &Grammar) -> Vec<usize> {
        if crossover.is_empty() {
            let all: Vec<usize> = (0..g.nonterminals.len())
                .filter(|&n| n != g.start)
                .collect();
            return if all.is_empty() { vec![g.start] } else { all };
        }
        let mut out = Vec::new();
        for c in crossover {
            match g.nt(c.as_str()) {
                Some(nt) => out.push(nt),
                None => self.diag.error(
                    Span::of(&c.as_span()),
                    format!("crossover type `{}` is not a non-terminal", c.as_str()),
                ),
            }
        }
        out
    }

    /// Pass 7: a production or non-terminal that can never finish a tree is an error.
    fn productivity(&mut self, g: &Grammar) {
        let all = vec![true; g.alts.len()];
        let depths = g.depths(&all);
        for (i, a) in g.alts.iter().enumerate() {
            if depths.alt_min[i].is_none() && depths.nt_min[a.lhs].is_some() {
                self.diag.error(
                    a.span,
                    format!(
                        "unproductive production `{}`: it has no finite derivation",
                        g.alt_text(i)
                    ),
                );
            }
        }
        for (nt, name) in g.nonterminals.iter().enumerate() {
            if depths.nt_min[nt].is_none() {
                let span = g
                    .rules
                    .iter()
                    .find(|r| r.lhs == nt)
                    .map(|r| r.span)
                    .unwrap_or_default();
                self.diag.error(
                    span,
                    format!(
                        "non-terminal `{name}` is unproductive: no rule of it derives only \
                         terminals"
                    ),
                );
            }
        }
    }

    /// Pass 8: templates, resolved as derivations of the start symbol.
    fn templates(&mut self, decls: Vec<Pair<'s, PestRule>>, g: &Grammar) -> Vec<Template> {
        let mut out: Vec<Template> = Vec::new();
        for t in decls {
            let mut it = t.into_inner();
            let nm = it.next().expect("name");
            let expr = it.next().expect("expr");
            if out.iter().any(|x| x.name == nm.as_str()) {
                self.diag.error(
                    Span::of(&nm.as_span()),
                    format!("template `{}` is defined twice", nm.as_str()),
                );
                continue;
            }
            let syn = SynExpr::from_pair(expr);
            let mut resolver = Resolver::for_template(g, self.path)
                .with_include_override(self.include.map(Path::to_path_buf));
            let before = self.diag.len();
            let resolved = resolver.resolve(&syn, g.start, &mut self.diag);
            let (name, span) = (nm.as_str().to_string(), Span::of(&nm.as_span()));
            if let Some(nodes) = resolved {
                let t = Template {
                    name,
                    nodes,
                    span,
                    includes: resolver.included().to_vec(),
                    unavailable: None,
                };
                if let Some(message) = too_deep(&t, g) {
                    self.diag.error(span, message);
                    continue;
                }
                out.push(t);
            } else if self.diag.len() - before == resolver.missing() {
                // Only its included trees are missing: the grammar itself is sound.
                if let Some(d) = self.diag.take_since(before) {
                    out.push(Template {
                        name,
                        nodes: Vec::new(),
                        span,
                        includes: Vec::new(),
                        unavailable: Some(d),
                    });
                }
            }
        }
        out
    }
}

/// Why a template would make trees gpc could not read back, if it would: its frozen part
/// (with the trees it includes) or a hole's subtree past [`MAX_TREE_HEIGHT`].
fn too_deep(t: &Template, g: &Grammar) -> Option<String> {
    // A hole counts as a node: its subtree has at least one.
    let deepest = t.depths(g).height;
    (deepest > MAX_TREE_HEIGHT).then(|| {
        format!(
            "template `{}` makes trees {deepest} derivation steps deep{}; a tree gpc writes may \
             be at most {MAX_TREE_HEIGHT} deep, so that it reads back",
            t.name,
            if t.includes.is_empty() {
                String::new()
            } else {
                " with the trees it includes".to_string()
            }
        )
    })
}

/// FNV-1a 64 over the grammar's canonical text, so a tree can tell whether its grammar changed.
fn canonical_hash(g: &Grammar) -> u64 {
    let mut text = format!("start {}\n", g.nonterminals[g.start]);
    for i in &g.inputs {
        text.push_str(&format!("{} {} {:?}\n", i.id(), i.name, i.kind));
    }
    for r in &g.rules {
        for &a in &r.alts {
            text.push_str(&format!("{} {}\n", r.subset, g.alt_text(a)));
        }
    }
    crate::syntax::source::fnv1a(text.as_bytes())
}
