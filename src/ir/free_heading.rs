//! freeHeading (nav-plus, `docs/semantics.md`, "freeHeading"): the free laser direction
//! closest to the goal, with the exact shortcuts that make it cheap; the interpreter, the JIT's
//! callback and the simplifier all call [`free_heading`], and the C runtime of compiled
//! controllers implements the plain version kept in the tests.

/// The laser's field of view that [`free_heading`] spreads its scan over (240°).
pub const FREE_HEADING_FOV: f64 = 4.0 * std::f64::consts::FRAC_PI_3;

/// freeHeading(S, L, W, G) (nav-plus, `docs/semantics.md`): `s` is read as a scan over the
/// laser's 240°, leftmost first (beam `k` of `n` at `120° − k·240°/(n − 1)`; a single beam
/// looks straight ahead). A reading `r < look` blocks the beams within
/// `⌊asin(width / r) / step⌋` beams of its own (every beam when `r <= width`): the rays that
/// pass closer than `width` to the point it saw. Of the free beams, the one whose index is
/// closest to the goal direction `atan2(g2, g1)` (in beams; the first of equals) gives the
/// result: minus its angle, in radians (in3's sign convention, −tan a: positive to the
/// right); π when every beam is blocked or `s` is empty. Nothing is blocked
/// unless `width > 0`; missing elements of `g` read 0.
///
/// The C runtime of compiled controllers (`src/compile/glue.c`) implements the steps of the
/// plain version kept in the tests (`free_heading_tests::reference`), with the same libm `asin`
/// and `atan2`; this one takes two shortcuts that give the same result bit for bit (the tests
/// compare them): the blocked counts come from a table of sines where that is provably
/// exact ([`blocked_beams`]: `asin` is most of the plain version's time), and the search for
/// the free beam stops at the first one past the goal's index.
pub fn free_heading(s: &[f64], look: f64, width: f64, g: &[f64]) -> f64 {
    let n = s.len();
    if n == 0 {
        return std::f64::consts::PI;
    }
    let (half, step) = beam_geometry(n);
    // Blocked intervals as a difference array: +1 at the first blocked beam, −1 past the last.
    // A count never exceeds `n`, and a vector of 2³¹ readings would not fit in memory, so i32
    // holds it; scans up to `STACK_BEAMS` beams (the laser's 680, its thirds and fifths) need
    // no allocation.
    const STACK_BEAMS: usize = 1024;
    let mut on_stack = [0i32; STACK_BEAMS + 1];
    let mut on_heap = Vec::new();
    let diff: &mut [i32] = if n <= STACK_BEAMS {
        &mut on_stack[..n + 1]
    } else {
        on_heap.resize(n + 1, 0);
        &mut on_heap
    };
    if width > 0.0 {
        let inv_step = 1.0 / step;
        SINES.with_borrow_mut(|tables| {
            let sines = sines_for(tables, n, step);
            for (j, &r) in s.iter().enumerate() {
                let count = |x| blocked_beams(x, step, inv_step, n, sines);
                if let Some(m) = blocked_by(r, look, width, n, count) {
                    mark_blocked(diff, j, m, n);
                }
            }
        });
    }
    let target = goal_beam(g, n, half, step);
    let mut covered = 0i32;
    let mut best: Option<(usize, f64)> = None;
    for (k, d) in diff[..n].iter().enumerate() {
        covered += d;
        if covered == 0 {
            nearer(&mut best, k, target);
            // Every later free beam is farther from the target than this one (the distances
            // beyond it grow by about 1 a beam, far above their rounding), so none can win.
            if k as f64 > target {
                break;
            }
        }
    }
    heading_of(best.map(|(k, _)| k), half, step)
}

/// Half the field of view and the spacing of `n ≥ 1` beams spread over it (a single beam looks
/// straight ahead).
#[inline]
fn beam_geometry(n: usize) -> (f64, f64) {
    if n > 1 {
        (FREE_HEADING_FOV / 2.0, FREE_HEADING_FOV / (n - 1) as f64)
    } else {
        (0.0, 0.0)
    }
}

