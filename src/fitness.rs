//! The thesis's six fitness functions (eqs. 1–6) over episode results, in their own directions
//! of optimisation. Adding one is one variant of [`FitnessFn`] and one arm in [`FitnessFn::score`].

use serde::{Deserialize, Serialize};

/// What one episode contributes to a fitness: the metrics the equations read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSummary {
    /// G_i: the goal was reached.
    pub reached: bool,
    /// T_i: time to the goal in seconds (T_max if not reached).
    pub time: f64,
    /// T_max: the episode's time limit in seconds.
    pub time_limit: f64,
    /// D_i: final distance from the goal.
    pub final_distance: f64,
    /// D_max,i: largest distance from the goal to any point of the map.
    pub d_max: f64,
    /// Distance from the goal at the start.
    pub start_distance: f64,
    /// N_i: control steps run.
    pub steps: u32,
    /// Steps whose proximity reading (laser minimum, or true clearance) was below 0.2, 0.3,
    /// 0.45 m.
    pub near_020: u32,
    pub near_030: u32,
    pub near_045: u32,
    pub collisions: u32,
    pub contact_steps: u32,
    pub path_length: f64,
    pub min_clearance: f64,
}

/// One of the thesis's fitness functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FitnessFn {
    /// Eq. 1: Σ (1 + D_i)(1 + C_i), minimised.
    F1,
    /// Eq. 2: Σ (1 + D_i)(1 + γ C_i), γ = 0.01 + 0.01·generation up to 0.45, minimised.
    F2,
    /// Eq. 3: Σ G_i + 5(1 − D_i/D_max,i) + 5(1 − T_i/T_max), maximised.
    F3,
    /// Eq. 4: Σ G_i + 5(1 − D_i/D_max,i) + 100 dS_i/N_i − O_i, maximised.
    F4,
    /// Eq. 5: 1 / (1 + Σ D_i), maximised (goal reaching).
    F5,
    /// Eq. 6: Σ G_i + 5(1 − D_i/D_max,i) − O_i with o_j = 0.006 under 0.2 m, maximised.
    F6,
    /// Not in the thesis: the mean over episodes of 1 + ½(1 − T_i/T_max) for a success (goal
    /// reached, no collision), ½ P_i for a timeout and ¼ P_i for a collision, where P_i is the
    /// share of the start distance covered (0 to 1); maximised. Success counts first, speed
    /// second, and a crash is worse than stopping short.
    Success,
}

impl FitnessFn {
    pub const ALL: [FitnessFn; 7] = [
        FitnessFn::F1,
        FitnessFn::F2,
        FitnessFn::F3,
        FitnessFn::F4,
        FitnessFn::F5,
        FitnessFn::F6,
        FitnessFn::Success,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FitnessFn::F1 => "f1",
            FitnessFn::F2 => "f2",
            FitnessFn::F3 => "f3",
            FitnessFn::F4 => "f4",
            FitnessFn::F5 => "f5",
            FitnessFn::F6 => "f6",
            FitnessFn::Success => "success",
        }
    }

    /// Whether larger scores are better.
    pub fn maximise(self) -> bool {
        !matches!(self, FitnessFn::F1 | FitnessFn::F2)
    }

    /// Whether the score reads the steps near obstacles (`near_020`, `near_030`, `near_045`:
    /// C_i and O_i); the others never need the laser minimum.
    pub fn reads_proximity(self) -> bool {
        matches!(
            self,
            FitnessFn::F1 | FitnessFn::F2 | FitnessFn::F4 | FitnessFn::F6
        )
    }

    /// Whether the score depends on the generation (eq. 2's γ).
    pub fn depends_on_generation(self) -> bool {
        self == FitnessFn::F2
    }

    /// γ of eq. 2 in generation `g` (0 for the initial population).
    pub fn gamma(generation: u64) -> f64 {
        (0.01 + 0.01 * generation as f64).min(0.45)
    }

    /// The fitness of one individual from its episodes on the experiment's maps.
    pub fn score(self, episodes: &[EpisodeSummary], generation: u64) -> f64 {
        let sum = |f: &dyn Fn(&EpisodeSummary) -> f64| episodes.iter().map(f).sum::<f64>();
        let goal = |e: &EpisodeSummary| f64::from(u8::from(e.reached));
        let closeness = |e: &EpisodeSummary| 5.0 * (1.0 - e.final_distance / e.d_max);
        match self {
            FitnessFn::F1 => sum(&|e| (1.0 + e.final_distance) * (1.0 + f64::from(e.near_020))),
            FitnessFn::F2 => {
                let gamma = Self::gamma(generation);
                sum(&|e| (1.0 + e.final_distance) * (1.0 + gamma * f64::from(e.near_020)))
            }
            FitnessFn::F3 => sum(&|e| goal(e) + closeness(e) + 5.0 * (1.0 - e.time / e.time_limit)),
            FitnessFn::F4 => sum(&|e| {
                // dS_i/N_i: the mean approach per update, positive when the robot closes in.
                let ds = (e.start_distance - e.final_distance) / f64::from(e.steps.max(1));
                goal(e) + closeness(e) + 100.0 * ds - penalty_f4(e)
            }),
            FitnessFn::F5 => 1.0 / (1.0 + sum(&|e| e.final_distance)),
            FitnessFn::F6 => sum(&|e| goal(e) + closeness(e) - 0.006 * f64::from(e.near_020)),
            FitnessFn::Success => sum(&success_score) / episodes.len().max(1) as f64,
        }
    }

    /// The score of one episode alone, larger is better (negated for a minimised function;
    /// NaN is −∞): the case that lexicase selection compares.
    pub fn case_goodness(self, episode: &EpisodeSummary, generation: u64) -> f64 {
        let s = self.score(std::slice::from_ref(episode), generation);
        let good = if self.maximise() { s } else { -s };
        if good.is_nan() {
            f64::NEG_INFINITY
        } else {
            good
        }
    }

    /// True when score `a` is better than `b` in this function's direction. NaN is worst.
    pub fn better(self, a: f64, b: f64) -> bool {
        match (a.is_nan(), b.is_nan()) {
            (true, _) => false,
            (false, true) => true,
            _ if self.maximise() => a > b,
            _ => a < b,
        }
    }
}

