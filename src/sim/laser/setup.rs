//! The set-up of a scan: every group of primitives the bounds cannot rule out is put in the
//! sensor frame (`Prims`) and its spans queued (`Queue`), by the portable fill here or by the
//! AVX2 fill (`avx2.rs`), which takes the same [`Setup`].

use super::cache::{Bounds, GeomCache, Sector};
use super::maths::Frame;
use super::prims::{Prims, NO_SPANS};
use super::queue::{Kind, Queue};
use super::sweep::Direct;
use super::{Build, LANES};

/// What one set-up serves: the pose, the beams cast, and where discs go.
pub(super) struct Setup<'a> {
    pub frame: Frame,
    /// The cast beams' sector, which a group must reach to be set up.
    pub sector: Sector,
    /// The first and the last beam served (as floats), which every span is clipped to.
    pub from: f64,
    pub to: f64,
    /// Whether groups are culled by their bounds (else every group is set up).
    pub cull: bool,
    /// The build the set-up runs in.
    pub build: Build,
    /// Where the AVX2 fill sweeps discs at once instead of queueing them (the portable one
    /// queues them all the same).
    pub direct: Option<Direct<'a>>,
}

/// Whether group `k` (of `b`'s groups) may be seen from `f` by a beam of `s`; every group is
/// when not culling.
#[inline(always)]
fn group_live(b: &[Bounds], k: usize, f: &Frame, s: &Sector, cull: bool) -> bool {
    !cull || s.live(&b[k / LANES], k % LANES, f)
}

impl Prims {
    /// Sizes the groups and empties the queue for the geometry of `c`, before either fill.
    #[inline(always)]
    pub fn begin(&mut self, q: &mut Queue, c: &GeomCache) {
        self.n_segs = c.segments().len();
        self.n_discs = c.discs.len();
        self.disc_start = self.n_segs.next_multiple_of(LANES);
        let ng = (self.disc_start + self.n_discs).div_ceil(LANES);
        if self.groups.len() < ng {
            self.groups.resize(ng, Default::default());
        }
        q.reset(2 * (self.disc_start + self.n_discs) + 2 * LANES);
    }

    /// Fills the groups for the geometry of `c` (after [`Prims::begin`]) as `s` asks, in the
    /// portable build, which queues every disc; a group whose bounds fail the sector (when
    /// culling) gets empty spans and nothing else. Returns whether the sensor is inside a disc.
    #[inline(always)]
    pub fn fill(&mut self, q: &mut Queue, c: &GeomCache, s: &Setup) -> bool {
        debug_assert!(s.build == Build::Portable);
        let (f, from, to) = (&s.frame, s.from, s.to);
        let ng = (self.disc_start + self.n_discs).div_ceil(LANES);
        let sg = self.disc_start / LANES;
        for gi in 0..sg {
            if !group_live(&c.seg_bounds, gi, f, &s.sector, s.cull) {
                self.groups[gi].span = NO_SPANS;
                continue;
            }
            for (i, seg) in c.segments().iter().enumerate().skip(LANES * gi).take(LANES) {
                self.fill_segment(i, f, seg, from, to);
            }
            self.drop_back_faces(gi, &c.seg_groups[gi].side);
        }
        let mut inside = false;
        for gi in 0..ng - sg {
            if !group_live(&c.disc_bounds, gi, f, &s.sector, s.cull) {
                self.groups[sg + gi].span = NO_SPANS;
                continue;
            }
            for (i, d) in c.discs.iter().enumerate().skip(LANES * gi).take(LANES) {
                inside |= self.fill_disc(self.disc_start + i, f, d, from, to);
            }
        }
        for (gi, gr) in self.groups[..ng].iter().enumerate() {
            let (kind, base, n) = if gi < sg {
                (Kind::Segments, 0, self.n_segs)
            } else {
                (Kind::Discs, self.disc_start, self.n_discs)
            };
            let start = LANES * gi - base;
            q.push_group(gr, LANES * gi, (n - start).min(LANES), kind);
        }
        inside
    }
}
