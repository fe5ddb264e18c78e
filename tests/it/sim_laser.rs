//! Laser ranges against hand-computed values (walls at known distance and angle, a circle, a
//! corner, grazing beams, no return), and the beam mask; property tests of the fast scan, masked
//! scans and `scan_min` against the reference cast on random poses in every shipped map, the
//! BARN worlds and the peer-comparison worlds, and on poses chosen to be awkward.

use gpc::inputs::{LASER_RANGE, SCAN_BEAMS};
use gpc::sim::geom::{point_segment_distance, Circle, Geometry, Segment};
use gpc::sim::{beam_angle, Laser, Map};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

fn scan(g: &Geometry, o: [f64; 2], th: f64) -> Vec<f64> {
    let mut out = vec![0.0; SCAN_BEAMS];
    Laser::new().scan(g, o, th, None, &mut out);
    out
}

#[test]
fn wall_at_known_distance_and_angle() {
    // Wall x = 3 (robot at origin heading 30°): beam at relative angle a hits at 3 / cos(30°+a).
    let mut g = Geometry::default();
    g.add_polyline(&[[3.0, -20.0], [3.0, 20.0]]);
    let th = PI / 6.0;
    let r = scan(&g, [0.0, 0.0], th);
    for (i, &ri) in r.iter().enumerate() {
        let c = (th + beam_angle(i)).cos();
        let expect = if c > 0.0 {
            (3.0 / c).min(LASER_RANGE)
        } else {
            LASER_RANGE
        };
        assert!((ri - expect).abs() < 1e-6, "beam {i}: {ri} vs {expect}");
    }
}

/// A laser keeps its own copy of the geometry it last scanned, current while the geometry's
/// revision is the same. Every change made between two scans (in place through `circles_mut`
/// and `segments_mut`, or by adding a polygon) is seen by the next scan of the same laser: bit
/// for bit what a new laser sees, and what the reference cast sees. A clone keeps its
/// original's revision and scans the same; equality ignores revisions.
#[test]
fn scans_follow_geometry_changed_in_place() {
    let mut g = Geometry::default();
    g.circles_mut().push(Circle {
        c: [2.0, 0.3],
        r: 0.5,
    });
    let mut laser = Laser::new();
    let (o, th) = ([0.0, 0.0], 0.1);
    let mut check = |g: &Geometry, what: &str| -> Vec<f64> {
        let mut out = vec![0.0; SCAN_BEAMS];
        let m = laser.scan(g, o, th, None, &mut out);
        let fresh = scan(g, o, th);
        assert!(
            out.iter()
                .zip(&fresh)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{what}: the reused laser differs from a new one"
        );
        let mut reference = vec![0.0; SCAN_BEAMS];
        Laser::scan_reference(g, o, th, &mut reference);
        for (i, (a, b)) in out.iter().zip(&reference).enumerate() {
            assert!((a - b).abs() < 1e-9, "{what}: beam {i}: {a} vs {b}");
        }
        assert_eq!(m, out.iter().cloned().fold(LASER_RANGE, f64::min), "{what}");
        out
    };
    let first = check(&g, "one disc");
    let r0 = g.revision();
    g.circles_mut()[0].c = [3.0, 0.3];
    assert_ne!(g.revision(), r0);
    let moved = check(&g, "the disc moved");
    assert!(moved.iter().zip(&first).any(|(a, b)| a != b));
    g.circles_mut()[0].r = 0.25;
    check(&g, "the disc shrunk");
    g.segments_mut().push(Segment {
        a: [1.0, -1.0],
        b: [1.0, 1.0],
    });
    check(&g, "a wall added in front");
    g.segments_mut()[0].b = [1.0, 0.0];
    check(&g, "the wall shortened");
    g.add_polygon(&[[-1.0, 1.0], [-0.5, 1.0], [-0.5, 1.5], [-1.0, 1.5]]);
    check(&g, "a box added");
    let copy = g.clone();
    assert_eq!(copy.revision(), g.revision());
    assert_eq!(copy, g);
    let same = check(&copy, "a clone");
    g.circles_mut().clear();
    g.segments_mut().clear();
    assert_eq!(copy, copy.clone());
    assert_ne!(copy, g);
    let empty = check(&g, "everything removed");
    assert!(empty.iter().all(|&r| r == LASER_RANGE));
    assert!(same.iter().any(|&r| r < LASER_RANGE));
    // The same content built twice: equal, with two revisions, each scanned afresh.
    let square = [[0.5, -0.5], [1.5, -0.5], [1.5, 0.5], [0.5, 0.5]];
    let (mut a, mut b) = (Geometry::default(), Geometry::default());
    a.add_polygon(&square);
    b.add_polygon(&square);
    assert_eq!(a, b);
    assert_ne!(a.revision(), b.revision());
    let ra = check(&a, "a square");
    assert_eq!(ra, check(&b, "the same square again"));
    assert!(ra.iter().any(|&r| r < LASER_RANGE));
}

