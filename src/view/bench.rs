//! The bench page (`gpc bench ... --html`): per suite and contender, one thumbnail per map
//! (the trajectory from the bench's own trace), failures first; a bounded number of episodes
//! (failures first, then a few successes) are replayed and embedded in full, trees with the
//! recording interpreter, so that a thumbnail opens its episode.

use super::data::{controller_json, episode_json, map_json, num, EpisodeData};
use super::page::{Kind, Page};
use super::record::{finish, ControllerView, Recorder, Recording};
use super::run::same_path;
use super::ViewError;
use crate::bench::stats::{OutcomeKind, Rate};
use crate::bench::{BenchConfig, Contender, ContenderResult, Suite, SuiteResult};
use crate::sim::{Episode, EpisodeConfig, Sim, TraceRow};
use rayon::prelude::*;
use serde_json::{json, Value};

/// Failures of each contender on each suite whose episodes are embedded in full.
pub const FULL_FAILURES: usize = 6;
/// Successes of each contender on each suite embedded in full.
pub const FULL_SUCCESSES: usize = 2;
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
) -> Result<(Episode, Recording), ViewError> {
    let m = &suite.maps[map];
    let mut rec = match c {
        Contender::Tree { expr, .. } => Recorder::interpreting(expr),
        other => Recorder::wrapping(other.controller(&m.robot, cfg.steps())?),
    };
    let ep = Sim::new(m, &m.robot).run(&mut rec, cfg);
    let mut r = rec.into_recordings().pop().unwrap_or_default();
    finish(m, &ep, &mut r);
    Ok((ep, r))
}

/// A trajectory thinned to at most [`THUMB_POINTS`] points (the last always kept), as flat
/// `[x0, y0, x1, y1, ...]` in centimetres' precision.
fn thumb_path(trace: &[TraceRow]) -> Vec<Value> {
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
    page.controllers = views.iter().map(controller_json).collect();
    let episode = EpisodeConfig {
        trace: true,
        scan_all: true,
        ..cfg.episode()
    };
    let mut disagree = Vec::new();
    let mut out_suites = Vec::new();
    for (r, suite) in results.iter().zip(suites) {
        let map0 = page.maps.len();
        page.maps.extend(suite.maps.iter().map(map_json));
        let mut out_contenders = Vec::new();
        for (ci, (c, res)) in contenders.iter().zip(&r.contenders).enumerate() {
            let pick = chosen(res);
            let replays = pick
                .par_iter()
                .map(|&i| replay(c, suite, i, &episode))
                .collect::<Result<Vec<_>, _>>()?;
            let mut embedded = vec![None; res.maps.len()];
            for (&i, (ep, rec)) in pick.iter().zip(&replays) {
                if !same_path(ep.trace.as_deref(), res.maps[i].trace.as_deref()) {
                    disagree.push(format!("{} on {}", res.name, res.maps[i].map));
                }
                embedded[i] = Some(page.episodes.len());
                page.episodes.push(episode_json(&EpisodeData {
                    title: format!("{} on {}", res.name, res.maps[i].map),
                    map: map0 + i,
                    controller: ci,
                    dt: cfg.dt,
                    episode: ep,
                    recording: Some(rec),
                    conditionals: views[ci].conditionals.len(),
                }));
            }
            let items: Vec<Value> = order(res)
                .into_iter()
                .map(|i| thumb(res, i, map0 + i, embedded[i]))
                .collect();
            out_contenders.push(json!({
                "name": res.name,
                "summary": summary(res),
                "items": items,
            }));
        }
        out_suites.push(json!({
            "name": r.suite,
            "maps": suite.maps.len(),
            "time_limit": cfg.time_limit,
            "note": format!(
                "Thumbnails: failures first (red: collision, orange: timeout, green: success). \
                 Embedded in full (framed, with laser and branches): up to {FULL_FAILURES} \
                 failures and {FULL_SUCCESSES} successes per controller; the others open as \
                 their trajectory only."
            ),
            "contenders": out_contenders,
        }));
    }
    page.notes.push(format!(
        "{} suite(s), {} controller(s); episodes end at the first contact. Embedded episodes \
         were replayed (trees with the reference interpreter, to record branches).",
        suites.len(),
        contenders.len()
    ));
    if !disagree.is_empty() {
        page.notes.push(format!(
            "WARNING: the replay drove another trajectory than the bench for {}: a controller \
             is not deterministic, or the engines disagree.",
            disagree.join(", ")
        ));
    }
    page.bench = Some(json!({ "suites": out_suites }));
    Ok(page)
}

/// One thumbnail: outcome, caption, the thinned trajectory, the embedded episode if any.
fn thumb(c: &ContenderResult, i: usize, map: usize, episode: Option<usize>) -> Value {
    let m = &c.maps[i];
    let o = &m.outcome;
    let label = match o.kind() {
        OutcomeKind::Success => format!("{}: goal {:.1} s", m.map, o.time),
        OutcomeKind::Collision => format!("{}: hit at {:.1} s", m.map, o.time),
        OutcomeKind::Timeout => format!("{}: timeout, {:.2} m", m.map, m.final_distance),
    };
    let trace = m.trace.as_deref().unwrap_or(&[]);
    json!({
        "map": map,
        "kind": kind_name(o.kind()),
        "label": label,
        "time": o.time,
        "path": thumb_path(trace),
        "episode": episode,
        "outcome": {
            "reached": o.reached,
            "time_to_goal": if o.reached { Some(o.time) } else { None },
            "collisions": u32::from(o.collided),
            "final_distance": num(m.final_distance, 4),
            "collision_points": [],
        },
    })
}
