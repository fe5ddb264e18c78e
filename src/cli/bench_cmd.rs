//! `gpc bench`: controllers side by side on suites of maps.

use super::common::{check_out, outln, print, written_size};
use anyhow::{bail, Result};
use gpc::bench::{report, run_suite, BenchConfig, Contender, Suite};
use gpc::engine::Engine;
use gpc::sim::Indexing;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
#[command(
    after_help = "SUITE is barn (the 250 shipped BARN worlds), barn-train, barn-val, \
                  barn-test (their fixed split, see maps/barn/README.md), \
                  gen:kind=boxes,n=100,seed=1000,size=8x8,obstacles=20 (generated maps; any \
                  key may be left out, kind may be mixed), gen:kind=barn,n=100,seed=1000 (BARN-style \
                  worlds: BARN's layout, fields grown by BARN's cellular automaton), \
                  gen:kind=maze,n=100,seed=1000,size=8x8 (deceptive worlds: kind maze, trap \
                  or office, 300 s episodes unless --time says otherwise), a folder \
                  of maps, a map, or a .txt \
                  file listing maps. Success is reaching the goal without a collision; an \
                  episode ends at its first contact."
)]
pub struct BenchArgs {
    /// Controllers: .tree files, run directories (their best.tree), `reactive`, `dwa`, or
    /// executables made by `gpc compile`.
    #[arg(required = true, num_args = 1..)]
    pub controllers: Vec<String>,
    /// Suites of maps (repeatable).
    #[arg(long, required = true, num_args = 1..)]
    pub suite: Vec<String>,
    /// Episode length in seconds [default: 100, BARN's; 300 on the generated maze, trap and
    /// office suites].
    #[arg(long)]
    pub time: Option<f64>,
    /// One row per map and controller as well.
    #[arg(long)]
    pub per_map: bool,
    /// Print everything as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Write a contact sheet (failures first) as PNG; with several suites, one file each
    /// with the suite's number before the extension.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Write a contact sheet as SVG.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Write a self-contained HTML page: every suite's thumbnails (failures first), each
    /// opening its episode; failures and a few successes are embedded in full.
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Seconds an external controller may take to answer one step; past it, or on an
    /// unreadable answer, the episode counts as a failure (the robot stands still for the
    /// rest of it), with a warning naming the controller and the map and the error in
    /// `--json` (`controller_error`). A compiled controller answers in microseconds.
    #[arg(long, default_value_t = 10.0, value_name = "SECONDS")]
    pub answer_timeout: f64,
    /// interp, jit or auto, for trees.
    #[arg(long, default_value = "jit")]
    pub engine: Engine,
    /// Run every episode under noise: a preset (none; mild; real = σ 2 cm + 1% range noise,
    /// 5% dropouts, 1 cm quantum, 1 cm bias, 10% wheel noise, 2% geometry error, one step of
    /// latency, 5 cm / 5° start jitter) or a TOML file of a noise model (docs/semantics.md,
    /// "Noise").
    #[arg(long, value_name = "PRESET|FILE")]
    pub noise: Option<String>,
    /// Noise seeds per map under --noise: each map is run this many times, named MAP~k, and
    /// success counts over maps × seeds.
    #[arg(long, default_value_t = 5, value_name = "N")]
    pub noise_seeds: u32,
    /// When maps are queried through a spatial index: auto (maps of more than 512 primitives),
    /// always or never. The results are the same bits; only the time differs.
    #[arg(long, value_enum, default_value = "auto")]
    pub spatial_index: SpatialIndex,
}

/// `--spatial-index`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpatialIndex {
    Auto,
    Always,
    Never,
}

impl From<SpatialIndex> for Indexing {
    fn from(s: SpatialIndex) -> Indexing {
        match s {
            SpatialIndex::Auto => Indexing::Auto,
            SpatialIndex::Always => Indexing::Always,
            SpatialIndex::Never => Indexing::Never,
        }
    }
}

/// `out.png` for the only suite, `out-2.png` for the third of several.
fn numbered(p: &std::path::Path, i: usize, n: usize) -> PathBuf {
    if n == 1 {
        return p.to_path_buf();
    }
    let stem = p
        .file_stem()
        .map_or("sheet".into(), |s| s.to_string_lossy().into_owned());
    let ext = p
        .extension()
        .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()));
    p.with_file_name(format!("{stem}-{i}{ext}"))
}

