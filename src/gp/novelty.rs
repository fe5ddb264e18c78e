//! Novelty–fitness selection: novelty search (Lehman & Stanley 2011) combined with the
//! objective, so that a behaviour no one has shown yet is worth breeding from even while its
//! fitness is poor: the way out of a trap first leads away from the goal, which a fitness
//! that rewards getting closer punishes.
//!
//! An individual's behaviour is a [`Behaviour`] descriptor of its episodes (how far it got,
//! how far it wandered, how often it reached the goal or touched something). Its novelty is
//! the mean distance to its `k` nearest neighbours among the rest of the population and an
//! archive of past behaviours; each generation the most novel individuals' behaviours join the
//! archive. Parents are drawn by tournament over a blend of the two ranks:
//! `(1 − weight) · fitness rank + weight · novelty rank`, each rank scaled to [0, 1].

use crate::fitness::EpisodeSummary;

/// Numbers in a behaviour descriptor.
pub const BEHAVIOUR_LEN: usize = 4;

/// The defaults of `[selection] kind = "novelty"` (`SelectionMethod::Novelty`): tournaments of
/// 4 over the blend, 15 neighbours, half novelty, 3 behaviours archived a generation.
pub const DEFAULT_SIZE: usize = 4;
pub const DEFAULT_K: usize = 15;
pub const DEFAULT_WEIGHT: f64 = 0.5;
pub const DEFAULT_ARCHIVE_ADD: usize = 3;

/// What an individual did, over its episodes, each part in [0, 1]: the mean progress towards
/// the goal (`1 − final distance / start distance`, clamped to [0, 1]), the mean path length
/// over four times the start distance (clamped: a robot circling in a pocket wanders far), the
/// share of episodes that reached the goal, and the share with a contact.
pub type Behaviour = [f64; BEHAVIOUR_LEN];

/// The behaviour of these episodes (all zeros for none).
pub fn behaviour(episodes: &[EpisodeSummary]) -> Behaviour {
    let n = episodes.len().max(1) as f64;
    let mut b = [0.0; BEHAVIOUR_LEN];
    for e in episodes {
        let start = e.start_distance.max(1e-3);
        let progress = 1.0 - e.final_distance / start;
        let wander = e.path_length / (4.0 * start);
        let parts = [
            progress,
            wander,
            f64::from(u8::from(e.reached)),
            f64::from(u8::from(e.collisions > 0)),
        ];
        for (s, x) in b.iter_mut().zip(parts) {
            *s += if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
        }
    }
    b.map(|s| s / n)
}

fn distance(a: &Behaviour, b: &Behaviour) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Each individual's novelty: the mean distance to its `k` nearest neighbours among the other
/// individuals and the archive (fewer when there are fewer; 0 when there are none).
pub fn novelty(population: &[Behaviour], archive: &[Behaviour], k: usize) -> Vec<f64> {
    let mut d = Vec::with_capacity(population.len() + archive.len());
    population
        .iter()
        .enumerate()
        .map(|(i, b)| {
            d.clear();
            d.extend(
                population
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, o)| distance(b, o)),
            );
            d.extend(archive.iter().map(|o| distance(b, o)));
            let k = k.min(d.len());
            if k == 0 {
                return 0.0;
            }
            d.select_nth_unstable_by(k - 1, f64::total_cmp);
            d[..k].iter().sum::<f64>() / k as f64
        })
        .collect()
}

/// Ranks scaled to [0, 1] (the largest value 1; ties share the lower rank; one value: 1).
fn ranks(values: &[f64]) -> Vec<f64> {
    let n = values.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
    let mut r = vec![1.0; n];
    if n < 2 {
        return r;
    }
    let mut start = 0;
    for pos in 1..=n {
        if pos == n || values[order[pos]] != values[order[start]] {
            for &i in &order[start..pos] {
                r[i] = start as f64 / (n - 1) as f64;
            }
            start = pos;
        }
    }
    r
}

