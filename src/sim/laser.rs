//! The Hokuyo URG-04LX laser model: 680 beams over 240°, range 5.6 m, exact f64 ray casts by an
//! angular sweep (each primitive only meets the beams inside its angular interval), plus the
//! brute-force reference cast it is tested against.

use super::geom::{Geometry, P2};
use crate::inputs::{LASER_RANGE, SCAN_BEAMS};
use std::f64::consts::PI;

/// Field of view in radians (240°).
pub const FOV: f64 = 4.0 * PI / 3.0;
/// Angle of beam 0 (the leftmost), relative to the heading: +120°.
pub const HALF_FOV: f64 = FOV / 2.0;
/// Angular spacing of the beams: 240° / 679.
pub const BEAM_STEP: f64 = FOV / (SCAN_BEAMS as f64 - 1.0);
const BLOCK: usize = 16;
const NBLOCKS: usize = SCAN_BEAMS.div_ceil(BLOCK);
/// Upper bound of `fast_atan2`'s error, plus slack, used to widen angular intervals.
const ANGLE_MARGIN: f64 = 1e-4;

/// Angle of beam `i` relative to the robot's heading: `+120° − i·240°/679` (beam 0 leftmost,
/// beam 679 rightmost, beam 339.5 straight ahead).
#[inline]
pub fn beam_angle(i: usize) -> f64 {
    HALF_FOV - i as f64 * BEAM_STEP
}

