//! The hand-written escape behind the README's "by hand" figures: `hand-freeheading.tree`'s
//! steering plus a stall-triggered goal rotation, with every parameter on the command line,
//! benched on suites (a prototype for the `escape` and `squeeze` templates, not shipped as a
//! controller). The stall counter and the rotation are navplus's own `sinceBest` and `rotate`.
//!
//!   cargo run --release --example proto_escape -- t=11.2 m=0.2 phi=1 w=0.16 gen:kind=barn,n=120,seed=1
//!
//! Keys: t patience (s), m progress margin (m), phi turn (rad), alt period of alternating the
//! turn's sign (s, 0 = never), lin turn rate growing with the stall time (rad/s, replaces the
//! fixed turn), look look-ahead (m), w half-width (m), v speed and k gain (rad/s); `list`
//! prints the failures.
use gpc::bench::stats::{Outcome, Summary};
use gpc::bench::suite::Suite;
use gpc::inputs::{GOAL_DIST, GOAL_XYZ, SCAN, SCAN_BEAMS};
use gpc::ir::semantics::{free_heading, rotate, since_best_step};
use gpc::sim::{Controller, EpisodeConfig, Sim};
use rayon::prelude::*;

#[derive(Clone, Copy, Debug)]
struct P {
    t_stall: f64,
    margin: f64,
    phi: f64,
    alt: f64,
    look: f64,
    width: f64,
    v: f64,
    k: f64,
    lin: f64,
}

struct Esc {
    p: P,
    /// sinceBest's three state cells.
    stall: [f64; 3],
    out: [f64; 2],
}

impl Controller for Esc {
    fn reset(&mut self) {
        self.stall = [0.0; 3];
    }
    fn step(&mut self, inp: &[f64], dt: f64) -> &[f64] {
        let since = since_best_step(&mut self.stall, inp[GOAL_DIST], self.p.margin, dt);
        let goal = &inp[GOAL_XYZ..GOAL_XYZ + 2];
        let g = if self.p.lin != 0.0 {
            rotate(goal, self.p.lin * since)
        } else if since > self.p.t_stall {
            let mut phi = self.p.phi;
            if self.p.alt > 0.0 && (((since - self.p.t_stall) / self.p.alt) as i64) % 2 == 1 {
                phi = -phi;
            }
            rotate(goal, phi)
        } else {
            [goal[0], goal[1]]
        };
        let fh = free_heading(&inp[SCAN..SCAN + SCAN_BEAMS], self.p.look, self.p.width, &g);
        self.out = [self.p.v + self.p.k * fh, self.p.v - self.p.k * fh];
        &self.out
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut p = P {
        t_stall: 1e9,
        margin: 0.1,
        phi: 1.0,
        alt: 0.0,
        look: 1.0,
        width: 0.2,
        v: 5.6,
        k: 5.6,
        lin: 0.0,
    };
    let mut suites = vec![];
    let mut list = false;
    for a in &args {
        if let Some((k, v)) = a.split_once('=') {
            let x: f64 = match v.parse() {
                Ok(x) => x,
                Err(_) => {
                    suites.push(a.clone());
                    continue;
                }
            };
            match k {
                "t" => p.t_stall = x,
                "m" => p.margin = x,
                "phi" => p.phi = x,
                "alt" => p.alt = x,
                "look" => p.look = x,
                "w" => p.width = x,
                "v" => p.v = x,
                "k" => p.k = x,
                "lin" => p.lin = x,
                _ => suites.push(a.clone()),
            }
        } else if a == "list" {
            list = true;
        } else {
            suites.push(a.clone());
        }
    }
    let cfg = EpisodeConfig {
        time_limit: 100.0,
        dt: 0.1,
        trace: false,
        scan_all: false,
        end_on_contact: true,
        min_all: false,
        ..EpisodeConfig::default()
    };
    println!("{p:?}");
    for s in &suites {
        let suite = Suite::parse(s).expect("suite");
        let ots = gpc::bench::runner::optimal_times(&suite);
        let outs: Vec<(String, Outcome)> = suite
            .maps
            .par_iter()
            .zip(&ots)
            .map(|(m, ot)| {
                let mut c = Esc {
                    p,
                    stall: [0.0; 3],
                    out: [0.0; 2],
                };
                let ep = Sim::new(m, &m.robot).run(&mut c, &cfg);
                (
                    m.name.clone(),
                    Outcome::from_episode(&ep, &cfg).with_optimal_time(*ot),
                )
            })
            .collect();
        let o: Vec<Outcome> = outs.iter().map(|x| x.1).collect();
        let sum = Summary::of(&o);
        println!(
            "{s}: ok {} coll {} to {} score {:.3}",
            sum.success.count,
            sum.collision.count,
            sum.timeout.count,
            sum.mean_score.unwrap_or(0.0)
        );
        if list {
            for (n, o) in &outs {
                if !o.success() {
                    println!("  {n}: {:?}", o.kind());
                }
            }
        }
    }
}