/// The blended goodness selection draws from: `(1 − weight)` of the fitness rank (`good`:
/// larger is better) and `weight` of the novelty rank.
pub fn blend(good: &[f64], novelty: &[f64], weight: f64) -> Vec<f64> {
    ranks(good)
        .into_iter()
        .zip(ranks(novelty))
        .map(|(f, n)| (1.0 - weight) * f + weight * n)
        .collect()
}

/// The indices of the `n` most novel individuals, most novel first (ties: the lower index).
pub fn most_novel(novelty: &[f64], n: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..novelty.len()).collect();
    idx.sort_by(|&a, &b| novelty[b].total_cmp(&novelty[a]).then(a.cmp(&b)));
    idx.truncate(n);
    idx
}

/// The archives (one per island) as CSV: `island,generation,progress,wander,reached,collided`,
/// one row per behaviour in the order it joined; `generation` is the population it came from
/// (`archive_add` join a generation).
pub fn archive_csv(archives: &[&[Behaviour]], archive_add: usize) -> String {
    let mut s = String::from("island,generation,progress,wander,reached,collided\n");
    for (island, a) in archives.iter().enumerate() {
        for (i, b) in a.iter().enumerate() {
            let g = i / archive_add.max(1);
            let parts: Vec<String> = b.iter().map(|x| format!("{x}")).collect();
            s.push_str(&format!("{island},{g},{}\n", parts.join(",")));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(final_distance: f64, path: f64, reached: bool, collisions: u32) -> EpisodeSummary {
        EpisodeSummary {
            reached,
            time: 10.0,
            time_limit: 100.0,
            final_distance,
            d_max: 10.0,
            start_distance: 5.0,
            steps: 100,
            near_020: 0,
            near_030: 0,
            near_045: 0,
            collisions,
            contact_steps: 0,
            path_length: path,
            min_clearance: 0.3,
        }
    }

    #[test]
    fn behaviours_average_their_clamped_parts() {
        let b = behaviour(&[ep(0.0, 5.0, true, 0), ep(10.0, 40.0, false, 2)]);
        // Progress 1 and −1 (clamped to 0), wander 0.25 and 2 (clamped to 1).
        assert_eq!(b, [0.5, 0.625, 0.5, 0.5]);
        assert_eq!(behaviour(&[]), [0.0; 4]);
        assert_eq!(behaviour(&[ep(f64::NAN, 1.0, false, 0)])[0], 0.0);
    }

    #[test]
    fn novelty_is_the_mean_distance_to_the_nearest() {
        let pop = [[0.0; 4], [0.1, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]];
        let n = novelty(&pop, &[], 1);
        assert!((n[0] - 0.1).abs() < 1e-12 && (n[1] - 0.1).abs() < 1e-12);
        assert!((n[2] - 0.9).abs() < 1e-12);
        // The archive counts as neighbours; k past what there is averages all.
        let n = novelty(&pop[..1], &[[0.0, 0.0, 0.0, 0.5]], 5);
        assert_eq!(n, vec![0.5]);
        assert_eq!(novelty(&pop[..1], &[], 3), vec![0.0]);
    }

    #[test]
    fn the_blend_mixes_ranks_and_the_archive_takes_the_most_novel() {
        assert_eq!(ranks(&[3.0, 1.0, 2.0, 1.0]), vec![1.0, 0.0, 2.0 / 3.0, 0.0]);
        let b = blend(&[3.0, 1.0, 2.0], &[0.0, 5.0, 1.0], 0.5);
        assert_eq!(b, vec![0.5, 0.5, 0.5]);
        assert_eq!(blend(&[3.0, 1.0], &[0.0, 5.0], 0.0), vec![1.0, 0.0]);
        assert_eq!(most_novel(&[0.2, 0.9, 0.2, 0.5], 3), vec![1, 3, 0]);
    }
}