impl std::str::FromStr for FitnessFn {
    type Err = String;
    fn from_str(s: &str) -> Result<FitnessFn, String> {
        crate::syntax::parse_name(s, "fitness")
    }
}

/// One episode's share of [`FitnessFn::Success`].
fn success_score(e: &EpisodeSummary) -> f64 {
    let progress = if e.start_distance > 0.0 {
        ((e.start_distance - e.final_distance) / e.start_distance).clamp(0.0, 1.0)
    } else {
        1.0
    };
    if e.collisions > 0 {
        0.25 * progress
    } else if e.reached {
        1.0 + 0.5 * (1.0 - e.time / e.time_limit).clamp(0.0, 1.0)
    } else {
        0.5 * progress
    }
}

/// O_i of eq. 4: each step adds the penalty of the closest band it falls in (0.004 under
/// 0.2 m, 0.002 under 0.3 m, 0.001 under 0.45 m); the bands do not add up.
fn penalty_f4(e: &EpisodeSummary) -> f64 {
    let under_02 = f64::from(e.near_020);
    let under_03 = f64::from(e.near_030.saturating_sub(e.near_020));
    let under_045 = f64::from(e.near_045.saturating_sub(e.near_030));
    0.004 * under_02 + 0.002 * under_03 + 0.001 * under_045
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(reached: bool, time: f64, d: f64, near: [u32; 3]) -> EpisodeSummary {
        EpisodeSummary {
            reached,
            time,
            time_limit: 30.0,
            final_distance: d,
            d_max: 10.0,
            start_distance: 8.0,
            steps: 300,
            near_020: near[0],
            near_030: near[1],
            near_045: near[2],
            collisions: 0,
            contact_steps: 0,
            path_length: 0.0,
            min_clearance: 1.0,
        }
    }

    #[test]
    fn each_equation_by_hand() {
        let a = ep(false, 30.0, 2.0, [3, 5, 10]);
        let b = ep(true, 12.0, 0.2, [0, 0, 4]);
        let eps = [a.clone(), b.clone()];
        // (1 + 2)(1 + 3) + (1 + 0.2)(1 + 0) = 12 + 1.2
        assert!((FitnessFn::F1.score(&eps, 0) - 13.2).abs() < 1e-12);
        // γ(5) = 0.06: 3 × 1.18 + 1.2
        assert!((FitnessFn::F2.score(&eps, 5) - (3.0 * 1.18 + 1.2)).abs() < 1e-12);
        assert_eq!(FitnessFn::gamma(100), 0.45);
        // a: 0 + 5(0.8) + 5(0) = 4; b: 1 + 5(0.98) + 5(0.6) = 8.9
        assert!((FitnessFn::F3.score(&eps, 0) - 12.9).abs() < 1e-12);
        // a: 0 + 4 + 100·6/300 − (0.004·3 + 0.002·2 + 0.001·5) = 4 + 2 − 0.021
        // b: 1 + 4.9 + 100·7.8/300 − 0.004
        let f4 = FitnessFn::F4.score(&eps, 0);
        assert!(
            (f4 - ((6.0 - 0.021) + (5.9 + 2.6 - 0.004))).abs() < 1e-12,
            "{f4}"
        );
        assert!((FitnessFn::F5.score(&eps, 0) - 1.0 / 3.2).abs() < 1e-12);
        // a: 4 − 0.018; b: 5.9
        assert!((FitnessFn::F6.score(&eps, 0) - (3.982 + 5.9)).abs() < 1e-12);
        // a (timeout): ½ · 6/8; b (success): 1 + ½(1 − 12/30); crashed after 4 m: ¼ · 4/8.
        let crash = EpisodeSummary {
            collisions: 1,
            ..ep(true, 5.0, 4.0, [0; 3])
        };
        let s = FitnessFn::Success.score(&[a, b, crash], 0);
        assert!((s - (0.375 + 1.3 + 0.125) / 3.0).abs() < 1e-12, "{s}");
        assert_eq!(FitnessFn::Success.score(&[], 0), 0.0);
    }

    /// A function that does not read the near counts scores the same whatever they are.
    #[test]
    fn only_proximity_readers_see_the_near_counts() {
        for f in FitnessFn::ALL {
            let base = [ep(true, 5.0, 4.0, [0; 3]), ep(false, 30.0, 2.0, [0; 3])];
            let near = [
                ep(true, 5.0, 4.0, [3, 5, 9]),
                ep(false, 30.0, 2.0, [1, 1, 4]),
            ];
            let same = f.score(&base, 7).to_bits() == f.score(&near, 7).to_bits();
            assert_eq!(same, !f.reads_proximity(), "{}", f.name());
        }
    }

    #[test]
    fn directions() {
        assert!(FitnessFn::F1.better(1.0, 2.0));
        assert!(FitnessFn::F3.better(2.0, 1.0));
        assert!(!FitnessFn::F3.better(f64::NAN, 1.0));
        assert!(FitnessFn::F1.better(5.0, f64::NAN));
        for f in FitnessFn::ALL {
            assert_eq!(f.name().parse::<FitnessFn>(), Ok(f));
        }
    }
}
