//! Episodes: Table 3 inputs, collisions (stop, count, no tunnelling), metrics, trace CSV.

use gpc::inputs::{self, GOAL_DIST, GOAL_TAN, GOAL_XYZ, INPUT_LEN, SCAN, WHEELS};
use gpc::sim::{
    run_episode, trace_csv, ConstantController, Controller, EpisodeConfig, Map, Pose, RobotParams,
    Sim,
};

fn map(src: &str) -> Map {
    Map::from_toml_str(src, "test.toml").unwrap()
}

const CORRIDOR: &str = r#"
[world]
size = [4.0, 2.0]
walls = true
[robot]
start = [0.5, 1.0, 0.0]
[goal]
at = [3.5, 1.0]
[[wall]]
points = [[2.0, 0.0], [2.0, 2.0]]
"#;

#[test]
fn table3_inputs_for_known_pose() {
    let m = map(r#"
[world]
size = [6.0, 6.0]
walls = true
[robot]
start = [1.0, 1.0, 1.5707963267948966]
[goal]
at = [4.0, 5.0]
"#);
    let mut sim = Sim::new(&m, &m.robot);
    let mut buf = inputs::new_buffer();
    assert_eq!(buf.len(), INPUT_LEN);
    let lmin = sim.sense(
        Pose {
            x: 1.0,
            y: 1.0,
            theta: std::f64::consts::FRAC_PI_2,
        },
        [1.5, -2.0],
        None,
        &mut buf,
    );
    assert_eq!(&buf[WHEELS..WHEELS + 2], &[1.5, -2.0]);
    // Goal is 4 m ahead (+y world) and 3 m to the right (+x world) of a robot facing +y.
    assert!((buf[GOAL_XYZ] - 4.0).abs() < 1e-12);
    assert!((buf[GOAL_XYZ + 1] + 3.0).abs() < 1e-12);
    assert_eq!(buf[GOAL_XYZ + 2], 0.0);
    assert!((buf[GOAL_TAN] - 0.75).abs() < 1e-12); // −tan(atan2(−3, 4))
    assert!((buf[GOAL_DIST] - 5.0).abs() < 1e-12);
    assert_eq!(&buf[inputs::ONES..inputs::ONES + 2], &[1.0, 1.0]);
    assert_eq!(buf[inputs::RANGE], 5.6);
    assert_eq!(buf[inputs::DANGER], 0.2);
    // Leftmost beam (+120° from +y, i.e. 210° world) hits the wall x = 0 at 1/cos(30°).
    let expect = 1.0 / (std::f64::consts::PI / 6.0).cos();
    assert!((buf[SCAN] - expect).abs() < 1e-9, "{}", buf[SCAN]);
    // Minimum: the wall x = 0 or y = 0, both 1 m away, seen by beams 90° off the heading.
    assert!((1.0 - 1e-12..1.001).contains(&lmin));
}

#[test]
fn wheels_input_is_previous_command() {
    struct Probe(Vec<[f64; 2]>, [f64; 2]);
    impl Controller for Probe {
        fn reset(&mut self) {
            self.0.clear();
        }
        fn step(&mut self, i: &[f64], _dt: f64) -> &[f64] {
            self.0.push([i[WHEELS], i[WHEELS + 1]]);
            &self.1
        }
    }
    let m = map(CORRIDOR);
    let mut p = Probe(Vec::new(), [100.0, 1.0]);
    let cfg = EpisodeConfig {
        time_limit: 0.3,
        ..Default::default()
    };
    let ep = run_episode(&m, &m.robot, &mut p, &cfg);
    assert_eq!(ep.steps, 3);
    let mx = m.robot.max_wheel_speed;
    assert_eq!(p.0, vec![[0.0, 0.0], [mx, 1.0], [mx, 1.0]]);
}

#[test]
fn collision_stops_and_is_counted() {
    let m = map(CORRIDOR);
    let mx = m.robot.max_wheel_speed;
    let mut c = ConstantController([mx, mx]);
    let cfg = EpisodeConfig {
        time_limit: 20.0,
        trace: true,
        ..Default::default()
    };
    let ep = run_episode(&m, &m.robot, &mut c, &cfg);
    assert!(!ep.reached);
    assert_eq!(ep.collisions, 1);
    assert!(ep.contact_steps > 100, "{}", ep.contact_steps);
    assert!(
        (ep.final_pose.x - (2.0 - m.robot.body_radius)).abs() < 1e-6,
        "{:?}",
        ep.final_pose
    );
    assert!(ep.min_clearance >= 0.0 && ep.min_clearance < 1e-6);
    assert!((ep.path_length - (1.5 - m.robot.body_radius)).abs() < 1e-6);
    assert_eq!(ep.collision_points.len(), 1);
    assert!(ep.laser_under_020 > 0 && ep.laser_under_020 <= ep.laser_under_030);
    assert!(ep.laser_under_030 <= ep.laser_under_045);
    assert!((ep.sum_ds - (ep.final_distance - 3.0)).abs() < 1e-9);
    assert!((ep.progress - ep.regress + ep.sum_ds).abs() < 1e-9);
    assert_eq!(ep.d_max, (3.5f64).hypot(1.0));
    let trace = ep.trace.as_ref().unwrap();
    let csv = trace_csv(trace);
    // `#` comments explain the columns, then the header, then one row per step and the final
    // row, every number reading back to the exact value.
    let mut lines = csv.lines().skip_while(|l| l.starts_with('#'));
    assert!(csv
        .lines()
        .take_while(|l| l.starts_with('#'))
        .any(|l| l.contains("contact")));
    assert_eq!(
        lines.next(),
        Some("t,x,y,theta,wheel_l,wheel_r,laser_min,goal_dist,contact")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), ep.steps as usize + 1);
    for (line, row) in rows.iter().zip(trace) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let want = [
            row.t,
            row.x,
            row.y,
            row.theta,
            row.wheel_l,
            row.wheel_r,
            row.laser_min,
            row.goal_dist,
            f64::from(u8::from(row.contact)),
        ];
        assert!(
            v.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()),
            "{line} vs {row:?}"
        );
    }
}

