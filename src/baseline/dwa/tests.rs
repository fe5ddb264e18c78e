use super::*;
use crate::inputs::{self, SCAN};

/// Brute-force distance from `q` to densely sampled poses of the arc.
fn sampled(q: P2, v: f64, w: f64, t: f64) -> f64 {
    let n = 20_000;
    (0..=n)
        .map(|i| {
            let e = integrate(Pose::default(), v, w, t * i as f64 / n as f64);
            (q[0] - e.x).hypot(q[1] - e.y)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn arc_distance_matches_sampling() {
    let vs = [0.3, -0.2, 0.05, 0.0];
    let ws = [0.0, 1e-12, 0.5, -1.5, 3.9, -6.0, 1e-5];
    let qs = [
        [0.5, 0.1],
        [0.2, -0.4],
        [-0.3, 0.0],
        [0.0, 0.3],
        [1.0, 1.0],
        [0.1, 0.05],
        [-0.2, -0.6],
    ];
    for &v in &vs {
        for &w in &ws {
            for &q in &qs {
                let t = 1.7;
                let e = integrate(Pose::default(), v, w, t);
                let exact = point_arc_distance(q, v, w, t, [e.x, e.y]);
                let approx = sampled(q, v, w, t);
                // Sampling overestimates by at most half a sample's chord.
                assert!(
                    exact <= approx + 1e-9 && approx - exact < 1e-4,
                    "v {v} w {w} q {q:?}: exact {exact} sampled {approx}"
                );
            }
        }
    }
}

#[test]
fn wrap_is_half_open() {
    assert_eq!(wrap(PI), PI);
    assert!((wrap(-PI) - PI).abs() < 1e-15);
    assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
}

fn inputs_with(scan: f64, goal: P2, wheels: [f64; 2]) -> Vec<f64> {
    let mut b = inputs::new_buffer();
    b[WHEELS] = wheels[0];
    b[WHEELS + 1] = wheels[1];
    inputs::fill_goal(&mut b, goal[0], goal[1]);
    b[SCAN..].fill(scan);
    b
}

#[test]
fn open_space_accelerates_toward_the_goal_within_the_window() {
    let robot = RobotParams::default();
    let mut c = DwaController::new(&robot);
    c.reset();
    let b = inputs_with(LASER_RANGE, [3.0, 0.0], [0.0, 0.0]);
    let out = c.step(&b, 0.1).to_vec();
    let (v, w) = robot.body_velocity([out[0], out[1]]);
    let p = DwaParams::default();
    assert!(v > 0.0 && v <= p.acc_lim_v * 0.1 + 1e-12, "v {v}");
    assert!(w.abs() < 1e-9, "w {w}");
    // Same inputs, same output (no hidden state besides the output buffer).
    assert_eq!(c.step(&b, 0.1), &out[..]);
}

#[test]
fn wall_ahead_never_drives_into_it_and_degenerate_inputs_do_not_panic() {
    let robot = RobotParams::default();
    let mut c = DwaController::new(&robot);
    // Everything 0.12 m away: only turning in place keeps the clearance.
    let b = inputs_with(0.12, [3.0, 0.0], [3.0, 3.0]);
    let out = c.step(&b, 0.1).to_vec();
    let (v, _) = robot.body_velocity([out[0], out[1]]);
    assert!(v.abs() < 1e-12, "v {v}");
    for scan in [0.0, f64::NAN, -1.0, f64::INFINITY] {
        for goal in [[0.0, 0.0], [f64::NAN, 1.0], [-1.0, 0.0]] {
            for wheels in [[f64::NAN, 0.0], [1e300, -1e300]] {
                let b = inputs_with(scan, goal, wheels);
                let out = c.step(&b, 0.1);
                assert!(out.iter().all(|x| x.is_finite()), "{scan} {goal:?} {out:?}");
            }
        }
    }
}
