//! Sensor and motion noise, latency and start-pose jitter: the ways a real robot differs from
//! the exact simulator (docs/semantics.md, "Noise"). A [`Noise`] is a model; an episode draws
//! from it with one seeded stream ([`NoiseDraw`]), so a noisy episode is a pure function of
//! the model, the seed and the controller, whatever the thread or rank count.
//!
//! With no noise (`EpisodeConfig::noise` is `None`) nothing here runs, and every episode is
//! bit for bit the exact one.

use super::motion::{centre_distance, Pose, CONTACT_EPS};
use super::robot::RobotParams;
use super::Geometry;
use crate::inputs::LASER_RANGE;
use crate::syntax::keys::toml_key;
use crate::syntax::{read_text, Diagnostic, SourceError, Span};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::path::Path;

/// A noise model. Every field defaults to none; `Noise::preset` names three.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Noise {
    pub laser: LaserNoise,
    pub motion: MotionNoise,
    /// Control steps between a scan and the application of the command that answers it (0:
    /// applied in the same step, as in the exact simulator).
    pub latency_steps: u32,
    pub start: StartNoise,
}

/// Range noise of the laser, applied to every beam that hits something (a beam with no
/// return reads the maximum range, noise or not, unless it drops out).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LaserNoise {
    /// Standard deviation of Gaussian range noise (m), per beam and step.
    pub sigma: f64,
    /// Standard deviation proportional to the range (m per m), added to `sigma`.
    pub sigma_per_metre: f64,
    /// Share of beams (per beam and step) that return no range.
    pub dropout: f64,
    /// What a dropped beam reads.
    pub dropout_reads: Dropout,
    /// Ranges are rounded to a multiple of this (m); 0 keeps them exact.
    pub resolution: f64,
    /// Standard deviation of a range bias drawn once per episode (m).
    pub bias_sigma: f64,
}

/// The reading of a beam that dropped out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dropout {
    /// The maximum range, as for no return.
    #[default]
    Max,
    /// Zero, as some drivers report an invalid beam.
    Zero,
}

/// Wheel noise: what the wheels do differs from what was commanded.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotionNoise {
    /// Standard deviation of each wheel's speed error per step, proportional to its speed.
    pub wheel_sigma: f64,
    /// Standard deviation of the per-episode error of wheel radius and axle length (each drawn
    /// once, proportional): a robot whose real geometry is not its nominal one.
    pub scale_sigma: f64,
    /// Probability that a wheel slips in a step, each wheel and step drawn apart.
    pub slip: f64,
    /// Share of a slipping wheel's speed lost in that step: traction lost, never gained.
    pub slip_loss: f64,
    /// Half-width of the control period's jitter, a share of `dt`: a step's motion lasts
    /// `dt · (1 + period_jitter · u)`, u uniform in [−1, 1), while the controller's clock
    /// (its `dt`, the episode's time) stays nominal.
    pub period_jitter: f64,
}

/// Jitter of the start pose, drawn once per episode.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StartNoise {
    /// Standard deviation of each coordinate of the start position (m).
    pub position_sigma: f64,
    /// Standard deviation of the start heading (rad).
    pub heading_sigma: f64,
}

/// The presets' names, as `gpc bench --noise` and an experiment's `noise` key take them.
pub const PRESETS: [&str; 3] = ["none", "mild", "real"];

impl Noise {
    /// A named model: `none`; `mild` (σ 1 cm range noise, 1% dropouts, 5% wheel noise, 2 cm
    /// and 2° start jitter); `real` (σ 2 cm + 1% of the range, 5% dropouts, a 1 cm quantum, a
    /// per-episode bias of σ 1 cm, 10% wheel noise, 2% geometry error, one step of latency,
    /// 5 cm and 5° start jitter).
    pub fn preset(name: &str) -> Option<Noise> {
        let deg = std::f64::consts::PI / 180.0;
        match name {
            "none" => Some(Noise::default()),
            "mild" => Some(Noise {
                laser: LaserNoise {
                    sigma: 0.01,
                    dropout: 0.01,
                    ..LaserNoise::default()
                },
                motion: MotionNoise {
                    wheel_sigma: 0.05,
                    ..MotionNoise::default()
                },
                latency_steps: 0,
                start: StartNoise {
                    position_sigma: 0.02,
                    heading_sigma: 2.0 * deg,
                },
            }),
            "real" => Some(Noise {
                laser: LaserNoise {
                    sigma: 0.02,
                    sigma_per_metre: 0.01,
                    dropout: 0.05,
                    dropout_reads: Dropout::Max,
                    resolution: 0.01,
                    bias_sigma: 0.01,
                },
                motion: MotionNoise {
                    wheel_sigma: 0.10,
                    scale_sigma: 0.02,
                    ..MotionNoise::default()
                },
                latency_steps: 1,
                start: StartNoise {
                    position_sigma: 0.05,
                    heading_sigma: 5.0 * deg,
                },
            }),
            _ => None,
        }
    }

