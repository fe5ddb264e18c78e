//! The set-up of a scan: every group of primitives the bounds cannot rule out is put in the
//! sensor frame (`Prims`) and its spans queued (`Queue`), by the portable fill here or by the
//! AVX2 fill (`avx2.rs`), which takes the same [`Setup`].

use super::cache::{Bounds, GeomCache, Sector};
use super::maths::Frame;
use super::prims::Prims;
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
    /// Sizes the groups, empties the queue and finds the bounds entries near the sensor of `s`
    /// for the geometry of `c`, before either fill.
    #[inline(always)]
    pub fn begin(&mut self, q: &mut Queue, c: &GeomCache, s: &Setup) {
        self.n_segs = c.segments().len();
        self.n_discs = c.discs.len();
        self.disc_start = self.n_segs.next_multiple_of(LANES);
        let ng = (self.disc_start + self.n_discs).div_ceil(LANES);
        if self.groups.len() < ng {
            self.groups.resize(ng, Default::default());
        }
        q.reset(2 * (self.disc_start + self.n_discs) + 2 * LANES);
        let o = s.frame.o;
        let seen = &mut self.seen;
        c.entries_near(Kind::Segments, o, s.cull, seen, &mut self.seg_entries);
        c.entries_near(Kind::Discs, o, s.cull, seen, &mut self.disc_entries);
    }

    /// Fills the groups of the entries near the sensor for the geometry of `c` (after
    /// [`Prims::begin`]) as `s` asks, in the portable build, which queues every disc; only the
    /// groups whose bounds pass the sector (when culling) are set up and queued, segment
    /// groups first, each kind in increasing order. Returns whether the sensor is inside a
    /// disc.
    #[inline(always)]
    pub fn fill(&mut self, q: &mut Queue, c: &GeomCache, s: &Setup) -> bool {
        debug_assert!(s.build == Build::Portable);
        let (f, from, to) = (&s.frame, s.from, s.to);
        let sg = self.disc_start / LANES;
        let n_seg_groups = self.n_segs.div_ceil(LANES);
        for ei in 0..self.seg_entries.len() {
            let e = self.seg_entries[ei] as usize;
            for gi in LANES * e..(LANES * e + LANES).min(n_seg_groups) {
                if !group_live(&c.seg_bounds, gi, f, &s.sector, s.cull) {
                    continue;
                }
                for (i, seg) in c.segments().iter().enumerate().skip(LANES * gi).take(LANES) {
                    self.fill_segment(i, f, seg, from, to);
                }
                self.drop_back_faces(gi, &c.seg_groups[gi].side);
                let lanes = (self.n_segs - LANES * gi).min(LANES);
                q.push_group(&self.groups[gi], LANES * gi, lanes, Kind::Segments);
            }
        }
        let mut inside = false;
        let n_disc_groups = self.n_discs.div_ceil(LANES);
        for ei in 0..self.disc_entries.len() {
            let e = self.disc_entries[ei] as usize;
            for gi in LANES * e..(LANES * e + LANES).min(n_disc_groups) {
                if !group_live(&c.disc_bounds, gi, f, &s.sector, s.cull) {
                    continue;
                }
                for (i, d) in c.discs.iter().enumerate().skip(LANES * gi).take(LANES) {
                    inside |= self.fill_disc(self.disc_start + i, f, d, from, to);
                }
                let base = self.disc_start + LANES * gi;
                let lanes = (self.n_discs - LANES * gi).min(LANES);
                q.push_group(&self.groups[sg + gi], base, lanes, Kind::Discs);
            }
        }
        inside
    }
}
