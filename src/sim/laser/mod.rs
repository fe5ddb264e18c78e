//! The robot's laser: 680 beams over 240°, each cast exactly, to 5.6 m, against a map's walls
//! and discs.
//!
//! It models the Hokuyo URG-04LX. [`Laser::scan`] gives every beam's range (or a mask's beams'),
//! [`Laser::scan_min`] only the smallest of them, [`Laser::scan_masked_min`] a mask's beams and
//! the smallest range of all from one set-up, and [`Laser::scan_reference`] is the brute-force
//! cast the others are tested against. The rest of this page is how the fast scans work.
//!
//! # The exactness contract (the invariant)
//!
//! Every (beam, primitive) pair has one fixed formula (`seg_t`, `circ_t` in `maths.rs`), and a
//! beam's range is the minimum of 5.6 and that formula over every primitive it hits (less a
//! box's back faces, below). All culling is conservative: a pair is skipped only when its
//! computed value provably cannot be below what the beam already holds. So the result does not
//! depend on the order primitives are visited in, and `scan_min` (which visits far fewer pairs)
//! returns bit for bit the minimum of `scan`. On x86-64 CPUs with AVX2 the hot loops run as
//! AVX2 code doing the same IEEE operations, so every CPU gets the same bits. Where a test
//! provably passes for every beam of a chunk, the AVX2 code may leave it out (a disc ahead of
//! the sensor, whose ranges are never negative; a well-conditioned segment's chunks inside its
//! span, which every beam hits), as the result is then the same bits. Nothing here may reorder
//! a floating-point operation of the formulas or of the set-up: the tests compare bits.
//!
//! # How a scan runs
//!
//! 1. **The cache** (`cache.rs`) is the geometry's primitives copied once per geometry (rebuilt
//!    when its revision changes): by coordinate, four to a group (discs in Morton order, so a
//!    group's four lie together), each group with a bounding circle, and a group that is a box
//!    marked with its orientation. None of it depends on the pose.
//! 2. **Group culling** (`setup.rs`): a group whose bounding circle is out of range, or outside
//!    the sector of the beams cast, is passed over with one test, before any set-up.
//! 3. **Set-up** (`setup.rs`, `prims.rs`): every other primitive is put in the sensor frame
//!    (`prims::Group`): its shape as the range formula takes it, a lower bound `lb` of every
//!    range computed against it (its distance less a relative slack far above rounding, or 0
//!    where ill-conditioned), its angular interval (widened by more than `fast_atan2`'s error)
//!    and the beam spans inside it, clipped to the beams served. Out of range, or a disc in the
//!    blind 120° behind the sensor, its spans are empty.
//! 4. **The queue** (`queue.rs`): every non-empty span, counting-sorted into near-to-far
//!    distance buckets (segments before discs within one). The order only changes the work.
//! 5. **The sweep** (`sweep.rs`): each queued span is cast against its beams in chunks of four,
//!    and a chunk whose every beam already holds a range at most `lb` is passed over. The
//!    minimum search (`scan_min`) walks the same queue, each primitive's beams outward from its
//!    nearest point, where the range only grows, and stops once no primitive can go below the
//!    running minimum.
//!
//! # AVX2 lanes
//!
//! A group's quantities are stored lane by lane (`[f64; 4]` each, lane `j` being primitive
//! `4·group + j`), so the AVX2 build (`avx2.rs`) sets up four primitives with one instruction
//! per operation, and the beams sit in chunks of four for the sweep. Which build runs is chosen
//! per scan (`Build`) by run-time detection; the portable build is the specification, and the
//! tests check the two agree bit for bit on every quantity a scan reads. Where no minimum search
//! follows, the AVX2 fill sweeps a disc as soon as it is set up instead of queueing it: its
//! sweep tests no chunk, so its order changes no work, and sweeping discs first lets segments
//! skip more.
//!
//! # Back faces
//!
//! A group of four segments that is a convex quadrilateral (a box) loses the faces with the
//! sensor on their inner side whenever another of its faces has the sensor on its outer side,
//! both well conditioned (so both signs are exact): the sensor is then outside the box, and a
//! beam reaching one of those faces crosses a near face first, at the same range or nearer, in
//! exact arithmetic. Every scan drops them alike (full, masked, minimum, either build), so all
//! still agree bit for bit. Only `scan_reference` casts them; the two agree to 1e-9 m except on
//! a beam that grazes a box's corner within rounding, where hit or miss is the rounding's
//! choice either way (the fast scans leave it to the near faces).

use super::geom::{Geometry, P2};
use crate::inputs::{LASER_RANGE, SCAN_BEAMS};
use maths::{min_of, select, Frame};
use setup::Setup;
use std::f64::consts::PI;
use sweep::{min_search, Beams, Direct};

