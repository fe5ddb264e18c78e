//! The episode shortcuts change no result: casting only the controller's beams while the laser
//! metrics keep the whole scan's minimum (`min_all`), and finishing a stateless controller's
//! episode at a fixed point without running it, give bit for bit the episode of the full scan
//! simulated step by step, on random nav.cfg trees in a Fig. 5 map and BARN worlds.

use gpc::engine::InterpController;
use gpc::expr::{self, Expr};
use gpc::gp::{self, InitMethod};
use gpc::grammar::{Grammar, Language, Selection};
use gpc::sim::{ConstantController, Controller, Episode, EpisodeConfig, Map, Sim};
use std::path::Path;
use std::sync::Arc;

/// A controller seen through another one: `stateless` as told, and the steps it was run.
struct Counted<'a> {
    inner: &'a mut dyn Controller,
    stateless: bool,
    steps: u32,
}

impl Controller for Counted<'_> {
    fn reset(&mut self) {
        self.inner.reset();
    }
    fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64] {
        self.steps += 1;
        self.inner.step(inputs, dt)
    }
    fn beams_needed(&self) -> Option<&[bool]> {
        self.inner.beams_needed()
    }
    fn stateless(&self) -> bool {
        self.stateless && self.inner.stateless()
    }
}

/// Every field, the sign of zero included.
fn same(a: &Episode, b: &Episode) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// The episode the old way (every beam cast, every step run) and the new way (only the read
/// beams, the whole minimum, fixed points skipped), with the steps the new way ran.
fn both_ways(map: &Map, ctl: &mut dyn Controller, cfg: &EpisodeConfig) -> (Episode, Episode, u32) {
    let full = EpisodeConfig {
        scan_all: true,
        ..*cfg
    };
    let short = EpisodeConfig {
        scan_all: false,
        min_all: true,
        ..*cfg
    };
    let mut old = Counted {
        inner: ctl,
        stateless: false,
        steps: 0,
    };
    let a = Sim::new(map, &map.robot).run(&mut old, &full);
    let mut new = Counted {
        inner: old.inner,
        stateless: true,
        steps: 0,
    };
    let b = Sim::new(map, &map.robot).run(&mut new, &short);
    (a, b, new.steps)
}

#[test]
fn shortcuts_give_the_full_episode_on_random_trees() {
    let g = Arc::new(Grammar::load(Path::new("grammars/nav.cfg")).unwrap());
    let sel = Selection {
        subsets: vec![1, 2, 3],
        inputs: None,
    };
    let lang = Language::new(g.clone(), &sel).unwrap();
    let maps: Vec<Map> = [
        "maps/fig5-random.toml",
        "maps/barn/barn_3.json",
        "maps/barn/barn_201.json",
    ]
    .iter()
    .map(|p| Map::load(p).unwrap())
    .collect();
    let mut rng = gp::rng_from_seed(13);
    let (mut skipped, mut masked) = (0, 0);
    for end_on_contact in [false, true] {
        let cfg = EpisodeConfig {
            time_limit: 100.0,
            end_on_contact,
            ..EpisodeConfig::default()
        };
        for n in 0..60 {
            let tree = gp::individual(&lang, None, InitMethod::Grow, 6, &mut rng);
            let prog = expr::lower(&Expr::from_tree(&g, &tree));
            let mut ctl = InterpController::new(prog);
            masked += ctl.beams_needed().unwrap().iter().any(|&b| !b) as u32;
            for map in &maps {
                let (a, b, ran) = both_ways(map, &mut ctl, &cfg);
                assert!(same(&a, &b), "tree {n} on {}:\n{a:?}\n{b:?}", map.name);
                skipped += a.steps - ran;
            }
        }
    }
    // Both shortcuts were taken, or this test would prove nothing.
    assert!(skipped > 10_000, "only {skipped} steps skipped");
    assert!(masked > 20, "only {masked} trees read part of the scan");
}

#[test]
fn a_robot_at_rest_is_finished_without_being_run() {
    let m = Map::load("maps/fig5-rooms.toml").unwrap();
    let cfg = EpisodeConfig {
        time_limit: 100.0,
        ..EpisodeConfig::default()
    };
    // Pushing into a wall, circling, standing; −0.0 is a different input from +0.0, so that
    // robot is at rest one step later.
    for (wheels, at_rest) in [
        ([3.0, 3.0], None),
        ([6.981, 6.0], None),
        ([0.0, 0.0], Some(1)),
        ([-0.0, 0.0], Some(2)),
    ] {
        let (a, b, ran) = both_ways(&m, &mut ConstantController(wheels), &cfg);
        assert!(same(&a, &b), "{wheels:?}:\n{a:?}\n{b:?}");
        assert_eq!(a.steps, 1000);
        if let Some(n) = at_rest {
            assert_eq!(ran, n, "{wheels:?}");
        }
    }
}
