//! Resolving expressions against a grammar: from `min(centralThird(scan_mid))` as written in a
//! template or `.tree` file to the alternatives of a derivation (type-directed, re-finding
//! the chain productions that printing elides), reading `include(...)`d trees on the way.

use super::{AltId, Grammar, NtId, Rhs, TemplateNode};
use crate::ir::Operation;
use crate::syntax::expr::{check_nesting, tree_file_expr};
use crate::syntax::{CfgParser, Collector, Diagnostics, Rule, Span, SynExpr, SynKind};
use pest::Parser;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};

/// What a resolution may contain.
#[derive(Clone, Debug)]
struct Allowed {
    holes: bool,
    includes: bool,
    consts: bool,
}

/// Matches expressions to a grammar, type-directed from an expected non-terminal. Chain
/// productions (`S → R`) are not printed, so they are found again by the shortest chain.
pub struct Resolver<'g> {
    grammar: &'g Grammar,
    base_dir: PathBuf,
    allowed: Allowed,
    /// Replaces the path of every `include(...)` (the command line's `--include`).
    include_override: Option<PathBuf>,
    depth: usize,
    included: Vec<PathBuf>,
    /// How many of the errors reported were included files that do not exist.
    missing: usize,
}

/// Why an `include(...)` failed: its file does not exist, or it is wrong (not a readable
/// regular text file, or a tree that does not fit).
enum IncludeError {
    Missing(String),
    Invalid(String),
}

/// A resolved node with the span of the text it came from.
pub type Resolved = Vec<(TemplateNode, Span)>;