#[test]
fn circle_ahead() {
    let mut g = Geometry::default();
    g.circles_mut().push(Circle {
        c: [2.0, 0.0],
        r: 0.5,
    });
    let r = scan(&g, [0.0, 0.0], 0.0);
    for (i, &ri) in r.iter().enumerate() {
        let a = beam_angle(i);
        // Ray (cos a, sin a) vs circle: t = 2 cos a - sqrt(0.25 - 4 sin² a).
        let disc = 0.25 - 4.0 * a.sin().powi(2);
        let expect = if disc >= 0.0 && a.cos() > 0.0 {
            2.0 * a.cos() - disc.sqrt()
        } else {
            LASER_RANGE
        };
        assert!((ri - expect).abs() < 1e-6, "beam {i}: {ri} vs {expect}");
    }
    // The two middle beams (339, 340) straddle straight ahead.
    assert!(
        (r[339]
            - (2.0 * beam_angle(339).cos() - (0.25 - 4.0 * beam_angle(339).sin().powi(2)).sqrt()))
        .abs()
            < 1e-12
    );
}

#[test]
fn corner_and_no_return() {
    // Corner of walls x = 1 and y = 1; robot at origin facing 45°: the beam into the corner
    // reads sqrt(2); beams pointing away read 5.6.
    let mut g = Geometry::default();
    g.add_polyline(&[[1.0, -5.0], [1.0, 1.0], [-5.0, 1.0]]);
    let r = scan(&g, [0.0, 0.0], PI / 4.0);
    for (i, &ri) in r.iter().enumerate() {
        let a = PI / 4.0 + beam_angle(i);
        let (s, c) = a.sin_cos();
        let tx = if c > 0.0 { 1.0 / c } else { f64::INFINITY };
        let ty = if s > 0.0 { 1.0 / s } else { f64::INFINITY };
        // Hits x = 1 only where y <= 1 there, and y = 1 only where x <= 1.
        let mut expect = LASER_RANGE;
        if tx.is_finite() && tx * s <= 1.0 {
            expect = expect.min(tx);
        }
        if ty.is_finite() && ty * c <= 1.0 {
            expect = expect.min(ty);
        }
        assert!((ri - expect).abs() < 1e-6, "beam {i}");
    }
    let empty = scan(&Geometry::default(), [0.0, 0.0], 1.0);
    assert!(empty.iter().all(|&x| x == LASER_RANGE));
}

#[test]
fn grazing_an_edge() {
    // A segment whose end lies exactly on beam 0's ray (+120°): the beam hits the end point.
    let a = beam_angle(0);
    let end = [2.0 * a.cos(), 2.0 * a.sin()];
    let mut g = Geometry::default();
    g.add_polyline(&[end, [end[0] - 1.0, end[1]]]);
    let r = scan(&g, [0.0, 0.0], 0.0);
    assert!((r[0] - 2.0).abs() < 1e-6, "{}", r[0]);
    // Beam 1 (slightly clockwise) passes the end: no return.
    assert_eq!(r[1], LASER_RANGE);
    // Something just beyond the range reads no return.
    let mut far = Geometry::default();
    far.add_polyline(&[[5.6 + 1e-6, -1.0], [5.6 + 1e-6, 1.0]]);
    assert!(scan(&far, [0.0, 0.0], 0.0)
        .iter()
        .all(|&x| x == LASER_RANGE));
}