/// The goal direction `atan2(g2, g1)` as a (fractional) beam index of `n` over `half` ± half.
#[inline]
fn goal_beam(g: &[f64], n: usize, half: f64, step: f64) -> f64 {
    let gx = g.first().copied().unwrap_or(0.0);
    let gy = g.get(1).copied().unwrap_or(0.0);
    if n > 1 {
        (half - gy.atan2(gx)) / step
    } else {
        0.0
    }
}

/// freeHeading's result for the chosen beam, or none free.
#[inline]
fn heading_of(beam: Option<usize>, half: f64, step: f64) -> f64 {
    match beam {
        // Negated, in in3's convention (−tan a): positive to the right, so that
        // plusMinus(speed, freeHeading(...)) turns towards the free direction.
        Some(k) => -(half - k as f64 * step),
        None => std::f64::consts::PI,
    }
}

/// `⌊asin(x) / step⌋`, or `n` from `n` on, for `0 < x < 1`, as the plain version computes
/// it (`asin`, then the quotient, truncated). Found without `asin` where that is provably the
/// same: a cheap estimate of `asin x` (Abramowitz and Stegun 4.4.45, within 5e-5 rad) picks a
/// count `k`, and `sines[k] < x < sines[k + 1]` (`sin(k·step)`, with a relative margin of
/// 1e-12, a million times the rounding of both sides) confirms it, as `sin` increases up to
/// 90°. Near a boundary, or where no confirmation is possible, `asin` decides.
#[inline]
fn blocked_beams(x: f64, step: f64, inv_step: f64, n: usize, sines: &[f64]) -> usize {
    const REL: f64 = 1e-12;
    let estimate = std::f64::consts::FRAC_PI_2
        - (1.0 - x).sqrt()
            * (1.570_728_8 + x * (-0.212_114_4 + x * (0.074_261_0 - 0.018_729_3 * x)));
    let k = (estimate * inv_step) as usize;
    for k in [k, k.wrapping_sub(1), k + 1] {
        if let (Some(&lo), Some(&hi)) = (sines.get(k), sines.get(k.wrapping_add(1))) {
            if x > lo * (1.0 + REL) && x < hi * (1.0 - REL) {
                return k;
            }
        }
    }
    exact_blocked(x, step, n)
}

/// `⌊asin(x) / step⌋`, or `n` from `n` on: the blocked count as the semantics state it.
#[inline]
fn exact_blocked(x: f64, step: f64, n: usize) -> usize {
    let q = x.asin() / step;
    if q >= n as f64 {
        n
    } else {
        q as usize
    }
}

/// How many beams either side reading `r` blocks, if any: only readings below the look-ahead
/// block (NaN and far ones do not), all `n` within the half-width, else `count(width / r)`
/// (for `0 < width / r < 1`).
#[inline(always)]
fn blocked_by(
    r: f64,
    look: f64,
    width: f64,
    n: usize,
    count: impl FnOnce(f64) -> usize,
) -> Option<usize> {
    if r.partial_cmp(&look) != Some(std::cmp::Ordering::Less) {
        None
    } else if r <= width {
        Some(n)
    } else if n == 1 {
        Some(0)
    } else {
        Some(count(width / r))
    }
}

/// Marks beams `j − m ..= j + m` (clipped to the `n` beams) blocked in the difference array.
#[inline]
fn mark_blocked(diff: &mut [i32], j: usize, m: usize, n: usize) {
    diff[j.saturating_sub(m)] += 1;
    diff[(j + m).min(n - 1) + 1] -= 1;
}

/// Keeps beam `k` as `best` if it is nearer `target` than the best so far (the first of
/// equals stays).
#[inline]
fn nearer(best: &mut Option<(usize, f64)>, k: usize, target: f64) {
    let dist = (k as f64 - target).abs();
    if best.is_none_or(|(_, b)| dist < b) {
        *best = Some((k, dist));
    }
}

