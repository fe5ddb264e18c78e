//! The JIT against the interpreter on random derivation trees of nav.cfg (every subset), with
//! adversarial inputs and multi-step ifGrDelay sequences, and whole episodes (of random trees
//! and of every shipped controller): identical trajectories, every pose bit for bit, with
//! either engine.

use crate::jit_support;

use gpc::engine::{InterpController, JitController};
use gpc::expr::{self, Expr};
use gpc::gp::{self, InitMethod};
use gpc::grammar::{Grammar, Language, Selection};
use gpc::interp::Interpreter;
use gpc::jit::CompiledController;
use gpc::sim::{EpisodeConfig, Map, Sim};
use jit_support::{random_dt, random_inputs, same_vec};
use rand::{RngExt, SeedableRng};
use std::path::Path;
use std::sync::Arc;

fn language(path: &str, subsets: &[u32]) -> Language {
    let g = Arc::new(Grammar::load(Path::new(path)).unwrap());
    Language::new(
        g,
        &Selection {
            subsets: subsets.to_vec(),
            inputs: None,
        },
    )
    .unwrap()
}

fn nav() -> Language {
    language("grammars/nav.cfg", &[1, 2, 3])
}

/// nav-plus adds freeHeading, sinceBest and rotate, which the JIT calls as native functions,
/// evolved constants, the hold register (subset 7) and ifGrDelay inside R (subset 8).
fn navplus() -> Language {
    language("grammars/navplus.cfg", &[1, 2, 3, 4, 5, 6, 7, 8])
}

