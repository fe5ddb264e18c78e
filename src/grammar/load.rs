//! From `.cfg` text to a validated [`Grammar`]: every error is collected with its span.

use super::diag::Span;
use super::{
    Alt, CfgParser, Diagnostics, Grammar, GrammarError, InputDecl, InputKind, PestRule, Rhs, Rule,
    Template,
};
use crate::inputs;
use crate::ir::Operation;
use crate::tree::syntax::{self, Resolver};
use pest::iterators::Pair;
use pest::Parser;
use std::collections::HashMap;
use std::path::Path;

struct RawRule<'a> {
    lhs: Pair<'a, PestRule>,
    subset: u32,
    alts: Vec<Pair<'a, PestRule>>,
}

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
    let mut diag = Diagnostics::collector(source, path);
    let file = match CfgParser::parse(PestRule::cfg_file, source) {
        Ok(mut p) => p.next().expect("cfg_file"),
        Err(e) => {
            diag.syntax(e);
            return Err(GrammarError::Invalid(diag.finish().unwrap_err()));
        }
    };

    let mut name: Option<String> = None;
    let mut start: Option<Pair<PestRule>> = None;
    let mut select: Vec<(u32, Span)> = Vec::new();
    let mut crossover: Vec<Pair<PestRule>> = Vec::new();
    let mut input_pairs: Vec<Pair<PestRule>> = Vec::new();
    let mut raw_rules: Vec<RawRule> = Vec::new();
    let mut template_pairs: Vec<Pair<PestRule>> = Vec::new();

    for item in file.into_inner() {
        match item.as_rule() {
            PestRule::grammar_decl => {
                let id = item.into_inner().next().expect("ident");
                if name.is_some() {
                    diag.error(Span::of(&id.as_span()), "the grammar is named twice");
                }
                name = Some(id.as_str().to_string());
            }
            PestRule::start_decl => {
                let id = item.into_inner().next().expect("ident");
                if start.is_some() {
                    diag.error(Span::of(&id.as_span()), "a second start symbol");
                }
                start = Some(id);
            }
            PestRule::select_decl => {
                for i in item.into_inner() {
                    match i.as_str().parse::<u32>() {
                        Ok(n) => select.push((n, Span::of(&i.as_span()))),
                        Err(_) => diag.error(Span::of(&i.as_span()), "subset number too large"),
                    }
                }
            }
            PestRule::crossover_decl => crossover.extend(item.into_inner()),
            PestRule::inputs_block => input_pairs.extend(item.into_inner()),
            PestRule::subset_block => {
                let mut it = item.into_inner();
                let num = it.next().expect("int");
                let subset = num.as_str().parse::<u32>().unwrap_or_else(|_| {
                    diag.error(Span::of(&num.as_span()), "subset number too large");
                    0
                });
                for rule in it {
                    let mut parts = rule.into_inner();
                    let lhs = parts.next().expect("lhs");
                    raw_rules.push(RawRule {
                        lhs,
                        subset,
                        alts: parts
                            .filter(|p| p.as_rule() == PestRule::alternative)
                            .collect(),
                    });
                }
            }
            PestRule::template_decl => template_pairs.push(item),
            PestRule::EOI => {}
            r => unreachable!("unexpected item {r:?}"),
        }
    }

    // Inputs.
    let mut inputs_out: Vec<InputDecl> = Vec::new();
    for decl in input_pairs {
        let mut it = decl.into_inner();
        let id = it.next().expect("id");
        let nm = it.next().expect("name");
        let val = it.next().expect("value");
        let span = Span::of(&id.as_span());
        let k = id
            .as_str()
            .strip_prefix("in")
            .and_then(|d| d.parse::<usize>().ok())
            .filter(|k| inputs::terminal_slot(*k).is_some());
        let Some(k) = k else {
            diag.error(
                span,
                format!(
                    "unknown input terminal `{}`: inputs are in1..in14 (Table 3)",
                    id.as_str()
                ),
            );
            continue;
        };
        if inputs_out.iter().any(|i| i.k == k) {
            diag.error(span, format!("input `{}` is declared twice", id.as_str()));
            continue;
        }
        let looks_like_other_id = nm.as_str() != id.as_str()
            && nm
                .as_str()
                .strip_prefix("in")
                .is_some_and(|d| d.parse::<usize>().is_ok());
        if looks_like_other_id || inputs_out.iter().any(|i| i.name == nm.as_str()) {
            diag.error(
                Span::of(&nm.as_span()),
                format!("input name `{}` is already used", nm.as_str()),
            );
            continue;
        }
        let kind = match val.as_rule() {
            PestRule::sensor_len => {
                let n_pair = val.into_inner().next().expect("int");
                let n: usize = n_pair.as_str().parse().unwrap_or(usize::MAX);
                let (_, want) = inputs::terminal_slot(k).expect("known k");
                if inputs::constant_value(k).is_some() {
                    diag.error(
                        Span::of(&n_pair.as_span()),
                        format!("in{k} is a constant in Table 3: give its value with `= [...]`"),
                    );
                    continue;
                }
                if n != want {
                    // Reported, then declared with the simulator's length so that its uses
                    // do not cascade into more errors.
                    diag.error(
                        Span::of(&n_pair.as_span()),
                        format!(
                            "in{k} has {want} values in the simulator, not {}",
                            n_pair.as_str()
                        ),
                    );
                }
                InputKind::Sensor(want)
            }
            _ => {
                let vec = val.into_inner().next().expect("vector");
                match syntax::parse_vector(&vec) {
                    Ok(v) => InputKind::Constant(v),
                    Err(msg) => {
                        diag.error(Span::of(&vec.as_span()), msg);
                        continue;
                    }
                }
            }
        };
        inputs_out.push(InputDecl {
            k,
            name: nm.as_str().to_string(),
            kind,
        });
    }

    // Non-terminals: every left side, in order of first appearance.
    let mut nonterminals: Vec<String> = Vec::new();
    for r in &raw_rules {
        let n = r.lhs.as_str();
        if !nonterminals.iter().any(|x| x == n) {
            if inputs_out.iter().any(|i| i.name == n || i.id() == n) {
                diag.error(
                    Span::of(&r.lhs.as_span()),
                    format!("`{n}` is an input terminal and cannot have rules"),
                );
            }
            nonterminals.push(n.to_string());
        }
    }
    let nt_of = |s: &str| nonterminals.iter().position(|n| n == s);
    let input_of = |s: &str| inputs_out.iter().position(|i| i.name == s || i.id() == s);

    // Rules and alternatives.
    let mut rules: Vec<Rule> = Vec::new();
    let mut alts: Vec<Alt> = Vec::new();
    let mut seen: HashMap<(usize, Rhs), Span> = HashMap::new();
    for r in &raw_rules {
        let lhs = nt_of(r.lhs.as_str()).expect("lhs collected");
        let rule_idx = rules.len();
        let mut alt_ids = Vec::new();
        let rule_span = Span::of(&r.lhs.as_span());
        for alt in &r.alts {
            let span = Span::of(&alt.as_span());
            let inner: Vec<Pair<PestRule>> = alt.clone().into_inner().collect();
            let mut rhss: Vec<(Rhs, Span)> = Vec::new();
            if inner.len() == 1 && inner[0].as_rule() == PestRule::input_range {
                let mut ends = inner[0].clone().into_inner();
                let (a, b) = (ends.next().expect("a"), ends.next().expect("b"));
                let ka = input_of(a.as_str()).map(|i| inputs_out[i].k);
                let kb = input_of(b.as_str()).map(|i| inputs_out[i].k);
                match (ka, kb) {
                    (Some(ka), Some(kb)) if ka <= kb => {
                        for k in ka..=kb {
                            match inputs_out.iter().position(|i| i.k == k) {
                                Some(i) => rhss.push((Rhs::Input(i), span)),
                                None => diag.error(
                                    span,
                                    format!("the range includes in{k}, which is not declared"),
                                ),
                            }
                        }
                    }
                    (Some(_), Some(_)) => {
                        diag.error(span, "an input range must go upwards (`in1..in6`)")
                    }
                    (None, _) => diag.error(
                        Span::of(&a.as_span()),
                        format!("unknown input `{}`", a.as_str()),
                    ),
                    (_, None) => diag.error(
                        Span::of(&b.as_span()),
                        format!("unknown input `{}`", b.as_str()),
                    ),
                }
            } else if inner.len() == 1 {
                let s = &inner[0];
                if let Some(i) = input_of(s.as_str()) {
                    rhss.push((Rhs::Input(i), span));
                } else if let Some(nt) = nt_of(s.as_str()) {
                    rhss.push((Rhs::Chain(nt), span));
                } else if Operation::from_name(s.as_str()).is_some() {
                    diag.error(
                        span,
                        format!("operation `{}` needs its arguments", s.as_str()),
                    );
                } else {
                    diag.error(
                        span,
                        format!("undefined non-terminal or input `{}`", s.as_str()),
                    );
                }
            } else {
                let op_pair = &inner[0];
                match Operation::from_name(op_pair.as_str()) {
                    None => diag.error(
                        Span::of(&op_pair.as_span()),
                        format!(
                            "unknown operation `{}` (Table 4 has {})",
                            op_pair.as_str(),
                            Operation::ALL.map(|(n, _)| n).join(", ")
                        ),
                    ),
                    Some(op) if op.arity() != inner.len() - 1 => diag.error(
                        Span::of(&op_pair.as_span()),
                        format!(
                            "`{}` takes {} argument{}, not {}",
                            op.name(),
                            op.arity(),
                            if op.arity() == 1 { "" } else { "s" },
                            inner.len() - 1
                        ),
                    ),
                    Some(op) => {
                        let mut args = Vec::new();
                        for a in &inner[1..] {
                            match nt_of(a.as_str()) {
                                Some(nt) => args.push(nt),
                                None if input_of(a.as_str()).is_some() => diag.error(
                                    Span::of(&a.as_span()),
                                    format!(
                                        "`{}` is an input: operation arguments are non-terminals \
                                         (write a rule `R ::= {}`)",
                                        a.as_str(),
                                        a.as_str()
                                    ),
                                ),
                                None => diag.error(
                                    Span::of(&a.as_span()),
                                    format!("undefined non-terminal `{}`", a.as_str()),
                                ),
                            }
                        }
                        if args.len() == op.arity() {
                            rhss.push((Rhs::Op { op, args }, span));
                        }
                    }
                }
            }
            for (rhs, span) in rhss {
                if let Some(first) = seen.get(&(lhs, rhs.clone())) {
                    let (line, _) = crate::util::line_col(source, first.start);
                    diag.error(
                        span,
                        format!("duplicate production (first given on line {line})"),
                    );
                    continue;
                }
                seen.insert((lhs, rhs.clone()), span);
                alt_ids.push(alts.len());
                alts.push(Alt {
                    lhs,
                    rhs,
                    rule: rule_idx,
                    span,
                });
            }
        }
        rules.push(Rule {
            lhs,
            subset: r.subset,
            alts: alt_ids,
            span: rule_span,
        });
    }

    if raw_rules.is_empty() {
        diag.error(
            Span {
                start: 0,
                end: source.len().min(1),
            },
            "the grammar has no rules (write them inside `subset N { ... }`)",
        );
        return Err(GrammarError::Invalid(diag.finish().unwrap_err()));
    }

    let start_nt = match &start {
        Some(p) => match nt_of(p.as_str()) {
            Some(nt) => nt,
            None => {
                diag.error(
                    Span::of(&p.as_span()),
                    format!("start symbol `{}` has no rules", p.as_str()),
                );
                0
            }
        },
        None => 0,
    };

    // Reachability from the start symbol over every alternative.
    let mut reach = vec![false; nonterminals.len()];
    reach[start_nt] = true;
    let mut stack = vec![start_nt];
    while let Some(nt) = stack.pop() {
        for a in alts.iter().filter(|a| a.lhs == nt) {
            for &c in a.rhs.children() {
                if !reach[c] {
                    reach[c] = true;
                    stack.push(c);
                }
            }
        }
    }
    for (nt, name) in nonterminals.iter().enumerate() {
        if !reach[nt] {
            let first = raw_rules
                .iter()
                .find(|r| r.lhs.as_str() == name)
                .expect("lhs");
            diag.error(
                Span::of(&first.lhs.as_span()),
                format!(
                    "non-terminal `{name}` is unreachable from the start symbol `{}`",
                    nonterminals[start_nt]
                ),
            );
        }
    }

    let default_subsets = if select.is_empty() {
        let mut s: Vec<u32> = rules.iter().map(|r| r.subset).collect();
        s.sort_unstable();
        s.dedup();
        s
    } else {
        for (n, span) in &select {
            if !rules.iter().any(|r| r.subset == *n) {
                diag.error(*span, format!("no rules are in subset {n}"));
            }
        }
        select.iter().map(|(n, _)| *n).collect()
    };

    let mut crossover_types = Vec::new();
    for c in &crossover {
        match nt_of(c.as_str()) {
            Some(nt) => crossover_types.push(nt),
            None => diag.error(
                Span::of(&c.as_span()),
                format!("crossover type `{}` is not a non-terminal", c.as_str()),
            ),
        }
    }
    if crossover.is_empty() {
        // The thesis cuts only at R: every non-terminal but the start symbol.
        crossover_types = (0..nonterminals.len()).filter(|&n| n != start_nt).collect();
        if crossover_types.is_empty() {
            crossover_types.push(start_nt);
        }
    }

    let mut grammar = Grammar {
        name: name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "grammar".into())
        }),
        path: path.to_path_buf(),
        hash: 0,
        nonterminals,
        start: start_nt,
        inputs: inputs_out,
        rules,
        alts,
        templates: Vec::new(),
        default_subsets,
        crossover_types,
    };

    // Productivity over the whole grammar: a rule that can never finish is an error.
    let all = vec![true; grammar.alts.len()];
    let depths = grammar.depths(&all);
    for (i, a) in grammar.alts.iter().enumerate() {
        if depths.alt_min[i].is_none() && depths.nt_min[a.lhs].is_some() {
            diag.error(
                a.span,
                format!(
                    "unproductive production `{}`: it has no finite derivation",
                    grammar.alt_text(i)
                ),
            );
        }
    }
    for (nt, name) in grammar.nonterminals.iter().enumerate() {
        if depths.nt_min[nt].is_none() {
            let span = grammar
                .rules
                .iter()
                .find(|r| r.lhs == nt)
                .map(|r| r.span)
                .unwrap_or_default();
            diag.error(
                span,
                format!(
                    "non-terminal `{name}` is unproductive: no rule of it derives only terminals"
                ),
            );
        }
    }
    grammar.hash = canonical_hash(&grammar);

    // Templates resolve against the finished grammar.
    if diag.is_empty() {
        let mut templates = Vec::new();
        for t in template_pairs {
            let mut it = t.into_inner();
            let nm = it.next().expect("name");
            let expr = it.next().expect("expr");
            if templates.iter().any(|x: &Template| x.name == nm.as_str()) {
                diag.error(
                    Span::of(&nm.as_span()),
                    format!("template `{}` is defined twice", nm.as_str()),
                );
                continue;
            }
            let syn = syntax::SynExpr::from_pair(expr);
            let mut resolver = Resolver::for_template(&grammar, path)
                .with_include_override(include.map(Path::to_path_buf));
            if let Some(nodes) = resolver.resolve(&syn, grammar.start, &mut diag) {
                templates.push(Template {
                    name: nm.as_str().to_string(),
                    nodes,
                    span: Span::of(&nm.as_span()),
                    includes: resolver.included().to_vec(),
                });
            }
        }
        grammar.templates = templates;
    }

    diag.finish().map_err(GrammarError::Invalid)?;
    Ok(grammar)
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
    crate::util::fnv1a(text.as_bytes())
}