#[test]
fn beam_order_is_left_to_right() {
    // A wall on the robot's left (y = 1) is seen by the low-index beams only.
    let mut g = Geometry::default();
    g.add_polyline(&[[-10.0, 1.0], [10.0, 1.0]]);
    let r = scan(&g, [0.0, 0.0], 0.0);
    assert!((r[0] - 1.0 / beam_angle(0).sin()).abs() < 1e-9);
    assert_eq!(r[679], LASER_RANGE);
}

#[test]
fn mask_skips_beams() {
    let mut g = Geometry::default();
    g.add_polyline(&[[1.0, -10.0], [1.0, 10.0]]);
    let mut mask = vec![false; SCAN_BEAMS];
    for m in mask.iter_mut().skip(272).take(136) {
        *m = true;
    }
    let mut out = vec![0.0; SCAN_BEAMS];
    let min = Laser::new().scan(&g, [0.0, 0.0], 0.0, Some(&mask), &mut out);
    assert_eq!(out[0], LASER_RANGE);
    assert!((out[300] - 1.0 / beam_angle(300).cos()).abs() < 1e-12);
    assert!((min - 1.0 / beam_angle(339).cos()).abs() < 1e-12);
}

/// Every shipped map (maps/*.toml, maps/barn/*.json) and, where the shared benchmark folder is
/// present beside the checkout, the peer worlds and a spread of BARN worlds (densest included).
fn worlds() -> Vec<Map> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = Vec::new();
    for (dir, ext) in [("maps", "toml"), ("maps/barn", "json")] {
        let mut v: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == ext))
            .collect();
        v.sort();
        files.extend(v);
    }
    let shared = root.join("../shared/benchmarks");
    for f in [
        "peers/rects.toml",
        "peers/circles.toml",
        "barn/barn_20.json",
        "barn/barn_150.json",
        "barn/barn_250.json",
        "barn/barn_299.json",
    ] {
        let p = shared.join(f);
        if p.exists() {
            files.push(p);
        }
    }
    files
        .iter()
        .map(|p| Map::load(p).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

/// Random poses: mostly anywhere in the bounds outside solids, some close to an obstacle.
fn poses(m: &Map, g: &Geometry, n: usize, seed: u64) -> Vec<([f64; 2], f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let [x0, y0, x1, y1] = m.bounds;
    let mut v = Vec::new();
    while v.len() < n {
        let p = [rng.random_range(x0..x1), rng.random_range(y0..y1)];
        let near = v.len() % 4 == 3;
        if g.inside_solid(p) || (near && g.distance(p) > 0.15) {
            continue;
        }
        v.push((p, rng.random_range(-7.0..7.0)));
    }
    v
}

fn assert_close(name: &str, p: [f64; 2], th: f64, fast: &[f64], reference: &[f64]) {
    for i in 0..SCAN_BEAMS {
        assert!(
            (fast[i] - reference[i]).abs() <= 1e-9,
            "{name}: pose {p:?} {th}: beam {i}: fast {} reference {}",
            fast[i],
            reference[i]
        );
    }
}

fn min_of(v: &[f64]) -> f64 {
    v.iter().copied().fold(LASER_RANGE, f64::min)
}

/// Masks a controller may ask for: each fifth (in10..in14), a sparse random set, one beam, the
/// first and the last beam, a short mask (the rest read as not cast), none.
fn masks(rng: &mut ChaCha8Rng) -> Vec<Vec<bool>> {
    let f = SCAN_BEAMS / 5;
    let mut v: Vec<Vec<bool>> = (0..5)
        .map(|k| (0..SCAN_BEAMS).map(|i| i / f == k).collect())
        .collect();
    v.push(
        (0..SCAN_BEAMS)
            .map(|_| rng.random_range(0..10) == 0)
            .collect(),
    );
    let one = rng.random_range(0..SCAN_BEAMS);
    v.push((0..SCAN_BEAMS).map(|i| i == one).collect());
    v.push(
        (0..SCAN_BEAMS)
            .map(|i| i == 0 || i == SCAN_BEAMS - 1)
            .collect(),
    );
    v.push(vec![true; 100]);
    v.push(vec![false; SCAN_BEAMS]);
    v
}

#[test]
fn fast_and_masked_scans_equal_reference_on_every_world() {
    let mut laser = Laser::new();
    let mut fast = vec![0.0; SCAN_BEAMS];
    let mut reference = vec![0.0; SCAN_BEAMS];
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for (k, m) in worlds().iter().enumerate() {
        let g = m.geometry();
        for (p, th) in poses(m, &g, 60, 1000 + k as u64) {
            Laser::scan_reference(&g, p, th, &mut reference);
            let min = laser.scan(&g, p, th, None, &mut fast);
            assert_close(&m.name, p, th, &fast, &reference);
            assert_eq!(min.to_bits(), min_of(&fast).to_bits(), "{}", m.name);
            for mask in masks(&mut rng) {
                let min = laser.scan(&g, p, th, Some(&mask), &mut fast);
                let mut expect = LASER_RANGE;
                for i in 0..SCAN_BEAMS {
                    if mask.get(i).copied().unwrap_or(false) {
                        assert!(
                            (fast[i] - reference[i]).abs() <= 1e-9,
                            "{}: masked, pose {p:?} {th}: beam {i}: {} vs {}",
                            m.name,
                            fast[i],
                            reference[i]
                        );
                        expect = expect.min(fast[i]);
                    } else {
                        assert_eq!(fast[i], LASER_RANGE, "{}: beam {i} not cast", m.name);
                    }
                }
                assert_eq!(min.to_bits(), expect.to_bits(), "{}: masked min", m.name);
            }
        }
    }
}

#[test]
fn scan_min_is_bit_equal_to_the_full_scans_minimum() {
    let mut laser = Laser::new();
    let mut other = Laser::new();
    let mut out = vec![0.0; SCAN_BEAMS];
    for (k, m) in worlds().iter().enumerate() {
        let g = m.geometry();
        for (p, th) in poses(m, &g, 400, 2000 + k as u64) {
            let full = laser.scan(&g, p, th, None, &mut out);
            let min = other.scan_min(&g, p, th);
            assert_eq!(
                min.to_bits(),
                full.to_bits(),
                "{}: pose {p:?} {th}: scan_min {min} vs scan {full}",
                m.name
            );
        }
    }
}

/// The masked scan with the minimum over every beam: the cast beams bit for bit `scan`'s with
/// the same mask, the minimum bit for bit the full scan's, on every world and mask.
#[test]
fn masked_scan_with_the_whole_minimum_equals_both_scans() {
    let mut laser = Laser::new();
    let mut other = Laser::new();
    let (mut full, mut masked, mut both) = (
        vec![0.0; SCAN_BEAMS],
        vec![0.0; SCAN_BEAMS],
        vec![0.0; SCAN_BEAMS],
    );
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    for (k, m) in worlds().iter().enumerate() {
        let g = m.geometry();
        for (p, th) in poses(m, &g, 60, 3000 + k as u64) {
            let min = laser.scan(&g, p, th, None, &mut full);
            for mask in masks(&mut rng) {
                laser.scan(&g, p, th, Some(&mask), &mut masked);
                let whole = other.scan_masked_min(&g, p, th, &mask, &mut both);
                assert_eq!(
                    whole.to_bits(),
                    min.to_bits(),
                    "{}: pose {p:?} {th}",
                    m.name
                );
                for i in 0..SCAN_BEAMS {
                    assert_eq!(
                        both[i].to_bits(),
                        masked[i].to_bits(),
                        "{}: beam {i}",
                        m.name
                    );
                }
            }
        }
    }
}

#[test]
fn scans_are_deterministic_whatever_came_before() {
    // The scratch state of a laser never leaks into a result: the same pose gives the same bits
    // from a fresh laser and from one that has just scanned other worlds.
    let ws = worlds();
    let mut used = Laser::new();
    let mut a = vec![0.0; SCAN_BEAMS];
    let mut b = vec![0.0; SCAN_BEAMS];
    for (k, m) in ws.iter().enumerate() {
        let g = m.geometry();
        let other = ws[(k + 1) % ws.len()].geometry();
        for (p, th) in poses(m, &g, 20, 3000 + k as u64) {
            used.scan(&other, p, th, None, &mut b);
            used.scan_min(&other, p, th);
            let ma = Laser::new().scan(&g, p, th, None, &mut a);
            let mb = used.scan(&g, p, th, None, &mut b);
            assert_eq!(ma.to_bits(), mb.to_bits());
            assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
            assert_eq!(
                Laser::new().scan_min(&g, p, th).to_bits(),
                used.scan_min(&g, p, th).to_bits()
            );
        }
    }
}

#[test]
fn awkward_poses_agree() {
    // Sensor on a vertex, on an edge, on an edge's line extension, a hair off an edge, touching
    // and inside a disc, beams straight along an edge; fast vs reference (to 1e-9) and scan_min
    // vs scan (bit-equal).
    let mut g = Geometry::default();
    g.add_polygon(&[[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]]);
    g.add_polyline(&[[-3.0, -1.0], [3.0, -1.0]]);
    g.circles_mut().push(Circle {
        c: [-1.5, 1.0],
        r: 0.5,
    });
    let mut poses: Vec<([f64; 2], f64)> = Vec::new();
    for th in [0.0, 0.3, PI / 2.0, PI, -2.0, 4.0] {
        for p in [
            [1.0, 1.0],
            [1.5, 1.0],
            [0.0, 1.0],
            [3.0, 2.0],
            [1.5, 1.0 - 1e-12],
            [1.5, 1.0 - 1e-7],
            [0.0, -1.0],
            [4.0, -1.0],
            [0.0, -1.0 + 1e-10],
            [-1.0, 1.0],
            [-1.5, 1.5],
            [-1.5, 1.0],
            [-1.0 - 1e-9, 1.0],
            [0.3, 0.2],
        ] {
            poses.push((p, th));
        }
    }
    // Beams exactly along the bottom wall (heading such that beam i points along +x), from on
    // the wall and from its line beyond the end.
    for i in [0, 100, 339, 679] {
        poses.push(([-2.0, -1.0], -beam_angle(i)));
        poses.push(([-4.0, -1.0], -beam_angle(i)));
    }
    let mut laser = Laser::new();
    let mut fast = vec![0.0; SCAN_BEAMS];
    let mut reference = vec![0.0; SCAN_BEAMS];
    for (p, th) in poses {
        let full = laser.scan(&g, p, th, None, &mut fast);
        let min = laser.scan_min(&g, p, th);
        assert_eq!(min.to_bits(), full.to_bits(), "pose {p:?} {th}");
        // With the sensor exactly on a segment, whether a beam "hits" it at 0 depends on the sign
        // of a rounding error in either cast (the reference's world frame or the fast cast's
        // sensor frame), so only the fast cast's self-consistency is checked there.
        if g.segments()
            .iter()
            .any(|s| point_segment_distance(p, s) == 0.0)
        {
            continue;
        }
        Laser::scan_reference(&g, p, th, &mut reference);
        // Grazing and collinear beams may legitimately differ between two exact-in-f64 casts
        // (a beam that runs along an edge, a tangent); everything else agrees to 1e-9.
        let bad = (0..SCAN_BEAMS)
            .filter(|&i| (fast[i] - reference[i]).abs() > 1e-9)
            .count();
        assert!(bad <= 2, "pose {p:?} {th}: {bad} beams differ");
    }
}
