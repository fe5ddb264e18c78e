//! The laser's own tests: the fast maths, the two builds against each other bit for bit, and
//! the culling (groups, back faces) against scans without it.

use super::maths::{beam_span, circ_t, fast_atan2, select};
use super::prims::{Group, Prims};
use super::*;
use crate::sim::geom::{Circle, Segment};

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

/// Beam index range `[lo, hi]` whose angles lie in `[l, h]` (any reals), if any.
fn beam_range(l: f64, h: f64) -> Option<(usize, usize)> {
    let (lo, hi) = beam_span(l, h);
    (lo <= hi).then_some((lo as usize, hi as usize))
}

/// Indices of every primitive of `p`.
fn indices(p: &Prims) -> impl Iterator<Item = usize> {
    (0..p.n_segs).chain(p.disc_start..p.disc_start + p.n_discs)
}

/// A laser that culls no group (it still drops back faces).
fn unculled() -> Laser {
    Laser::with_culling(Culling {
        groups: false,
        ..Culling::ALL
    })
}

/// The full scan.
const FULL: ScanRequest = ScanRequest {
    beams: BeamSet::All,
    minimum: Minimum::OfCast,
};

/// The scans of every kind: the full one, and each mask's alone and with the minimum of all.
fn requests(masks: &[Vec<bool>]) -> Vec<ScanRequest<'_>> {
    let mut reqs = vec![FULL];
    for m in masks {
        for minimum in [Minimum::OfCast, Minimum::OfAll] {
            reqs.push(ScanRequest {
                beams: BeamSet::Mask(m),
                minimum,
            });
        }
    }
    reqs
}

/// The shape of primitive `i` of `p` as the range formulas read it.
fn shape(p: &Prims, i: usize) -> Vec<f64> {
    let (g, j) = p.at(i);
    let mut v = vec![g.point[0][j], g.point[1][j]];
    if i < p.disc_start {
        v.extend([g.edge[0][j], g.edge[1][j], g.cpe[j]]);
    } else {
        v.push(g.cc[j]);
    }
    v
}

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

/// `circ_t`'s hit test (`t ≥ 0`) is the plain one (`b > 0` and `disc ≥ 0`, the root taken
/// only then), bit for bit on random discs and directions and on directions grazing a disc
/// or square to its centre; on NaN and infinite inputs (which no sweep reaches: such a disc
/// is never in range) both miss, or give a NaN that a range keeps as it keeps a miss.
#[test]
fn disc_hit_test_is_the_plain_one() {
    use rand::{RngExt, SeedableRng};
    let plain = |w: P2, cc: f64, dx: f64, dy: f64| {
        let b = w[0] * dx + w[1] * dy;
        let disc = b * b - cc;
        let hit = (b > 0.0) & (disc >= 0.0);
        select(hit, b - select(hit, disc, 0.0).sqrt(), f64::INFINITY)
    };
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(17);
    let (mut hits, mut n) = (0, 0);
    while n < 200_000 {
        let w = [rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0)];
        let r: f64 = rng.random_range(1e-4..1.0);
        let dd = w[0] * w[0] + w[1] * w[1];
        let cc = dd - r * r;
        if cc <= 0.0 {
            continue;
        }
        let centre = w[1].atan2(w[0]);
        let off = (r / dd.sqrt()).asin();
        let tiny = [0.0, 1e-15, -1e-15, 1e-9, -1e-9][rng.random_range(0..5)];
        let a = match rng.random_range(0..4) {
            0 => rng.random_range(-PI..PI),
            1 => centre + off + tiny,
            2 => centre - off + tiny,
            _ => centre + PI / 2.0 + tiny,
        };
        let (dy, dx) = a.sin_cos();
        let t = circ_t(w, cc, dx, dy);
        assert_eq!(
            t.to_bits(),
            plain(w, cc, dx, dy).to_bits(),
            "{w:?} {cc} {a}"
        );
        hits += usize::from(t.is_finite());
        n += 1;
    }
    assert!(hits > 40_000, "{hits}");
    for w in [
        [f64::NAN, 1.0],
        [f64::INFINITY, 0.0],
        [1.0, f64::NEG_INFINITY],
    ] {
        for cc in [1.0, f64::NAN, f64::INFINITY] {
            let keep = |t: f64| select(t < 5.6, t, 5.6);
            let (t, p) = (circ_t(w, cc, 0.6, 0.8), plain(w, cc, 0.6, 0.8));
            assert_eq!(keep(t).to_bits(), keep(p).to_bits(), "{w:?} {cc}");
        }
    }
}

