//! The `.tree` file: a short `key = value` header, a `---` line, and the readable expression.
//!
//! ```text
//! # gpc tree
//! grammar = "nav"
//! grammar_hash = "9f1c0e2a7b3d4c5e"
//! fitness = 7.28
//! generation = 71
//! seed = 42
//! written_by = "gpc 0.1.0"
//! ---
//! ifGreater(min(centralThird(scan_mid)), laser_range, wheels, ones)
//! ```
//!
//! Older files name the writer `engine = "..."`; it is read as `written_by`.

use crate::expr::{pretty, Expr, PrintOptions};
use crate::grammar::{Grammar, Resolver, TemplateNode};
use crate::syntax::expr::{check_nesting, tree_file_expr};
use crate::syntax::{fmt_num, CfgParser, Collector, Diagnostics, Rule, SourceError, Span, SynExpr};
use crate::tree::{const_kind, NodeKind, Tree};
use pest::iterators::Pair;
use pest::Parser;
use std::path::Path;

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
    /// The program that wrote the file (`gpc <version>`).
    pub written_by: String,
}

impl TreeMeta {
    /// Metadata for a tree of `g` written by this build of gpc.
    pub fn new(g: &Grammar) -> TreeMeta {
        TreeMeta {
            grammar: g.name.clone(),
            grammar_hash: Some(g.hash),
            written_by: gpc_version(),
            ..TreeMeta::default()
        }
    }
}

/// `gpc <version>`.
pub fn gpc_version() -> String {
    format!("gpc {}", env!("CARGO_PKG_VERSION"))
}

#[derive(Debug, thiserror::Error)]
pub enum TreeError {
    #[error(transparent)]
    Source(#[from] SourceError),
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
        s.push_str(&format!("fitness = {}\n", fmt_num(f)));
    }
    if let Some(n) = meta.generation {
        s.push_str(&format!("generation = {n}\n"));
    }
    if let Some(n) = meta.seed {
        s.push_str(&format!("seed = {n}\n"));
    }
    s.push_str(&format!("written_by = {:?}\n", meta.written_by));
    s.push_str("---\n");
    s.push_str(&pretty(&Expr::from_tree(g, tree), &PrintOptions::default()));
    s.push('\n');
    s
}

/// Writes a tree file atomically.
pub fn save(path: &Path, g: &Grammar, tree: &Tree, meta: &TreeMeta) -> std::io::Result<()> {
    super::write_atomic(path, to_string(g, tree, meta).as_bytes())
}

/// Reads a tree file and checks it against `g`.
pub fn load(path: &Path, g: &Grammar) -> Result<TreeFile, TreeError> {
    let source = crate::syntax::read_text(path)?;
    parse(&source, path, g)
}

/// The header of tree-file text alone (to find its grammar before the tree can be read).
pub fn parse_header(source: &str, path: &Path) -> Result<TreeMeta, TreeError> {
    let mut diag = Diagnostics::collector(source, path);
    let file = parse_syntax(source, path)?;
    let header = read_header(file, &mut diag);
    diag.finish().map_err(TreeError::Invalid)?;
    Ok(header.meta)
}

/// Parses tree-file text; every mismatch with the grammar is reported with its position.
pub fn parse(source: &str, path: &Path, g: &Grammar) -> Result<TreeFile, TreeError> {
    let mut diag = Diagnostics::collector(source, path);
    let file = parse_syntax(source, path)?;
    let header = read_header(file.clone(), &mut diag);
    let meta = header.meta;
    let mut warnings = Vec::new();
    if let Some(span) = header.grammar_span {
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
    let expr = SynExpr::from_pair(tree_file_expr(file));
    let tree = resolve_tree(&expr, &meta, header.template_span, g, &mut diag);
    diag.finish().map_err(TreeError::Invalid)?;
    Ok(TreeFile {
        meta,
        tree: tree.expect("a tree when there are no errors"),
        warnings,
    })
}

fn parse_syntax<'s>(source: &'s str, path: &Path) -> Result<Pair<'s, Rule>, TreeError> {
    check_nesting(source, path).map_err(|d| TreeError::Invalid(d.into()))?;
    match CfgParser::parse(Rule::tree_file, source) {
        Ok(mut p) => Ok(p.next().expect("tree_file")),
        Err(e) => {
            let mut d = Diagnostics::collector(source, path);
            d.syntax(e);
            Err(TreeError::Invalid(d.into_diagnostics()))
        }
    }
}

