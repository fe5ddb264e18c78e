//! The classical baselines on real maps: the reactive controller equals the original, both
//! baselines solve every shipped thesis map, and the planner finds sane, sound paths on BARN
//! worlds and none on a walled-off map.

use gpc::baseline::{DwaController, ReactiveController};
use gpc::bench::planner::{optimal_time, shortest_path, PlanTarget, PlannerParams};
use gpc::sim::motion::centre_distance;
use gpc::sim::{Controller, EpisodeConfig, Map, Sim};
use std::path::{Path, PathBuf};

fn maps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("maps")
}

fn load_dir(dir: &Path, ext: &str) -> Vec<Map> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v.iter()
        .map(|p| Map::load(p).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

fn cfg_100s() -> EpisodeConfig {
    EpisodeConfig {
        time_limit: 100.0,
        ..Default::default()
    }
}

fn assert_solves(name: &str, m: &Map, c: &mut dyn Controller) {
    let ep = Sim::new(m, &m.robot).run(c, &cfg_100s());
    assert!(
        ep.reached && ep.collisions == 0,
        "{name} on {}: reached {} in {:?} s, {} collisions, final distance {:.2}",
        m.name,
        ep.reached,
        ep.time_to_goal,
        ep.collisions,
        ep.final_distance
    );
    assert!(ep.min_clearance > 0.0, "{name} on {}: contact", m.name);
}

#[test]
fn both_baselines_solve_every_shipped_map() {
    let maps = load_dir(&maps_dir(), "toml");
    assert_eq!(maps.len(), 11);
    for m in &maps {
        assert_solves("reactive", m, &mut ReactiveController::new(&m.robot));
        assert_solves("dwa", m, &mut DwaController::new(&m.robot));
    }
}

#[test]
fn dwa_is_deterministic_and_uses_only_its_beams() {
    let m = Map::load(maps_dir().join("barn/barn_100.json")).unwrap();
    let mut sim = Sim::new(&m, &m.robot);
    let mut cfg = cfg_100s();
    cfg.trace = true;
    let a = sim.run(&mut DwaController::new(&m.robot), &cfg);
    let b = sim.run(&mut DwaController::new(&m.robot), &cfg);
    assert_eq!(a, b);
    // Casting only the beams it reads changes the laser metrics, not the drive.
    cfg.scan_all = false;
    let c = sim.run(&mut DwaController::new(&m.robot), &cfg);
    assert_eq!(a.final_pose, c.final_pose);
    assert_eq!(a.time_to_goal, c.time_to_goal);
}

/// Samples every segment of the path and checks the body clears every obstacle.
fn assert_sound(m: &Map, pts: &[[f64; 2]]) {
    let g = m.geometry();
    for w in pts.windows(2) {
        let n = (((w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])) / 0.005).ceil() as usize + 1;
        for s in 0..=n {
            let t = s as f64 / n as f64;
            let q = [
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ];
            let d = centre_distance(&g, q);
            assert!(
                d >= m.robot.body_radius - 1e-9,
                "{}: path point {q:?} at {d}",
                m.name
            );
        }
    }
}

#[test]
fn planner_finds_sane_sound_paths_on_barn_worlds() {
    let maps = load_dir(&maps_dir().join("barn"), "json");
    assert_eq!(maps.len(), 250, "every shipped BARN world");
    for m in &maps {
        let straight = (m.goal[0] - m.start.x).hypot(m.goal[1] - m.start.y);
        let p = shortest_path(m, &PlannerParams::default())
            .unwrap_or_else(|| panic!("{}: no path", m.name));
        assert!(
            p.length >= straight - m.goal_radius - 1e-9 && p.length <= 1.5 * straight,
            "{}: length {} for straight-line distance {straight}",
            m.name,
            p.length
        );
        assert_eq!(p.points[0], m.start.pos());
        let end = *p.points.last().unwrap();
        assert!((end[0] - m.goal[0]).hypot(end[1] - m.goal[1]) <= m.goal_radius);
        assert_sound(m, &p.points);
        let ot = optimal_time(p.length, &m.robot);
        assert!((ot * m.robot.max_linear_speed() - p.length).abs() < 1e-9);
        // To the goal's centre it is longer, by at most a detour around the goal region.
        let c = PlannerParams {
            target: PlanTarget::GoalCentre,
            ..Default::default()
        };
        let q = shortest_path(m, &c).unwrap();
        assert!(q.length >= p.length && q.length <= p.length + 2.0 * m.goal_radius);
        assert_eq!(*q.points.last().unwrap(), m.goal);
        assert_sound(m, &q.points);
    }
}

#[test]
fn planner_finds_no_path_on_a_walled_off_map() {
    // testing.toml with a closed ring of thin walls around the goal.
    let m = Map::load(maps_dir().join("testing.toml")).unwrap();
    let [gx, gy] = m.goal;
    let d = 0.4;
    let mut walled = m.clone();
    walled.wall_lines.push(vec![
        [gx - d, gy - d],
        [gx + d, gy - d],
        [gx + d, gy + d],
        [gx - d, gy + d],
        [gx - d, gy - d],
    ]);
    assert!(shortest_path(&m, &PlannerParams::default()).is_some());
    assert!(shortest_path(&walled, &PlannerParams::default()).is_none());
    // A gap narrower than the body does not help.
    let mut gap = m.clone();
    gap.wall_lines.push(vec![
        [gx - d, gy - d],
        [gx + d, gy - d],
        [gx + d, gy + d],
        [gx - d, gy + d],
        [gx - d, gy - d + 0.15],
    ]);
    assert!(shortest_path(&gap, &PlannerParams::default()).is_none());
    // Baselines do not panic there either.
    let cfg = EpisodeConfig {
        time_limit: 5.0,
        ..Default::default()
    };
    let mut sim = Sim::new(&walled, &walled.robot);
    assert!(
        !sim.run(&mut DwaController::new(&walled.robot), &cfg)
            .reached
    );
    assert!(
        !sim.run(&mut ReactiveController::new(&walled.robot), &cfg)
            .reached
    );
}

#[test]
fn baselines_handle_degenerate_maps() {
    // An empty world with the goal at the start, and an empty world without walls.
    let src =
        "[world]\nsize = [3.0, 3.0]\n[robot]\nstart = [1.0, 1.0, 0.0]\n[goal]\nat = [1.0, 1.0]\n";
    let m = Map::from_toml_str(src, "empty.toml").unwrap();
    let ep = Sim::new(&m, &m.robot).run(&mut DwaController::new(&m.robot), &cfg_100s());
    assert!(ep.reached && ep.steps == 0);
    assert_eq!(
        shortest_path(&m, &PlannerParams::default()).unwrap().length,
        0.0
    );
    let src =
        "[world]\nsize = [3.0, 3.0]\n[robot]\nstart = [0.5, 0.5, 3.0]\n[goal]\nat = [2.5, 2.5]\n";
    let m = Map::from_toml_str(src, "open.toml").unwrap();
    assert_solves("dwa", &m, &mut DwaController::new(&m.robot));
    assert_solves("reactive", &m, &mut ReactiveController::new(&m.robot));
    let p = shortest_path(&m, &PlannerParams::default()).unwrap();
    assert!((p.length - (8f64.sqrt() - 0.25)).abs() < 1e-9);
}