/// Trees per CI run; `GPC_JIT_TREES` raises it for a longer opt-in run.
fn tree_count() -> usize {
    std::env::var("GPC_JIT_TREES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(12_000)
}

#[test]
fn jit_equals_interpreter_on_grammar_trees() {
    let pairs = check_random_trees(&nav(), tree_count());
    assert!(pairs >= 50_000, "only {pairs} pairs");
}

#[test]
fn jit_equals_interpreter_on_navplus_trees() {
    let lang = navplus();
    let pairs = check_random_trees(&lang, tree_count() / 4);
    assert!(pairs >= 10_000, "only {pairs} pairs");
}

#[test]
fn hold_latches_in_both_engines() {
    // The goal's x latched at the steps where the laser's range ahead (scan_mid) is short:
    // steps 1 and 3 set it, the others keep it.
    let lang = navplus();
    let text = "plusMinus(hold(goal, minusNumber(danger, min(scan_mid))), \
                ifGrDelay(goal_dist, danger, zeros, ones, ones))";
    let file = format!("# gpc tree\ngrammar = \"navplus\"\n---\n{text}\n");
    let g = &lang.grammar;
    let tf = gpc::files::tree_file::parse(&file, Path::new("latch.tree"), g)
        .unwrap_or_else(|err| panic!("{err}"));
    let prog = expr::lower(&Expr::from_tree(g, &tf.tree));
    let mut interp = Interpreter::new(prog.clone());
    let mut jit = CompiledController::compile(&prog).unwrap();
    let mut inputs = vec![0.0; gpc::inputs::INPUT_LEN];
    inputs[gpc::inputs::DANGER] = 0.2;
    let mut latched = Vec::new();
    for (step, (x, ahead)) in [(1.0, 5.0), (2.0, 0.1), (3.0, 4.0), (4.0, 0.05), (5.0, 3.0)]
        .into_iter()
        .enumerate()
    {
        inputs[gpc::inputs::GOAL_XYZ] = x;
        inputs[gpc::inputs::GOAL_DIST] = 1.0;
        let mid = gpc::inputs::SCAN + 2 * 136;
        inputs[mid..mid + 136].fill(ahead);
        let a = interp.step(&inputs, 0.1).to_vec();
        let b = jit.step(&inputs, 0.1).to_vec();
        assert!(same_vec(&a, &b), "step {step}: interp {a:?}, jit {b:?}");
        assert!(same_vec(interp.state(), jit.state()), "step {step}");
        latched.push(a[0]);
    }
    assert_eq!(latched, [0.0, 2.0, 2.0, 4.0, 4.0]);
}

/// Random trees of `lang`, each a few steps on random inputs in both engines; returns the
/// number of (tree, inputs) pairs compared.
fn check_random_trees(lang: &Language, count: usize) -> usize {
    let g = &lang.grammar;
    let seed: u64 = std::env::var("GPC_JIT_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2026);
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed);
    let mut tree_rng = gp::rng_from_seed(seed);
    let mut pairs = 0usize;
    for n in 0..count {
        let depth = rng.random_range(2..=7);
        let method = if rng.random_bool(0.5) {
            InitMethod::Grow
        } else {
            InitMethod::Full
        };
        let tree = gp::individual(lang, None, method, depth, &mut tree_rng);
        let e = Expr::from_tree(g, &tree);
        let prog = expr::lower(&e);
        let mut interp = Interpreter::new(prog.clone());
        let mut jit =
            CompiledController::compile(&prog).unwrap_or_else(|err| panic!("tree {n}: {err}"));
        let steps = rng.random_range(1..=10);
        for step in 0..steps {
            let inputs = random_inputs(&mut rng);
            let dt = random_dt(&mut rng);
            let a = interp.step(&inputs, dt).to_vec();
            let b = jit.step(&inputs, dt).to_vec();
            assert!(
                same_vec(&a, &b),
                "tree {n} step {step}: {}\ninterp {a:?}\njit    {b:?}",
                expr::flat(&e, false)
            );
            assert!(
                same_vec(interp.state(), jit.state()),
                "tree {n} step {step}: timers differ"
            );
            pairs += 1;
        }
    }
    pairs
}

#[test]
fn whole_episodes_are_identical_with_either_engine() {
    let lang = nav();
    let g = &lang.grammar;
    let maps: Vec<Map> = ["maps/fig5-random.toml", "maps/fig6-a.toml"]
        .iter()
        .map(|p| Map::load(p).unwrap())
        .collect();
    let mut rng = gp::rng_from_seed(99);
    let cfg = EpisodeConfig {
        trace: true,
        time_limit: 20.0,
        ..EpisodeConfig::default()
    };
    for n in 0..40 {
        let tree = gp::individual(&lang, None, InitMethod::Grow, 6, &mut rng);
        let prog = expr::lower(&Expr::from_tree(g, &tree));
        for map in &maps {
            let mut a = InterpController::new(prog.clone());
            let mut b = JitController::new(&prog).expect("compiles");
            let ea = Sim::new(map, &map.robot).run(&mut a, &cfg);
            let eb = Sim::new(map, &map.robot).run(&mut b, &cfg);
            let (ta, tb) = (ea.trace.as_ref().unwrap(), eb.trace.as_ref().unwrap());
            assert_eq!(ta.len(), tb.len(), "tree {n} on {}", map.name);
            for (ra, rb) in ta.iter().zip(tb) {
                for (x, y) in [
                    (ra.x, rb.x),
                    (ra.y, rb.y),
                    (ra.theta, rb.theta),
                    (ra.wheel_l, rb.wheel_l),
                    (ra.wheel_r, rb.wheel_r),
                ] {
                    assert_eq!(
                        x.to_bits(),
                        y.to_bits(),
                        "tree {n} on {} at t={}",
                        map.name,
                        ra.t
                    );
                }
            }
            assert_eq!(ea.final_distance.to_bits(), eb.final_distance.to_bits());
        }
    }
}

/// Every shipped controller (`controllers/*.tree`) loads with the grammar its header names
/// (the grammar hash matches) and drives a whole BARN episode identically with either engine.
#[test]
fn shipped_controllers_drive_identically_with_either_engine() {
    let map = Map::load("maps/barn/barn_3.json").unwrap();
    let cfg = EpisodeConfig {
        trace: true,
        time_limit: 40.0,
        ..EpisodeConfig::default()
    };
    let mut names = Vec::new();
    for entry in std::fs::read_dir("controllers").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("tree") {
            continue;
        }
        let (g, tf) = gpc::files::tree_file::load_with_grammar(&path, None)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            tf.warnings.is_empty(),
            "{}: {:?}",
            path.display(),
            tf.warnings
        );
        let prog = expr::lower(&Expr::from_tree(&g, &tf.tree));
        let mut a = InterpController::new(prog.clone());
        let mut b = JitController::new(&prog).expect("compiles");
        let ea = Sim::new(&map, &map.robot).run(&mut a, &cfg);
        let eb = Sim::new(&map, &map.robot).run(&mut b, &cfg);
        let (ta, tb) = (ea.trace.as_ref().unwrap(), eb.trace.as_ref().unwrap());
        assert_eq!(ta.len(), tb.len(), "{}", path.display());
        for (ra, rb) in ta.iter().zip(tb) {
            for (x, y) in [(ra.x, rb.x), (ra.y, rb.y), (ra.theta, rb.theta)] {
                assert_eq!(x.to_bits(), y.to_bits(), "{} at t={}", path.display(), ra.t);
            }
        }
        names.push(path.file_name().unwrap().to_string_lossy().into_owned());
    }
    for shipped in [
        "main.tree",
        "recipe.tree",
        "barn-best.tree",
        "squeeze.tree",
        "escape.tree",
    ] {
        assert!(names.iter().any(|n| n == shipped), "{shipped} in {names:?}");
    }
}