/// `sin(k·step)` for the counts `k` [`blocked_beams`] can confirm, for scans of `n` beams:
/// NaN (which confirms nothing) from within 1e-6 rad of 90° on, where `sin` stops increasing.
/// Kept per scan length in `tables` (a tree may read the scan, its thirds and its fifths), the
/// oldest dropped beyond [`SINE_TABLES`] lengths.
fn sines_for(tables: &mut Vec<(usize, Vec<f64>)>, n: usize, step: f64) -> &[f64] {
    let at = match tables.iter().position(|(len, _)| *len == n) {
        Some(at) => at,
        None => {
            if tables.len() == SINE_TABLES {
                tables.remove(0);
            }
            let last = (std::f64::consts::FRAC_PI_2 / step) as usize + 2;
            let sines = (0..=last.min(n))
                .map(|k| {
                    let a = k as f64 * step;
                    if a < std::f64::consts::FRAC_PI_2 - 1e-6 {
                        a.sin()
                    } else {
                        f64::NAN
                    }
                })
                .collect();
            tables.push((n, sines));
            tables.len() - 1
        }
    };
    &tables[at].1
}

/// Scan lengths whose sine tables a thread keeps.
const SINE_TABLES: usize = 8;

thread_local! {
    /// [`sines_for`]'s tables on this thread.
    static SINES: std::cell::RefCell<Vec<(usize, Vec<f64>)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

#[cfg(test)]
mod free_heading_tests {
    use super::*;
    use std::f64::consts::PI;

    /// freeHeading as `docs/semantics.md` states it, step for step (as `glue.c` does): what
    /// [`free_heading`] must equal bit for bit.
    pub(super) fn reference(s: &[f64], look: f64, width: f64, g: &[f64]) -> f64 {
        let n = s.len();
        if n == 0 {
            return PI;
        }
        let (half, step) = beam_geometry(n);
        // Blocked intervals as a difference array: +1 at the first blocked beam, −1 past the last.
        let mut diff = vec![0i32; n + 1];
        if width > 0.0 {
            for (j, &r) in s.iter().enumerate() {
                if let Some(m) = blocked_by(r, look, width, n, |x| exact_blocked(x, step, n)) {
                    mark_blocked(&mut diff, j, m, n);
                }
            }
        }
        let target = goal_beam(g, n, half, step);
        let mut covered = 0;
        let mut best: Option<(usize, f64)> = None;
        for (k, d) in diff[..n].iter().enumerate() {
            covered += d;
            if covered == 0 {
                nearer(&mut best, k, target);
            }
        }
        heading_of(best.map(|(k, _)| k), half, step)
    }

    /// The shortcuts change no bit: random scans of every length class (the laser's 680, its
    /// fifths, short ones and longer than the stack buffer), with NaNs, negative and
    /// near-width readings, and readings placed where `asin(w/r)/step` is within a few ulp of
    /// a whole number of beams, where the table cannot confirm a count and `asin` decides.
    #[test]
    fn equals_the_reference_bit_for_bit() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(11);
        let specials = [f64::NAN, f64::INFINITY, -1.0, 0.0, -0.0];
        let mut near_integer = 0;
        for case in 0..20_000 {
            // Nine lengths above 1: more than a thread keeps sine tables for.
            let n = [0, 1, 2, 3, 17, 40, 136, 680, 1024, 1025, 1500][case % 11];
            let width = match case % 7 {
                0 => specials[rng.random_range(0..specials.len())],
                _ => rng.random_range(0.01..0.6),
            };
            let look = match case % 13 {
                0 => specials[rng.random_range(0..specials.len())],
                _ => rng.random_range(0.2..3.0),
            };
            let step = if n > 1 {
                FREE_HEADING_FOV / (n - 1) as f64
            } else {
                1.0
            };
            let s: Vec<f64> = (0..n)
                .map(|_| match rng.random_range(0..10) {
                    0 => specials[rng.random_range(0..specials.len())],
                    1 => width * rng.random_range(0.9..1.1),
                    2 | 3 => {
                        // Just off a boundary of the blocked count: r = w / sin(k·step).
                        let k = rng.random_range(1..40) as f64;
                        let a = k * step;
                        if a < 1.5 {
                            near_integer += 1;
                            let r = width / a.sin();
                            let ulps = rng.random_range(-3i64..=3);
                            f64::from_bits((r.to_bits() as i64 + ulps) as u64)
                        } else {
                            rng.random_range(0.0..5.6)
                        }
                    }
                    _ => rng.random_range(0.0..5.6),
                })
                .collect();
            let g: Vec<f64> = match case % 17 {
                0 => vec![],
                1 => vec![f64::NAN, 1.0],
                _ => vec![rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)],
            };
            let (a, b) = (
                free_heading(&s, look, width, &g),
                reference(&s, look, width, &g),
            );
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "case {case}: n {n} w {width} L {look}"
            );
        }
        assert!(
            near_integer > 100_000,
            "{near_integer} readings near a boundary"
        );
    }

    const FAR: f64 = 5.6;

    #[test]
    fn hand_checked_cases() {
        let third = FREE_HEADING_FOV / 2.0; // 120°
                                            // Three beams at +120°, 0°, −120° (step 120°).
        assert_eq!(free_heading(&[], 1.0, 0.3, &[1.0, 0.0]), PI);
        // Goal to the left (90°): t = (120° − 90°)/120° = 0.25, beam 0.
        assert_eq!(free_heading(&[FAR; 3], 1.0, 0.3, &[0.0, 1.0]), -third);
        // Goal ahead, middle beam free: 0.
        assert_eq!(free_heading(&[FAR; 3], 1.0, 0.3, &[1.0, 0.0]), 0.0);
        // Middle reading 0.5 < look blocks ⌊asin(0.6)/step⌋ = 0 beams either side: beams 0 and 2
        // are both one beam from t = 1, the first wins.
        assert_eq!(
            free_heading(&[FAR, 0.5, FAR], 1.0, 0.3, &[1.0, 0.0]),
            -third
        );
        // A reading within the half-width blocks every beam.
        assert_eq!(free_heading(&[FAR, 0.25, FAR], 1.0, 0.3, &[1.0, 0.0]), PI);
        // Beyond the look-ahead, NaN readings, W ≤ 0 or a NaN look block nothing.
        assert_eq!(free_heading(&[FAR, 2.0, FAR], 1.0, 0.3, &[1.0, 0.0]), 0.0);
        assert_eq!(free_heading(&[FAR, f64::NAN, FAR], 1.0, 0.3, &[1.0]), 0.0);
        assert_eq!(free_heading(&[FAR, 0.1, FAR], 1.0, 0.0, &[1.0, 0.0]), 0.0);
        assert_eq!(
            free_heading(&[FAR, 0.1, FAR], f64::NAN, 0.3, &[1.0, 0.0]),
            0.0
        );
        // A missing goal reads [0, 0]: atan2(0, 0) = 0, straight ahead.
        assert_eq!(free_heading(&[FAR; 3], 1.0, 0.3, &[]), 0.0);
        // A NaN goal direction takes the first free beam.
        assert_eq!(free_heading(&[FAR; 3], 1.0, 0.3, &[f64::NAN, 0.0]), -third);
        // One beam looks straight ahead.
        assert_eq!(free_heading(&[FAR], 1.0, 0.3, &[0.0, 1.0]), 0.0);
        assert_eq!(free_heading(&[0.2], 1.0, 0.3, &[0.0, 1.0]), PI);
    }

    #[test]
    fn a_wall_ahead_on_the_full_scan_turns_past_its_edge() {
        // 680 beams; an obstacle 0.8 m away straight ahead spanning beams 300..380.
        let mut s = vec![FAR; 680];
        for r in &mut s[300..380] {
            *r = 0.8;
        }
        let step = FREE_HEADING_FOV / 679.0;
        let m = ((0.3f64 / 0.8).asin() / step) as usize;
        // Goal straight ahead (t = 339.5): the nearest free beam is just left of the blocked
        // span (index 300 − m − 1), which is as close to t as the right edge (380 + m) and first.
        let h = free_heading(&s, 1.0, 0.3, &[1.0, 0.0]);
        let left = 300 - m - 1;
        let right = 379 + m + 1;
        let want = if (left as f64 - 339.5).abs() <= (right as f64 - 339.5).abs() {
            left
        } else {
            right
        };
        assert_eq!(h, -(FREE_HEADING_FOV / 2.0 - want as f64 * step));
    }
}