    /// The model at `level` times its size (0: none, 1: itself): every standard deviation,
    /// rate and quantum times `level` (rates and shares at most 1), the latency rounded to the
    /// nearest whole step, what a dropout reads and how much a slip loses unchanged.
    pub fn scaled(&self, level: f64) -> Noise {
        let (l, m, st) = (&self.laser, &self.motion, &self.start);
        let share = |x: f64| (x * level).min(1.0);
        Noise {
            laser: LaserNoise {
                sigma: l.sigma * level,
                sigma_per_metre: l.sigma_per_metre * level,
                dropout: share(l.dropout),
                dropout_reads: l.dropout_reads,
                resolution: l.resolution * level,
                bias_sigma: l.bias_sigma * level,
            },
            motion: MotionNoise {
                wheel_sigma: share(m.wheel_sigma),
                scale_sigma: (m.scale_sigma * level).min(0.5),
                slip: share(m.slip),
                slip_loss: m.slip_loss,
                period_jitter: (m.period_jitter * level).min(0.5),
            },
            latency_steps: (self.latency_steps as f64 * level).round() as u32,
            start: StartNoise {
                position_sigma: st.position_sigma * level,
                heading_sigma: st.heading_sigma * level,
            },
        }
    }

    /// Whether the model changes nothing.
    pub fn is_none(&self) -> bool {
        *self == Noise::default()
    }

    /// The first bad value, named by its key, with what it must be; `None` when all are good.
    pub fn check(&self) -> Option<(&'static str, String)> {
        let (l, m, st) = (&self.laser, &self.motion, &self.start);
        let bounds: [(f64, f64, &'static str, &str); 13] = [
            (l.sigma, 10.0, "laser.sigma", " m"),
            (l.sigma_per_metre, 10.0, "laser.sigma_per_metre", ""),
            (l.dropout, 1.0, "laser.dropout", " (a share)"),
            (l.resolution, 10.0, "laser.resolution", " m"),
            (l.bias_sigma, 10.0, "laser.bias_sigma", " m"),
            (m.wheel_sigma, 1.0, "motion.wheel_sigma", ""),
            (m.scale_sigma, 0.5, "motion.scale_sigma", ""),
            (m.slip, 1.0, "motion.slip", " (a probability)"),
            (m.slip_loss, 1.0, "motion.slip_loss", " (a share)"),
            (
                m.period_jitter,
                0.5,
                "motion.period_jitter",
                " (a share of the period)",
            ),
            (
                self.latency_steps as f64,
                100.0,
                "latency_steps",
                " control steps",
            ),
            (st.position_sigma, 10.0, "start.position_sigma", " m"),
            (st.heading_sigma, 10.0, "start.heading_sigma", " rad"),
        ];
        bounds
            .iter()
            .find(|(x, hi, _, _)| !(0.0..=*hi).contains(x))
            .map(|&(_, hi, key, unit)| (key, format!("must be between 0 and {hi}{unit}")))
    }
}

/// Why a noise file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum NoiseError {
    #[error(transparent)]
    Source(#[from] SourceError),
    #[error("{0}")]
    Invalid(Box<Diagnostic>),
}

/// Reads a noise model from a TOML file of [`Noise`]'s keys (`latency_steps`, `[laser]`,
/// `[motion]`, `[start]`); a bad key or value is located in the file.
pub fn load(path: &Path) -> Result<Noise, NoiseError> {
    let src = read_text(path)?;
    let located = |span: Span, msg: String| {
        NoiseError::Invalid(Box::new(Diagnostic::new(&src, path, span, msg)))
    };
    let model: Noise = toml::from_str(&src).map_err(|e| {
        let at = e.span().map_or(0, |s| s.start);
        located(Span::at(at), e.message().trim().to_string())
    })?;
    if let Some((key, msg)) = model.check() {
        let at = toml_key(&src, key).unwrap_or(Span::at(0));
        return Err(located(at, format!("`{key}` {msg}")));
    }
    Ok(model)
}

/// A model and the seed of one episode's draws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoiseDraw {
    pub model: Noise,
    pub seed: u64,
}