#[test]
fn beam_geometry() {
    assert!((beam_angle(0) - 2.0 * PI / 3.0).abs() < 1e-15);
    assert!((beam_angle(679) + 2.0 * PI / 3.0).abs() < 1e-12);
    assert_eq!(beam_range(-1e-12, 1e-12), None); // no beam straight ahead (339.5)
    assert_eq!(beam_range(-0.01, 0.01), Some((338, 341)));
}

/// The AVX2 build and the portable build give the same bits: ranges, minima, and every
/// quantity of the fill (on a CPU without AVX2 both are the portable build).
#[test]
fn avx2_and_portable_builds_agree_bit_for_bit() {
    use rand::{RngExt, SeedableRng};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(5);
    let mut mask = vec![false; SCAN_BEAMS];
    for m in mask.iter_mut().skip(100).take(250) {
        *m = true;
    }
    let masks = [mask];
    for f in [
        "maps/fig5-random.toml",
        "maps/fig5-rooms.toml",
        "maps/fig26-ahead.toml",
        "maps/barn/barn_1.json",
    ] {
        let map = crate::sim::Map::load(root.join(f)).unwrap();
        let g = map.geometry();
        let [x0, y0, x1, y1] = map.bounds;
        let (mut a, mut b) = (Laser::new(), Laser::new());
        let (mut oa, mut ob) = (vec![0.0; SCAN_BEAMS], vec![0.0; SCAN_BEAMS]);
        for _ in 0..200 {
            let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
            let th = rng.random_range(-4.0..4.0);
            for req in requests(&masks) {
                let ma = a.scan_dispatch(&g, p, th, req, &mut oa);
                let mb = b.scan_impl(&g, p, th, req, &mut ob, Build::Portable);
                assert_eq!(ma.to_bits(), mb.to_bits(), "{f} {p:?} {th}");
                assert!(oa.iter().zip(&ob).all(|(x, y)| x.to_bits() == y.to_bits()));
            }
            let (pa, pb) = (&a.prims, &b.prims);
            for i in indices(pa) {
                let ((ga, j), (gb, _)) = (pa.at(i), pb.at(i));
                let empty = |g: &Group| g.span[0][j] > g.span[1][j] && g.span[2][j] > g.span[3][j];
                assert_eq!(empty(ga), empty(gb));
                if empty(ga) {
                    continue;
                }
                let mut fa = vec![ga.lb[j], ga.well[j], ga.l[j], ga.h[j]];
                let mut fb = vec![gb.lb[j], gb.well[j], gb.l[j], gb.h[j]];
                fa.extend(shape(pa, i));
                fb.extend(shape(pb, i));
                assert!(fa.iter().zip(&fb).all(|(x, y)| x.to_bits() == y.to_bits()));
                assert_eq!(
                    (ga.key[j], ga.span.map(|s| s[j])),
                    (gb.key[j], gb.span.map(|s| s[j]))
                );
            }
            let ma = a.scan_min(&g, p, th);
            let mb = b.scan_min_impl(&g, p, th, Build::Portable);
            assert_eq!(ma.to_bits(), mb.to_bits(), "{f} {p:?} {th}");
        }
    }
}

/// Scans of every kind with the group culling and without it, on `g` from `p`: the same
/// bits, in the AVX2 build and in the portable one.
fn assert_culling_changes_nothing(g: &Geometry, p: P2, th: f64, masks: &[Vec<bool>]) {
    assert_scans_agree(g, p, th, masks, &mut Laser::new(), &mut unculled());
}

