//! `gpc view`: a self-contained HTML viewer of a tree's episodes or of a run.

use super::common::{check_out, load_tree, outln, written_size, GrammarArg};
use anyhow::{bail, Result};
use gpc::evolve::{RunDir, SimEvaluator};
use gpc::view;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
#[command(
    after_help = "The page needs no server and no network: open it from disk. It plays \
                  each episode (play/pause, speed, a step slider; space and the arrow keys \
                  too) with the laser fan (the beams the controller reads in orange), plots of \
                  the wheel commands, laser minimum and goal distance, and the expression with \
                  the branch each ifGreater/ifGrDelay takes. For a run directory it adds the \
                  fitness curve and the best controller of each generation. Episodes are \
                  replayed with the reference interpreter, with the run's robot, control \
                  period and episode length."
)]
pub struct ViewArgs {
    /// A tree file, or a run directory (its best tree on its own maps).
    pub target: PathBuf,
    #[command(flatten)]
    pub grammar: GrammarArg,
    /// Maps, one episode each: needed for a tree, and replacing a run's own maps.
    #[arg(long = "map", num_args = 1..)]
    pub maps: Vec<PathBuf>,
    /// Episode length in seconds (default: the run's t_sim, else 30).
    #[arg(long)]
    pub time: Option<f64>,
    /// The HTML file to write.
    #[arg(long, short = 'o')]
    pub out: PathBuf,
    /// A tree's episodes under noise (a preset or a noise file, as `gpc sim --noise`): the
    /// page shows the noisy scans the controller read.
    #[arg(long, value_name = "PRESET|FILE")]
    pub noise: Option<String>,
    /// The seed of the noise (default 1).
    #[arg(long, value_name = "SEED")]
    pub noise_seed: Option<u64>,
}

pub fn view(a: ViewArgs) -> Result<()> {
    check_out(&a.out)?;
    if !a.target.exists() {
        bail!("{}: no such file or directory", a.target.display());
    }
    let page = if a.target.is_dir() {
        if a.grammar.grammar.is_some() {
            bail!("--grammar is for a tree file: a run directory has its own grammar.cfg");
        }
        if !RunDir::is_run(&a.target) {
            bail!(
                "{}: not a run directory (no config.toml)",
                a.target.display()
            );
        }
        if a.noise.is_some() || a.noise_seed.is_some() {
            bail!("--noise is for a tree file: a run directory shows its own run's noise");
        }
        view::run_page(&a.target, &a.maps, a.time)?
    } else {
        if a.maps.is_empty() {
            bail!("a tree is viewed on maps: give them with --map");
        }
        let (g, tf) = load_tree(&a.target, &a.grammar)?;
        let exp = super::sim_cmd::scenario(&a.target, &a.maps, a.time, None)?;
        let exp = super::sim_cmd::with_noise(exp, a.noise.as_deref(), a.noise_seed)?;
        let eval = SimEvaluator::new(g, &exp, Path::new(""))?;
        let name = a.target.display().to_string();
        let rec = view::record_tree(&eval, &name, &tf.tree, "give a shorter --time")?;
        view::episodes_page(&format!("gpc view {name}"), &rec)
    };
    view::write(&a.out, &page)?;
    for n in page.notes.iter().take(2) {
        outln!("{n}")?;
    }
    outln!(
        "wrote {}{}: open it in a browser",
        a.out.display(),
        written_size(&a.out)
    )?;
    Ok(())
}
