//! Unit tests of the planner: open space, the analytic disc detour, maps with no path.

use super::*;
use crate::sim::map::CircleObs;

fn open_map(start: P2, goal: P2, goal_radius: f64) -> Map {
    let mut m = crate::sim::mapgen::deceptive::walled("t".into(), [1.0, 1.0], start, goal);
    m.bounds = [-1.0, -2.0, 6.0, 2.0];
    m.walls = false;
    m.start.theta = 0.0;
    m.goal_radius = goal_radius;
    m
}

#[test]
fn open_space_is_the_straight_line() {
    let m = open_map([0.013, 0.0], [5.0, 0.3], 1.0);
    let p = shortest_path(&m, &PlannerParams::default()).unwrap();
    let exact = dist([0.013, 0.0], [5.0, 0.3]) - 1.0;
    assert!((p.length - exact).abs() < 1e-9, "{} vs {exact}", p.length);
    let c = PlannerParams {
        target: PlanTarget::GoalCentre,
        ..Default::default()
    };
    let p = shortest_path(&m, &c).unwrap();
    assert!((p.length - (exact + 1.0)).abs() < 1e-9, "{}", p.length);
    assert_eq!(*p.points.last().unwrap(), [5.0, 0.3]);
    // Start inside the goal region.
    let m = open_map([4.5, 0.3], [5.0, 0.3], 1.0);
    assert_eq!(
        shortest_path(&m, &PlannerParams::default()).unwrap().length,
        0.0
    );
}

/// Start and goal 4 m apart with a disc of radius 0.5 m halfway: the exact shortest path
/// for a robot of radius 0.1 is tangent, arc of the 0.6 m inflated disc, tangent.
#[test]
fn disc_detour_is_within_a_third_of_a_percent_of_exact() {
    let mut m = open_map([0.0, 0.0], [4.0, 0.0], 1e-3);
    m.circles.push(CircleObs {
        center: [2.0, 0.0],
        radius: 0.5,
    });
    let (d, rr) = (2.0f64, 0.6f64);
    let tangent = (d * d - rr * rr).sqrt();
    let alpha = (rr / d).acos();
    let exact = 2.0 * tangent + rr * (std::f64::consts::PI - 2.0 * alpha);
    for target in [PlanTarget::GoalCentre, PlanTarget::GoalRegion] {
        let c = PlannerParams {
            target,
            ..Default::default()
        };
        let p = shortest_path(&m, &c).unwrap();
        let lower = exact
            - if target == PlanTarget::GoalRegion {
                1e-3
            } else {
                0.0
            };
        assert!(
            p.length >= lower && p.length <= lower * 1.003,
            "{target:?}: {} vs exact {lower}",
            p.length
        );
        // Sound: every vertex and segment keeps the body off the disc.
        let g = m.geometry();
        for w in p.points.windows(2) {
            for s in 0..=100 {
                let t = s as f64 / 100.0;
                let q = [
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                ];
                assert!(centre_distance(&g, q) >= 0.1, "{q:?}");
            }
        }
    }
}

#[test]
fn walled_off_and_degenerate_maps_give_none() {
    let mut m = open_map([0.0, 0.0], [4.0, 0.0], 0.25);
    m.wall_lines.push(vec![[2.0, -3.0], [2.0, 3.0]]);
    assert!(shortest_path(&m, &PlannerParams::default()).is_none());
    let mut m = open_map([0.0, 0.0], [4.0, 0.0], 0.25);
    m.bounds = [f64::NAN, 0.0, 1.0, 1.0];
    assert!(shortest_path(&m, &PlannerParams::default()).is_none());
    let m = open_map([-5.0, 0.0], [4.0, 0.0], 0.25);
    assert!(shortest_path(&m, &PlannerParams::default()).is_none());
    // A goal inside an obstacle: its region may still be reachable, its centre is not.
    let mut m = open_map([0.0, 0.0], [4.0, 0.0], 0.5);
    m.circles.push(CircleObs {
        center: [4.0, 0.0],
        radius: 0.2,
    });
    assert!(shortest_path(&m, &PlannerParams::default()).is_some());
    let c = PlannerParams {
        target: PlanTarget::GoalCentre,
        ..Default::default()
    };
    assert!(shortest_path(&m, &c).is_none());
    // A huge world is coarsened, not refused.
    let mut m = open_map([0.0, 0.0], [4.0, 0.0], 0.25);
    m.bounds = [-1.0, -1000.0, 1000.0, 1000.0];
    let c = PlannerParams {
        max_cells: 100_000,
        ..Default::default()
    };
    let p = shortest_path(&m, &c).unwrap();
    assert!(p.resolution > 1.0 && (p.length - 3.75).abs() < 1e-9);
}