/// Scans of every kind by `a` and by `b` (lasers set up differently), on `g` from `p`: the
/// same bits, in the AVX2 build and in the portable one.
fn assert_scans_agree(
    g: &Geometry,
    p: P2,
    th: f64,
    masks: &[Vec<bool>],
    a: &mut Laser,
    b: &mut Laser,
) {
    assert_scans_agree_on([(a, g), (b, g)], p, th, masks);
}

/// Scans of every kind by each laser of its geometry from `p`: the same bits, in the AVX2
/// build and in the portable one.
pub(super) fn assert_scans_agree_on(
    [(a, ga), (b, gb)]: [(&mut Laser, &Geometry); 2],
    p: P2,
    th: f64,
    masks: &[Vec<bool>],
) {
    let (mut oa, mut ob) = (vec![0.0; SCAN_BEAMS], vec![0.0; SCAN_BEAMS]);
    for avx in [true, false] {
        for req in requests(masks) {
            let (ma, mb) = if avx {
                (
                    a.scan_dispatch(ga, p, th, req, &mut oa),
                    b.scan_dispatch(gb, p, th, req, &mut ob),
                )
            } else {
                (
                    a.scan_impl(ga, p, th, req, &mut oa, Build::Portable),
                    b.scan_impl(gb, p, th, req, &mut ob, Build::Portable),
                )
            };
            assert_eq!(ma.to_bits(), mb.to_bits(), "{p:?} {th} {req:?}");
            for (i, (x, y)) in oa.iter().zip(&ob).enumerate() {
                assert_eq!(x.to_bits(), y.to_bits(), "{p:?} {th} beam {i}: {x} vs {y}");
            }
        }
        let (ma, mb) = if avx {
            (a.scan_min(ga, p, th), b.scan_min(gb, p, th))
        } else {
            (
                a.scan_min_impl(ga, p, th, Build::Portable),
                b.scan_min_impl(gb, p, th, Build::Portable),
            )
        };
        assert_eq!(ma.to_bits(), mb.to_bits(), "{p:?} {th} min");
    }
}

/// Segments that start or end exactly on a beam (`u` = 0 or 1), lie along one (`den` =
/// 0), or pass through the sensor: the AVX2 sweep's sign-bit test keeps the portable
/// build's ranges bit for bit.
#[test]
fn segment_ends_on_beams_agree_in_both_builds() {
    let l = Laser::new();
    let dir = |k: usize| l.beams.dir(k);
    let at = |s: f64, d: P2| [s * d[0], s * d[1]];
    let (mut ends, mut through) = (Geometry::default(), Geometry::default());
    let mut on_ends = Vec::new();
    for (n, k) in (3..SCAN_BEAMS).step_by(23).enumerate() {
        let (d, e) = (dir(k), dir(k - 3));
        let r = 1.0 + 0.1 * n as f64;
        match n % 3 {
            0 => ends.add_polyline(&[at(r, d), at(r, e)]),
            1 => ends.add_polyline(&[at(r, e), at(r, d)]),
            _ => ends.add_polyline(&[at(r, d), at(r + 0.5, d)]),
        }
        if n % 3 < 2 {
            on_ends.push((k, r));
        }
        through.add_polyline(&[at(-r, d), at(r, d)]);
    }
    through.add_polyline(&[[-0.0, 2.0], [-0.0, -2.0]]);
    let masks = sector_masks();
    for g in [&ends, &through] {
        for p in [[0.0, 0.0], [-0.0, 0.0], [1e-300, 0.0]] {
            let (mut a, mut b) = (Laser::new(), unculled());
            assert_scans_agree(g, p, 0.0, &masks, &mut a, &mut b);
            let out = assert_builds_agree(g, p, 0.0, &mut a, &mut b);
            if std::ptr::eq(g, &ends) {
                // Rounding decides each end beam, hit or miss; some hit.
                assert!(on_ends.iter().any(|&(k, r)| (out[k] - r).abs() < 1e-12));
            }
        }
    }
}

