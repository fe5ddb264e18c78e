//! `gpc check`, `gpc show` and `gpc eval`: the language-level commands.

use anyhow::{Context, Result};
use gpc::expr::{self, Expr, PrintOptions};
use gpc::grammar::{self, Grammar, InputKind, Language, Rhs, Selection};
use gpc::inputs;
use gpc::interp::Interpreter;
use gpc::tree::file::{self as treefile, TreeFile};
use gpc::tree::{NodeKind, Tree};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// The grammar file (.cfg).
    pub file: PathBuf,
    /// Also print minDS/maxDS for these production subsets only (e.g. 1,2).
    #[arg(long, value_delimiter = ',')]
    pub subsets: Vec<u32>,
}

pub fn check(a: CheckArgs) -> Result<()> {
    let g = Grammar::load(&a.file)?;
    print!("{}", grammar::summary(&g));
    if !a.subsets.is_empty() {
        let g = Arc::new(g);
        let lang = Language::new(
            g.clone(),
            &Selection {
                subsets: a.subsets.clone(),
                inputs: None,
            },
        )?;
        println!("\nwith subsets {:?} only:", a.subsets);
        for (nt, name) in g.nonterminals.iter().enumerate() {
            let min = lang.depths.nt_min[nt].map_or("-".into(), |m| m.to_string());
            let max = lang.depths.nt_max[nt].map_or("-".into(), |m| m.to_string());
            println!(
                "  {name:<5} {min:>3} / {max}   ({} alternatives)",
                lang.by_nt[nt].len()
            );
        }
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct GrammarArg {
    /// The grammar of the tree; by default `grammar.cfg` beside the tree, else
    /// `grammars/<name>.cfg` with the name from the tree's header.
    #[arg(long, short = 'g')]
    pub grammar: Option<PathBuf>,
}

/// Finds the grammar of a tree file and loads both.
pub fn load_tree(path: &Path, grammar: &GrammarArg) -> Result<(Arc<Grammar>, TreeFile)> {
    let gpath = match &grammar.grammar {
        Some(p) => p.clone(),
        None => {
            let beside = path.parent().unwrap_or(Path::new(".")).join("grammar.cfg");
            if beside.exists() {
                beside
            } else {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("cannot read {}", path.display()))?;
                let name = header_grammar(&text).with_context(|| {
                    format!(
                        "{}: the header names no grammar; give one with --grammar",
                        path.display()
                    )
                })?;
                PathBuf::from("grammars").join(format!("{name}.cfg"))
            }
        }
    };
    // A run directory keeps its template's included tree as include.tree beside grammar.cfg.
    let include = gpath
        .parent()
        .map(|d| d.join("include.tree"))
        .filter(|p| p.exists());
    let g = Arc::new(Grammar::load_with(&gpath, include.as_deref())?);
    let tf = treefile::load(path, &g)?;
    for w in &tf.warnings {
        eprintln!("warning: {w}");
    }
    Ok((g, tf))
}

fn header_grammar(text: &str) -> Option<String> {
    text.lines()
        .take_while(|l| l.trim() != "---")
        .find_map(|l| {
            let (k, v) = l.split_once('=')?;
            (k.trim() == "grammar").then(|| v.trim().trim_matches('"').to_string())
        })
}

#[derive(clap::Args, Debug)]
pub struct ShowArgs {
    /// The tree file.
    pub file: PathBuf,
    #[command(flatten)]
    pub grammar: GrammarArg,
    /// An indented derivation tree, one production per line.
    #[arg(long, conflicts_with_all = ["dot", "stats"])]
    pub tree: bool,
    /// Graphviz DOT of the derivation tree.
    #[arg(long, conflicts_with_all = ["tree", "stats"])]
    pub dot: bool,
    /// Size, depth, inputs and operations used.
    #[arg(long, conflicts_with_all = ["tree", "dot"])]
    pub stats: bool,
    /// The effective controller: constants folded, dead branches removed.
    #[arg(long)]
    pub simplify: bool,
    /// Line width for the expression.
    #[arg(long, default_value_t = 100)]
    pub width: usize,
    /// Run the tree on these maps and draw the trajectories (with --svg / --png).
    #[arg(long = "map", num_args = 1..)]
    pub maps: Vec<PathBuf>,
    /// Write the trajectory picture as SVG.
    #[arg(long, requires = "maps")]
    pub svg: Option<PathBuf>,
    /// Write the trajectory picture as PNG.
    #[arg(long, requires = "maps")]
    pub png: Option<PathBuf>,
    /// Episode length for the pictures, in seconds.
    #[arg(long, default_value_t = 30.0)]
    pub time: f64,
}

pub fn show(a: ShowArgs) -> Result<()> {
    if !a.maps.is_empty() {
        if a.svg.is_none() && a.png.is_none() {
            anyhow::bail!("--map draws pictures: give --svg FILE and/or --png FILE");
        }
        return super::run::pictures(
            &a.file,
            &a.grammar,
            &a.maps,
            a.time,
            a.svg.as_deref(),
            a.png.as_deref(),
        );
    }
    let (g, tf) = load_tree(&a.file, &a.grammar)?;
    let t = &tf.tree;
    let mut out = String::new();
    if a.tree {
        out = ascii_tree(&g, t);
    } else if a.dot {
        out = dot(&g, t);
    } else if a.stats {
        out = stats(&g, t);
    } else {
        let mut e = Expr::from_tree(&g, t);
        if a.simplify {
            e = expr::simplify(&e);
        }
        out.push_str(&expr::pretty(
            &e,
            &PrintOptions {
                width: a.width,
                mark_frozen: true,
            },
        ));
        out.push('\n');
    }
    std::io::stdout().write_all(out.as_bytes())?;
    Ok(())
}

fn node_label(g: &Grammar, t: &Tree, i: usize) -> String {
    match &t.nodes[i].kind {
        NodeKind::Const(bits) => format!("{:?}", gpc::tree::const_values(bits)),
        NodeKind::Alt(a) => {
            let mut s = g.alt_text(*a);
            if let Rhs::Input(inp) = g.alts[*a].rhs {
                s.push_str(&format!(" ({})", g.inputs[inp].name));
            }
            s
        }
    }
}

/// The derivation tree drawn with box characters; frozen nodes are marked.
pub fn ascii_tree(g: &Grammar, t: &Tree) -> String {
    fn walk(
        g: &Grammar,
        t: &Tree,
        i: usize,
        prefix: &str,
        last: bool,
        root: bool,
        out: &mut String,
    ) {
        let branch = if root {
            ""
        } else if last {
            "└─ "
        } else {
            "├─ "
        };
        let mark = if t.nodes[i].frozen { "  [frozen]" } else { "" };
        out.push_str(&format!("{prefix}{branch}{}{mark}\n", node_label(g, t, i)));
        let kids = t.children(i);
        let next = if root {
            String::new()
        } else if last {
            format!("{prefix}   ")
        } else {
            format!("{prefix}│  ")
        };
        for (k, &c) in kids.iter().enumerate() {
            walk(g, t, c, &next, k + 1 == kids.len(), false, out);
        }
    }
    let mut out = String::new();
    walk(g, t, 0, "", true, true, &mut out);
    out
}

/// Graphviz DOT: non-terminal nodes as ellipses, frozen ones grey.
pub fn dot(g: &Grammar, t: &Tree) -> String {
    let mut s = String::from("digraph tree {\n  node [fontname=\"Helvetica\"];\n");
    for i in 0..t.len() {
        let label = node_label(g, t, i).replace('"', "\\\"");
        let style = if t.nodes[i].frozen {
            ", style=filled, fillcolor=\"#dddddd\""
        } else {
            ""
        };
        s.push_str(&format!("  n{i} [label=\"{label}\"{style}];\n"));
        for c in t.children(i) {
            s.push_str(&format!("  n{i} -> n{c};\n"));
        }
    }
    s.push_str("}\n");
    s
}

/// Size, depth, inputs and operations of a tree.
pub fn stats(g: &Grammar, t: &Tree) -> String {
    let e = Expr::from_tree(g, t);
    let prog = expr::lower(&e);
    let mut ops: std::collections::BTreeMap<String, usize> = Default::default();
    for n in &t.nodes {
        if let NodeKind::Alt(a) = n.kind {
            if let Rhs::Op { op, .. } = g.alts[a].rhs {
                *ops.entry(op.name().to_string()).or_default() += 1;
            }
        }
    }
    let used: Vec<String> = t
        .inputs_used(g)
        .into_iter()
        .map(|i| format!("{} ({})", g.inputs[i].id(), g.inputs[i].name))
        .collect();
    let beams = prog.inputs_read(inputs::INPUT_LEN)[inputs::SCAN..]
        .iter()
        .filter(|b| **b)
        .count();
    let frozen = t.nodes.iter().filter(|n| n.frozen).count();
    let mut s = String::new();
    s.push_str(&format!("nodes: {} ({} frozen)\n", t.len(), frozen));
    s.push_str(&format!("expression size: {}\n", e.size()));
    s.push_str(&format!(
        "depth: {} (evolved part: {})\n",
        t.height(),
        t.evolved_height()
    ));
    s.push_str(&format!(
        "inputs used: {}\n",
        if used.is_empty() {
            "none".into()
        } else {
            used.join(", ")
        }
    ));
    s.push_str(&format!(
        "laser beams read: {beams} of {}\n",
        inputs::SCAN_BEAMS
    ));
    s.push_str(&format!(
        "operations: {}\n",
        ops.iter()
            .map(|(k, v)| format!("{k}×{v}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    s.push_str(&format!(
        "IR: {} ops, {} state cells, output length {}\n",
        prog.ops.len(),
        prog.state_len,
        fmt_bound(prog.lens[prog.output as usize])
    ));
    s
}

fn fmt_bound(b: gpc::ir::LenBound) -> String {
    if b.is_exact() {
        b.min.to_string()
    } else {
        format!("{}..={}", b.min, b.max)
    }
}

#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// The tree file.
    pub file: PathBuf,
    #[command(flatten)]
    pub grammar: GrammarArg,
    /// One step: a JSON object keyed by in1..in14 or the inputs' names.
    #[arg(long, conflicts_with = "steps", required_unless_present = "steps")]
    pub inputs: Option<PathBuf>,
    /// A sequence: one JSON object per line, each with an optional `dt` (seconds, default
    /// 0.1); ifGrDelay state carries from line to line.
    #[arg(long)]
    pub steps: Option<PathBuf>,
}

pub fn eval(a: EvalArgs) -> Result<()> {
    let (g, tf) = load_tree(&a.file, &a.grammar)?;
    let e = Expr::from_tree(&g, &tf.tree);
    let prog = expr::lower(&e);
    let needed = tf.tree.inputs_used(&g);
    let mut interp = Interpreter::new(prog);
    let mut out = std::io::stdout().lock();
    if let Some(p) = &a.inputs {
        let text =
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}:{}:{}: {e}", p.display(), e.line(), e.column()))?;
        let (buf, dt) = inputs_from_json(&g, &v, &needed)
            .map_err(|m| anyhow::anyhow!("{}: {m}", p.display()))?;
        writeln!(out, "{}", json_vector(interp.step(&buf, dt)))?;
    } else if let Some(p) = &a.steps {
        let f = std::fs::File::open(p).with_context(|| format!("cannot read {}", p.display()))?;
        for (n, line) in std::io::BufReader::new(f).lines().enumerate() {
            let line = line?;
            if line.trim().is_empty() {
                continue;
            }
            let v: serde_json::Value = serde_json::from_str(&line)
                .map_err(|e| anyhow::anyhow!("{}:{}:{}: {e}", p.display(), n + 1, e.column()))?;
            let (buf, dt) = inputs_from_json(&g, &v, &needed)
                .map_err(|m| anyhow::anyhow!("{}:{}: {m}", p.display(), n + 1))?;
            writeln!(out, "{}", json_vector(interp.step(&buf, dt)))?;
        }
    }
    Ok(())
}

/// A vector as JSON; NaN and infinities, which JSON lacks, as the strings "NaN", "inf", "-inf".
pub fn json_vector(v: &[f64]) -> String {
    let parts: Vec<String> = v
        .iter()
        .map(|&x| {
            if x.is_finite() {
                expr::fmt_num(x)
            } else {
                format!("\"{}\"", expr::fmt_num(x))
            }
        })
        .collect();
    format!("[{}]", parts.join(", "))
}

fn json_number(v: &serde_json::Value) -> Option<f64> {
    match v {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::String(s) => match s.as_str() {
            "NaN" => Some(f64::NAN),
            "inf" => Some(f64::INFINITY),
            "-inf" => Some(f64::NEG_INFINITY),
            _ => None,
        },
        _ => None,
    }
}

/// Fills the flat input buffer from a JSON object keyed by `in<k>` or input names. Sensor
/// inputs the tree reads (`needed`, indices of declared inputs) must be present with their exact length (a scan fifth may come
/// from the whole scan `in9`); constants may be omitted and, if given, must equal the grammar's.
pub fn inputs_from_json(
    g: &Grammar,
    v: &serde_json::Value,
    needed: &std::collections::BTreeSet<usize>,
) -> std::result::Result<(Vec<f64>, f64), String> {
    let obj = v.as_object().ok_or("the inputs must be a JSON object")?;
    let mut buf = inputs::new_buffer();
    let mut given = vec![false; inputs::INPUT_LEN];
    let mut dt = 0.1;
    for (key, val) in obj {
        if key == "dt" {
            dt = json_number(val)
                .filter(|d| d.is_finite() && *d >= 0.0)
                .ok_or("`dt` must be a non-negative number of seconds")?;
            continue;
        }
        let Some(idx) = g.input(key) else {
            let known: Vec<String> = g
                .inputs
                .iter()
                .map(|i| format!("{}/{}", i.id(), i.name))
                .collect();
            return Err(format!(
                "unknown input `{key}` (the grammar declares {})",
                known.join(", ")
            ));
        };
        let decl = &g.inputs[idx];
        let arr = val
            .as_array()
            .ok_or_else(|| format!("input `{key}` must be an array of numbers"))?;
        let nums: Vec<f64> = arr
            .iter()
            .enumerate()
            .map(|(i, x)| {
                json_number(x).ok_or_else(|| format!("input `{key}`[{i}] is not a number"))
            })
            .collect::<std::result::Result<_, _>>()?;
        if nums.len() != decl.len() {
            return Err(format!(
                "input `{key}` ({}) needs {} values, got {}",
                decl.id(),
                decl.len(),
                nums.len()
            ));
        }
        match &decl.kind {
            InputKind::Constant(c) => {
                if c.iter().zip(&nums).any(|(a, b)| a.to_bits() != b.to_bits()) {
                    return Err(format!(
                        "input `{key}` is the constant {c:?} in this grammar"
                    ));
                }
            }
            InputKind::Sensor(_) => {
                let (off, _) =
                    inputs::terminal_slot(decl.k).expect("declared inputs are in1..in14");
                for (j, x) in nums.iter().enumerate() {
                    let at = off + j;
                    if given[at] && buf[at].to_bits() != x.to_bits() {
                        return Err(format!(
                            "input `{key}` disagrees with the scan given in in9 at beam {}",
                            at - inputs::SCAN
                        ));
                    }
                    buf[at] = *x;
                    given[at] = true;
                }
            }
        }
    }
    for &i in needed {
        let d = &g.inputs[i];
        if let InputKind::Sensor(_) = d.kind {
            let (off, len) = inputs::terminal_slot(d.k).expect("declared inputs are in1..in14");
            if !given[off..off + len].iter().all(|b| *b) {
                return Err(format!(
                    "missing input `{}` ({}), {} values",
                    d.name,
                    d.id(),
                    d.len()
                ));
            }
        }
    }
    Ok((buf, dt))
}
