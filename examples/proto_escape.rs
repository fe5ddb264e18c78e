//! Scratch: a freeHeading controller with a stall-triggered escape (not shipped).
use gpc::bench::stats::{Outcome, Summary};
use gpc::bench::suite::Suite;
use gpc::inputs::{GOAL_DIST, GOAL_XYZ, SCAN, SCAN_BEAMS};
use gpc::ir::semantics::free_heading;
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
    best: f64,
    since: f64,
    out: [f64; 2],
}

impl Controller for Esc {
    fn reset(&mut self) {
        self.best = f64::INFINITY;
        self.since = 0.0;
    }
    fn step(&mut self, inp: &[f64], dt: f64) -> &[f64] {
        let d = inp[GOAL_DIST];
        if d < self.best - self.p.margin {
            self.best = d;
            self.since = 0.0;
        } else {
            self.since += dt;
        }
        let (gx, gy) = (inp[GOAL_XYZ], inp[GOAL_XYZ + 1]);
        let mut g = [gx, gy];
        if self.p.lin != 0.0 {
            let (s, c) = (self.p.lin * self.since).sin_cos();
            g = [c * gx - s * gy, s * gx + c * gy];
        } else if self.since > self.p.t_stall {
            let mut phi = self.p.phi;
            if self.p.alt > 0.0 && (((self.since - self.p.t_stall) / self.p.alt) as i64) % 2 == 1 {
                phi = -phi;
            }
            let (s, c) = phi.sin_cos();
            g = [c * gx - s * gy, s * gx + c * gy];
        }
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
    };
    println!("{p:?}");
    for s in &suites {
        let suite = Suite::parse(s).expect("suite");
        let ots = gpc::bench::run::optimal_times(&suite);
        let outs: Vec<(String, Outcome)> = suite
            .maps
            .par_iter()
            .zip(&ots)
            .map(|(m, ot)| {
                let mut c = Esc {
                    p,
                    best: f64::INFINITY,
                    since: 0.0,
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
