//! The end of a run: choosing the final controller on the validation suites, then benching it
//! on the validation and test suites. The test suites never influence the choice.

use super::Run;
use crate::bench::report::{summary_table, to_json};
use crate::bench::{run_suite, BenchConfig, Contender, Suite};
use crate::evolve::error::EvolveError;
use crate::evolve::evaluator::load_suite;
use crate::evolve::experiment::{ConfigError, NOISE_SEEDS};
use crate::evolve::quality::{self, QualityRow};
use crate::expr::{self, Expr};
use crate::files::tree_file;
use crate::files::write_atomic;
use crate::gp::ga::Individual;
use std::cmp::Ordering;

impl Run {
    /// After the last generation. With validation suites, benches the `validate_top` best
    /// distinct trees of the final population on them and makes the best there (most
    /// successes, then the higher BARN score, then the earlier rank) the final controller,
    /// rewriting best.tree. Then benches the final controller on the validation and test
    /// suites and writes bench.txt and bench.json. Returns bench.txt's text (`None` when the
    /// experiment names no suites).
    pub fn finish(&mut self, note: &dyn Fn(&str)) -> Result<Option<String>, EvolveError> {
        let exp = &self.exp;
        if exp.validation_suites.is_empty() && exp.test_suites.is_empty() {
            return Ok(None);
        }
        let cfg = BenchConfig {
            time_limit: exp.t_sim,
            dt: exp.dt,
            traces: false,
            noise: exp.noise_model(),
            ..BenchConfig::default()
        };
        let val = self.suites("validation_suites", &exp.validation_suites)?;
        let test = self.suites("test_suites", &exp.test_suites)?;
        if !val.is_empty() {
            self.choose_on(&val, &cfg, note)?;
            if self.exp.quality_every > 0 {
                self.write_quality(&val, &cfg, note)?;
            }
        }
        self.bench_final(&val, &test, &cfg, note).map(Some)
    }

    /// Benches the best tree of every `quality_every`-th generation (and the last) on the
    /// validation suites and writes `quality.csv` (`evolve::quality`). Each distinct tree is
    /// simulated once.
    fn write_quality(
        &self,
        val: &[Suite],
        cfg: &BenchConfig,
        note: &dyn Fn(&str),
    ) -> Result<(), EvolveError> {
        let exp = &self.exp;
        let last = self.ga.generation();
        let gens = quality::sampled(last, exp.quality_every);
        let entries = self.history.entries();
        // Each sampled generation's tree (by its text) and the index of its contender.
        let mut texts: Vec<&str> = Vec::new();
        let mut pick: Vec<(u64, usize)> = Vec::new();
        for g in gens {
            let Some(e) = entries.iter().find(|e| e.generation == g) else {
                continue;
            };
            let at = texts.iter().position(|t| *t == e.tree).unwrap_or_else(|| {
                texts.push(&e.tree);
                texts.len() - 1
            });
            pick.push((g, at));
        }
        note(&format!(
            "search quality: benching the best of {} generations ({} distinct trees) on the \
             validation suites",
            pick.len(),
            texts.len()
        ));
        let path = self.dir.quality_csv();
        let mut contenders = Vec::new();
        for (i, t) in texts.iter().enumerate() {
            let text = format!("---\n{t}\n");
            let tf = tree_file::parse(&text, &self.dir.history(), &self.grammar)
                .map_err(|e| EvolveError::Bench(format!("history.jsonl: {e}")))?;
            contenders.push(self.contender(&format!("generation best {}", i + 1), &tf.tree));
        }
        let per_gen =
            exp.population as u64 * exp.islands.count as u64 * self.eval.maps_per_tree() as u64;
        let mut rows = Vec::new();
        for suite in val {
            let r = run_suite(&contenders, suite, cfg).map_err(bench_err)?;
            for &(g, at) in &pick {
                let stats = self.stats.iter().find(|s| s.generation == g);
                rows.push(QualityRow {
                    generation: g,
                    episodes: per_gen * (g + 1),
                    evaluations: stats.map_or(0, |s| s.evaluations),
                    suite: r.suite.clone(),
                    maps: r.contenders[at].maps.len(),
                    successes: r.contenders[at]
                        .maps
                        .iter()
                        .filter(|m| m.outcome.success())
                        .count(),
                });
            }
        }
        rows.sort_by_key(|r| r.generation);
        write_atomic(&path, quality::to_csv(&rows).as_bytes())
            .map_err(crate::evolve::error::io_err(&path))
    }