#[cfg(target_arch = "x86_64")]
mod avx2;
mod cache;
#[cfg(test)]
mod index_tests;
mod maths;
mod prims;
mod queue;
mod setup;
mod sweep;
#[cfg(test)]
mod tests;

use cache::{GeomCache, Sector};

/// Field of view in radians (240°).
pub const FOV: f64 = 4.0 * PI / 3.0;
/// Angle of beam 0 (the leftmost), relative to the heading: +120°.
pub const HALF_FOV: f64 = FOV / 2.0;
/// Angular spacing of the beams: 240° / 679.
pub const BEAM_STEP: f64 = FOV / (SCAN_BEAMS as f64 - 1.0);
/// Beams are swept in aligned chunks of 4 (the vector width), each with the largest range it
/// holds, so a primitive skips chunks already nearer than it; primitives are processed in
/// groups of 4 (the same width), stored lane by lane.
const LANES: usize = 4;
const NCHUNKS: usize = SCAN_BEAMS / LANES;
const _: () = assert!(SCAN_BEAMS.is_multiple_of(LANES));

/// Angle of beam `i` relative to the robot's heading: `+120° − i·240°/679` (beam 0 leftmost,
/// beam 679 rightmost, beam 339.5 straight ahead).
#[inline]
pub fn beam_angle(i: usize) -> f64 {
    HALF_FOV - i as f64 * BEAM_STEP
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

/// Which exact short cuts a [`Laser`] takes: all of them unless it was made by
/// [`Laser::with_culling`]. Turning one off only costs time: without group culling every scan
/// gives the same bits; keeping back faces changes a range only on a beam that grazes a box's
/// corner within rounding (see the module documentation). For tests and measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Culling {
    /// Pass over a whole group of four primitives, before any set-up, when its bounding circle
    /// is out of range or outside the sector of the beams cast.
    pub groups: bool,
    /// Drop the faces of a box turned away from the sensor.
    pub back_faces: bool,
}

impl Culling {
    /// Every short cut: what [`Laser::new`] takes.
    pub const ALL: Culling = Culling {
        groups: true,
        back_faces: true,
    };
}

impl Default for Culling {
    fn default() -> Self {
        Self::ALL
    }
}

/// The beams a scan casts.
#[derive(Debug, Clone, Copy)]
enum BeamSet<'a> {
    All,
    /// Beam `i` where `mask[i]` is true (a mask shorter than the scan casts none past its end).
    Mask(&'a [bool]),
}

/// The beams a scan's returned minimum is taken over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Minimum {
    /// The cast beams (5.6 if none hit).
    OfCast,
    /// Every beam, cast or not: bit for bit the minimum of a full scan.
    OfAll,
}

/// What a scan computes: the beams it writes, and the beams its minimum is over.
#[derive(Debug, Clone, Copy)]
struct ScanRequest<'a> {
    beams: BeamSet<'a>,
    minimum: Minimum,
}

impl ScanRequest<'_> {
    /// Whether the minimum needs a search beyond the cast beams.
    fn searches(&self) -> bool {
        matches!(self.beams, BeamSet::Mask(_)) && self.minimum == Minimum::OfAll
    }
}

/// Which code a scan runs: the same bits either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Build {
    /// Plain Rust, for every CPU.
    Portable,
    /// `avx2.rs`'s intrinsics; only given where the CPU has AVX2.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    Avx2,
}

/// Whether this CPU runs the AVX2 builds of the scans (`std` caches the answer).
#[cfg(target_arch = "x86_64")]
#[inline]
fn avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// The laser, with its precomputed beam directions and scratch buffers (reuse one per thread).
#[derive(Debug, Clone)]
pub struct Laser {
    beams: Box<Beams>,
    cache: GeomCache,
    prims: prims::Prims,
    queue: queue::Queue,
    culling: Culling,
}

impl Default for Laser {
    fn default() -> Self {
        Self::new()
    }
}

impl Laser {
    /// A laser with 680 beams over 240°.
    pub fn new() -> Self {
        Self::with_culling(Culling::ALL)
    }

