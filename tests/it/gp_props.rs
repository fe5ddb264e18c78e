//! Property tests over random trees of the shipped grammars: operators keep trees grammatical
//! and within depth, frozen parts never change, print → parse is the identity, simplification
//! keeps the semantics.

use gpc::expr::{self, Expr, PrintOptions};
use gpc::files::tree_file::{self as file, TreeMeta};
use gpc::gp::{self, InitMethod, OperatorConfig};
use gpc::grammar::{Grammar, Language, Rhs, Selection};
use gpc::interp::Interpreter;
use gpc::tree::{NodeKind, Tree};
use proptest::prelude::*;
use std::path::Path;
use std::sync::Arc;

fn lang(path: &str, subsets: &[u32]) -> Language {
    let g = Arc::new(Grammar::load(Path::new(path)).expect("shipped grammar loads"));
    Language::new(
        g,
        &Selection {
            subsets: subsets.to_vec(),
            inputs: None,
        },
    )
    .expect("selection")
}

fn assert_grammatical(lang: &Language, t: &Tree) {
    let g = &lang.grammar;
    t.check(g).expect("tree is grammatical");
    let types = t.types(g);
    for (i, n) in t.nodes.iter().enumerate() {
        match (&n.kind, n.frozen) {
            (NodeKind::Alt(a), false) => {
                assert!(lang.enabled[*a], "evolved node uses a disabled production");
            }
            (NodeKind::Const(bits), false) => {
                // An evolved constant: one value, drawn from an enabled `const(lo, hi)`.
                let v = f64::from_bits(bits[0]);
                assert_eq!(bits.len(), 1);
                assert!(
                    g.alts.iter().enumerate().any(|(k, a)| lang.enabled[k]
                        && a.lhs == types[i]
                        && matches!(a.rhs, Rhs::Random(r) if r.lo() <= v && v < r.hi())),
                    "evolved constant {v} from no enabled range"
                );
            }
            _ => {}
        }
    }
}

