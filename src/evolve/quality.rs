//! The search-quality curve of a run (`quality.csv`): how well the search's answer of each
//! sampled generation does on the validation suites, against the episodes spent to find it.
//! The answer of a generation is its best tree (history.jsonl); the curves of several seeds of
//! one method give its median and spread at equal budgets (`gpc report --quality-plot`).

use crate::gp::stats::median;
use crate::render::MethodCurve;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One generation's best on one validation suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QualityRow {
    pub generation: u64,
    /// The training budget spent through this generation: population × maps per tree ×
    /// (generation + 1), the same for every method at the same settings.
    pub episodes: u64,
    /// Trees simulated through this generation (the cache answers the rest).
    pub evaluations: u64,
    pub suite: String,
    pub maps: usize,
    pub successes: usize,
}

impl QualityRow {
    pub const CSV_HEADER: &'static str =
        "generation,episodes,evaluations,suite,maps,successes,rate";

    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{:.4}",
            self.generation,
            self.episodes,
            self.evaluations,
            self.suite.replace(',', ";"),
            self.maps,
            self.successes,
            self.rate()
        )
    }

    /// Successes over maps (0 for an empty suite).
    pub fn rate(&self) -> f64 {
        self.successes as f64 / self.maps.max(1) as f64
    }
}

/// The whole file's text.
pub fn to_csv(rows: &[QualityRow]) -> String {
    let mut s = String::from(QualityRow::CSV_HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&r.csv_row());
        s.push('\n');
    }
    s
}

/// Reads `quality.csv` text; the first bad line's error as `path:line: message`.
pub fn parse(text: &str, path: &Path) -> Result<Vec<QualityRow>, String> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == QualityRow::CSV_HEADER => {}
        _ => {
            return Err(format!(
                "{}:1: not a quality file (its header is `{}`)",
                path.display(),
                QualityRow::CSV_HEADER
            ))
        }
    }
    let mut rows = Vec::new();
    for (i, line) in lines.filter(|(_, l)| !l.trim().is_empty()) {
        let bad = |what: &str| format!("{}:{}: {what}: `{line}`", path.display(), i + 1);
        let c: Vec<&str> = line.split(',').collect();
        if c.len() != 7 {
            return Err(bad("expected 7 fields"));
        }
        let int = |k: usize| c[k].trim().parse::<u64>().map_err(|_| bad("not a count"));
        rows.push(QualityRow {
            generation: int(0)?,
            episodes: int(1)?,
            evaluations: int(2)?,
            suite: c[3].to_string(),
            maps: int(4)? as usize,
            successes: int(5)? as usize,
        });
    }
    Ok(rows)
}

/// A run's `quality.csv` at `path`, `None` when there is none; a file that does not read is
/// an error naming it (and the line, as [`parse`]).
pub fn read(path: &Path) -> Result<Option<Vec<QualityRow>>, String> {
    match std::fs::read_to_string(path) {
        Ok(text) => parse(&text, path).map(Some),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("{}: {e}", path.display())),
    }
}

/// The generations a curve samples: every `every`-th from 0, and the last.
pub fn sampled(last: u64, every: u64) -> Vec<u64> {
    let mut g: Vec<u64> = (0..=last).step_by(every.max(1) as usize).collect();
    if g.last() != Some(&last) {
        g.push(last);
    }
    g
}

/// One sampled generation's success over all validation suites together.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pooled {
    pub generation: u64,
    /// Training episodes spent through the generation.
    pub episodes: u64,
    /// Successes over maps, all suites counted together.
    pub rate: f64,
}

/// Each sampled generation's [`Pooled`] success, in generation order.
pub fn pooled(rows: &[QualityRow]) -> Vec<Pooled> {
    let mut by_gen: std::collections::BTreeMap<u64, (u64, usize, usize)> = Default::default();
    for r in rows {
        let e = by_gen.entry(r.generation).or_insert((r.episodes, 0, 0));
        e.1 += r.successes;
        e.2 += r.maps;
    }
    by_gen
        .into_iter()
        .map(|(generation, (episodes, s, m))| Pooled {
            generation,
            episodes,
            rate: s as f64 / m.max(1) as f64,
        })
        .collect()
}

/// The curve of one method over its seeds' runs (each run's [`pooled`] points): at every
/// generation all of them sampled, the median, lowest and highest success.
pub fn method_curve(label: &str, runs: &[Vec<Pooled>]) -> MethodCurve {
    let first = runs.first().map(Vec::as_slice).unwrap_or_default();
    let points = first
        .iter()
        .filter_map(
            |&Pooled {
                 generation: g,
                 episodes,
                 ..
             }| {
                let mut at: Vec<f64> = runs
                    .iter()
                    .map(|r| r.iter().find(|p| p.generation == g).map(|p| p.rate))
                    .collect::<Option<_>>()?;
                let mid = median(&mut at);
                Some((episodes, mid, at[0], at[at.len() - 1]))
            },
        )
        .collect();
    MethodCurve {
        label: label.to_string(),
        seeds: runs.len(),
        points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(generation: u64, suite: &str, successes: usize) -> QualityRow {
        QualityRow {
            generation,
            episodes: 3600 * (generation + 1),
            evaluations: 290 * (generation + 1),
            suite: suite.into(),
            maps: 50,
            successes,
        }
    }

    #[test]
    fn rows_round_trip_and_bad_lines_are_placed() {
        let rows = vec![row(0, "barn-val", 7), row(5, "gen:kind=mixed,n=100", 30)];
        let text = to_csv(&rows);
        let back = parse(&text, Path::new("q.csv")).unwrap();
        assert_eq!(back[0], rows[0]);
        assert_eq!(back[1].suite, "gen:kind=mixed;n=100");
        assert_eq!(back[1].rate(), 0.6);
        let err = parse(&text.replace("3600,", "x,"), Path::new("q.csv")).unwrap_err();
        assert!(err.starts_with("q.csv:2: not a count"), "{err}");
        assert!(parse("a,b\n", Path::new("q.csv"))
            .unwrap_err()
            .contains("q.csv:1"));
    }

    fn points(p: &[(u64, u64, f64)]) -> Vec<Pooled> {
        p.iter()
            .map(|&(generation, episodes, rate)| Pooled {
                generation,
                episodes,
                rate,
            })
            .collect()
    }

    #[test]
    fn samples_include_the_last_generation_and_pool_the_suites() {
        assert_eq!(sampled(20, 5), vec![0, 5, 10, 15, 20]);
        assert_eq!(sampled(7, 5), vec![0, 5, 7]);
        assert_eq!(sampled(0, 5), vec![0]);
        let p = pooled(&[row(5, "a", 10), row(0, "a", 5), row(5, "b", 40)]);
        assert_eq!(p, points(&[(0, 3600, 0.1), (5, 21600, 0.5)]));
    }

    #[test]
    fn a_method_curve_is_the_median_and_range_over_seeds() {
        let runs = vec![
            points(&[(0, 10, 0.1), (5, 60, 0.5)]),
            points(&[(0, 10, 0.3), (5, 60, 0.9)]),
            points(&[(0, 10, 0.2), (5, 60, 0.4), (9, 100, 0.6)]),
        ];
        let c = method_curve("m", &runs);
        assert_eq!(c.seeds, 3);
        assert_eq!(c.points, vec![(10, 0.2, 0.1, 0.3), (60, 0.5, 0.4, 0.9)]);
        let c = method_curve("m", &runs[..2]);
        assert_eq!(c.points[0], (10, 0.2, 0.1, 0.3));
    }
}