    /// A laser that takes only the short cuts `culling` names.
    pub fn with_culling(culling: Culling) -> Self {
        let mut beams = Box::new(Beams {
            dx: [[0.0; LANES]; NCHUNKS],
            dy: [[0.0; LANES]; NCHUNKS],
            cmax: [0.0; NCHUNKS],
        });
        for i in 0..SCAN_BEAMS {
            let (s, c) = beam_angle(i).sin_cos();
            beams.dx[i / LANES][i % LANES] = c;
            beams.dy[i / LANES][i % LANES] = s;
        }
        Laser {
            beams,
            cache: GeomCache::new(culling.back_faces),
            prims: Default::default(),
            queue: queue::Queue::new(),
            culling,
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
        let beams = mask.map_or(BeamSet::All, BeamSet::Mask);
        let req = ScanRequest {
            beams,
            minimum: Minimum::OfCast,
        };
        self.scan_dispatch(geom, o, heading, req, out)
    }

    /// [`Laser::scan`] of the beams in `mask` (the others read 5.6), returning the minimum over
    /// **all** 680 beams: bit for bit what `scan` without a mask returns, at the cost of the
    /// masked scan plus [`Laser::scan_min`]'s few extra beams (one set-up of the primitives
    /// serves both). For a fitness that reads the laser minimum and a controller that reads a
    /// few beams.
    pub fn scan_masked_min(
        &mut self,
        geom: &Geometry,
        o: P2,
        heading: f64,
        mask: &[bool],
        out: &mut [f64],
    ) -> f64 {
        let req = ScanRequest {
            beams: BeamSet::Mask(mask),
            minimum: Minimum::OfAll,
        };
        self.scan_dispatch(geom, o, heading, req, out)
    }

    /// The laser minimum over all 680 beams: bit for bit the value [`Laser::scan`] returns
    /// without a mask, while casting only a few beams. Primitives are visited nearest first
    /// until none can beat the running minimum; within one, beams are walked outward from its
    /// nearest point, where the range only grows, and each walk stops once the range exceeds
    /// the minimum (or the beams miss, after which all further ones miss too).
    pub fn scan_min(&mut self, geom: &Geometry, o: P2, heading: f64) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            // SAFETY: `scan_min_avx2` only requires AVX2, and the CPU has it (checked just above).
            return unsafe { self.scan_min_avx2(geom, o, heading) };
        }
        self.scan_min_impl(geom, o, heading, Build::Portable)
    }

    /// Reference scan: every beam cast in the world frame against every primitive (brute force).
    pub fn scan_reference(geom: &Geometry, o: P2, heading: f64, out: &mut [f64]) {
        for (i, r) in out[..SCAN_BEAMS].iter_mut().enumerate() {
            let (s, c) = (heading + beam_angle(i)).sin_cos();
            *r = geom.ray_cast(o, [c, s], LASER_RANGE);
        }
    }

    /// `scan_impl` in the AVX2 build where the CPU has it, else the portable one.
    #[inline(always)]
    fn scan_dispatch(
        &mut self,
        g: &Geometry,
        o: P2,
        th: f64,
        req: ScanRequest,
        out: &mut [f64],
    ) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            // SAFETY: `scan_avx2` only requires AVX2, and the CPU has it (checked just above).
            return unsafe { self.scan_avx2(g, o, th, req, out) };
        }
        self.scan_impl(g, o, th, req, out, Build::Portable)
    }

    /// [`Laser::scan`] compiled for AVX2 (same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn scan_avx2(&mut self, g: &Geometry, o: P2, th: f64, r: ScanRequest, out: &mut [f64]) -> f64 {
        self.scan_impl(g, o, th, r, out, Build::Avx2)
    }

    /// [`Laser::scan_min`] compiled for AVX2 (same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn scan_min_avx2(&mut self, geom: &Geometry, o: P2, heading: f64) -> f64 {
        self.scan_min_impl(geom, o, heading, Build::Avx2)
    }

    /// The scan `req` asks for, in `build`.
    #[inline(always)]
    fn scan_impl(
        &mut self,
        geom: &Geometry,
        o: P2,
        heading: f64,
        req: ScanRequest,
        out: &mut [f64],
        build: Build,
    ) -> f64 {
        let out = &mut out[..SCAN_BEAMS];
        let Some(served) = self.start(req, out, build) else {
            out.fill(LASER_RANGE);
            return match req.minimum {
                Minimum::OfAll => self.scan_min_impl(geom, o, heading, build),
                Minimum::OfCast => LASER_RANGE,
            };
        };
        let mut setup = self.setup(o, heading, served, build);
        // Only the minimum search needs the discs queued.
        let search = req.searches();
        if build == Build::Avx2 && !search {
            setup.direct = Some(Direct {
                out: out.as_chunks_mut::<LANES>().0,
            });
        }
        if self.fill(geom, setup) {
            // Inside a disc every cast beam reads 0, the disc's range in every direction.
            for r in out.iter_mut() {
                *r = select(*r >= 0.0, 0.0, -1.0);
            }
        } else {
            self.sweep(out, build);
        }
        if let BeamSet::Mask(_) = req.beams {
            for r in out.iter_mut() {
                // `+ 0.0` keeps the store unconditional.
                *r = select(*r < 0.0, LASER_RANGE, *r) + 0.0;
            }
        }
        // Beams not cast now read 5.6, which is never below a cast beam's minimum.
        let m = min_of(out);
        // A cast beam's range is a true range, so starting the search from the cast beams'
        // minimum only culls more; the disc case (0) is already the minimum.
        if search && m > 0.0 {
            min_search(&self.prims, &self.queue, &self.beams, m)
        } else {
            m
        }
    }

    /// Readies `out` and the chunk maxima for the beams `req` casts (a beam not cast holds −1
    /// while sweeping) and returns the first and the last beam the set-up serves, `None` when
    /// `req` casts no beam.
    #[inline(always)]
    fn start(&mut self, req: ScanRequest, out: &mut [f64], build: Build) -> Option<(usize, usize)> {
        let bm = &mut *self.beams;
        let m = match req.beams {
            BeamSet::All => {
                out.fill(LASER_RANGE);
                // Only the portable sweep keeps chunk maxima.
                if build == Build::Portable {
                    bm.cmax.fill(LASER_RANGE);
                }
                return Some((0, SCAN_BEAMS - 1));
            }
            BeamSet::Mask(m) => &m[..m.len().min(SCAN_BEAMS)],
        };
        for (r, &need) in out.iter_mut().zip(m) {
            *r = select(need, LASER_RANGE, -1.0);
        }
        out[m.len()..].fill(-1.0);
        let (chunks, _) = out.as_chunks::<LANES>();
        for (c, v) in bm.cmax.iter_mut().zip(chunks) {
            *c = maths::fmax(maths::fmax(v[0], v[1]), maths::fmax(v[2], v[3]));
        }
        // Chunk-aligned bounds of the cast beams are tight enough to clip spans with.
        let first = bm.cmax.iter().position(|&c| c >= 0.0)?;
        let last = bm.cmax.iter().rposition(|&c| c >= 0.0)?;
        // The minimum over every beam needs every beam's span.
        Some(match req.minimum {
            Minimum::OfAll => (0, SCAN_BEAMS - 1),
            Minimum::OfCast => (first * LANES, last * LANES + LANES - 1),
        })
    }

    /// `scan_min` in `build`.
    #[inline(always)]
    fn scan_min_impl(&mut self, geom: &Geometry, o: P2, heading: f64, build: Build) -> f64 {
        let setup = self.setup(o, heading, (0, SCAN_BEAMS - 1), build);
        if self.fill(geom, setup) {
            return 0.0;
        }
        min_search(&self.prims, &self.queue, &self.beams, LASER_RANGE)
    }

    /// The set-up of the beams `served` (first and last) from `o` with `heading`, queueing
    /// every disc.
    #[inline(always)]
    fn setup<'a>(&self, o: P2, heading: f64, served: (usize, usize), build: Build) -> Setup<'a> {
        let (from, to) = served;
        Setup {
            frame: Frame::new(o, heading),
            sector: self.sector(from, to),
            from: from as f64,
            to: to as f64,
            cull: self.culling.groups,
            build,
            direct: None,
        }
    }

    /// The sector of beams `from..=to`, bounded by the directions those two beams are cast
    /// along.
    #[inline(always)]
    fn sector(&self, from: usize, to: usize) -> Sector {
        Sector {
            l: self.beams.dir(from),
            r: self.beams.dir(to),
            wide: (to - from) as f64 * BEAM_STEP > PI,
        }
    }

    /// Sets up the primitives of the cached copy of `geom` (brought up to date first) as `s`
    /// asks, and sorts the queue. Returns whether the sensor is inside a disc.
    #[inline(always)]
    fn fill(&mut self, geom: &Geometry, s: Setup) -> bool {
        self.cache.sync(geom);
        let (p, q, c) = (&mut self.prims, &mut self.queue, &self.cache);
        p.begin(q, c, &s);
        #[cfg(target_arch = "x86_64")]
        let inside = if s.build == Build::Avx2 {
            // SAFETY: `Build::Avx2` is only given by the AVX2 builds of the scans, which run
            // only after AVX2 was detected.
            unsafe { avx2::fill(p, q, c, s, &self.beams) }
        } else {
            p.fill(q, c, &s)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let inside = p.fill(q, c, &s);
        q.sort();
        inside
    }

    /// The sweep of every queued span into `out`, in `build`.
    #[inline(always)]
    fn sweep(&mut self, out: &mut [f64], build: Build) {
        let (chunks, _) = out.as_chunks_mut::<LANES>();
        let (p, q, b) = (&self.prims, &self.queue, &mut *self.beams);
        #[cfg(target_arch = "x86_64")]
        if build == Build::Avx2 {
            // SAFETY: as in `fill`.
            unsafe { avx2::sweep_all(p, q, chunks, b) };
            return;
        }
        let _ = build;
        sweep::sweep_all(p, q, chunks, b);
    }
}