/// A header as read, with the places of the values later checks point at.
struct Header {
    meta: TreeMeta,
    grammar_span: Option<Span>,
    template_span: Span,
}

fn read_header(file: Pair<'_, Rule>, diag: &mut Collector<'_>) -> Header {
    let mut h = Header {
        meta: TreeMeta::default(),
        grammar_span: None,
        template_span: Span::default(),
    };
    let Some(header) = file.into_inner().find(|p| p.as_rule() == Rule::header) else {
        return h;
    };
    for line in header.into_inner() {
        let mut it = line.into_inner();
        let key = it.next().expect("key");
        let val = it
            .next()
            .expect("value")
            .into_inner()
            .next()
            .expect("value");
        let vspan = Span::of(&val.as_span());
        let is_string = val.as_rule() == Rule::string;
        let text = match val.as_rule() {
            Rule::string => val
                .into_inner()
                .next()
                .map_or("", |b| b.as_str())
                .to_string(),
            _ => val.as_str().to_string(),
        };
        let mut bad = |what: &str| diag.error(vspan, format!("`{}` must be {what}", key.as_str()));
        let m = &mut h.meta;
        match key.as_str() {
            "grammar" if is_string => {
                h.grammar_span = Some(vspan);
                m.grammar = text;
            }
            "grammar" => bad("a quoted name"),
            "grammar_hash" => match u64::from_str_radix(&text, 16) {
                Ok(v) if is_string => m.grammar_hash = Some(v),
                _ => bad("a quoted hexadecimal hash"),
            },
            "template" if is_string => {
                h.template_span = vspan;
                m.template = Some(text);
            }
            "template" => bad("a quoted template name"),
            "fitness" => match text.parse::<f64>() {
                Ok(f) if !is_string => m.fitness = Some(f),
                _ => bad("a number"),
            },
            "generation" => match text.parse::<u64>() {
                Ok(n) if !is_string => m.generation = Some(n),
                _ => bad("a whole number"),
            },
            "seed" => match text.parse::<u64>() {
                Ok(n) if !is_string => m.seed = Some(n),
                _ => bad("a whole number"),
            },
            "written_by" | "engine" if is_string => m.written_by = text,
            "written_by" | "engine" => bad("a quoted program name"),
            other => diag.error(
                Span::of(&key.as_span()),
                format!(
                    "unknown header key `{other}` (known: grammar, grammar_hash, template, \
                     fitness, generation, seed, written_by)"
                ),
            ),
        }
    }
    h
}

/// The tree an expression stands for, with its template's frozen parts marked.
fn resolve_tree(
    expr: &SynExpr,
    meta: &TreeMeta,
    template_span: Span,
    g: &Grammar,
    diag: &mut Collector<'_>,
) -> Option<Tree> {
    let template = meta.template.as_ref().and_then(|name| {
        let t = g.template(name);
        match t.map(|t| &t.unavailable) {
            None => diag.error(
                template_span,
                format!("the grammar has no template `{name}`"),
            ),
            Some(Some(d)) => {
                let why = d.errors.first().map_or(String::new(), |e| {
                    format!(": {} (at {}:{}:{})", e.message, e.path, e.line, e.col)
                });
                diag.error(
                    template_span,
                    format!("the grammar's template `{name}` cannot be used{why}"),
                )
            }
            Some(None) => {}
        }
        t.filter(|t| t.unavailable.is_none())
    });
    let resolved = Resolver::for_tree(g).resolve_spanned(expr, g.start, diag)?;
    let spans: Vec<Span> = resolved.iter().map(|(_, s)| *s).collect();
    let items = resolved
        .into_iter()
        .map(|(n, _)| {
            let kind = match n {
                TemplateNode::Alt(a) => NodeKind::Alt(a),
                TemplateNode::Const(v) => const_kind(&v),
                TemplateNode::Hole(_) => unreachable!("trees have no holes"),
            };
            (kind, false)
        })
        .collect();
    let mut tree = Tree::from_preorder(g, items);
    if let Some(t) = template {
        if let Err((i, msg)) = tree.apply_template(g, t) {
            diag.error(spans.get(i).copied().unwrap_or_default(), msg);
        }
    }
    let types = tree.types(g);
    for (i, n) in tree.nodes.iter().enumerate() {
        if let NodeKind::Const(bits) = &n.kind {
            if !n.frozen && !g.admits_constant(types[i], bits) {
                diag.error(
                    spans[i],
                    format!(
                        "a literal constant is only allowed in a template's frozen part, or as one number where the grammar has `{} ::= const(lo, hi)` with lo ≤ it ≤ hi",
                        g.nonterminals[types[i]]
                    ),
                );
            }
        }
    }
    Some(tree)
}

