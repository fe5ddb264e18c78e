//! The portable sweep (every queued span cast against its beams, chunk by chunk) and the
//! minimum search (`scan_min`'s walk outward from each primitive's nearest point), with the
//! per-beam state both read.

use super::maths::{circ_t, seg_t};
use super::maths::{floor_f, fmax, fmin, select, BUCKET_SCALE, INV_STEP};
use super::prims::{Prims, DIST_SLACK};
use super::queue::{Item, Queue};
use super::{HALF_FOV, LANES, NCHUNKS};
use std::f64::consts::PI;

/// Per-beam state of a scan, in chunks.
#[derive(Debug, Clone)]
pub(super) struct Beams {
    /// Beam directions in the sensor frame, by coordinate.
    pub dx: [[f64; LANES]; NCHUNKS],
    pub dy: [[f64; LANES]; NCHUNKS],
    /// Largest range of each chunk (−1 marks a beam not cast: no range is below it, so it is
    /// never written and never keeps a chunk open).
    pub cmax: [f64; NCHUNKS],
}

impl Beams {
    /// The direction of beam `k` in the sensor frame.
    #[inline(always)]
    pub fn dir(&self, k: usize) -> [f64; 2] {
        [self.dx[k / LANES][k % LANES], self.dy[k / LANES][k % LANES]]
    }
}

/// Where the AVX2 fill sweeps the discs itself, as soon as their spans are known, instead of
/// queueing them: the ranges, in chunks. Only for scans that need no minimum search (which
/// walks the queue), and only worth it because the AVX2 sweep tests no chunk of a disc: then
/// the order discs are swept in changes no work, and sweeping them first only lets the
/// segments skip more.
pub(super) struct Direct<'a> {
    pub out: &'a mut [[f64; LANES]],
}

/// The sweep of every queued span, in the portable build.
#[inline(always)]
pub(super) fn sweep_all(p: &Prims, q: &Queue, out: &mut [[f64; LANES]], b: &mut Beams) {
    for it in q.order() {
        p.sweep(it, out, b);
    }
}

impl Prims {
    /// Lowers `out[k]` to the range of item `it`'s primitive on beam `k` for every beam of the
    /// chunks its span touches whose largest range is above its `lb`, and updates those chunks'
    /// largest ranges. Beams of a chunk outside the primitive's span are cast too: any (beam,
    /// primitive) pair is a true range, so extra pairs change nothing.
    #[inline(always)]
    // Chunk `c` indexes several parallel arrays (out, ranges, beam directions).
    #[allow(clippy::needless_range_loop)]
    fn sweep(&self, it: &Item, out: &mut [[f64; LANES]], b: &mut Beams) {
        let (i, lb) = (it.idx as usize, it.lb);
        let (c0, c1) = (it.lo as usize / LANES, it.hi as usize / LANES);
        let (gr, j) = self.at(i);
        let w = [gr.point[0][j], gr.point[1][j]];
        let (e, cpe, cc) = ([gr.edge[0][j], gr.edge[1][j]], gr.cpe[j], gr.cc[j]);
        let seg = i < self.disc_start;
        for c in c0..=c1 {
            if b.cmax[c] <= lb {
                continue;
            }
            let (o, x, y) = (&mut out[c], &b.dx[c], &b.dy[c]);
            let mut v = [0.0; LANES];
            for k in 0..LANES {
                let t = if seg {
                    seg_t(w, e, cpe, x[k], y[k])
                } else {
                    circ_t(w, cc, x[k], y[k])
                };
                // `+ 0.0` (a no-op on these values) keeps the store unconditional: a masked
                // store is slow on some CPUs.
                v[k] = select(t < o[k], t, o[k]) + 0.0;
            }
            *o = v;
            b.cmax[c] = fmax(fmax(v[0], v[1]), fmax(v[2], v[3]));
        }
    }
}

/// `min(m, every beam's range)` over the primitives the set-up queued for all beams.
#[inline(always)]
pub(super) fn min_search(p: &Prims, q: &Queue, b: &Beams, mut m: f64) -> f64 {
    // Near buckets first; every primitive of a bucket whose lower edge is past the minimum
    // has a lower bound past it too (`bucket` is monotone), so the search stops there.
    for it in q.order() {
        if (it.slot / 2) as f64 > m * BUCKET_SCALE {
            break;
        }
        if it.lb < m {
            m = min_over(p, b, it.idx as usize, m);
        }
    }
    m
}

/// `min(m, ranges of primitive i's beams)`, skipping beams that provably cannot go below `m`.
#[inline(always)]
fn min_over(p: &Prims, b: &Beams, i: usize, mut m: f64) -> f64 {
    let t = |k: usize| p.t(i, b.dx[k / LANES][k % LANES], b.dy[k / LANES][k % LANES]);
    let ft = p.foot_angle(i);
    let (gr, j) = p.at(i);
    let sp = [gr.span[0][j], gr.span[1][j], gr.span[2][j], gr.span[3][j]];
    let shift = select(gr.h[j] > PI, -2.0 * PI, 2.0 * PI);
    for (lo, hi, s) in [(sp[0], sp[1], 0.0), (sp[2], sp[3], shift)] {
        if lo > hi {
            continue;
        }
        let (lo, hi) = (lo as usize, hi as usize);
        if gr.well[j] == 0.0 {
            for k in lo..=hi {
                m = fmin(t(k), m);
            }
            continue;
        }
        // Beams within 0.01 of the nearest point's (approximate, to 0.002) index are cast
        // outright; beyond them the range grows away from it on both sides. Once a range
        // exceeds `stop`, every further one provably stays at or above `m` after rounding.
        let f = (HALF_FOV - ft - s) * INV_STEP;
        let a = -floor_f(0.01 - f);
        let bf = floor_f(f + 0.01);
        let mut stop = m * (1.0 + 8.0 * DIST_SLACK);
        let take = |tk: f64, m: &mut f64, stop: &mut f64| {
            if tk < *m {
                *m = tk;
                *stop = tk * (1.0 + 8.0 * DIST_SLACK);
            }
        };
        let mid_lo = fmax(a, lo as f64);
        let mid_hi = fmin(bf, hi as f64);
        if mid_lo <= mid_hi {
            for k in mid_lo as usize..=mid_hi as usize {
                take(t(k), &mut m, &mut stop);
            }
        }
        if a - 1.0 >= lo as f64 {
            for k in (lo..=fmin(a - 1.0, hi as f64) as usize).rev() {
                let tk = t(k);
                if tk > stop {
                    break;
                }
                take(tk, &mut m, &mut stop);
            }
        }
        if bf + 1.0 <= hi as f64 {
            for k in fmax(bf + 1.0, lo as f64) as usize..=hi {
                let tk = t(k);
                if tk > stop {
                    break;
                }
                take(tk, &mut m, &mut stop);
            }
        }
    }
    m
}