/// The flags' values and outputs, checked before anything runs.
fn check_args(a: &BenchArgs) -> Result<()> {
    if let Some(t) = a
        .time
        .filter(|&t| !(t > 0.0 && t.is_finite() && t / 0.1 <= 1e7))
    {
        bail!("--time must be a positive number of seconds, at most 10^6, got {t}");
    }
    if let Some(n) = a.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global()?;
    }
    if !(a.answer_timeout > 0.0 && a.answer_timeout <= 86_400.0) {
        bail!(
            "--answer-timeout must be a positive number of seconds, at most a day, got {}",
            a.answer_timeout
        );
    }
    let n = a.suite.len();
    for (flag, p) in [("--png", &a.png), ("--svg", &a.svg)] {
        if let Some(p) = p
            .as_deref()
            .filter(|p| n > 1 && gpc::files::atomic::is_stream(p))
        {
            bail!(
                "{flag} {}: a device or FIFO takes one stream, but {n} suites make {n} contact \
                 sheets (numbered beside it); give a file name, or one suite",
                p.display()
            );
        }
    }
    for p in [&a.png, &a.svg, &a.html].into_iter().flatten() {
        check_out(p)?;
    }
    Ok(())
}

pub fn bench(a: BenchArgs) -> Result<()> {
    check_args(&a)?;
    let n = a.suite.len();
    let limit = std::time::Duration::from_secs_f64(a.answer_timeout);
    let contenders = a
        .controllers
        .iter()
        .map(|c| Contender::parse(c, a.engine).map(|c| c.with_answer_timeout(limit)))
        .collect::<Result<Vec<_>, _>>()?;
    let noise = a
        .noise
        .as_deref()
        .map(super::common::noise_model)
        .transpose()?;
    let noise = noise.filter(|n| !n.is_none());
    if noise.is_some() && !(1..=1000).contains(&a.noise_seeds) {
        bail!(
            "--noise-seeds must be between 1 and 1000, got {}",
            a.noise_seeds
        );
    }
    let base = BenchConfig {
        traces: a.png.is_some() || a.svg.is_some() || a.html.is_some(),
        noise,
        indexing: a.spatial_index.into(),
        ..BenchConfig::default()
    };
    let mut results = Vec::new();
    let mut suites = Vec::new();
    for (i, spec) in a.suite.iter().enumerate() {
        let mut suite = Suite::parse(spec)?;
        if let (Some(_), Some(label)) = (noise, a.noise.as_deref()) {
            suite = suite.under_noise(label, a.noise_seeds);
        }
        let cfg = BenchConfig {
            time_limit: a.time.unwrap_or(suite.episode_time),
            ..base
        };
        if a.html.is_some() {
            gpc::view::budget::check_episode(&cfg.episode(), "give a shorter --time")?;
        }
        let r = run_suite(&contenders, &suite, &cfg)?;
        for e in report::controller_errors(&r) {
            gpc::note!("warning: {e}");
        }
        if a.png.is_some() || a.svg.is_some() {
            let svg = a.svg.as_deref().map(|p| numbered(p, i, n));
            let png = a.png.as_deref().map(|p| numbered(p, i, n));
            report::contact_sheet(&r, &suite.maps, svg.as_deref(), png.as_deref())?;
        }
        if !a.json {
            let mut text = report::summary_table(&r);
            if a.per_map {
                text.push('\n');
                text.push_str(&report::per_map_table(&r));
            }
            if i + 1 < a.suite.len() {
                text.push('\n');
            }
            print(&text)?;
        }
        results.push(r);
        if a.html.is_some() {
            suites.push(suite);
        }
    }
    if let Some(p) = &a.html {
        let page = gpc::view::bench_page(&results, &suites, &contenders, &base)?;
        gpc::view::write(p, &page)?;
        gpc::note!("wrote {}{}", p.display(), written_size(p));
    }
    if a.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&report::to_json(&results))?
        )?;
    }
    Ok(())
}