/// Fast atan2 with absolute error below 1e-5 rad (only used to find beam intervals, which are
/// widened by more than the error, so ranges stay exact).
#[inline]
pub(crate) fn fast_atan2(y: f64, x: f64) -> f64 {
    let ax = x.abs();
    let ay = y.abs();
    let mx = ax.max(ay);
    if mx == 0.0 {
        return 0.0;
    }
    let a = ax.min(ay) / mx;
    let s = a * a;
    let mut r = ((((-0.011_721_20 * s + 0.052_653_32) * s - 0.116_432_87) * s + 0.193_543_46) * s
        - 0.332_623_47)
        * s
        * a
        + 0.999_977_26 * a;
    if ay > ax {
        r = PI / 2.0 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 {
        -r
    } else {
        r
    }
}

#[inline]
fn wrap(a: f64) -> f64 {
    let mut a = a;
    while a > PI {
        a -= 2.0 * PI;
    }
    while a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// Beam index range `[lo, hi]` whose angles lie in `[l, h]` (both within `[-π, π]`), if any.
#[inline]
fn beam_range(l: f64, h: f64) -> Option<(usize, usize)> {
    let h = h.min(HALF_FOV);
    let l = l.max(-HALF_FOV);
    if l > h {
        return None;
    }
    let lo = ((HALF_FOV - h) / BEAM_STEP).ceil().max(0.0) as usize;
    let hi = (((HALF_FOV - l) / BEAM_STEP).floor() as usize).min(SCAN_BEAMS - 1);
    (lo <= hi).then_some((lo, hi))
}

/// The laser, with its precomputed beam directions and scratch buffers (reuse one per thread).
#[derive(Debug, Clone)]
pub struct Laser {
    dirs: Vec<P2>,
    block_max: [f64; NBLOCKS],
    cand: Vec<(f64, u32)>,
}

impl Default for Laser {
    fn default() -> Self {
        Self::new()
    }
}

enum Prim {
    Seg { p: P2, e: P2, cpe: f64 },
    Circ { w: P2, cc: f64 },
}

impl Laser {
    /// A laser with 680 beams over 240°.
    pub fn new() -> Self {
        let dirs = (0..SCAN_BEAMS)
            .map(|i| {
                let (s, c) = beam_angle(i).sin_cos();
                [c, s]
            })
            .collect();
        Laser {
            dirs,
            block_max: [0.0; NBLOCKS],
            cand: Vec::with_capacity(256),
        }
    }

    /// Fast exact scan from sensor position `o` with heading `heading` into `out` (680 values,
    /// leftmost beam first). Beams with `mask[i] == false` are not cast and read 5.6.
    /// Returns the minimum over the cast beams (5.6 if none hit).
    pub fn scan(
        &mut self,
        geom: &Geometry,
        o: P2,
        heading: f64,
        mask: Option<&[bool]>,
        out: &mut [f64],
    ) -> f64 {
        let out = &mut out[..SCAN_BEAMS];
        match mask {
            None => out.fill(LASER_RANGE),
            Some(m) => {
                for (r, &need) in out
                    .iter_mut()
                    .zip(m.iter().chain(std::iter::repeat(&false)))
                {
                    *r = if need { LASER_RANGE } else { -1.0 };
                }
            }
        }
        for (b, bm) in self.block_max.iter_mut().enumerate() {
            let end = ((b + 1) * BLOCK).min(SCAN_BEAMS);
            *bm = out[b * BLOCK..end].iter().copied().fold(-1.0, f64::max);
        }
        let (sn, cs) = heading.sin_cos();
        let to_local = |p: P2| -> P2 {
            let dx = p[0] - o[0];
            let dy = p[1] - o[1];
            [cs * dx + sn * dy, -sn * dx + cs * dy]
        };
        self.cand.clear();
        let nseg = geom.segments.len();
        for (k, s) in geom.segments.iter().enumerate() {
            let d = super::geom::point_segment_distance(o, s);
            if d < LASER_RANGE {
                self.cand.push((d, k as u32));
            }
        }
        for (k, c) in geom.circles.iter().enumerate() {
            let d = ((c.c[0] - o[0]).hypot(c.c[1] - o[1]) - c.r).max(0.0);
            if d < LASER_RANGE {
                self.cand.push((d, (nseg + k) as u32));
            }
        }
        self.cand.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        for ci in 0..self.cand.len() {
            let (dmin, k) = self.cand[ci];
            let k = k as usize;
            // Angular interval (local frame) and the per-beam primitive data.
            let (lo, hi, prim) = if k < nseg {
                let s = &geom.segments[k];
                let p = to_local(s.a);
                let q = to_local(s.b);
                let e = [q[0] - p[0], q[1] - p[1]];
                let cpe = p[0] * e[1] - p[1] * e[0];
                let prim = Prim::Seg { p, e, cpe };
                if dmin < 1e-9 {
                    (-PI, PI, prim)
                } else {
                    let a0 = fast_atan2(p[1], p[0]);
                    let a1 = fast_atan2(q[1], q[0]);
                    let diff = wrap(a1 - a0);
                    let lo = a0 + diff.min(0.0);
                    (lo, lo + diff.abs(), prim)
                }
            } else {
                let c = &geom.circles[k - nseg];
                let w = to_local(c.c);
                let dd = w[0] * w[0] + w[1] * w[1];
                let cc = dd - c.r * c.r;
                let prim = Prim::Circ { w, cc };
                if cc <= 0.0 {
                    (-PI, PI, prim)
                } else {
                    let ac = fast_atan2(w[1], w[0]);
                    let half = (c.r / dd.sqrt()).min(1.0).asin();
                    (ac - half, ac + half, prim)
                }
            };
            let width = (hi - lo + 2.0 * ANGLE_MARGIN).min(2.0 * PI);
            let lo = wrap(lo - ANGLE_MARGIN);
            let hi = lo + width;
            let mut parts = [None, None];
            if hi > PI {
                parts[0] = beam_range(lo, PI);
                parts[1] = beam_range(-PI, hi - 2.0 * PI);
            } else {
                parts[0] = beam_range(lo, hi);
            }
            for (ilo, ihi) in parts.into_iter().flatten() {
                for b in ilo / BLOCK..=ihi / BLOCK {
                    if self.block_max[b] <= dmin {
                        continue;
                    }
                    let from = ilo.max(b * BLOCK);
                    let to = ihi.min(b * BLOCK + BLOCK - 1);
                    let mut changed = false;
                    #[allow(clippy::needless_range_loop)]
                    for i in from..=to {
                        let d = self.dirs[i];
                        let t = match prim {
                            Prim::Seg { p, e, cpe } => {
                                let den = d[0] * e[1] - d[1] * e[0];
                                if den == 0.0 {
                                    continue;
                                }
                                let inv = 1.0 / den;
                                let t = cpe * inv;
                                let u = (p[0] * d[1] - p[1] * d[0]) * inv;
                                if t >= 0.0 && (0.0..=1.0).contains(&u) {
                                    t
                                } else {
                                    continue;
                                }
                            }
                            Prim::Circ { w, cc } => {
                                if cc <= 0.0 {
                                    0.0
                                } else {
                                    let bb = w[0] * d[0] + w[1] * d[1];
                                    if bb <= 0.0 {
                                        continue;
                                    }
                                    let disc = bb * bb - cc;
                                    if disc < 0.0 {
                                        continue;
                                    }
                                    cc / (bb + disc.sqrt())
                                }
                            }
                        };
                        if t < out[i] {
                            out[i] = t;
                            changed = true;
                        }
                    }
                    if changed {
                        let end = ((b + 1) * BLOCK).min(SCAN_BEAMS);
                        self.block_max[b] =
                            out[b * BLOCK..end].iter().copied().fold(-1.0, f64::max);
                    }
                }
            }
        }
        let mut min = LASER_RANGE;
        for r in out.iter_mut() {
            if *r < 0.0 {
                *r = LASER_RANGE;
            } else if *r < min {
                min = *r;
            }
        }
        min
    }

    /// Reference scan: every beam cast in the world frame against every primitive (brute force).
    pub fn scan_reference(geom: &Geometry, o: P2, heading: f64, out: &mut [f64]) {
        for (i, r) in out[..SCAN_BEAMS].iter_mut().enumerate() {
            let (s, c) = (heading + beam_angle(i)).sin_cos();
            *r = geom.ray_cast(o, [c, s], LASER_RANGE);
        }
    }
}

/// World position of the laser for a robot at `(x, y, theta)` with `offset` `[fwd, left]`.
#[inline]
pub fn sensor_position(x: f64, y: f64, theta: f64, offset: [f64; 2]) -> P2 {
    if offset == [0.0, 0.0] {
        return [x, y];
    }
    let (s, c) = theta.sin_cos();
    [
        x + c * offset[0] - s * offset[1],
        y + s * offset[0] + c * offset[1],
    ]
}

#[cfg(test)]
mod tests {
    use super::super::geom::{Circle, Segment};
    use super::*;

    #[test]
    fn fast_atan2_error() {
        let mut worst: f64 = 0.0;
        for k in 0..100_000 {
            let a = -PI + 2.0 * PI * (k as f64 + 0.5) / 100_000.0;
            for r in [1e-3, 1.0, 1e3] {
                let (s, c) = a.sin_cos();
                let e = wrap(fast_atan2(r * s, r * c) - (r * s).atan2(r * c)).abs();
                worst = worst.max(e);
            }
        }
        assert!(worst < 1e-5, "worst {worst}");
    }

    #[test]
    fn beam_geometry() {
        assert!((beam_angle(0) - 2.0 * PI / 3.0).abs() < 1e-15);
        assert!((beam_angle(679) + 2.0 * PI / 3.0).abs() < 1e-12);
        assert_eq!(beam_range(-1e-12, 1e-12), None); // no beam straight ahead (339.5)
        assert_eq!(beam_range(-0.01, 0.01), Some((338, 341)));
    }

    #[test]
    fn wall_ahead_and_mask() {
        let mut g = Geometry::default();
        g.segments.push(Segment {
            a: [2.0, -10.0],
            b: [2.0, 10.0],
        });
        g.circles.push(Circle {
            c: [-1.0, 0.0],
            r: 0.2,
        });
        let mut l = Laser::new();
        let mut out = vec![0.0; SCAN_BEAMS];
        l.scan(&g, [0.0, 0.0], 0.0, None, &mut out);
        let mut reference = vec![0.0; SCAN_BEAMS];
        Laser::scan_reference(&g, [0.0, 0.0], 0.0, &mut reference);
        for i in 0..SCAN_BEAMS {
            let a = beam_angle(i);
            let expect = if a.cos() > 0.0 {
                (2.0 / a.cos()).min(LASER_RANGE)
            } else {
                LASER_RANGE
            };
            assert!(
                (out[i] - expect).abs() < 1e-9,
                "beam {i}: {} vs {expect}",
                out[i]
            );
            assert!((out[i] - reference[i]).abs() < 1e-12);
        }
        let mut mask = vec![false; SCAN_BEAMS];
        mask[339] = true;
        let m = l.scan(&g, [0.0, 0.0], 0.0, Some(&mask), &mut out);
        assert!((out[339] - 2.0 / beam_angle(339).cos()).abs() < 1e-12);
        assert_eq!(out[0], LASER_RANGE);
        assert_eq!(m, out[339]);
    }
}