/// Where the grammar of the tree file at `path` is, unless the caller names one: `grammar.cfg`
/// beside the tree (a run directory), else `grammars/<name>.cfg` with the name from the
/// tree's header, looked for in the working directory, then beside each folder above the tree
/// (so `controllers/x.tree` finds the checkout's `grammars/` from anywhere), then in the
/// checkout gpc was built from.
pub fn grammar_of(path: &Path) -> Result<std::path::PathBuf, TreeError> {
    let beside = path.parent().unwrap_or(Path::new(".")).join("grammar.cfg");
    if beside.exists() {
        return Ok(beside);
    }
    let text = crate::syntax::read_text(path)?;
    let meta = parse_header(&text, path)?;
    if meta.grammar.is_empty() {
        let d = crate::syntax::Diagnostic::new(
            &text,
            path,
            Span::at(0),
            "the header names no grammar (`grammar = \"nav\"`); give one with --grammar",
        );
        return Err(TreeError::Invalid(d.into()));
    }
    let file = format!("{}.cfg", meta.grammar);
    let tree_dir = std::path::absolute(path)
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf));
    let mut candidates = vec![std::path::PathBuf::from("grammars").join(&file)];
    if let Some(dir) = &tree_dir {
        candidates.extend(dir.ancestors().map(|a| a.join("grammars").join(&file)));
    }
    candidates.push(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("grammars")
            .join(&file),
    );
    if let Some(found) = candidates.iter().find(|c| c.is_file()) {
        return Ok(found.clone());
    }
    // None found: the header's key is the mistake, so the error points there.
    let at = crate::syntax::keys::toml_key(&text, "grammar").unwrap_or(Span::at(0));
    let d = crate::syntax::Diagnostic::new(
        &text,
        path,
        at,
        format!(
            "the header names grammar `{}`, and there is no grammars/{} here, beside a \
             folder above the tree, or in gpc's own grammars; give the grammar with --grammar",
            meta.grammar, file
        ),
    );
    Err(TreeError::Invalid(d.into()))
}

/// Loads the tree file at `path` with its grammar: `grammar` if given, else the one
/// [`grammar_of`] finds. A run directory's included tree (`include.tree` beside its grammar)
/// is read in place of the template's `include(...)`.
pub fn load_with_grammar(
    path: &Path,
    grammar: Option<&Path>,
) -> Result<(std::sync::Arc<Grammar>, TreeFile), LoadError> {
    let gpath = match grammar {
        Some(p) => p.to_path_buf(),
        None => grammar_of(path)?,
    };
    let include = gpath
        .parent()
        .map(|d| d.join("include.tree"))
        .filter(|p| p.exists());
    let g = std::sync::Arc::new(Grammar::load_with(&gpath, include.as_deref())?);
    let tf = load(path, &g)?;
    Ok((g, tf))
}

/// A tree or its grammar that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error(transparent)]
    Tree(#[from] TreeError),
    #[error(transparent)]
    Grammar(#[from] crate::grammar::GrammarError),
}
