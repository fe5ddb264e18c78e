//! The `.tree` file: a short `key = value` header, a `---` line, and the readable expression.
//!
//! ```text
//! # gpc tree
//! grammar = "nav"
//! grammar_hash = "9f1c0e2a7b3d4c5e"
//! fitness = 7.28
//! generation = 71
//! seed = 42
//! engine = "gpc 0.1.0"
//! ---
//! ifGreater(min(centralThird(scan_mid)), laser_range, wheels, ones)
//! ```

use super::syntax::{Resolver, SynExpr};
use super::{NodeKind, Tree};
use crate::expr::{pretty, Expr, PrintOptions};
use crate::grammar::{CfgParser, Diagnostics, Grammar, PestRule as Rule, Span, TemplateNode};
use pest::Parser;
use std::path::{Path, PathBuf};

/// What a tree file says about its tree.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TreeMeta {
    pub grammar: String,
    /// The grammar's content hash when the tree was written.
    pub grammar_hash: Option<u64>,
    /// The template whose frozen parts the tree carries.
    pub template: Option<String>,
    pub fitness: Option<f64>,
    pub generation: Option<u64>,
    pub seed: Option<u64>,
    pub engine: String,
}

impl TreeMeta {
    /// Metadata for a tree of `g` written by this build of gpc.
    pub fn new(g: &Grammar) -> TreeMeta {
        TreeMeta {
            grammar: g.name.clone(),
            grammar_hash: Some(g.hash),
            engine: engine_version(),
            ..TreeMeta::default()
        }
    }
}

/// `gpc <version>`.
pub fn engine_version() -> String {
    format!("gpc {}", env!("CARGO_PKG_VERSION"))
}

#[derive(Debug, thiserror::Error)]
pub enum TreeError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{0}")]
    Invalid(Diagnostics),
}

/// A loaded tree with its header and any warnings (such as a changed grammar hash).
#[derive(Clone, Debug)]
pub struct TreeFile {
    pub meta: TreeMeta,
    pub tree: Tree,
    pub warnings: Vec<String>,
}

/// Writes a tree file's text.
pub fn to_string(g: &Grammar, tree: &Tree, meta: &TreeMeta) -> String {
    let mut s = String::from("# gpc tree\n");
    s.push_str(&format!("grammar = {:?}\n", meta.grammar));
    if let Some(h) = meta.grammar_hash {
        s.push_str(&format!("grammar_hash = \"{h:016x}\"\n"));
    }
    if let Some(t) = &meta.template {
        s.push_str(&format!("template = {t:?}\n"));
    }
    if let Some(f) = meta.fitness {
        s.push_str(&format!("fitness = {}\n", crate::expr::fmt_num(f)));
    }
    if let Some(n) = meta.generation {
        s.push_str(&format!("generation = {n}\n"));
    }
    if let Some(n) = meta.seed {
        s.push_str(&format!("seed = {n}\n"));
    }
    s.push_str(&format!("engine = {:?}\n", meta.engine));
    s.push_str("---\n");
    s.push_str(&pretty(&Expr::from_tree(g, tree), &PrintOptions::default()));
    s.push('\n');
    s
}

/// Writes a tree file atomically.
pub fn save(path: &Path, g: &Grammar, tree: &Tree, meta: &TreeMeta) -> std::io::Result<()> {
    crate::util::write_atomic(path, to_string(g, tree, meta).as_bytes())
}