impl<'g> Resolver<'g> {
    pub fn for_template(grammar: &'g Grammar, path: &Path) -> Resolver<'g> {
        Resolver {
            grammar,
            base_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            allowed: Allowed {
                holes: true,
                includes: true,
                consts: true,
            },
            include_override: None,
            depth: 0,
            included: Vec::new(),
            missing: 0,
        }
    }

    pub fn with_include_override(mut self, path: Option<PathBuf>) -> Self {
        self.include_override = path;
        self
    }

    /// The files `include(...)` read so far.
    pub fn included(&self) -> &[PathBuf] {
        &self.included
    }

    /// How many errors reported so far were an included file that does not exist (as opposed
    /// to a mistake in the text resolved or in the file included).
    pub fn missing(&self) -> usize {
        self.missing
    }

    /// For `.tree` files: no holes or includes; literal constants only where a template has
    /// them (checked when the tree is matched to its template).
    pub fn for_tree(grammar: &'g Grammar) -> Resolver<'g> {
        Resolver {
            grammar,
            base_dir: PathBuf::new(),
            allowed: Allowed {
                holes: false,
                includes: false,
                consts: true,
            },
            include_override: None,
            depth: 0,
            included: Vec::new(),
            missing: 0,
        }
    }

    /// Resolves `e` as a derivation of `nt`, reporting every mismatch to `diag`.
    pub fn resolve(
        &mut self,
        e: &SynExpr,
        nt: NtId,
        diag: &mut Collector<'_>,
    ) -> Option<Vec<TemplateNode>> {
        self.resolve_spanned(e, nt, diag)
            .map(|v| v.into_iter().map(|(n, _)| n).collect())
    }

    pub fn resolve_spanned(
        &mut self,
        e: &SynExpr,
        nt: NtId,
        diag: &mut Collector<'_>,
    ) -> Option<Resolved> {
        let mut out = Vec::new();
        let before = diag_len(diag);
        self.walk(e, nt, diag, &mut out);
        (diag_len(diag) == before).then_some(out)
    }

    fn walk(&mut self, e: &SynExpr, nt: NtId, diag: &mut Collector<'_>, out: &mut Resolved) {
        match &e.kind {
            SynKind::Frozen(inner) => self.walk(inner, nt, diag, out),
            SynKind::Call {
                name,
                name_span,
                args,
                ..
            } => {
                let Some(path) = self.call_alts(name, *name_span, args.len(), nt, diag) else {
                    return;
                };
                let last = *path.last().expect("non-empty path");
                for &a in &path {
                    out.push((TemplateNode::Alt(a), e.span));
                }
                let Rhs::Op { args: arg_nts, .. } = &self.grammar.alts[last].rhs else {
                    unreachable!("found an op alternative")
                };
                for (arg, &ant) in args.iter().zip(arg_nts) {
                    self.walk(arg, ant, diag, out);
                }
            }
            SynKind::Name(name) => self.walk_name(e, name, nt, diag, out),
            SynKind::Const(v) => self.walk_const(e, v, nt, diag, out),
            SynKind::Hole(name) => self.walk_hole(e, name, nt, diag, out),
            SynKind::Include { file, part } => self.walk_include(e, file, part, nt, diag, out),
        }
    }

    /// The alternatives from `nt` down to the one applying operation `name` with `n_args`
    /// arguments, or None once the error is reported.
    fn call_alts(
        &self,
        name: &str,
        name_span: Span,
        n_args: usize,
        nt: NtId,
        diag: &mut Collector<'_>,
    ) -> Option<Vec<AltId>> {
        let g = self.grammar;
        let nt_name = &g.nonterminals[nt];
        let Some(op) = Operation::from_name(name) else {
            let hint = if g.input(name).is_some() {
                format!("`{name}` is an input, not an operation: drop the parentheses")
            } else {
                format!("unknown operation `{name}`")
            };
            diag.error(name_span, hint);
            return None;
        };
        if op.arity() != n_args {
            diag.error(
                name_span,
                format!(
                    "`{name}` takes {} argument{}, not {}",
                    op.arity(),
                    if op.arity() == 1 { "" } else { "s" },
                    n_args
                ),
            );
            return None;
        }
        let found = self
            .grammar
            .derivation(nt, |rhs| matches!(rhs, Rhs::Op { op: o, .. } if *o == op));
        let Some(path) = found else {
            diag.error(
                name_span,
                format!("no production of `{nt_name}` applies `{name}` here"),
            );
            return None;
        };
        Some(path)
    }

    /// An input, with the chain productions from `nt` down to it.
    fn walk_name(
        &mut self,
        e: &SynExpr,
        name: &str,
        nt: NtId,
        diag: &mut Collector<'_>,
        out: &mut Resolved,
    ) {
        let g = self.grammar;
        let nt_name = &g.nonterminals[nt];
        let Some(input) = g.input(name) else {
            let msg = if Operation::from_name(name).is_some() {
                format!("operation `{name}` needs its arguments: `{name}(...)`")
            } else {
                format!("unknown input `{name}`")
            };
            diag.error(e.span, msg);
            return;
        };
        match self.grammar.derivation(nt, |rhs| *rhs == Rhs::Input(input)) {
            Some(path) => out.extend(path.into_iter().map(|a| (TemplateNode::Alt(a), e.span))),
            None => diag.error(
                e.span,
                format!("no production of `{nt_name}` gives the input `{name}`"),
            ),
        }
    }

    /// A literal constant (templates only).
    fn walk_const(
        &mut self,
        e: &SynExpr,
        v: &[f64],
        nt: NtId,
        diag: &mut Collector<'_>,
        out: &mut Resolved,
    ) {
        if !self.allowed.consts {
            diag.error(e.span, "literal constants are only allowed in templates");
            return;
        }
        // An evolved constant of a type below `nt` is printed without the chain
        // productions above it (`S → R → const`): find them again.
        let below = self
            .grammar
            .derivation(nt, |rhs| matches!(rhs, Rhs::Random(r) if r.admits(v)));
        if let Some(mut path) = below {
            path.pop();
            out.extend(path.into_iter().map(|a| (TemplateNode::Alt(a), e.span)));
        }
        out.push((TemplateNode::Const(v.to_vec()), e.span));
    }

    /// A hole `?R` (templates only), below the chain productions that lead to its type.
    fn walk_hole(
        &mut self,
        e: &SynExpr,
        name: &str,
        nt: NtId,
        diag: &mut Collector<'_>,
        out: &mut Resolved,
    ) {
        let g = self.grammar;
        let nt_name = &g.nonterminals[nt];
        if !self.allowed.holes {
            diag.error(e.span, "holes `?R` are only allowed in templates");
            return;
        }
        let Some(hole_nt) = g.nt(name) else {
            diag.error(e.span, format!("undefined non-terminal `{name}`"));
            return;
        };
        if hole_nt == nt {
            out.push((TemplateNode::Hole(nt), e.span));
        } else {
            match self
                .grammar
                .derivation(nt, |rhs| *rhs == Rhs::Chain(hole_nt))
            {
                Some(path) => {
                    out.extend(path.into_iter().map(|a| (TemplateNode::Alt(a), e.span)));
                    out.push((TemplateNode::Hole(hole_nt), e.span));
                }
                None => diag.error(
                    e.span,
                    format!("a `{name}` cannot stand where a `{nt_name}` is expected"),
                ),
            }
        }
    }

    /// `include("file", k)` (templates only): the included tree's nodes.
    fn walk_include(
        &mut self,
        e: &SynExpr,
        file: &str,
        part: &Option<(String, Span)>,
        nt: NtId,
        diag: &mut Collector<'_>,
        out: &mut Resolved,
    ) {
        if !self.allowed.includes {
            diag.error(e.span, "include(...) is only allowed in templates");
            return;
        }
        if self.depth > 8 {
            diag.error(e.span, "includes nested too deeply (a cycle?)");
            return;
        }
        let path = match &self.include_override {
            Some(p) => p.clone(),
            None => self.base_dir.join(file),
        };
        self.included.push(path.clone());
        let part = match part {
            None => None,
            Some((text, span)) => match text.parse::<usize>() {
                Ok(k) if k >= 1 => Some(k),
                _ => {
                    diag.error(
                        *span,
                        format!("`{text}` is not a part number (1 for the first)"),
                    );
                    return;
                }
            },
        };
        match self.include(&path, part, nt) {
            Ok(nodes) => out.extend(nodes.into_iter().map(|n| (n, e.span))),
            Err(IncludeError::Missing(msg)) => {
                self.missing += 1;
                diag.error(e.span, msg)
            }
            Err(IncludeError::Invalid(msg)) => diag.error(e.span, msg),
        }
    }

    /// Reads a `.tree` file and resolves its expression, or its `part`-th evolved part
    /// ([`SynExpr::evolved_parts`], 1-based), as a `nt`.
    fn include(
        &mut self,
        path: &Path,
        part: Option<usize>,
        nt: NtId,
    ) -> Result<Vec<TemplateNode>, IncludeError> {
        use crate::syntax::SourceError;
        let source = crate::syntax::source::read_text(path).map_err(|e| {
            let msg = format!("cannot include {e}");
            match &e {
                SourceError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
                    IncludeError::Missing(msg)
                }
                _ => IncludeError::Invalid(msg),
            }
        })?;
        self.include_text(&source, path, part, nt)
            .map_err(IncludeError::Invalid)
    }

    /// [`Resolver::include`] of the text read from `path`.
    fn include_text(
        &mut self,
        source: &str,
        path: &Path,
        part: Option<usize>,
        nt: NtId,
    ) -> Result<Vec<TemplateNode>, String> {
        let mut inner = Diagnostics::collector(source, path);
        if let Err(d) = check_nesting(source, path) {
            return Err(format!("in the included tree:\n{d}"));
        }
        let expr = match CfgParser::parse(Rule::tree_file, source) {
            Ok(mut p) => tree_file_expr(p.next().expect("tree_file")),
            Err(e) => {
                inner.syntax(e);
                return Err(format!(
                    "in the included tree:\n{}",
                    inner.into_diagnostics()
                ));
            }
        };
        let whole = SynExpr::from_pair(expr);
        let syn = match part {
            None => whole,
            Some(k) => {
                let parts = whole.evolved_parts();
                match parts.get(k - 1) {
                    Some(&p) => p.clone(),
                    None => {
                        return Err(format!(
                            "{} has {} evolved part{}, so there is no part {k}",
                            path.display(),
                            parts.len(),
                            if parts.len() == 1 { "" } else { "s" }
                        ))
                    }
                }
            }
        };
        let mut nested = Resolver {
            grammar: self.grammar,
            base_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            allowed: Allowed {
                holes: false,
                includes: true,
                consts: true,
            },
            include_override: None,
            depth: self.depth + 1,
            included: Vec::new(),
            missing: 0,
        };
        // An included tree is a whole program: its own start chain (`S → R`) is skipped so
        // that it fits below an `R`.
        let syn = strip_frozen(&syn);
        match nested.resolve(&syn, nt, &mut inner) {
            Some(nodes) => Ok(nodes),
            None => Err(format!(
                "the included tree does not fit here:\n{}",
                inner.into_diagnostics()
            )),
        }
    }
}

impl Grammar {
    /// The shortest chain of alternatives from `nt` to one whose right side satisfies `want`:
    /// `[chain..., target]`, ties to the alternative declared first. This is how printed text
    /// is read back, so it decides which of several derivations that print alike a tree file
    /// means (see [`crate::tree::Tree::canonical`]).
    pub fn derivation(&self, nt: NtId, want: impl Fn(&Rhs) -> bool) -> Option<Vec<AltId>> {
        let g = self;
        let mut queue: VecDeque<(NtId, Vec<AltId>)> = VecDeque::from([(nt, vec![])]);
        let mut seen = vec![false; g.nonterminals.len()];
        seen[nt] = true;
        while let Some((cur, path)) = queue.pop_front() {
            if let Some(a) = g.alts.iter().position(|a| a.lhs == cur && want(&a.rhs)) {
                let mut p = path;
                p.push(a);
                return Some(p);
            }
            for (i, a) in g.alts.iter().enumerate() {
                if let (true, Rhs::Chain(next)) = (a.lhs == cur, &a.rhs) {
                    if !seen[*next] {
                        seen[*next] = true;
                        let mut p = path.clone();
                        p.push(i);
                        queue.push_back((*next, p));
                    }
                }
            }
        }
        None
    }

