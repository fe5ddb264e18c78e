//! gpc: grammar-guided genetic programming of mobile-robot controllers.
//!
//! Pipeline: `grammar` (the `.cfg` file) → `tree` (derivation trees) → `gp` (operators and the GA)
//! → `ir` (flat typed ops) → `interp` / `jit` → `sim` (world, robot, laser) → `fitness`.
//! See ARCHITECTURE.md for the map and the invariants.

pub mod compile;
pub mod engine;
pub mod evolve;
pub mod expr;
pub mod fitness;
pub mod gp;
pub mod grammar;
pub mod inputs;
pub mod interp;
pub mod ir;
pub mod jit;
pub mod plot;
pub mod sim;
pub mod tree;
pub mod util;