    /// The suites named under `key`, relative to the run's root; under the run's noise, each
    /// map [`NOISE_SEEDS`] times.
    fn suites(&self, key: &str, specs: &[String]) -> Result<Vec<Suite>, EvolveError> {
        let base = self.dir.root();
        let noise = self.exp.noise_model().and(self.exp.noise.as_ref());
        specs
            .iter()
            .map(|s| {
                let suite = load_suite(s, base).map_err(|m| ConfigError::new(key, m))?;
                Ok(match noise {
                    Some(n) => suite.under_noise(n.label(), NOISE_SEEDS),
                    None => suite,
                })
            })
            .collect()
    }

    /// The `validate_top` best distinct trees of the final population, best first.
    fn distinct_best(&self) -> Vec<Individual> {
        let f = self.exp.fitness;
        let mut ranked: Vec<&Individual> = self.ga.population();
        ranked.sort_by(|a, b| {
            if f.better(a.fitness, b.fitness) {
                Ordering::Less
            } else if f.better(b.fitness, a.fitness) {
                Ordering::Greater
            } else {
                Ordering::Equal
            }
        });
        let mut candidates: Vec<Individual> = Vec::new();
        for ind in ranked {
            if candidates.len() < self.exp.validate_top
                && !candidates.iter().any(|c| c.tree == ind.tree)
            {
                candidates.push(ind.clone());
            }
        }
        candidates
    }

    /// Benches the candidates on the validation suites and makes the best the final
    /// controller, rewriting best.tree.
    fn choose_on(
        &mut self,
        val: &[Suite],
        cfg: &BenchConfig,
        note: &dyn Fn(&str),
    ) -> Result<(), EvolveError> {
        let mut candidates = self.distinct_best();
        note(&format!(
            "validating the {} best distinct trees on {}",
            candidates.len(),
            self.exp.validation_suites.join(", ")
        ));
        let contenders: Vec<Contender> = candidates
            .iter()
            .enumerate()
            .map(|(i, c)| self.contender(&format!("candidate {}", i + 1), &c.tree))
            .collect();
        let mut wins = vec![0usize; candidates.len()];
        let mut score = vec![0.0f64; candidates.len()];
        for suite in val {
            let r = run_suite(&contenders, suite, cfg).map_err(bench_err)?;
            for (i, c) in r.contenders.iter().enumerate() {
                wins[i] += c.maps.iter().filter(|m| m.outcome.success()).count();
                score[i] += c.summary.mean_score.unwrap_or(0.0);
            }
        }
        // `max_by` keeps the last of equals: scan in reverse so the best-ranked wins ties.
        let pick = (0..candidates.len())
            .rev()
            .max_by(|&a, &b| {
                (wins[a], score[a])
                    .partial_cmp(&(wins[b], score[b]))
                    .unwrap_or(Ordering::Equal)
            })
            .expect("a population is never empty");
        note(&format!(
            "chose candidate {} of {}: {} validation successes",
            pick + 1,
            candidates.len(),
            wins[pick]
        ));
        self.chosen = Some(candidates.swap_remove(pick));
        self.save_best()
    }

    /// Benches the final controller on every suite and writes bench.txt and bench.json;
    /// returns bench.txt's text.
    fn bench_final(
        &self,
        val: &[Suite],
        test: &[Suite],
        cfg: &BenchConfig,
        note: &dyn Fn(&str),
    ) -> Result<String, EvolveError> {
        note("benching the final controller on the validation and test suites");
        let final_ctl = [self.contender("final", &self.best().tree)];
        let mut results = Vec::new();
        let mut text = String::new();
        for (role, suites) in [("validation", val), ("test", test)] {
            for suite in suites {
                let r = run_suite(&final_ctl, suite, cfg).map_err(bench_err)?;
                // The table's first line names the suite: "validation suite barn-val (...)".
                text.push_str(&format!("{role} "));
                text.push_str(&summary_table(&r));
                text.push('\n');
                results.push(r);
            }
        }
        let files = [
            (self.dir.bench_txt(), text.clone().into_bytes()),
            (
                self.dir.bench_json(),
                format!("{:#}\n", to_json(&results)).into_bytes(),
            ),
        ];
        for (p, bytes) in files {
            write_atomic(&p, &bytes).map_err(crate::evolve::error::io_err(&p))?;
        }
        Ok(text)
    }

    fn contender(&self, name: &str, tree: &crate::tree::Tree) -> Contender {
        let e = Expr::from_tree(&self.grammar, tree);
        Contender::Tree {
            name: name.to_string(),
            program: expr::lower(&e),
            expr: Box::new(e),
            engine: self.exp.engine,
        }
    }
}

fn bench_err(e: crate::bench::BenchError) -> EvolveError {
    EvolveError::Bench(e.to_string())
}
