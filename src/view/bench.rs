//! The bench page (`gpc bench ... --html`): per suite and contender, one thumbnail per map
//! (the trajectory from the bench's own trace), failures first; a bounded number of episodes
//! (failures first, then a few successes) are replayed and embedded in full, trees with the
//! recording interpreter, so that a thumbnail opens its episode.

use super::budget;
use super::data::{num, ControllerRecord, EpisodeData, EpisodeRecord, Laser, MapRecord};
use super::page::{Kind, Page};
use super::record::{finish, ControllerView, Recorder, Recording};
use super::run::same_path;
use super::sections::{BenchRecord, ContenderRecord, SuiteRecord, ThumbOutcome, ThumbRecord};
use super::ViewError;
use crate::bench::stats::{OutcomeKind, Rate};
use crate::bench::{BenchConfig, Contender, ContenderResult, Suite, SuiteResult};
use crate::sim::{Episode, EpisodeConfig, Sim, TraceRow};
use rayon::prelude::*;

/// Failures of each contender on each suite whose episodes are embedded in full.
pub const FULL_FAILURES: usize = 5;
/// Successes of each contender on each suite embedded in full.
pub const FULL_SUCCESSES: usize = 1;
/// Scans embedded per episode at most: a longer episode has the scan of every n-th step.
pub const SCAN_ROWS: usize = 300;
/// Bytes of scans (before base64) a page embeds at most; the episodes past it keep their
/// per-step series and branches but not the laser. Episodes are served in turn: every
/// contender's first failure, then every second one, and so on.
pub const SCAN_BUDGET: usize = 4 << 20;
/// Points of a thumbnail's trajectory at most.
const THUMB_POINTS: usize = 120;

fn kind_order(k: OutcomeKind) -> u8 {
    match k {
        OutcomeKind::Collision => 0,
        OutcomeKind::Timeout => 1,
        OutcomeKind::Success => 2,
    }
}

fn kind_name(k: OutcomeKind) -> &'static str {
    match k {
        OutcomeKind::Collision => "collision",
        OutcomeKind::Timeout => "timeout",
        OutcomeKind::Success => "success",
    }
}

/// The maps of one contender's results in thumbnail order: collisions, timeouts, successes,
/// each in suite order.
fn order(c: &ContenderResult) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..c.maps.len()).collect();
    idx.sort_by_key(|&i| (kind_order(c.maps[i].outcome.kind()), i));
    idx
}

/// Which maps of a contender are embedded in full.
fn chosen(c: &ContenderResult) -> Vec<usize> {
    let (mut fails, mut wins) = (0, 0);
    order(c)
        .into_iter()
        .filter(|&i| {
            if c.maps[i].outcome.success() {
                wins += 1;
                wins <= FULL_SUCCESSES
            } else {
                fails += 1;
                fails <= FULL_FAILURES
            }
        })
        .collect()
}

/// A contender's view: the expression for a tree, opaque otherwise.
fn view_of(c: &Contender) -> ControllerView {
    match c {
        Contender::Tree { name, expr, .. } => ControllerView::of_expr(name, expr),
        other => ControllerView::opaque(other.name()),
    }
}

/// Replays one bench episode with a recording controller: the bench's settings, every beam
/// cast for the picture.
fn replay(
    c: &Contender,
    suite: &Suite,
    map: usize,
    cfg: &EpisodeConfig,
    scan_stride: usize,
) -> Result<(Episode, Recording), ViewError> {
    let m = &suite.maps[map];
    let rec = match c {
        Contender::Tree { expr, .. } => Recorder::interpreting(expr),
        other => Recorder::wrapping(other.controller(&m.robot, cfg.steps())?),
    };
    let mut rec = rec.thinning_scans(scan_stride);
    let ep = Sim::new(m, &m.robot).run(&mut rec, cfg);
    let mut r = rec.into_recordings().pop().unwrap_or_default();
    finish(m, &ep, &mut r);
    Ok((ep, r))
}

/// A trajectory thinned to at most [`THUMB_POINTS`] points (the last always kept), as flat
/// `[x0, y0, x1, y1, ...]` in centimetres' precision.
fn thumb_path(trace: &[TraceRow]) -> Vec<Option<f64>> {
    let step = trace.len().div_ceil(THUMB_POINTS).max(1);
    let mut out = Vec::new();
    for (i, r) in trace.iter().enumerate() {
        if i % step == 0 || i + 1 == trace.len() {
            out.push(num(r.x, 3));
            out.push(num(r.y, 3));
        }
    }
    out
}