/// Long walls seen from near and far, head-on, obliquely and almost along their lines, and
/// with the sensor a hair off them (well and ill conditioned): the AVX2 sweep casts the
/// chunks inside a well-conditioned wall's span without hit tests, and both builds still
/// give the same bits in every kind of scan.
#[test]
fn wall_interiors_agree_in_both_builds() {
    let masks = sector_masks();
    let mut walls = Geometry::default();
    walls.add_polyline(&[[-8.0, 1.0], [8.0, 1.0]]);
    walls.add_polyline(&[[2.0, -8.0], [2.0, 8.0]]);
    walls.add_polyline(&[[-3.0, -3.0], [0.5, -1.0]]);
    walls.add_polyline(&[[-1.0, -0.2], [-6.0, -0.2]]);
    let mut poses = vec![[0.0, 0.0], [1.0, 0.0], [-7.0, 0.9], [1.999, 0.999]];
    for off in [1e-3, 1e-6, 1e-8, 2e-9, 1e-12] {
        // Beside the first wall, beside its line past its end, and beside a corner.
        poses.extend([[0.3, 1.0 - off], [8.5, 1.0 - off], [2.0 - off, 1.0 - off]]);
    }
    let mut checked = 0;
    for p in poses {
        let (mut a, mut b) = (Laser::new(), unculled());
        for h in 0..64 {
            let th = -PI + h as f64 * (2.0 * PI / 64.0) + 1e-3;
            assert_scans_agree(&walls, p, th, &masks, &mut a, &mut b);
            let out = assert_builds_agree(&walls, p, th, &mut a, &mut b);
            checked += out.iter().filter(|&&r| r < LASER_RANGE).count();
        }
    }
    assert!(checked > 100_000, "{checked}");
}

/// Discs beside the sensor, from well clear of the `in_front` bound (`r/d ≤ 0.5`, where the
/// AVX2 sweep casts without a sign test) to a hair from touching (where a beam at the edge
/// of a cast chunk crosses the disc's line behind the sensor, `t < 0`): both builds give the
/// same bits in every kind of scan, at many headings.
#[test]
fn discs_beside_the_sensor_agree_in_both_builds() {
    let ratios = [
        0.1,
        0.49,
        0.4999999,
        0.5,
        0.5000001,
        0.7,
        0.99,
        0.999999,
        1.0 - 1e-9,
        1.0 - 1e-13,
    ];
    let masks = sector_masks();
    for (n, &x) in ratios.iter().enumerate() {
        let mut g = Geometry::default();
        for k in 0..6 {
            let r = 0.05 * (1 + (n + k) % 3) as f64;
            let d = r / x;
            let a = 1.047 * k as f64 + 0.01 * n as f64;
            g.circles_mut().push(Circle {
                c: [d * a.cos(), d * a.sin()],
                r,
            });
        }
        let (mut a, mut b) = (Laser::new(), unculled());
        let p = [0.0, 0.0];
        for h in 0..96 {
            let th = -PI + h as f64 * (2.0 * PI / 96.0) + 1e-3 * n as f64;
            assert_scans_agree(&g, p, th, &masks, &mut a, &mut b);
            let out = assert_builds_agree(&g, p, th, &mut a, &mut b);
            for (i, y) in out.iter().enumerate() {
                assert!(*y > 0.0, "{x} {th} beam {i}: {y}");
            }
        }
    }
}

/// The full scan of `g` from `p` by `a` in the AVX2 build (where the CPU has it) and by `b`
/// in the portable build: the same bits on every beam. Returns `a`'s ranges.
fn assert_builds_agree(g: &Geometry, p: P2, th: f64, a: &mut Laser, b: &mut Laser) -> Vec<f64> {
    let mut out = vec![0.0; SCAN_BEAMS];
    let mut portable = vec![0.0; SCAN_BEAMS];
    a.scan_dispatch(g, p, th, FULL, &mut out);
    b.scan_impl(g, p, th, FULL, &mut portable, Build::Portable);
    for (i, (x, y)) in out.iter().zip(&portable).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "{p:?} {th} beam {i}: {x} vs {y}");
    }
    out
}

