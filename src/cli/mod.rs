//! The command line: clap structs, converted to the library's config types, one function per
//! subcommand. Nothing below `cli` imports clap.

mod bench_cmd;
pub mod common;
mod compile_cmd;
mod evolve_cmd;
mod lang;
mod map_cmd;
mod mpi;
mod sim_cmd;
mod view_cmd;

use anyhow::Result;
use clap::{Parser as _, Subcommand};
use std::process::ExitCode;

#[derive(clap::Parser, Debug)]
#[command(
    name = "gpc",
    version,
    about = "Grammar-guided genetic programming of mobile-robot controllers",
    long_about = "gpc evolves readable, native-compiled robot controllers: a grammar file in, \
                  a controller out, evolved in a fast deterministic 2D simulator."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Validate a grammar file and print its productions, inputs and minDS/maxDS.
    Check(lang::CheckArgs),
    /// Print a tree readably (expression, derivation tree, DOT, stats, simplified).
    Show(lang::ShowArgs),
    /// Evaluate a tree on inputs from JSON: one step, or a JSONL sequence.
    Eval(lang::EvalArgs),
    /// Evolve controllers: `gpc evolve grammars/nav.cfg` runs the embedded default.
    Evolve(Box<evolve_cmd::EvolveArgs>),
    /// Run a tree on maps and report each episode.
    Sim(sim_cmd::SimArgs),
    /// Summarise one or more runs.
    Report(evolve_cmd::ReportArgs),
    /// Generate or draw maps.
    Map(map_cmd::MapCmd),
    /// Print the 680 laser ranges at a pose.
    Scan(map_cmd::ScanArgs),
    /// Compile a tree to a standalone controller binary or an object file
    Compile(compile_cmd::CompileArgs),
    /// Benchmark controllers on suites of maps (success, collisions, BARN score)
    Bench(bench_cmd::BenchArgs),
    /// Write a self-contained HTML viewer of a tree's episodes or of a run
    View(view_cmd::ViewArgs),
}

/// Runs the command line; the exit status on success (130 for a run stopped by Ctrl-C).
pub fn run() -> Result<ExitCode> {
    let cli = Cli::parse();
    let done = |r: Result<()>| r.map(|()| ExitCode::SUCCESS);
    match cli.command {
        Command::Check(a) => done(lang::check(a)),
        Command::Show(a) => done(lang::show(a)),
        Command::Eval(a) => done(lang::eval(a)),
        Command::Evolve(a) => evolve_cmd::evolve(*a),
        Command::Sim(a) => sim_cmd::sim(a),
        Command::Report(a) => evolve_cmd::report(a),
        Command::Map(a) => done(a.run()),
        Command::Scan(a) => done(a.run()),
        Command::Compile(a) => done(a.run()),
        Command::Bench(a) => done(bench_cmd::bench(a)),
        Command::View(a) => done(view_cmd::view(a)),
    }
}
