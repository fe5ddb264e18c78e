//! An experiment's values checked against their ranges, each error at the key that caused it.

use super::*;

impl Experiment {
    /// Checks every value's range; the first bad one with its key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_run()?;
        self.validate_islands()?;
        self.validate_alps()?;
        self.validate_operators()?;
        self.validate_noise()?;
        self.validate_selection()
    }

    /// The population, the generations, the episodes and the maps.
    fn validate_run(&self) -> Result<(), ConfigError> {
        let bad = |k: &str, m: &str| Err(ConfigError::new(k, m));
        if self.population < 2 {
            return bad("population", "needs at least 2 individuals");
        }
        if self.population > limits::POPULATION {
            return bad("population", "is more than 1,000,000 individuals");
        }
        if self.generations > limits::GENERATIONS {
            return bad("generations", "is more than 10,000,000");
        }
        if !(0.0..=1.0).contains(&self.p_cross) {
            return bad("p_cross", "is a probability in [0, 1]");
        }
        if !(0.0..=1.0).contains(&self.p_mut) {
            return bad("p_mut", "is a probability in [0, 1]");
        }
        if !(self.t_sim > 0.0 && self.t_sim.is_finite()) {
            return bad("t_sim", "must be a positive number of seconds");
        }
        if !(self.dt > 0.0 && self.dt <= self.t_sim) {
            return bad("dt", "must be positive and at most t_sim");
        }
        if self.dt < limits::MIN_DT {
            return bad("dt", "must be at least 0.1 ms");
        }
        if self.t_sim / self.dt > limits::EPISODE_STEPS {
            return bad(
                "t_sim",
                "asks for more than 10^7 control steps per episode (t_sim / dt)",
            );
        }
        if self.maps.is_empty() {
            return bad("maps", "needs at least one map");
        }
        if !self.train_suites.is_empty() && !(1..=100_000).contains(&self.maps_per_generation) {
            return bad("maps_per_generation", "must be between 1 and 100,000");
        }
        if !self.validation_suites.is_empty() && !(1..=1000).contains(&self.validate_top) {
            return bad("validate_top", "must be between 1 and 1,000");
        }
        if self.quality_every > 0 && self.validation_suites.is_empty() {
            return bad(
                "quality_every",
                "needs validation_suites (the curve is the success on them)",
            );
        }
        Ok(())
    }

    /// The island model's count, interval and migrants.
    fn validate_islands(&self) -> Result<(), ConfigError> {
        let bad = |k: &str, m: &str| Err(ConfigError::new(k, m));
        let isl = &self.islands;
        if !(1..=limits::ISLANDS).contains(&isl.count) {
            return bad("islands.count", "must be between 1 and 10,000");
        }
        if isl.count.saturating_mul(self.population) > limits::POPULATION {
            return bad(
                "islands.count",
                "times the population is more than 1,000,000 individuals",
            );
        }
        if isl.migration_interval == 0 {
            return bad(
                "islands.migration_interval",
                "must be at least 1 generation",
            );
        }
        // Migrants matter only between islands.
        if isl.count > 1 && isl.migrants >= self.population {
            return bad(
                "islands.migrants",
                "must be fewer than the population of an island",
            );
        }
        Ok(())
    }

    /// Age layers: their count and gap, room for each layer, and a selection they can share.
    fn validate_alps(&self) -> Result<(), ConfigError> {
        let Some(a) = self.alps else {
            return Ok(());
        };
        let bad = |k: &str, m: &str| Err(ConfigError::new(k, m));
        if !(2..=100).contains(&a.layers) {
            return bad("alps.layers", "must be between 2 and 100");
        }
        if a.layers.saturating_mul(2) > self.population {
            return bad(
                "alps.layers",
                "leaves fewer than 2 individuals a layer (population / layers)",
            );
        }
        if !(1..=limits::GENERATIONS).contains(&a.age_gap) {
            return bad(
                "alps.age_gap",
                "must be between 1 and 10,000,000 generations",
            );
        }
        if let SelectionMethod::MapElites { .. } = self.selection {
            return bad(
                "alps",
                "does not combine with map-elites selection (its map is the whole population)",
            );
        }
        Ok(())
    }

    /// Initialisation, the depth limits and the constants' Gaussian mutation.
    fn validate_operators(&self) -> Result<(), ConfigError> {
        let bad = |k: &str, m: &str| Err(ConfigError::new(k, m));
        if self.init.d_min > self.init.d_max {
            return bad("init.d_min", "must not exceed init.d_max");
        }
        if self.init.tries == 0 || self.init.tries > limits::INIT_TRIES {
            return bad("init.tries", "must be between 1 and 1,000,000");
        }
        if self.max_depth < self.init.d_max {
            return bad("max_depth", "must be at least init.d_max");
        }
        if self.max_depth > limits::MAX_DEPTH {
            return bad("max_depth", "must be at most 200");
        }
        if self.mutation_depth > limits::MAX_DEPTH {
            return bad("mutation_depth", "must be at most 200");
        }
        if let Some(c) = self.constant_mutation {
            if !(c.sigma > 0.0 && c.sigma <= 10.0) {
                return bad("constant_mutation.sigma", "must be above 0 and at most 10");
            }
            if !(0.0..=1.0).contains(&c.share) {
                return bad("constant_mutation.share", "must be between 0 and 1");
            }
        }
        Ok(())
    }

    /// The noise: a known preset, values in range.
    fn validate_noise(&self) -> Result<(), ConfigError> {
        let Some(spec) = &self.noise else {
            return match self.noise_level {
                Some(_) => Err(ConfigError::new(
                    "noise_level",
                    "scales the noise: it needs a `noise` (a preset or a [noise] table)",
                )),
                None => Ok(()),
            };
        };
        let Some(model) = spec.model() else {
            let msg = format!("is a preset ({}) or a [noise] table", PRESETS.join(", "));
            return Err(ConfigError::new("noise", msg));
        };
        if let Some((key, msg)) = model.check() {
            return Err(ConfigError::new(&format!("noise.{key}"), msg));
        }
        match self.noise_level {
            Some([lo, hi]) if !(0.0 <= lo && lo <= hi && hi <= 2.0) => Err(ConfigError::new(
                "noise_level",
                format!("must be [lo, hi] with 0 ≤ lo ≤ hi ≤ 2, not [{lo}, {hi}]"),
            )),
            _ => Ok(()),
        }
    }

    /// The selection method's parameters.
    fn validate_selection(&self) -> Result<(), ConfigError> {
        let bad = |k: &str, m: &str| Err(ConfigError::new(k, m));
        match self.selection {
            SelectionMethod::Tournament { size } if size < 1 || size > self.population => bad(
                "selection.size",
                "must be between 1 and the population size",
            ),
            SelectionMethod::Roulette { multiplier }
                if multiplier.is_nan() || multiplier <= 1.0 =>
            {
                bad("selection.multiplier", "must be above 1")
            }
            SelectionMethod::Lexicase {
                epsilon: Some(e), ..
            } if !(e >= 0.0 && e.is_finite()) => {
                bad("selection.epsilon", "must be a finite number, 0 or more")
            }
            SelectionMethod::Lexicase {
                novelty_k: Some(k), ..
            } if !(1..=10_000).contains(&k) => {
                bad("selection.novelty_k", "must be between 1 and 10,000")
            }
            SelectionMethod::Novelty { size, .. } if size < 1 || size > self.population => bad(
                "selection.size",
                "must be between 1 and the population size",
            ),
            SelectionMethod::Novelty { k, .. } if !(1..=10_000).contains(&k) => {
                bad("selection.k", "must be between 1 and 10,000")
            }
            SelectionMethod::Novelty { weight, .. } if !(0.0..=1.0).contains(&weight) => {
                bad("selection.weight", "must be between 0 and 1")
            }
            SelectionMethod::Novelty { archive_add, .. } if archive_add > 100 => {
                bad("selection.archive_add", "must be at most 100")
            }
            SelectionMethod::MapElites { bins } if !(1..=10).contains(&bins) => {
                bad("selection.bins", "must be between 1 and 10")
            }
            _ => self.validate_bloat(),
        }
    }

    /// Bloat control fits the selection method.
    fn validate_bloat(&self) -> Result<(), ConfigError> {
        match (self.bloat, self.selection) {
            (Some(Bloat::Lexicographic), SelectionMethod::Roulette { .. }) => Err(
                ConfigError::new("bloat.kind", "lexicographic needs tournament, lexicase, novelty or map-elites selection (a roulette has no ties)"),
            ),
            (Some(Bloat::Tarpeian { rate }), _) if !(0.0..=1.0).contains(&rate) => {
                Err(ConfigError::new("bloat.rate", "must be between 0 and 1"))
            }
            _ => Ok(()),
        }
    }
}