/// The seed of the noise of episode `index` (a noise seed, a generation and a map) under
/// `base`: a mix of the three, so neighbouring episodes draw unrelated streams.
pub fn episode_seed(base: u64, a: u64, b: u64) -> u64 {
    let mut x = base ^ 0x9e37_79b9_7f4a_7c15;
    for v in [a, b] {
        x = splitmix(x ^ splitmix(v));
    }
    x
}

/// The noise level of the episode seeded `seed` drawn uniformly from `[lo, hi]` (an
/// experiment's `noise_level`): one SplitMix64 draw of its own, so the episode's other draws
/// are those of the same seed at any level.
pub fn level_of(seed: u64, lo: f64, hi: f64) -> f64 {
    let u = (splitmix(seed ^ 0x1e7e_1000_5ca1_e5ed) >> 11) as f64 / (1u64 << 53) as f64;
    lo + (hi - lo) * u
}

/// A standard normal approximated by the sum of four uniforms of 12 bits each (the Irwin–Hall
/// distribution, scaled to variance 1; its tails end at ±2√3): a few operations instead of a
/// logarithm, a root and a cosine, for 680 beams a step.
fn irwin_hall(bits48: u64) -> f64 {
    let mut sum = 0.0;
    for k in 0..4 {
        sum += (((bits48 >> (12 * k)) & 0xfff) as f64 + 0.5) / 4096.0;
    }
    (sum - 2.0) * 3f64.sqrt()
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// One episode's noise: the stream, the per-episode draws and the commands in flight.
pub(super) struct EpisodeNoise {
    model: Noise,
    rng: ChaCha8Rng,
    /// The seed of the scan's draws, and the scans drawn so far: beam `b` of scan `k` draws
    /// from a hash of (seed, k, b) alone.
    scan_seed: u64,
    scans: u64,
    bias: f64,
    in_flight: VecDeque<[f64; 2]>,
}

impl EpisodeNoise {
    /// Draws the per-episode values in a fixed order: range bias, wheel-radius and axle
    /// errors (giving the robot's real `params`), then the start pose's jitter.
    pub(super) fn new(
        draw: &NoiseDraw,
        params: &mut RobotParams,
        start: &mut Pose,
        geom: &Geometry,
    ) -> EpisodeNoise {
        let m = draw.model;
        let mut rng = ChaCha8Rng::seed_from_u64(draw.seed);
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let bias = m.laser.bias_sigma * normal();
        params.wheel_radius *= 1.0 + m.motion.scale_sigma * normal();
        params.axle_length *= 1.0 + m.motion.scale_sigma * normal();
        let body = params.body_radius;
        let jitter = [normal(), normal(), normal()];
        let moved = Pose {
            x: start.x + m.start.position_sigma * jitter[0],
            y: start.y + m.start.position_sigma * jitter[1],
            theta: start.theta + m.start.heading_sigma * jitter[2],
        };
        // A jittered start inside or touching an obstacle keeps the exact position (the
        // heading still turns): the episode must start free.
        if centre_distance(geom, moved.pos()) - body > CONTACT_EPS {
            *start = moved;
        } else {
            start.theta = moved.theta;
        }
        EpisodeNoise {
            model: m,
            scan_seed: splitmix(draw.seed ^ 0x5ca1_ab1e),
            scans: 0,
            rng,
            bias,
            in_flight: VecDeque::from(vec![[0.0; 2]; m.latency_steps as usize]),
        }
    }

    /// Perturbs the beams of a scan that `mask` names (all when `None`) in place. Each beam's
    /// draws are a hash of (the episode's seed, the scan's number, the beam), so a beam reads
    /// the same noisy range whichever other beams are cast, and only cast beams cost anything.
    pub(super) fn perturb_scan(&mut self, scan: &mut [f64], mask: Option<&[bool]>) {
        let l = self.model.laser;
        let base = splitmix(self.scan_seed ^ self.scans.wrapping_mul(0xd6e8_feb8_6659_fd93));
        self.scans += 1;
        for (b, r) in scan.iter_mut().enumerate() {
            if mask.is_some_and(|m| !m.get(b).copied().unwrap_or(false)) {
                continue;
            }
            let bits = splitmix(base ^ (b as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
            // The low 16 bits decide the dropout, the other 48 the normal draw.
            if ((bits & 0xffff) as f64 + 0.5) / 65_536.0 < l.dropout {
                *r = match l.dropout_reads {
                    Dropout::Max => LASER_RANGE,
                    Dropout::Zero => 0.0,
                };
                continue;
            }
            if *r >= LASER_RANGE {
                continue;
            }
            let gauss = irwin_hall(bits >> 16);
            let mut x = *r + self.bias + (l.sigma + l.sigma_per_metre * *r) * gauss;
            if l.resolution > 0.0 {
                x = (x / l.resolution).round() * l.resolution;
            }
            *r = x.clamp(0.0, LASER_RANGE);
        }
    }

    /// The wheel speeds executed this step for `command`: the command `latency_steps` old,
    /// each wheel off by its proportional noise and kept within the wheels' limit, then
    /// slowed by its slip if it slips. Slip's draws (one uniform a wheel) follow the wheel
    /// noise's and are made only when `slip > 0`, so a model without slip draws as before.
    pub(super) fn execute(&mut self, command: [f64; 2], max_speed: f64) -> [f64; 2] {
        self.in_flight.push_back(command);
        let applied = self.in_flight.pop_front().unwrap_or(command);
        let m = self.model.motion;
        let mut out = applied;
        for w in &mut out {
            let e: f64 = StandardNormal.sample(&mut self.rng);
            *w = (*w * (1.0 + m.wheel_sigma * e)).clamp(-max_speed, max_speed);
        }
        if m.slip > 0.0 {
            for w in &mut out {
                if self.rng.random::<f64>() < m.slip {
                    *w *= 1.0 - m.slip_loss;
                }
            }
        }
        out
    }

    /// How long this step's motion lasts for a control period `dt`: `dt` itself without
    /// jitter (no draw), else `dt · (1 + period_jitter · u)` with one uniform draw after the
    /// step's wheel draws.
    pub(super) fn period(&mut self, dt: f64) -> f64 {
        let j = self.model.motion.period_jitter;
        if j > 0.0 {
            let u = 2.0 * self.rng.random::<f64>() - 1.0;
            dt * (1.0 + j * u)
        } else {
            dt
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An episode's noise for `model` and `seed`, at the origin of an empty world.
    fn episode(model: Noise, seed: u64) -> EpisodeNoise {
        let mut start = Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        };
        let draw = NoiseDraw { model, seed };
        EpisodeNoise::new(
            &draw,
            &mut RobotParams::default(),
            &mut start,
            &Geometry::default(),
        )
    }

    #[test]
    fn presets_check_and_none_is_none() {
        for p in PRESETS {
            let n = Noise::preset(p).unwrap();
            assert_eq!(n.check(), None, "{p}");
            assert_eq!(n.is_none(), p == "none");
        }
        assert!(Noise::preset("loud").is_none());
    }

    #[test]
    fn a_level_scales_the_model_between_none_and_itself() {
        let real = Noise::preset("real").unwrap();
        assert_eq!(real.scaled(1.0), real);
        assert!(real.scaled(0.0).is_none());
        let half = real.scaled(0.5);
        assert_eq!(half.laser.sigma, 0.01);
        assert_eq!(half.laser.dropout, 0.025);
        assert_eq!(half.latency_steps, 1, "half a step rounds away from zero");
        assert_eq!(real.scaled(0.4).latency_steps, 0);
        assert_eq!(half.check(), None);
        // Rates stay rates, and a scaled model is still a valid one.
        let loud = real.scaled(30.0);
        assert_eq!(loud.laser.dropout, 1.0);
        assert_eq!(loud.motion.wheel_sigma, 1.0);
        assert_eq!(loud.motion.scale_sigma, 0.5);
    }

    #[test]
    fn levels_are_uniform_in_their_range_and_fixed_by_the_seed() {
        let levels: Vec<f64> = (0..4000)
            .map(|k| level_of(episode_seed(7, 1, k), 0.0, 1.0))
            .collect();
        assert!(levels.iter().all(|l| (0.0..1.0).contains(l)));
        for q in 0..4 {
            let lo = q as f64 / 4.0;
            let n = levels
                .iter()
                .filter(|&&l| (lo..lo + 0.25).contains(&l))
                .count();
            assert!((900..1100).contains(&n), "quarter {q}: {n} of 4000");
        }
        assert_eq!(level_of(5, 0.5, 0.5), 0.5);
        assert_eq!(level_of(5, 0.0, 2.0), level_of(5, 0.0, 2.0));
    }

    #[test]
    fn seeds_differ_by_each_part() {
        let s = episode_seed(1, 2, 3);
        assert_ne!(s, episode_seed(1, 3, 2));
        assert_ne!(s, episode_seed(0, 2, 3));
        assert_eq!(s, episode_seed(1, 2, 3));
    }

    #[test]
    fn a_beam_reads_the_same_whichever_beams_are_cast() {
        let model = Noise::preset("real").unwrap();
        let mut scans = Vec::new();
        for mask in [None, Some(vec![false, true, false, true])] {
            let mut n = episode(model, 11);
            let mut scan = vec![2.0; 4];
            n.perturb_scan(&mut scan, mask.as_deref());
            n.perturb_scan(&mut scan, mask.as_deref());
            scans.push(scan);
        }
        assert_eq!(scans[0][1], scans[1][1]);
        assert_eq!(scans[0][3], scans[1][3]);
        assert_eq!(scans[1][0], 2.0, "an uncast beam is left alone");
    }

    #[test]
    fn the_normal_draw_has_mean_0_and_variance_1() {
        let v: Vec<f64> = (0..100_000u64)
            .map(|i| irwin_hall(splitmix(i) >> 16))
            .collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.02,
            "{mean} {var}"
        );
    }

    #[test]
    fn latency_delays_commands_by_its_steps() {
        let model = Noise {
            latency_steps: 2,
            ..Noise::default()
        };
        let mut n = episode(model, 7);
        let got: Vec<[f64; 2]> = (1..=4).map(|k| n.execute([k as f64; 2], 10.0)).collect();
        assert_eq!(got, vec![[0.0; 2], [0.0; 2], [1.0; 2], [2.0; 2]]);
    }

    #[test]
    fn slip_only_slows_and_period_jitter_stays_in_its_band() {
        let model = Noise {
            motion: MotionNoise {
                slip: 0.3,
                slip_loss: 0.5,
                period_jitter: 0.2,
                ..MotionNoise::default()
            },
            ..Noise::default()
        };
        let mut n = episode(model, 5);
        let (mut slipped, mut periods) = (0, Vec::new());
        for _ in 0..2000 {
            let w = n.execute([4.0, -4.0], 10.0);
            for (got, full) in w.into_iter().zip([4.0, -4.0]) {
                assert!(got == full || got == full * 0.5, "{got}");
                slipped += usize::from(got != full);
            }
            periods.push(n.period(0.1));
        }
        // 30% of 4000 wheel-steps, give or take.
        assert!((1000..1400).contains(&slipped), "{slipped}");
        assert!(periods.iter().all(|p| (0.08..0.12).contains(p)));
        let mean = periods.iter().sum::<f64>() / periods.len() as f64;
        assert!((mean - 0.1).abs() < 0.002, "{mean}");
        // Without jitter the period is dt itself and draws nothing: the wheels of a model
        // without slip or jitter are the same draws as before either existed.
        let plain = Noise::preset("real").unwrap();
        let (mut a, mut b) = (episode(plain, 9), episode(plain, 9));
        for _ in 0..50 {
            assert_eq!(a.period(0.1), 0.1);
            assert_eq!(a.execute([3.0, 2.0], 10.0), b.execute([3.0, 2.0], 10.0));
        }
    }

    #[test]
    fn scan_noise_keeps_ranges_in_bounds_and_quantised() {
        let model = Noise::preset("real").unwrap();
        let mut n = episode(model, 3);
        let mut scan = vec![1.0; 680];
        n.perturb_scan(&mut scan, None);
        assert!(scan.iter().all(|&r| (0.0..=LASER_RANGE).contains(&r)));
        assert!(scan.iter().any(|&r| r != 1.0));
        let dropped = scan.iter().filter(|&&r| r == LASER_RANGE).count();
        assert!(
            (10..=70).contains(&dropped),
            "{dropped} of 680 dropped at 5%"
        );
        assert!(scan
            .iter()
            .all(|&r| r == LASER_RANGE || ((r / 0.01).round() * 0.01 - r).abs() < 1e-12));
    }
}