/// Reads a tree file and checks it against `g`.
pub fn load(path: &Path, g: &Grammar) -> Result<TreeFile, TreeError> {
    let source = std::fs::read_to_string(path).map_err(|e| TreeError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    parse(&source, path, g)
}

/// Parses tree-file text; every mismatch with the grammar is reported with its position.
pub fn parse(source: &str, path: &Path, g: &Grammar) -> Result<TreeFile, TreeError> {
    let mut diag = Diagnostics::collector(source, path);
    let file = match CfgParser::parse(Rule::tree_file, source) {
        Ok(mut p) => p.next().expect("tree_file"),
        Err(e) => {
            diag.syntax(e);
            return Err(TreeError::Invalid(diag.finish().unwrap_err()));
        }
    };
    let mut meta = TreeMeta::default();
    let mut expr = None;
    let mut warnings = Vec::new();
    let mut grammar_span = None;
    let mut template_span = Span::default();
    for part in file.into_inner() {
        match part.as_rule() {
            Rule::header => {
                for line in part.into_inner() {
                    let mut it = line.into_inner();
                    let key = it.next().expect("key");
                    let val = it
                        .next()
                        .expect("value")
                        .into_inner()
                        .next()
                        .expect("value");
                    let vspan = Span::of(&val.as_span());
                    let text = match val.as_rule() {
                        Rule::string => val
                            .into_inner()
                            .next()
                            .map_or("", |b| b.as_str())
                            .to_string(),
                        _ => val.as_str().to_string(),
                    };
                    let is_string = source[vspan.start..].starts_with('"');
                    let mut bad = |what: &str| {
                        diag.error(vspan, format!("`{}` must be {what}", key.as_str()))
                    };
                    match key.as_str() {
                        "grammar" if is_string => {
                            grammar_span = Some(vspan);
                            meta.grammar = text;
                        }
                        "grammar" => bad("a quoted name"),
                        "grammar_hash" => match u64::from_str_radix(&text, 16) {
                            Ok(h) if is_string => meta.grammar_hash = Some(h),
                            _ => bad("a quoted hexadecimal hash"),
                        },
                        "template" if is_string => {
                            template_span = vspan;
                            meta.template = Some(text);
                        }
                        "template" => bad("a quoted template name"),
                        "fitness" => match text.parse::<f64>() {
                            Ok(f) if !is_string => meta.fitness = Some(f),
                            _ => bad("a number"),
                        },
                        "generation" => match text.parse::<u64>() {
                            Ok(n) if !is_string => meta.generation = Some(n),
                            _ => bad("a whole number"),
                        },
                        "seed" => match text.parse::<u64>() {
                            Ok(n) if !is_string => meta.seed = Some(n),
                            _ => bad("a whole number"),
                        },
                        "engine" if is_string => meta.engine = text,
                        "engine" => bad("a quoted version"),
                        other => diag.error(
                            Span::of(&key.as_span()),
                            format!(
                                "unknown header key `{other}` (known: grammar, grammar_hash, \
                                 template, fitness, generation, seed, engine)"
                            ),
                        ),
                    }
                }
            }
            Rule::expr => expr = Some(SynExpr::from_pair(part)),
            _ => {}
        }
    }
    if let Some(span) = grammar_span {
        if meta.grammar != g.name {
            diag.error(
                span,
                format!(
                    "this tree is for grammar `{}`, but `{}` is `{}`",
                    meta.grammar,
                    g.path.display(),
                    g.name
                ),
            );
        }
    }
    if meta.grammar_hash.is_some_and(|h| h != g.hash) {
        warnings.push(format!(
            "{}: the grammar `{}` changed since this tree was written (hash {:016x}, now {:016x})",
            path.display(),
            g.name,
            meta.grammar_hash.unwrap_or(0),
            g.hash
        ));
    }
    let template = match &meta.template {
        Some(name) => match g.template(name) {
            Some(t) => Some(t),
            None => {
                diag.error(
                    template_span,
                    format!("the grammar has no template `{name}`"),
                );
                None
            }
        },
        None => None,
    };
    let expr = expr.expect("tree_file has an expression");
    let mut resolver = Resolver::for_tree(g);
    let resolved = resolver.resolve_spanned(&expr, g.start, &mut diag);
    let Some(resolved) = resolved else {
        return Err(TreeError::Invalid(diag.finish().unwrap_err()));
    };
    let spans: Vec<Span> = resolved.iter().map(|(_, s)| *s).collect();
    let items = resolved
        .into_iter()
        .map(|(n, _)| {
            let kind = match n {
                TemplateNode::Alt(a) => NodeKind::Alt(a),
                TemplateNode::Const(v) => super::const_kind(&v),
                TemplateNode::Hole(_) => unreachable!("trees have no holes"),
            };
            (kind, false)
        })
        .collect();
    let mut tree = Tree::from_preorder(g, items);
    if let Some(t) = template {
        if let Err((i, msg)) = t.apply_to(g, &mut tree) {
            diag.error(spans.get(i).copied().unwrap_or_default(), msg);
        }
    }
    for (i, n) in tree.nodes.iter().enumerate() {
        if !n.frozen && matches!(n.kind, NodeKind::Const(_)) {
            diag.error(
                spans[i],
                "a literal constant is only allowed in a template's frozen part",
            );
        }
    }
    diag.finish().map_err(TreeError::Invalid)?;
    Ok(TreeFile {
        meta,
        tree,
        warnings,
    })
}
