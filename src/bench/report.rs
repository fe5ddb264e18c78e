//! Benchmark results for people and programs: the summary table (one row per contender), the
//! per-map table, JSON, and the contact sheet (small trajectory panels, failures first).

use super::runner::{ContenderResult, SuiteResult};
use super::stats::{OutcomeKind, Rate};
use super::BenchError;
use crate::render::{self, Layout, Panel};
use crate::sim::Map;
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;

fn pct(r: &Rate) -> String {
    format!(
        "{:5.1}% [{:4.1}, {:5.1}]",
        100.0 * r.rate,
        100.0 * r.ci95.0,
        100.0 * r.ci95.1
    )
}

fn opt(x: Option<f64>, unit: &str, digits: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.digits$}{unit}"))
}

/// The summary: one row per contender, rates with their 95 % Wilson intervals.
pub fn summary_table(r: &SuiteResult) -> String {
    let w = r
        .contenders
        .iter()
        .map(|c| c.name.chars().count())
        .max()
        .unwrap_or(10)
        .max(10);
    let mut s = format!(
        "suite {} ({} maps, {} s episodes)\n",
        r.suite,
        r.optimal_times.len(),
        r.config.time_limit
    );
    let _ = writeln!(
        s,
        "{:<w$}  {:<21}  {:<21}  {:<21}  {:>7}  {:>7}  {:>9}  {:>6}",
        "controller",
        "success [95% CI]",
        "collision",
        "timeout",
        "time",
        "path",
        "clearance",
        "BARN"
    );
    for c in &r.contenders {
        let m = &c.summary;
        let _ = writeln!(
            s,
            "{:<w$}  {:<21}  {:<21}  {:<21}  {:>7}  {:>7}  {:>9}  {:>6}",
            c.name,
            pct(&m.success),
            pct(&m.collision),
            pct(&m.timeout),
            opt(m.mean_success_time, " s", 1),
            opt(c.mean_success_path(), " m", 1),
            opt(c.mean_min_clearance(), " m", 3),
            opt(m.mean_score, "", 3),
        );
    }
    s
}

fn kind_name(k: OutcomeKind) -> &'static str {
    match k {
        OutcomeKind::Success => "success",
        OutcomeKind::Collision => "collision",
        OutcomeKind::Timeout => "timeout",
    }
}

/// One row per map and contender.
/// One line per episode whose controller failed (`CONTROLLER on MAP: why`), for the notes.
pub fn controller_errors(r: &SuiteResult) -> Vec<String> {
    r.contenders
        .iter()
        .flat_map(|c| {
            c.maps.iter().filter_map(|m| {
                let why = m.controller_error.as_deref()?;
                Some(format!(
                    "{} on {}: {why}; the episode counts as a failure",
                    c.name, m.map
                ))
            })
        })
        .collect()
}

pub fn per_map_table(r: &SuiteResult) -> String {
    let mut s = format!(
        "{:<24} {:<16} {:<9} {:>7} {:>7} {:>9} {:>7} {:>6}\n",
        "map", "controller", "outcome", "time", "path", "clearance", "OT", "BARN"
    );
    for (i, ot) in r.optimal_times.iter().enumerate() {
        for c in &r.contenders {
            let m = &c.maps[i];
            let _ = writeln!(
                s,
                "{:<24} {:<16} {:<9} {:>7.1} {:>7.2} {:>9.3} {:>7} {:>6}",
                m.map,
                c.name,
                kind_name(m.outcome.kind()),
                m.outcome.time,
                m.path_length,
                m.min_clearance.max(0.0),
                opt(*ot, "", 1),
                opt(m.outcome.score(), "", 3),
            );
        }
    }
    s
}

fn rate_json(r: &Rate) -> serde_json::Value {
    json!({ "count": r.count, "rate": r.rate, "ci95": [r.ci95.0, r.ci95.1] })
}