/// Masks whose sectors are narrow, a half turn or so, and wide.
pub(super) fn sector_masks() -> Vec<Vec<bool>> {
    [
        (0, 4),
        (100, 250),
        (336, 344),
        (0, 340),
        (90, 600),
        (676, 680),
    ]
    .iter()
    .map(|&(a, b)| (0..SCAN_BEAMS).map(|i| (a..b).contains(&i)).collect())
    .collect()
}

/// Group culling (by range, behind the sensor, outside a mask's sector) changes no bit of
/// any scan: on the shipped worlds and BARN worlds from random poses, and on poses that put
/// primitives just inside and just outside the range, and just inside and outside the
/// field of view's edges and a mask sector's edges.
#[test]
fn group_culling_changes_no_bit() {
    use rand::{RngExt, SeedableRng};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(13);
    let masks = sector_masks();
    for f in [
        "maps/fig5-random.toml",
        "maps/fig5-rooms.toml",
        "maps/fig26-behind.toml",
        "maps/barn/barn_1.json",
        "../shared/benchmarks/barn/barn_20.json",
        "../shared/benchmarks/barn/barn_250.json",
        "../shared/benchmarks/peers/circles.toml",
        "../shared/benchmarks/peers/rects.toml",
    ] {
        let path = root.join(f);
        if !path.exists() {
            continue;
        }
        let map = crate::sim::Map::load(path).unwrap();
        let g = map.geometry();
        let [x0, y0, x1, y1] = map.bounds;
        for _ in 0..40 {
            let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
            assert_culling_changes_nothing(&g, p, rng.random_range(-4.0..4.0), &masks);
        }
        // A primitive's point at the range limit or at an edge of a sector, give or take.
        let points: Vec<(P2, f64)> = g
            .circles()
            .iter()
            .map(|c| (c.c, c.r))
            .chain(g.segments().iter().map(|s| (s.a, 0.0)))
            .collect();
        for _ in 0..30 {
            let (c, r) = points[rng.random_range(0..points.len())];
            let d = LASER_RANGE
                + r
                + [-1e-3, -1e-6, 0.0, 1e-7, 1e-6, 1e-5, 1e-3][rng.random_range(0..7)];
            let d = select(
                rng.random_range(0..3) == 0,
                rng.random_range(0.2..LASER_RANGE),
                d,
            );
            let a: f64 = rng.random_range(-PI..PI);
            let p = [c[0] - d * a.cos(), c[1] - d * a.sin()];
            let edge = [0.0, HALF_FOV, -HALF_FOV, beam_angle(100), beam_angle(249)];
            let off = [0.0, 1e-6, -1e-6, 1e-4, -1e-4, 0.02, -0.02][rng.random_range(0..7)];
            let th = a - edge[rng.random_range(0..edge.len())] + off;
            assert_culling_changes_nothing(&g, p, th, &masks);
        }
    }
}

/// The same, in a world built for it: a row of small discs and short walls at the range
/// limit (some just in, some just out), discs grouped far behind and beside the sensor, and
/// a wall behind them all.
#[test]
fn group_culling_at_the_edges_changes_no_bit() {
    let mut g = Geometry::default();
    for k in 0..64 {
        let a = -PI + 2.0 * PI * k as f64 / 64.0;
        let d = LASER_RANGE + [-2e-6, -1e-9, 0.0, 1e-9, 2e-6, 1e-3][k % 6];
        let c = [d * a.cos(), d * a.sin()];
        g.circles_mut().push(Circle { c, r: 1e-3 });
        g.circles_mut().push(Circle {
            c: [c[0] * 1.01, c[1] * 1.01],
            r: 0.05,
        });
        g.segments_mut().push(Segment {
            a: [c[0] * 0.9, c[1] * 0.9],
            b: [c[0] * 0.9 + 0.01, c[1] * 0.9 - 0.01],
        });
    }
    g.add_polyline(&[[-7.0, -7.0], [7.0, -7.0], [7.0, 7.0]]);
    let masks = sector_masks();
    for th in [0.0, 0.1, PI / 2.0, PI, -2.0, HALF_FOV, -HALF_FOV, PI / 32.0] {
        for p in [[0.0, 0.0], [1e-7, 0.0], [0.0, -1e-6], [0.3, 0.2]] {
            assert_culling_changes_nothing(&g, p, th, &masks);
        }
    }
    // The culling did cull here, and not everything.
    #[cfg(target_arch = "x86_64")]
    if avx2() {
        let mut l = Laser::new();
        l.scan(&g, [0.0, 0.0], 0.0, None, &mut vec![0.0; SCAN_BEAMS]);
        let n = l.prims.live_discs.len();
        assert!(0 < n && n < g.circles().len().div_ceil(LANES), "{n}");
    }
}