fn rate(r: &Rate) -> String {
    format!(
        "{:.1}% [{:.1}, {:.1}]",
        100.0 * r.rate,
        100.0 * r.ci95.0,
        100.0 * r.ci95.1
    )
}

fn summary(c: &ContenderResult) -> String {
    let s = &c.summary;
    let mut t = format!(
        "success {}, collision {}, timeout {} ({} maps)",
        rate(&s.success),
        rate(&s.collision),
        rate(&s.timeout),
        s.n
    );
    if let Some(x) = s.mean_score {
        t.push_str(&format!(", BARN score {x:.3}"));
    }
    t
}

/// One episode to embed in full: where it is, whether its laser fits, its replay.
struct Full {
    suite: usize,
    contender: usize,
    map: usize,
    laser: Laser,
    episode: Episode,
    recording: Recording,
}

/// One episode chosen for embedding, with what its page budget allows.
struct Job {
    suite: usize,
    contender: usize,
    map: usize,
    rank: usize,
    /// The scan stride of its recording.
    stride: usize,
    laser: Laser,
}

/// The chosen episodes that fit the page, decided from the bench's own traces before
/// anything is replayed: episodes are served in turn (every contender's first failure, then
/// every second one, ...) while their per-step data fits [`budget::MAX_PAGE_CELLS`] and their
/// scans [`SCAN_BUDGET`]. Returns them and how many chosen ones did not fit.
fn plan(results: &[SuiteResult], views: &[ControllerView]) -> (Vec<Job>, usize) {
    let mut chosen_all = Vec::new();
    for (si, r) in results.iter().enumerate() {
        for (ci, res) in r.contenders.iter().enumerate() {
            for (rank, map) in chosen(res).into_iter().enumerate() {
                let rows = res.maps[map].trace.as_ref().map_or(0, Vec::len);
                chosen_all.push((rank, si, ci, map, rows));
            }
        }
    }
    chosen_all.sort_unstable();
    let (mut cells, mut scan_bytes, mut left_out) = (0, 0, 0);
    let mut jobs = Vec::new();
    for (rank, si, ci, map, rows) in chosen_all {
        let c = budget::cells(rows, views[ci].conditionals.len());
        if cells + c > budget::MAX_PAGE_CELLS {
            left_out += 1;
            continue;
        }
        cells += c;
        let stride = budget::scan_stride(rows, SCAN_ROWS);
        let bytes = rows.div_ceil(stride) * crate::inputs::SCAN_BEAMS * 2;
        let laser = if scan_bytes + bytes <= SCAN_BUDGET {
            scan_bytes += bytes;
            Laser::Embedded
        } else {
            Laser::LeftOut
        };
        jobs.push(Job {
            suite: si,
            contender: ci,
            map,
            rank,
            stride,
            laser,
        });
    }
    // The page lists them by suite, contender and rank.
    jobs.sort_unstable_by_key(|j| (j.suite, j.contender, j.rank));
    (jobs, left_out)
}

/// Replays the planned episodes, in parallel.
fn replay_planned(
    jobs: &[Job],
    results: &[SuiteResult],
    suites: &[Suite],
    contenders: &[Contender],
) -> Result<Vec<Full>, ViewError> {
    jobs.par_iter()
        .map(|j| {
            // Each suite as it was run (its episode length may be its own).
            let episode = EpisodeConfig {
                trace: true,
                scan_all: true,
                ..results[j.suite]
                    .config
                    .episode_on(&suites[j.suite].maps[j.map])
            };
            let (ep, rec) = replay(
                &contenders[j.contender],
                &suites[j.suite],
                j.map,
                &episode,
                j.stride,
            )?;
            Ok(Full {
                suite: j.suite,
                contender: j.contender,
                map: j.map,
                laser: j.laser,
                episode: ep,
                recording: rec,
            })
        })
        .collect()
}

