//! `gpc check`, `gpc show` and `gpc eval`: the language-level commands.

use super::common::{load_tree, out, outln, print, GrammarArg};
use anyhow::Result;
use gpc::expr::{self, Expr, PrintOptions};
use gpc::files::inputs_json::{json_vector, read_inputs};
use gpc::grammar::{self, Grammar, Language, Selection};
use gpc::interp::Interpreter;
use gpc::tree::display;
use std::path::PathBuf;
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
    out!("{}", grammar::summary(&g))?;
    if !a.subsets.is_empty() {
        let g = Arc::new(g);
        let lang = Language::new(
            g.clone(),
            &Selection {
                subsets: a.subsets.clone(),
                inputs: None,
            },
        )?;
        outln!("\nwith subsets {:?} only:", a.subsets)?;
        for (nt, name) in g.nonterminals.iter().enumerate() {
            let min = lang.depths.nt_min[nt].map_or("-".into(), |m| m.to_string());
            let max = lang.depths.nt_max[nt].map_or("-".into(), |m| m.to_string());
            outln!(
                "  {name:<5} {min:>3} / {max}   ({} alternatives)",
                lang.by_nt[nt].len()
            )?;
        }
    }
    Ok(())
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
    /// Episode length for the pictures, in seconds (default: the run's t_sim for a tree in a
    /// run directory, else 30).
    #[arg(long)]
    pub time: Option<f64>,
}

pub fn show(a: ShowArgs) -> Result<()> {
    if !a.maps.is_empty() {
        if a.svg.is_none() && a.png.is_none() {
            anyhow::bail!("--map draws pictures: give --svg FILE and/or --png FILE");
        }
        return super::sim_cmd::pictures(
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
        out = display::ascii_tree(&g, t);
    } else if a.dot {
        out = display::dot(&g, t);
    } else if a.stats {
        out = expr::stats::stats(&g, t);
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
    print(&out)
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
    let prog = expr::lower(&Expr::from_tree(&g, &tf.tree));
    let needed = tf.tree.inputs_used(&g);
    let mut interp = Interpreter::new(prog);
    let (path, whole_file) = match (&a.inputs, &a.steps) {
        (Some(p), _) => (p, true),
        (None, Some(p)) => (p, false),
        (None, None) => unreachable!("clap requires --inputs or --steps"),
    };
    let text = gpc::syntax::read_text(path)?;
    let objects: Vec<(usize, usize)> = if whole_file {
        vec![(0, text.len())]
    } else {
        let mut at = 0;
        let mut lines = Vec::new();
        for line in text.split_inclusive('\n') {
            if !line.trim().is_empty() {
                lines.push((at, at + line.trim_end().len()));
            }
            at += line.len();
        }
        lines
    };
    let mut results = String::new();
    for range in objects {
        let (buf, dt) = read_inputs(&text, range, path, &g, &needed)?;
        results.push_str(&json_vector(interp.step(&buf, dt)));
        results.push('\n');
    }
    print(&results)
}
