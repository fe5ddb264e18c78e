//! Genetic programming over derivation trees: initialisation (Algorithm 1, grow / full /
//! ramped half-and-half), crossover (Algorithm 2) and mutation (Algorithm 3). Every random
//! choice comes from the caller's seeded generator.

pub mod alps;
pub mod bloat;
pub mod distinct;
pub mod elites;
pub mod ga;
pub mod init;
pub mod islands;
pub mod lexicase;
pub mod novelty;
pub mod operators;
pub mod selection;
pub mod stats;

pub use alps::{Aging, AlpsConfig};
pub use bloat::Bloat;
pub use distinct::Duplicates;
pub use init::{
    full, grow, individual, population, ramped_half_and_half, InitConfig, InitMethod,
    PopulationInit,
};
pub use operators::{crossover, cut_points, mutate, ConstantMutation, OperatorConfig};

/// The generator every random choice of gpc draws from.
pub type Rng = rand::rngs::ChaCha8Rng;

/// A generator from a seed.
pub fn rng_from_seed(seed: u64) -> Rng {
    use rand::SeedableRng;
    Rng::seed_from_u64(seed)
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GpError {
    #[error(
        "the grammar gave only {got} distinct trees of the {wanted} asked for \
         (depths {dmin}..={dmax}, {tries} tries each): raise the depths or shrink the population"
    )]
    TooFewDistinct {
        wanted: usize,
        got: usize,
        dmin: u32,
        dmax: u32,
        tries: usize,
    },
    #[error("depth {depth} is below the smallest tree the grammar allows ({min})")]
    DepthTooSmall { depth: u32, min: u32 },
    #[error("the saved population does not fit this run: {0}")]
    SnapshotMismatch(String),
}