/// The bench page of `results` (one per suite, in `suites`' order, run with `cfg`, which must
/// have kept the traces) for `contenders`.
pub fn bench_page(
    results: &[SuiteResult],
    suites: &[Suite],
    contenders: &[Contender],
    cfg: &BenchConfig,
) -> Result<Page, ViewError> {
    let mut page = Page::new(Kind::Bench, "gpc bench");
    let views: Vec<ControllerView> = contenders.iter().map(view_of).collect();
    page.controllers = views.iter().map(ControllerRecord::of).collect();
    let (jobs, left_out) = plan(results, &views);
    let full = replay_planned(&jobs, results, suites, contenders)?;
    let mut map0 = Vec::new();
    for suite in suites {
        map0.push(page.maps.len());
        page.maps.extend(suite.maps.iter().map(MapRecord::of));
    }
    // embedded[suite][contender][map]: the episode's index in the page.
    let mut embedded: Vec<Vec<Vec<Option<usize>>>> = results
        .iter()
        .map(|r| {
            r.contenders
                .iter()
                .map(|c| vec![None; c.maps.len()])
                .collect()
        })
        .collect();
    let mut disagree = Vec::new();
    let mut without_scan = 0;
    for f in &full {
        let res = &results[f.suite].contenders[f.contender];
        let m = &res.maps[f.map];
        if !same_path(f.episode.trace.as_deref(), m.trace.as_deref()) {
            disagree.push(format!("{} on {}", res.name, m.map));
        }
        without_scan += usize::from(f.laser == Laser::LeftOut);
        embedded[f.suite][f.contender][f.map] = Some(page.episodes.len());
        page.episodes.push(EpisodeRecord::of(&EpisodeData {
            title: format!("{} on {}", res.name, m.map),
            map: map0[f.suite] + f.map,
            controller: f.contender,
            dt: cfg.dt,
            episode: &f.episode,
            recording: Some(&f.recording),
            laser: f.laser,
            conditionals: views[f.contender].conditionals.len(),
        }));
    }
    let out_suites: Vec<SuiteRecord> = results
        .iter()
        .zip(suites)
        .enumerate()
        .map(|(si, (r, suite))| suite_record(r, suite, map0[si], &embedded[si]))
        .collect();
    page.notes.push(format!(
        "{} suite(s), {} controller(s); episodes end at the first contact. Embedded episodes \
         were replayed (trees with the reference interpreter, to record branches){}.",
        suites.len(),
        contenders.len(),
        if without_scan > 0 {
            format!(
                "; {without_scan} of them without the laser, to keep the page under \
                 {} MB of scans",
                SCAN_BUDGET >> 20
            )
        } else {
            String::new()
        }
    ));
    if left_out > 0 {
        page.notes.push(format!(
            "{left_out} more chosen episode(s) open as their trajectory only: the page holds \
             at most {} cells of per-step data.",
            budget::MAX_PAGE_CELLS
        ));
    }
    if !disagree.is_empty() {
        page.notes.push(format!(
            "WARNING: the replay drove another trajectory than the bench for {}: a controller \
             is not deterministic, or the engines disagree.",
            disagree.join(", ")
        ));
    }
    page.bench = Some(BenchRecord { suites: out_suites });
    Ok(page)
}

/// A suite's section: per contender its summary and thumbnails, failures first.
fn suite_record(
    r: &SuiteResult,
    suite: &Suite,
    map0: usize,
    embedded: &[Vec<Option<usize>>],
) -> SuiteRecord {
    let contenders = r
        .contenders
        .iter()
        .zip(embedded)
        .map(|(res, emb)| ContenderRecord {
            items: order(res)
                .into_iter()
                .map(|i| thumb(res, i, map0 + i, emb[i]))
                .collect(),
            name: res.name.clone(),
            summary: summary(res),
        })
        .collect();
    SuiteRecord {
        contenders,
        maps: suite.maps.len(),
        name: r.suite.clone(),
        note: format!(
            "Thumbnails: failures first (red: collision, orange: timeout, green: success). \
             Embedded in full (framed: per-step data, laser and branches): up to \
             {FULL_FAILURES} failures and {FULL_SUCCESSES} success(es) per controller; the \
             others open as their trajectory only."
        ),
        time_limit: r.config.time_limit,
    }
}

/// One thumbnail: outcome, caption, the thinned trajectory, the embedded episode if any.
fn thumb(c: &ContenderResult, i: usize, map: usize, episode: Option<usize>) -> ThumbRecord {
    let m = &c.maps[i];
    let o = &m.outcome;
    let label = match o.kind() {
        OutcomeKind::Success => format!("{}: goal {:.1} s", m.map, o.time),
        OutcomeKind::Collision => format!("{}: hit at {:.1} s", m.map, o.time),
        OutcomeKind::Timeout => format!("{}: timeout, {:.2} m", m.map, m.final_distance),
    };
    let trace = m.trace.as_deref().unwrap_or(&[]);
    ThumbRecord {
        episode,
        kind: kind_name(o.kind()),
        label,
        map,
        outcome: ThumbOutcome {
            collision_points: Vec::new(),
            collisions: u32::from(o.collided),
            final_distance: num(m.final_distance, 4),
            reached: o.reached,
            time_to_goal: o.reached.then_some(o.time),
        },
        path: thumb_path(trace),
        time: o.time,
    }
}