fn frozen_part(t: &Tree) -> Vec<(usize, NodeKind)> {
    // Frozen nodes in pre-order with their count of preceding frozen nodes: the template's
    // shape, independent of how big the holes are.
    t.nodes
        .iter()
        .filter(|n| n.frozen)
        .enumerate()
        .map(|(i, n)| (i, n.kind.clone()))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn init_respects_depth_and_grammar(seed in any::<u64>(), d in 3u32..7, full in any::<bool>()) {
        let lang = lang("grammars/nav.cfg", &[1, 2, 3]);
        let mut rng = gp::rng_from_seed(seed);
        let method = if full { InitMethod::Full } else { InitMethod::Grow };
        let t = gp::individual(&lang, None, method, d, &mut rng);
        assert_grammatical(&lang, &t);
        prop_assert!(t.height() <= d);
        if full {
            // nav.cfg's R recurses everywhere, so full trees reach the depth exactly.
            prop_assert_eq!(t.height(), d);
        }
    }

    #[test]
    fn operators_keep_trees_grammatical_and_shallow(seed in any::<u64>()) {
        let lang = lang("grammars/nav.cfg", &[1, 2]);
        let mut rng = gp::rng_from_seed(seed);
        let cfg = OperatorConfig { max_depth: 8, mutation_depth: 5, retries: 8, constants: None };
        let pop = gp::ramped_half_and_half(&lang, None, 6, 3, 6, 1000, &mut rng).unwrap();
        let (a, b) = gp::crossover(&lang, &pop[0], &pop[1], &cfg, &mut rng);
        for t in [&a, &b] {
            assert_grammatical(&lang, t);
            prop_assert!(t.height() <= cfg.max_depth);
        }
        let m = gp::mutate(&lang, &a, &cfg, &mut rng);
        assert_grammatical(&lang, &m);
        prop_assert!(m.height() <= cfg.max_depth);
    }

    #[test]
    fn operators_keep_evolved_constants_in_range(seed in any::<u64>()) {
        let lang = lang("grammars/navplus.cfg", &[1, 2, 3, 4, 5, 6, 7, 8]);
        let mut rng = gp::rng_from_seed(seed);
        let cfg = OperatorConfig { max_depth: 8, mutation_depth: 4, retries: 8, constants: None };
        let pop = gp::ramped_half_and_half(&lang, None, 6, 2, 5, 1000, &mut rng).unwrap();
        for t in &pop {
            assert_grammatical(&lang, t);
        }
        let (a, b) = gp::crossover(&lang, &pop[0], &pop[1], &cfg, &mut rng);
        let m = gp::mutate(&lang, &a, &cfg, &mut rng);
        for t in [&a, &b, &m] {
            assert_grammatical(&lang, t);
        }
    }

    #[test]
    fn print_parse_is_identity(seed in any::<u64>(), d in 2u32..7, plus in any::<bool>()) {
        let lang = if plus {
            lang("grammars/navplus.cfg", &[1, 2, 3, 4, 5, 6, 7, 8])
        } else {
            lang("grammars/nav.cfg", &[1, 2, 3])
        };
        let g = &lang.grammar;
        let mut rng = gp::rng_from_seed(seed);
        let t = gp::individual(&lang, None, InitMethod::Grow, d, &mut rng);
        let text = file::to_string(g, &t, &TreeMeta::new(g));
        let back = file::parse(&text, Path::new("mem.tree"), g).expect("own output parses");
        prop_assert_eq!(&back.tree, &t);
        prop_assert_eq!(file::to_string(g, &back.tree, &TreeMeta::new(g)), text);
    }

    #[test]
    fn offspring_read_back_as_themselves(seed in any::<u64>()) {
        // navplus 3 and 8 give `ifGrDelay` at the top two derivations that print alike: what
        // crossover and mutation make must still be the tree its text reads back as.
        let lang = lang("grammars/navplus.cfg", &[1, 2, 3, 4, 5, 6, 7, 8]);
        let g = &lang.grammar;
        let mut rng = gp::rng_from_seed(seed);
        let cfg = OperatorConfig { max_depth: 7, mutation_depth: 4, retries: 8, constants: None };
        let pop = gp::ramped_half_and_half(&lang, None, 6, 2, 5, 1000, &mut rng).unwrap();
        let (a, b) = gp::crossover(&lang, &pop[0], &pop[1], &cfg, &mut rng);
        let m = gp::mutate(&lang, &pop[2], &cfg, &mut rng);
        for t in pop.iter().chain([&a, &b, &m]) {
            let text = file::to_string(g, t, &TreeMeta::new(g));
            let back = file::parse(&text, Path::new("mem.tree"), g).expect("own output parses");
            prop_assert_eq!(&back.tree, t);
        }
    }

    #[test]
    fn simplify_keeps_semantics(
        seed in any::<u64>(), d in 2u32..6, scan_seed in any::<u64>(), plus in any::<bool>()
    ) {
        // navplus adds sinceBest and hold, whose state must survive simplification step after step.
        let lang = if plus {
            lang("grammars/navplus.cfg", &[1, 2, 3, 4, 5, 6, 7, 8])
        } else {
            lang("grammars/nav.cfg", &[1, 2, 3])
        };
        let g = &lang.grammar;
        let mut rng = gp::rng_from_seed(seed);
        let t = gp::individual(&lang, None, InitMethod::Grow, d, &mut rng);
        let e = Expr::from_tree(g, &t);
        let s = expr::simplify(&e);
        let mut a = Interpreter::new(expr::lower(&e));
        let mut b = Interpreter::new(expr::lower(&s));
        let mut inputs = gpc::inputs::new_buffer();
        let mut r = gp::rng_from_seed(scan_seed);
        for step in 0..30 {
            use rand::RngExt;
            for x in inputs.iter_mut().take(7) { *x = r.random_range(-3.0..3.0); }
            for x in inputs.iter_mut().skip(gpc::inputs::SCAN) { *x = r.random_range(0.0..5.6); }
            let (oa, ob) = (a.step(&inputs, 0.1).to_vec(), b.step(&inputs, 0.1).to_vec());
            prop_assert_eq!(oa.len(), ob.len(), "step {}", step);
            for (x, y) in oa.iter().zip(&ob) {
                prop_assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                    "step {}: {} vs {} for {}", step, x, y, expr::flat(&e, false));
            }
        }
    }

    #[test]
    fn frozen_parts_never_change(seed in any::<u64>()) {
        let lang = lang("grammars/restricted.cfg", &[1, 2, 3]);
        let g = &lang.grammar;
        let tpl = g.template("restricted").expect("template");
        let mut rng = gp::rng_from_seed(seed);
        let cfg = OperatorConfig { max_depth: 8, mutation_depth: 5, retries: 8, constants: None };
        let mut pop = gp::ramped_half_and_half(&lang, Some(tpl), 4, 3, 6, 1000, &mut rng).unwrap();
        let reference = frozen_part(&pop[0]);
        for _ in 0..10 {
            let (a, b) = gp::crossover(&lang, &pop[0], &pop[1], &cfg, &mut rng);
            let c = gp::mutate(&lang, &pop[2], &cfg, &mut rng);
            for t in [&a, &b, &c] {
                assert_grammatical(&lang, t);
                prop_assert_eq!(frozen_part(t), reference.clone());
                prop_assert!(t.evolved_height() <= cfg.max_depth);
            }
            pop = vec![a, b, c, pop[3].clone()];
        }
        // The restricted top survives a round trip through a file naming its template.
        let mut meta = TreeMeta::new(g);
        meta.template = Some("restricted".into());
        let text = file::to_string(g, &pop[0], &meta);
        let back = file::parse(&text, Path::new("mem.tree"), g).expect("parses");
        prop_assert_eq!(&back.tree, &pop[0]);
    }
}

