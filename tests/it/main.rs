//! The integration tests, one binary: each module is one area, and most drive the real `gpc`
//! binary on real files. The browser (headless Chromium) and MPI (`--features mpi`, mpirun)
//! tests are binaries of their own beside it, since each needs a program this one does not.

#[path = "../common/mod.rs"]
mod common;
mod jit_support;
#[path = "../common/runs.rs"]
mod runs;

mod architecture;
mod baselines;
mod bench;
mod cli_errors;
mod cli_eval;
mod compile_controller;
mod delay_grid;
mod episode_shortcuts;
mod evolve;
mod fuzz;
mod golden;
mod gp_props;
mod hostile;
mod jit_differential;
mod jit_memory;
mod jit_ops;
mod jit_trees;
mod noise;
mod search_methods;
mod sim_episode;
mod sim_laser;
mod sim_maperr;
mod sim_maps;
mod sim_oracle;
mod sim_ros;
mod spatial_index;
mod viewer;