/// Dropping a box's back faces changes no bit of any scan, from random poses around, beside
/// and inside boxes of both orientations, rotated and thin, and from poses a hair off a
/// face or on a face's line; and faces were dropped (the queue is shorter) from most poses
/// outside the boxes.
#[test]
fn back_faces_change_no_bit() {
    use rand::{RngExt, SeedableRng};
    let mut g = Geometry::default();
    let boxes = [
        ([2.0, 2.0], [1.0, 0.6], 0.0),
        ([5.0, 2.5], [0.05, 2.0], 0.3),
        ([2.5, 5.5], [1.5, 0.1], -1.1),
        ([6.0, 6.0], [0.8, 0.8], 2.0),
    ];
    for (k, &(c, size, angle)) in boxes.iter().enumerate() {
        let mut corners = crate::sim::geom::box_corners(c, size, angle);
        if k % 2 == 1 {
            corners.reverse();
        }
        g.add_polygon(&corners);
    }
    g.add_polyline(&[[0.0, 0.0], [8.0, 0.0], [8.0, 8.0], [0.0, 8.0], [0.0, 0.0]]);
    let masks = sector_masks();
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(21);
    let (mut shorter, mut outside) = (0, 0);
    for n in 0..400 {
        let p = if n % 4 == 3 {
            // A hair off a face, or on its line beyond an end.
            let s = g.segments()[rng.random_range(0..16)];
            let t = [0.5, 1.5, -0.5, 0.0, 1.0][rng.random_range(0..5)];
            let off = [0.0, 1e-7, -1e-7, 1e-3, -1e-3][rng.random_range(0..5)];
            let e = [s.b[0] - s.a[0], s.b[1] - s.a[1]];
            let l = e[0].hypot(e[1]);
            [
                s.a[0] + t * e[0] - off * e[1] / l,
                s.a[1] + t * e[1] + off * e[0] / l,
            ]
        } else {
            [rng.random_range(0.0..8.0), rng.random_range(0.0..8.0)]
        };
        let th = rng.random_range(-4.0..4.0);
        let mut b = Laser::with_culling(Culling {
            back_faces: false,
            ..Culling::ALL
        });
        let mut a = Laser::new();
        assert_scans_agree(&g, p, th, &masks, &mut a, &mut b);
        let mut out = vec![0.0; SCAN_BEAMS];
        a.scan_impl(&g, p, th, FULL, &mut out, Build::Portable);
        b.scan_impl(&g, p, th, FULL, &mut out, Build::Portable);
        assert!(a.queue.len <= b.queue.len);
        if g.distance(p) > 1e-3 && !g.inside_polygon(p) {
            outside += 1;
            shorter += usize::from(a.queue.len < b.queue.len);
        }
    }
    assert!(shorter * 2 > outside, "{shorter} of {outside}");
}

#[test]
fn wall_ahead_and_mask() {
    let mut g = Geometry::default();
    g.segments_mut().push(Segment {
        a: [2.0, -10.0],
        b: [2.0, 10.0],
    });
    g.circles_mut().push(Circle {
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
