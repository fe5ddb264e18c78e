//! gpc: grammar-guided genetic programming of mobile-robot controllers.
//!
//! The modules are listed in pipeline order, and each imports only modules listed above it:
//! text (`syntax`) → the input layout and the operations (`inputs`, `ir`) → the language
//! (`grammar`, `tree`, `expr`) → file formats (`files`) → engines (`interp`, `jit`) → the
//! simulator (`sim`) and the controllers that drive it (`engine`, `compile`) → scoring and
//! search (`fitness`, `gp`) → pictures (`render`) → benchmarks (`bench`) → experiments and
//! runs (`evolve`) → HTML viewers of episodes, runs and benches (`view`). See
//! ARCHITECTURE.md for the map and the invariants.
//!
//! Evaluating a controller by hand: load a grammar, read a tree, lower it and run one step.
//!
//! ```
//! use gpc::{expr, files::tree_file, grammar::Grammar, interp::Interpreter};
//! use std::path::Path;
//!
//! let g = Grammar::load(Path::new("grammars/nav.cfg")).unwrap();
//! let text = "# gpc tree\ngrammar = \"nav\"\n---\nplusNumber(wheels, min(centralThird(scan)))\n";
//! let tree = tree_file::parse(text, Path::new("example.tree"), &g).unwrap().tree;
//! let program = expr::lower(&expr::Expr::from_tree(&g, &tree));
//!
//! let mut inputs = gpc::inputs::new_buffer();
//! inputs[gpc::inputs::WHEELS..gpc::inputs::WHEELS + 2].copy_from_slice(&[1.0, 2.0]);
//! inputs[gpc::inputs::SCAN..].fill(3.0);
//! let mut interp = Interpreter::new(program);
//! assert_eq!(interp.step(&inputs, 0.1), &[4.0, 5.0]);
//! ```

/// `eprintln!` that cannot panic: with stderr closed or full the line is lost and nothing
/// else (the exit status still tells); `eprintln!` would abort with "failed printing to
/// stderr".
#[macro_export]
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

// Text: parsing, source files, positioned errors.
pub mod syntax;

// The flat input buffer of Table 3, and the operations with their numeric meaning.
pub mod inputs;
pub mod ir;

// The language: grammars, derivation trees, their readable expressions.
pub mod grammar;

pub mod tree;

pub mod expr;

// Tree files, controller inputs as JSON, atomic writes.
pub mod files;

// The engines that run programs.
pub mod interp;
pub mod jit;

// The simulator, and controllers for it: classical baselines, engines behind its Controller,
// compiled binaries.
pub mod sim;

pub mod baseline;

pub mod engine;

pub mod compile;

// Scoring episodes and searching for trees.
pub mod fitness;

pub mod gp;

// Pictures of episodes and runs.
pub mod render;

// Benchmarks of controllers on suites of maps they were not trained on.
pub mod bench;

// Experiments and runs.
pub mod evolve;

// Self-contained HTML viewers of episodes, runs and bench results.
pub mod view;