    /// A derivation the selection `enabled` allows whose text would read back through an
    /// alternative it leaves out: `(from, alt, read_back)`, the type `alt` is reached from by
    /// enabled chains and the derivation reading its text gives. With subset 8 alone,
    /// `S → R → ifGrDelay(...)` prints like, and reads back as, subset 3's `S → ifGrDelay`.
    pub fn unreadable(&self, enabled: &[bool]) -> Option<(NtId, AltId, Vec<AltId>)> {
        for from in 0..self.nonterminals.len() {
            for below in self.chain_reach(from, enabled) {
                for (a, alt) in self.alts.iter().enumerate() {
                    if !enabled[a] || alt.lhs != below {
                        continue;
                    }
                    let path = match &alt.rhs {
                        Rhs::Chain(_) => continue,
                        Rhs::Random(r) => {
                            let lo = [r.lo()];
                            self.derivation(from, |x| matches!(x, Rhs::Random(c) if c.admits(&lo)))
                        }
                        rhs => self.derivation(from, |x| x.prints_like(rhs)),
                    };
                    if let Some(path) = path.filter(|p| p.iter().any(|&b| !enabled[b])) {
                        return Some((from, a, path));
                    }
                }
            }
        }
        None
    }

    /// The non-terminals `nt` reaches through enabled chain productions, itself first.
    fn chain_reach(&self, nt: NtId, enabled: &[bool]) -> Vec<NtId> {
        let mut reach = vec![nt];
        let mut k = 0;
        while k < reach.len() {
            let cur = reach[k];
            for (a, alt) in self.alts.iter().enumerate() {
                if let (true, true, Rhs::Chain(next)) = (enabled[a], alt.lhs == cur, &alt.rhs) {
                    if !reach.contains(next) {
                        reach.push(*next);
                    }
                }
            }
            k += 1;
        }
        reach
    }
}

fn strip_frozen(e: &SynExpr) -> SynExpr {
    match &e.kind {
        SynKind::Frozen(inner) => strip_frozen(inner),
        _ => e.clone(),
    }
}

fn diag_len(d: &Collector<'_>) -> usize {
    d.len()
}
