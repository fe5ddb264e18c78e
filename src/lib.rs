//! gpc: grammar-guided genetic programming of mobile-robot controllers.
//!
//! Pipeline: `grammar` (the `.cfg` file) → `tree` (derivation trees) → `gp` (operators and the GA)
//! → `ir` (flat typed ops) → `interp` / `jit` → `sim` (world, robot, laser) → `fitness`.
//! See ARCHITECTURE.md for the map and the invariants.

pub mod inputs;
pub mod ir;
pub mod interp;
pub mod expr;
pub mod grammar;
pub mod tree;
pub mod util;
pub mod sim;
pub mod gp;
pub mod fitness;
pub mod engine;
pub mod jit;
pub mod evolve;
pub mod plot;
