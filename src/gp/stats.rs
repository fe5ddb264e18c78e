//! A generation's statistics, the rows of `stats.csv`: the scores of the population, its
//! trees' sizes and variety, and the run's counters of the work done.

use crate::fitness::FitnessFn;
use crate::tree::Tree;
use serde::{Deserialize, Serialize};

/// The median of `v` (sorted in place; the mean of the middle two for an even count).
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// One row of `stats.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenStats {
    pub generation: u64,
    pub best: f64,
    pub mean: f64,
    pub worst: f64,
    pub std: f64,
    pub best_so_far: f64,
    pub mean_size: f64,
    pub mean_depth: f64,
    pub unique: usize,
    pub evaluations: u64,
    pub cache_hits: u64,
    /// Control steps simulated so far (a machine-independent measure of the work done).
    #[serde(default)]
    pub steps: u64,
    pub wall_seconds: f64,
    pub gamma: Option<f64>,
}

impl GenStats {
    pub const CSV_HEADER: &'static str = "generation,best,mean,worst,std,best_so_far,mean_size,mean_depth,unique,evaluations,cache_hits,steps,wall_seconds,gamma";

    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{:.3},{:.3},{},{},{},{},{:.3},{}",
            self.generation,
            self.best,
            self.mean,
            self.worst,
            self.std,
            self.best_so_far,
            self.mean_size,
            self.mean_depth,
            self.unique,
            self.evaluations,
            self.cache_hits,
            self.steps,
            self.wall_seconds,
            self.gamma.map_or(String::new(), |g| format!("{g:.2}"))
        )
    }
}

/// The statistics of `pop` (each individual's fitness and tree) in `generation` that depend
/// on the individuals alone (the
/// counters, best-so-far and wall time are left at zero for the caller).
pub fn population_stats(f: FitnessFn, generation: u64, pop: &[(f64, &Tree)]) -> GenStats {
    let fit: Vec<f64> = pop.iter().map(|i| i.0).filter(|x| x.is_finite()).collect();
    let n = fit.len().max(1) as f64;
    let mean = fit.iter().sum::<f64>() / n;
    let var = fit.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let (best, worst) = fit.iter().fold((f64::NAN, f64::NAN), |(b, w), &x| {
        (
            if f.better(x, b) { x } else { b },
            if f.better(w, x) || w.is_nan() { x } else { w },
        )
    });
    let unique: std::collections::HashSet<&Tree> = pop.iter().map(|i| i.1).collect();
    let size = pop.len().max(1) as f64;
    GenStats {
        generation,
        best,
        mean,
        worst,
        std: var.sqrt(),
        best_so_far: f64::NAN,
        mean_size: pop.iter().map(|i| i.1.len() as f64).sum::<f64>() / size,
        mean_depth: pop.iter().map(|i| f64::from(i.1.height())).sum::<f64>() / size,
        unique: unique.len(),
        evaluations: 0,
        cache_hits: 0,
        steps: 0,
        wall_seconds: 0.0,
        gamma: f
            .depends_on_generation()
            .then(|| FitnessFn::gamma(generation)),
    }
}
