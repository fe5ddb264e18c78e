//! The GA's unit tests: elitism and its rescoring, MAP-Elites' carried elites.

use super::*;

/// Episodes that depend only on the tree's size, so scores are predictable.
struct BySize;

impl Evaluator for BySize {
    fn evaluate(&self, t: &Tree, _generation: u64) -> Vec<EpisodeSummary> {
        vec![EpisodeSummary {
            reached: false,
            time: 30.0,
            time_limit: 30.0,
            final_distance: 1.0,
            d_max: 10.0,
            start_distance: 5.0,
            steps: 300,
            near_020: t.len() as u32,
            near_030: t.len() as u32,
            near_045: t.len() as u32,
            collisions: 0,
            contact_steps: 0,
            path_length: 0.0,
            min_clearance: 1.0,
        }]
    }
}

/// Episodes whose behaviour (progress, wander) depends on the tree's size.
struct ByShape;

impl Evaluator for ByShape {
    fn evaluate(&self, t: &Tree, generation: u64) -> Vec<EpisodeSummary> {
        let mut e = BySize.evaluate(t, generation).remove(0);
        e.final_distance = (t.len() % 5) as f64;
        e.path_length = t.len() as f64;
        vec![e]
    }
}

#[test]
fn map_elites_carries_every_cells_elite() {
    let mut ga = ga_of(EliteRescore::Never, &ByShape);
    ga.cfg.selection = SelectionMethod::MapElites { bins: 3 };
    ga.rescore_all(&ByShape);
    let elites = |ga: &Ga| -> Vec<(f64, Tree)> {
        let scores: Vec<f64> = ga.population.iter().map(|i| i.fitness).collect();
        let behaviours = ga.behaviours();
        let parents = Parents::new(
            ga.cfg.selection,
            ga.cfg.fitness,
            Standing {
                scores: &scores,
                cases: Vec::new,
                novelty: &[],
                behaviours: &behaviours,
                tie_sizes: Vec::new(),
            },
        );
        let trees = parents.elites().iter();
        trees
            .map(|&i| (ga.population[i].fitness, ga.population[i].tree.clone()))
            .collect()
    };
    for _ in 0..3 {
        let before = elites(&ga);
        assert!(before.len() > 1, "several cells are occupied");
        let n = ga.population.len();
        let mut best: Vec<(f64, Tree)> = before.clone();
        // F2 is minimised: the carried elites are the lowest scores.
        best.sort_by(|a, b| a.0.total_cmp(&b.0));
        ga.step(&ByShape);
        // Carried before any child is bred: among the first places.
        let front = &ga.population[..(n / 2 + 1).min(n)];
        for (_, t) in best.iter().take(n / 2) {
            assert!(front.iter().any(|i| &i.tree == t));
        }
    }
}

fn ga(rescore: EliteRescore) -> Ga {
    ga_of(rescore, &BySize)
}

fn ga_of(rescore: EliteRescore, eval: &dyn Evaluator) -> Ga {
    let g =
        Arc::new(crate::grammar::Grammar::load(std::path::Path::new("grammars/nav.cfg")).unwrap());
    let lang = Arc::new(Language::new(g, &crate::grammar::Selection::default()).unwrap());
    let cfg = GaConfig {
        population: 10,
        p_cross: 0.9,
        p_mut: 0.1,
        init: InitConfig::default(),
        operators: OperatorConfig::default(),
        selection: SelectionMethod::default(),
        fitness: FitnessFn::F2,
        elitism: true,
        rescore,
        bloat: None,
        duplicates: Duplicates::Kept,
        alps: None,
    };
    Ga::new(lang, None, cfg, super::super::rng_from_seed(3), eval).unwrap()
}

#[test]
fn elite_keeps_its_score_or_is_rescored() {
    for rescore in [EliteRescore::Never, EliteRescore::EveryGeneration] {
        let mut ga = ga(rescore);
        let best = ga.population[ga.best_index()].clone();
        ga.step(&BySize);
        let elite = &ga.population[0];
        assert_eq!(elite.tree, best.tree, "elitism copies the best first");
        let fresh = FitnessFn::F2.score(&BySize.evaluate(&elite.tree, 1), 1);
        match rescore {
            // GAlib: the elite's score is the one it got under generation 0's γ.
            EliteRescore::Never => {
                assert_eq!(elite.fitness, best.fitness);
                assert_eq!(elite.scored_at, 0);
            }
            _ => {
                assert_eq!(elite.fitness, fresh);
                assert_eq!(elite.scored_at, 1);
            }
        }
        // Eq. 2 is minimised and γ grew, so the re-scored elite is worse than before.
        assert!(fresh > best.fitness);
    }
}

#[test]
fn age_layers_keep_their_quotas_limits_and_restarts() {
    let alps = AlpsConfig {
        layers: 3,
        age_gap: 2,
        aging: super::alps::Aging::Linear,
    };
    let mut ga = ga(EliteRescore::Never);
    ga.cfg.population = 12;
    ga.cfg.alps = Some(alps);
    ga.cfg.selection = SelectionMethod::Tournament { size: 2 };
    let g0 = Ga::new(
        ga.lang.clone(),
        None,
        ga.cfg.clone(),
        super::super::rng_from_seed(5),
        &BySize,
    );
    let mut ga = g0.unwrap();
    assert_eq!(ga.layers(), &[4, 4, 4]);
    let mut oldest = 0;
    for _ in 0..9 {
        ga.step(&BySize);
        let sizes = ga.layers().to_vec();
        assert_eq!(sizes.iter().sum::<usize>(), ga.population().len());
        assert!(sizes.iter().all(|&s| s <= 4), "{sizes:?}");
        for (l, span) in super::alps::spans(&sizes).into_iter().enumerate() {
            for ind in &ga.population()[span] {
                if let Some(limit) = alps.age_limit(l) {
                    assert!(ind.age < limit, "layer {l}: age {} ≥ {limit}", ind.age);
                }
                oldest = oldest.max(ind.age);
            }
        }
        if alps.restarts(ga.generation()) {
            let bottom = &ga.population()[..sizes[0]];
            assert!(bottom.iter().all(|i| i.age == 0), "layer 0 starts afresh");
        }
        // A snapshot continues as the GA does.
        let mut twin = Ga::restore(ga.lang.clone(), None, ga.cfg.clone(), ga.snapshot()).unwrap();
        let mut probe = Ga::restore(ga.lang.clone(), None, ga.cfg.clone(), ga.snapshot()).unwrap();
        twin.step(&BySize);
        probe.step(&BySize);
        assert_eq!(twin.snapshot(), probe.snapshot());
    }
    assert!(oldest >= 6, "lineages age past the lower limits: {oldest}");
}

#[test]
fn a_snapshot_that_does_not_fit_the_layers_is_refused() {
    let ga = ga(EliteRescore::Never);
    let mut cfg = ga.cfg.clone();
    cfg.alps = Some(AlpsConfig::default());
    let err = Ga::restore(ga.lang.clone(), None, cfg, ga.snapshot())
        .err()
        .unwrap();
    assert!(err.to_string().contains("age layers"), "{err}");
    let mut snap = ga.snapshot();
    snap.layers = vec![5, 5];
    let err = Ga::restore(ga.lang.clone(), None, ga.cfg.clone(), snap)
        .err()
        .unwrap();
    assert!(
        err.to_string()
            .contains("age layers, the configuration none"),
        "{err}"
    );
}