#[test]
fn a_timer_at_the_top_reads_back_as_the_tree_evolution_made() {
    // Found by print_parse_is_identity: this seed grows `S → R → ifGrDelay(...)`, which
    // reads back as `S → ifGrDelay(...)` unless evolution keeps the canonical form.
    let lang = lang("grammars/navplus.cfg", &[1, 2, 3, 4, 5, 6, 7, 8]);
    let g = &lang.grammar;
    let mut rng = gp::rng_from_seed(15941100622053112256);
    let t = gp::individual(&lang, None, InitMethod::Grow, 3, &mut rng);
    let text = file::to_string(g, &t, &TreeMeta::new(g));
    assert!(text.contains("ifGrDelay("), "{text}");
    let back = file::parse(&text, Path::new("mem.tree"), g).expect("own output parses");
    assert_eq!(back.tree, t);
}

#[test]
fn a_selection_whose_trees_would_read_back_otherwise_is_refused() {
    let g = Arc::new(Grammar::load(Path::new("grammars/navplus.cfg")).unwrap());
    let sel = |subsets: &[u32]| Selection {
        subsets: subsets.to_vec(),
        inputs: None,
    };
    let err = Language::new(g.clone(), &sel(&[1, 2, 8]))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("`R → ifGrDelay R R R R R` (subset 8)")
            && err.contains("`S → ifGrDelay R R R R R` (subset 3)")
            && err.contains("select subset 3 too"),
        "{err}"
    );
    Language::new(g, &sel(&[1, 2, 3, 8])).expect("with subset 3 the timer reads back");
}

#[test]
fn ramped_half_and_half_has_no_duplicates_and_all_depths() {
    let lang = lang("grammars/nav.cfg", &[1, 2]);
    let mut rng = gp::rng_from_seed(7);
    let pop = gp::ramped_half_and_half(&lang, None, 100, 3, 6, 1000, &mut rng).unwrap();
    let set: std::collections::HashSet<&Tree> = pop.iter().collect();
    assert_eq!(set.len(), 100);
    for d in 3..=6 {
        assert!(pop.iter().any(|t| t.height() == d), "no tree of depth {d}");
    }
    assert!(pop.iter().all(|t| t.height() <= 6));
}

#[test]
fn too_few_distinct_trees_is_a_clear_error() {
    // goal.cfg at depth 2 has only S → R → input: six trees.
    let lang = lang("grammars/goal.cfg", &[1]);
    let mut rng = gp::rng_from_seed(1);
    let err = gp::ramped_half_and_half(&lang, None, 10, 2, 2, 50, &mut rng).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("only 6 distinct trees"), "{msg}");
}

#[test]
fn template_trees_print_frozen_parts_marked() {
    let lang = lang("grammars/restricted.cfg", &[1, 2, 3]);
    let g = &lang.grammar;
    let tpl = g.template("restricted").unwrap();
    let mut rng = gp::rng_from_seed(3);
    let t = gp::individual(&lang, Some(tpl), InitMethod::Grow, 3, &mut rng);
    let text = expr::pretty(
        &Expr::from_tree(g, &t),
        &PrintOptions {
            width: 1000,
            mark_frozen: true,
        },
    );
    assert!(
        text.starts_with("{ifGrDelay}({min(centralThird(scan_mid))}, {0.5}, {double("),
        "{text}"
    );
}