fn contender_json(c: &ContenderResult, ots: &[Option<f64>]) -> serde_json::Value {
    let m = &c.summary;
    let maps: Vec<serde_json::Value> = c
        .maps
        .iter()
        .zip(ots)
        .map(|(e, ot)| {
            let mut m = json!({
                "map": e.map,
                "outcome": kind_name(e.outcome.kind()),
                "reached": e.outcome.reached,
                "collided": e.outcome.collided,
                "time": e.outcome.time,
                "path_length": e.path_length,
                "min_clearance": e.min_clearance,
                "final_distance": e.final_distance,
                "optimal_time": ot,
                "barn_score": e.outcome.score(),
            });
            if let Some(why) = &e.controller_error {
                m["controller_error"] = json!(why);
            }
            m
        })
        .collect();
    json!({
        "controller": c.name,
        "episodes": m.n,
        "success": rate_json(&m.success),
        "collision": rate_json(&m.collision),
        "timeout": rate_json(&m.timeout),
        "mean_success_time": m.mean_success_time,
        "mean_success_path": c.mean_success_path(),
        "mean_min_clearance": c.mean_min_clearance(),
        "mean_barn_score": m.mean_score,
        "maps": maps,
    })
}

/// Everything as JSON: per suite, per contender, the summary and every episode.
pub fn to_json(results: &[SuiteResult]) -> serde_json::Value {
    let suites: Vec<serde_json::Value> = results
        .iter()
        .map(|r| {
            let mut suite = json!({
                "suite": r.suite,
                "time_limit": r.config.time_limit,
                "dt": r.config.dt,
                "maps": r.optimal_times.len(),
                "controllers": r.contenders.iter()
                    .map(|c| contender_json(c, &r.optimal_times))
                    .collect::<Vec<_>>(),
            });
            // Only noisy benches say so: an exact bench's JSON is what it always was.
            if let Some(n) = &r.config.noise {
                suite["noise"] = serde_json::to_value(n).unwrap_or_default();
            }
            suite
        })
        .collect();
    json!({ "written_by": crate::files::tree_file::gpc_version(), "suites": suites })
}

/// The most panels a contact sheet shows (failures first); the rest are counted in its
/// caption.
pub const MAX_PANELS: usize = 120;

/// A contact sheet of the episodes of `r` on `maps` (the suite's maps, in order): failures
/// first, each panel titled with the map, the contender (when there are several) and the
/// outcome. Needs the traces (`BenchConfig::traces`).
pub fn contact_sheet(
    r: &SuiteResult,
    maps: &[Map],
    svg: Option<&Path>,
    png: Option<&Path>,
) -> Result<(), BenchError> {
    let several = r.contenders.len() > 1;
    let mut items: Vec<(usize, &ContenderResult, usize)> = Vec::new();
    for c in &r.contenders {
        for i in 0..maps.len() {
            let order = match c.maps[i].outcome.kind() {
                OutcomeKind::Collision => 0,
                OutcomeKind::Timeout => 1,
                OutcomeKind::Success => 2,
            };
            items.push((order, c, i));
        }
    }
    items.sort_by_key(|(order, _, i)| (*order, *i));
    items.truncate(MAX_PANELS);
    let titles: Vec<String> = items
        .iter()
        .map(|(_, c, i)| {
            let m = &c.maps[*i];
            let who = if several {
                format!(" {}", c.name)
            } else {
                String::new()
            };
            let what = match m.outcome.kind() {
                OutcomeKind::Success => format!("goal {:.0} s", m.outcome.time),
                OutcomeKind::Collision => format!("hit at {:.0} s", m.outcome.time),
                OutcomeKind::Timeout => format!("timeout {:.1} m", m.final_distance),
            };
            format!("{}{who}: {what}", m.map)
        })
        .collect();
    let panels: Vec<Panel> = items
        .iter()
        .zip(&titles)
        .map(|((_, c, i), t)| Panel {
            map: &maps[*i],
            trace: c.maps[*i].trace.as_deref(),
            title: t,
        })
        .collect();
    let layout = Layout::sheet(10);
    if let Some(p) = svg {
        render::write_svg_with(p, &panels, &layout)?;
    }
    if let Some(p) = png {
        render::write_png_with(p, &panels, &layout)?;
    }
    Ok(())
}
