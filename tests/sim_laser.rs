//! Laser ranges against hand-computed values (walls at known distance and angle, a circle, a
//! corner, grazing beams, no return), and the beam mask.

use gpc::inputs::{LASER_RANGE, SCAN_BEAMS};
use gpc::sim::geom::{Circle, Geometry};
use gpc::sim::{beam_angle, Laser};
use std::f64::consts::PI;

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

#[test]
fn circle_ahead() {
    let mut g = Geometry::default();
    g.circles.push(Circle {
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
