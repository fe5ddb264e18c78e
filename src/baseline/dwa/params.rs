//! [`DwaParams`]: the DWA's tuning and how its defaults were found.

use serde::{Deserialize, Serialize};

/// Tuning of [`super::DwaController`].
///
/// The defaults were tuned only on BARN's training split (150 worlds, [`crate::baseline::BarnSplit`])
/// and 300 generated maps (`mapgen::generate(seed, [7, 7], n, kind)`, seeds 1..=50, n = 12 and
/// 24, boxes / circles / rooms), 100 s episodes, with `examples/tune_dwa.rs`: start from
/// DWB-like values, sweep one parameter at a time (weights, horizon, yaw rate, margins, look,
/// hysteresis), then combine the best; success = goal reached without a collision. The starting
/// point (`corridor_margin` 0.06, `hysteresis` 0.8) solved 147/150 + 291/300; these defaults
/// solve 149/150 + 298/300, with no collision anywhere. The weights barely matter (±2 maps);
/// the local goal's corridor does.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DwaParams {
    /// Top forward speed as a fraction of the robot's largest (`wheel_radius ·
    /// max_wheel_speed`).
    pub max_speed: f64,
    /// Lowest forward speed (m/s). 0 by default: the laser sees only the front 240°, so
    /// reversing would be blind.
    pub min_speed: f64,
    /// Largest yaw rate magnitude (rad/s); the wheel limit may cut it further at speed.
    pub max_yaw_rate: f64,
    /// Linear acceleration limit (m/s²): how far `v` may change in one control period.
    pub acc_lim_v: f64,
    /// Angular acceleration limit (rad/s²).
    pub acc_lim_w: f64,
    /// Samples of `v` across the window (≥ 1; 1 samples the window's centre).
    pub v_samples: usize,
    /// Samples of `ω` across the window.
    pub w_samples: usize,
    /// Time (s) each sample is held for the prediction (DWB's `sim_time`).
    pub horizon: f64,
    /// Smallest admissible clearance (m) between the body and a laser point along the arc.
    pub safety_margin: f64,
    /// Clearance (m) beyond which more clearance earns nothing.
    pub clearance_cap: f64,
    /// Weight of the local goal's bearing at the arc's end.
    pub heading_weight: f64,
    /// Weight of the progress toward the local goal over the arc.
    pub progress_weight: f64,
    /// Weight of the clearance.
    pub clearance_weight: f64,
    /// Weight of the forward speed.
    pub speed_weight: f64,
    /// Only every `beam_stride`-th beam becomes a laser point (the rest are not even cast when
    /// the episode casts only the needed beams).
    pub beam_stride: usize,
    /// Length (m) a direction's corridor must be free for to be a local goal direction
    /// (shortened to the goal distance near the goal).
    pub look: f64,
    /// Extra half-width (m) of that corridor beyond the body radius.
    pub corridor_margin: f64,
    /// Weight (per radian) pulling the local goal direction toward the previous step's, so it
    /// does not jump between two gaps.
    pub hysteresis: f64,
    /// Yaw rate (rad/s) of the recovery turn in place when no sample is admissible.
    pub recovery_yaw_rate: f64,
}

impl Default for DwaParams {
    fn default() -> Self {
        DwaParams {
            max_speed: 1.0,
            min_speed: 0.0,
            max_yaw_rate: 2.0,
            acc_lim_v: 1.0,
            acc_lim_w: 8.0,
            v_samples: 5,
            w_samples: 11,
            horizon: 1.5,
            safety_margin: 0.03,
            clearance_cap: 0.2,
            heading_weight: 1.0,
            progress_weight: 1.0,
            clearance_weight: 0.5,
            speed_weight: 0.5,
            beam_stride: 4,
            look: 1.2,
            corridor_margin: 0.03,
            hysteresis: 0.3,
            recovery_yaw_rate: 1.5,
        }
    }
}