#[test]
fn no_tunnelling_through_thin_wall_at_max_speed() {
    // 1 cm wall, robot at 5x the default maximum speed (1.5 m per period would jump it).
    let params = RobotParams {
        max_wheel_speed: 350.0,
        ..RobotParams::default()
    };
    let m = map(r#"
[world]
size = [6.0, 2.0]
walls = true
[robot]
start = [0.5, 1.0, 0.0]
[goal]
at = [5.5, 1.0]
[[box]]
center = [2.0, 1.0]
size = [0.01, 2.0]
"#);
    for th in [0.0, 0.3, -0.4] {
        let mut m2 = m.clone();
        m2.start.theta = th;
        let mut c = ConstantController([350.0, 350.0]);
        let ep = run_episode(
            &m2,
            &params,
            &mut c,
            &EpisodeConfig {
                time_limit: 3.0,
                ..Default::default()
            },
        );
        assert!(
            ep.final_pose.x < 2.0 - 0.005 - params.body_radius + 1e-6,
            "{th}: {:?}",
            ep.final_pose
        );
        assert!(ep.collisions >= 1);
        assert!(ep.min_clearance >= -1e-9);
    }
}

#[test]
fn moving_away_after_contact_is_allowed() {
    struct BackOff(u32, [f64; 2]);
    impl Controller for BackOff {
        fn reset(&mut self) {
            self.0 = 0;
        }
        fn step(&mut self, _i: &[f64], _dt: f64) -> &[f64] {
            self.0 += 1;
            self.1 = if self.0 < 60 {
                [7.0, 7.0]
            } else {
                [-7.0, -7.0]
            };
            &self.1
        }
    }
    let m = map(CORRIDOR);
    let ep = run_episode(
        &m,
        &m.robot,
        &mut BackOff(0, [0.0; 2]),
        &EpisodeConfig {
            time_limit: 8.0,
            ..Default::default()
        },
    );
    assert_eq!(ep.collisions, 1);
    // 21 steps backwards at 0.3 m/s from the contact pose x = 1.9.
    assert!(
        (ep.final_pose.x - (1.9 - 21.0 * 0.1 * m.robot.max_linear_speed())).abs() < 1e-6,
        "{:?}",
        ep.final_pose
    );
    assert!(ep.contact_steps < 60);
}

#[test]
fn goal_reached_ends_episode() {
    let m = map(r#"
[world]
size = [4.0, 4.0]
walls = true
[robot]
start = [1.0, 2.0, 0.0]
[goal]
at = [2.0, 2.0]
radius = 0.25
"#);
    let w = 0.3 / m.robot.wheel_radius; // 0.3 m/s
    let mut c = ConstantController([w, w]);
    let ep = run_episode(&m, &m.robot, &mut c, &EpisodeConfig::default());
    assert!(ep.reached);
    // 0.75 m at 0.3 m/s = 2.5 s: reached at the end of step 25.
    assert!(
        (ep.time_to_goal.unwrap() - 2.5).abs() < 1e-9,
        "{:?}",
        ep.time_to_goal
    );
    assert_eq!(ep.steps, 25);
    assert!(ep.final_distance <= 0.25 + 1e-12);
}

#[test]
fn deterministic() {
    let m = map(CORRIDOR);
    let mut c = ConstantController([3.0, 3.5]);
    let a = run_episode(
        &m,
        &m.robot,
        &mut c,
        &EpisodeConfig {
            trace: true,
            ..Default::default()
        },
    );
    let b = run_episode(
        &m,
        &m.robot,
        &mut c,
        &EpisodeConfig {
            trace: true,
            ..Default::default()
        },
    );
    assert_eq!(a, b);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
}
