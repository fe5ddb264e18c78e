//! Control steps per second of gpc's simulator on one map, for the peer comparison in
//! `benches/peers/`: episodes from the map's start with a dash-to-goal controller (turn toward
//! the goal, full speed when facing it), a full 680-beam scan every step, as IR-SIM's `dash`
//! behaviour drives its robot. Prints one JSON object.
//!
//! `cargo run --release --example peer_steps -- MAP [--seconds S] [--rounds R] [--scan]`: at
//! least R episodes (default 20) and S seconds (default 2); `--scan` also prints the scan at the
//! start pose, leftmost beam first.

use gpc::inputs::{GOAL_XYZ, SCAN_BEAMS};
use gpc::sim::laser::sensor_position;
use gpc::sim::{Controller, EpisodeConfig, Laser, Map, RobotParams, Sim};
use std::time::Instant;

/// Heads for the goal: turn rate proportional to the bearing, forward speed falling off with it.
struct Dash {
    params: RobotParams,
    out: [f64; 2],
}

impl Controller for Dash {
    fn reset(&mut self) {}
    fn step(&mut self, inputs: &[f64], _dt: f64) -> &[f64] {
        let (gx, gy) = (inputs[GOAL_XYZ], inputs[GOAL_XYZ + 1]);
        let a = gy.atan2(gx);
        let p = &self.params;
        let v = p.max_linear_speed() * a.cos().max(0.0);
        let w = 2.0 * a;
        let half = 0.5 * p.axle_length * w;
        self.out = [(v - half) / p.wheel_radius, (v + half) / p.wheel_radius];
        &self.out
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut map = None;
    let (mut seconds, mut rounds, mut scan) = (2.0f64, 20usize, false);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seconds" => seconds = it.next().and_then(|s| s.parse().ok()).expect("--seconds S"),
            "--rounds" => rounds = it.next().and_then(|s| s.parse().ok()).expect("--rounds R"),
            "--scan" => scan = true,
            _ => map = Some(a.clone()),
        }
    }
    let path = map.expect("usage: peer_steps MAP [--seconds S] [--rounds R] [--scan]");
    let m = Map::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Sim::new(&m, &m.robot);
    let mut ctl = Dash {
        params: m.robot,
        out: [0.0; 2],
    };
    let cfg = EpisodeConfig {
        time_limit: 60.0,
        ..EpisodeConfig::default()
    };
    // Each episode is timed on its own: on a shared machine the fastest episodes are the ones
    // least disturbed by other load, so the best rate is reported beside the median.
    let mut rates = Vec::new();
    let (mut steps, mut reached) = (0u64, true);
    let all = Instant::now();
    while rates.len() < rounds.max(1) || all.elapsed().as_secs_f64() < seconds {
        let t = Instant::now();
        let ep = sim.run(&mut ctl, &cfg);
        rates.push(ep.steps as f64 / t.elapsed().as_secs_f64());
        steps += ep.steps as u64;
        reached &= ep.reached;
    }
    let episodes = rates.len();
    rates.sort_by(f64::total_cmp);
    let mut s = format!(
        "{{\"map\": \"{}\", \"steps\": {steps}, \"episodes\": {episodes}, \"reached\": {reached}, \
         \"steps_per_s_best\": {:.1}, \"steps_per_s_median\": {:.1}",
        m.name,
        rates[rates.len() - 1],
        rates[rates.len() / 2]
    );
    if scan {
        let o = sensor_position(m.start.x, m.start.y, m.start.theta, m.robot.laser_offset);
        let mut out = vec![0.0; SCAN_BEAMS];
        Laser::new().scan(&m.geometry(), o, m.start.theta, None, &mut out);
        let v: Vec<String> = out.iter().map(|r| format!("{r}")).collect();
        s += &format!(", \"scan\": [{}]", v.join(", "));
    }
    println!("{s}}}");
}
