//! How much a viewer page may hold. The bounds are checked before anything is simulated, from
//! the episode length and the number of maps, so that neither the page nor the memory that
//! makes it grows with `--time`: an episode past [`MAX_EPISODE_STEPS`] or a page past
//! [`MAX_PAGE_CELLS`] is refused with what to change, and the laser is thinned to
//! [`PAGE_SCAN_ROWS`] scans a page while it is recorded (`docs/viewer.md`, "Bounds").

use super::ViewError;
use crate::sim::EpisodeConfig;

/// Control steps one embedded episode may have: an hour at the default 0.1 s period.
pub const MAX_EPISODE_STEPS: usize = 36_000;
/// Cells of per-step data a page embeds at most (about 20 MB of JSON): per trace row, the
/// seven series and one per conditional of the controller.
pub const MAX_PAGE_CELLS: usize = 2_500_000;
/// Scans an episodes page embeds at most, over all its episodes (8 MB before base64): a
/// longer page has the scan of every n-th row.
pub const PAGE_SCAN_ROWS: usize = 6_000;
/// The per-row series every episode has (x, y, theta, wheel_l, wheel_r, laser_min, goal_dist).
const SERIES: usize = 7;

/// The cells of an episode of `rows` trace rows whose controller has `conditionals`.
pub fn cells(rows: usize, conditionals: usize) -> usize {
    rows.saturating_mul(SERIES + conditionals)
}

/// Trace rows of a full episode: one per control step and the final state.
pub fn rows(cfg: &EpisodeConfig) -> usize {
    cfg.steps().saturating_add(1)
}

/// Refuses an episode longer than [`MAX_EPISODE_STEPS`]; `hint` says how to shorten it.
pub fn check_episode(cfg: &EpisodeConfig, hint: &str) -> Result<(), ViewError> {
    let steps = cfg.steps();
    if steps <= MAX_EPISODE_STEPS {
        return Ok(());
    }
    Err(ViewError::TooLarge(format!(
        "episodes of {} s are {steps} control steps of {} s; a viewer page plays at most \
         {MAX_EPISODE_STEPS} steps an episode ({} s): {hint}",
        secs(cfg.time_limit),
        secs(cfg.dt),
        secs(MAX_EPISODE_STEPS as f64 * cfg.dt),
    )))
}

/// Checks a page of `episodes` full episodes of a controller with `conditionals` and returns
/// the stride of the scans it embeds (1: every row).
pub fn plan_episodes(
    episodes: usize,
    cfg: &EpisodeConfig,
    conditionals: usize,
    hint: &str,
) -> Result<usize, ViewError> {
    check_episode(cfg, hint)?;
    let rows = rows(cfg);
    let total = cells(rows, conditionals).saturating_mul(episodes);
    if total > MAX_PAGE_CELLS {
        let fit = (MAX_PAGE_CELLS / (episodes.max(1) * (SERIES + conditionals))).max(1) - 1;
        return Err(ViewError::TooLarge(format!(
            "{episodes} episodes of {rows} rows, with {conditionals} conditional(s) shown per \
             step, are {total} cells of per-step data; a viewer page holds at most \
             {MAX_PAGE_CELLS}: view fewer maps, or episodes of at most {} s",
            secs(fit as f64 * cfg.dt)
        )));
    }
    Ok(scan_stride(rows.saturating_mul(episodes), PAGE_SCAN_ROWS))
}

/// Seconds as a person writes them: at most three decimals, no trailing zeros.
fn secs(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The stride that keeps `rows` scans to at most `budget`.
pub fn scan_stride(rows: usize, budget: usize) -> usize {
    rows.div_ceil(budget.max(1)).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(time: f64) -> EpisodeConfig {
        EpisodeConfig {
            time_limit: time,
            dt: 0.1,
            ..EpisodeConfig::default()
        }
    }

    #[test]
    fn an_hour_plays_and_a_second_more_does_not() {
        assert!(check_episode(&cfg(3600.0), "").is_ok());
        let e = check_episode(&cfg(3600.1), "give --time").unwrap_err();
        assert_eq!(
            e.to_string(),
            "episodes of 3600.1 s are 36001 control steps of 0.1 s; a viewer page plays at \
             most 36000 steps an episode (3600 s): give --time"
        );
        assert!(check_episode(&cfg(1e308), "").is_err());
    }

    #[test]
    fn pages_thin_the_laser_and_refuse_past_the_cells() {
        // Five maps of 100 s: every scan (5,005 rows).
        assert_eq!(plan_episodes(5, &cfg(100.0), 2, "").unwrap(), 1);
        // Five maps of an hour: every 31st scan.
        assert_eq!(plan_episodes(5, &cfg(3600.0), 0, "").unwrap(), 31);
        let e = plan_episodes(20, &cfg(3600.0), 3, "")
            .unwrap_err()
            .to_string();
        assert!(e.contains("7200200 cells"), "{e}");
        assert!(e.contains("at most 1249.9 s"), "{e}");
        // The length it names fits.
        assert!(plan_episodes(20, &cfg(1249.9), 3, "").is_ok());
    }
}
