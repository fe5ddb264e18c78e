//! What several commands share: finding a tree's grammar, and writing to stdout so that a
//! closed pipe ends the program quietly instead of panicking.

use anyhow::{bail, Result};
use gpc::files::tree_file::{self, TreeFile};
use gpc::grammar::Grammar;
use gpc::sim::noise::PRESETS;
use gpc::sim::Noise;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(clap::Args, Debug)]
pub struct GrammarArg {
    /// The grammar of the tree; by default `grammar.cfg` beside the tree, else
    /// `grammars/<name>.cfg` (name from the tree's header) in the working directory or beside
    /// a folder above the tree.
    #[arg(long, short = 'g')]
    pub grammar: Option<PathBuf>,
}

/// Finds the grammar of a tree file and loads both, printing any warnings.
pub fn load_tree(path: &Path, grammar: &GrammarArg) -> Result<(Arc<Grammar>, TreeFile)> {
    let (g, tf) = tree_file::load_with_grammar(path, grammar.grammar.as_deref())?;
    for w in &tf.warnings {
        gpc::note!("warning: {w}");
    }
    Ok((g, tf))
}

/// Writes `text` to stdout; a closed pipe or a full disk is an error (see `main`), never a
/// panic.
pub fn print(text: &str) -> Result<()> {
    use anyhow::Context;
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("cannot write to stdout")
}

/// Fails early when an output's folder does not exist (`files::atomic::check_folder`).
pub fn check_out(path: &Path) -> Result<()> {
    gpc::files::atomic::check_folder(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// What `wrote PATH` adds about the file: its size, or nothing for a device or FIFO.
pub fn written_size(path: &Path) -> String {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => format!(" ({:.0} KB)", m.len() as f64 / 1024.0),
        _ => String::new(),
    }
}

/// `print!` to stdout through [`print`].
macro_rules! out {
    ($($arg:tt)*) => { $crate::cli::common::print(&format!($($arg)*)) };
}

/// `println!` to stdout through [`print`].
macro_rules! outln {
    () => { $crate::cli::common::print("\n") };
    ($($arg:tt)*) => { $crate::cli::common::print(&format!("{}\n", format!($($arg)*))) };
}

pub(crate) use {out, outln};

/// The noise model `--noise` names: a preset, else a TOML file of one.
pub fn noise_model(arg: &str) -> Result<Noise> {
    if let Some(n) = Noise::preset(arg) {
        return Ok(n);
    }
    let path = std::path::Path::new(arg);
    if !path.exists() {
        bail!(
            "--noise {arg}: neither a preset ({}) nor a file",
            PRESETS.join(", ")
        );
    }
    Ok(gpc::sim::noise::load(path)?)
}
