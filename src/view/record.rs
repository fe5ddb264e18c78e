//! Recording episodes for the viewer: a [`Recorder`] is a simulator controller that drives the
//! robot with the reference interpreter (watching every ifGreater and ifGrDelay through
//! [`interp::Observer`](crate::interp::Observer)) or with any other controller, and keeps, per
//! control step, the laser scan the controller was given and the branch each conditional took.

use crate::engine::beam_mask;
use crate::expr::{self, Expr};
use crate::inputs::{SCAN, SCAN_BEAMS};
use crate::interp::{Branch, Interpreter, Observer};
use crate::ir::{Op, Slot};
use crate::sim::{Controller, Episode, Map, Sim};

/// A controller as the viewer shows it: its expression, which op computes each expression
/// node, which ops are conditionals, and the beams it reads.
#[derive(Clone, Debug)]
pub struct ControllerView {
    /// Shown in the page (a file name, `reactive`, ...).
    pub name: String,
    /// The expression, for controllers that are trees.
    pub expr: Option<Expr>,
    /// The slot of each expression node, in pre-order (`expr::lower_with_slots`).
    pub slots: Vec<Slot>,
    /// The slots of the conditional ops, in op order: how a step's branches are listed.
    pub conditionals: Vec<Slot>,
    /// The beams the controller can read (all for controllers that are not trees).
    pub beams: Vec<bool>,
}

impl ControllerView {
    /// The view of a tree's expression.
    pub fn of_expr(name: &str, e: &Expr) -> ControllerView {
        let (program, slots) = expr::lower_with_slots(e);
        let conditionals = program
            .ops
            .iter()
            .enumerate()
            .filter(|(_, op)| matches!(op, Op::IfGreater { .. } | Op::IfGrDelay { .. }))
            .map(|(i, _)| i as Slot)
            .collect();
        ControllerView {
            name: name.to_string(),
            beams: beam_mask(&program),
            expr: Some(e.clone()),
            slots,
            conditionals,
        }
    }

    /// A controller the viewer cannot look into (a baseline, an executable).
    pub fn opaque(name: &str) -> ControllerView {
        ControllerView {
            name: name.to_string(),
            expr: None,
            slots: Vec::new(),
            conditionals: Vec::new(),
            beams: vec![true; SCAN_BEAMS],
        }
    }
}

/// What one episode's controller saw and did, step by step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// The scan of every `scan_stride`-th trace row (rows 0, n, 2n, ...), in millimetres
    /// (5.6 m reads 5600), `SCAN_BEAMS` per row; the final state's scan is added by
    /// [`finish`] when its row is one of them.
    pub scans: Vec<u16>,
    /// Rows per kept scan (0 reads as 1).
    pub scan_stride: usize,
    /// Trace rows seen so far: control steps, then the final state.
    pub rows: usize,
    /// The branch of each conditional (in [`ControllerView::conditionals`] order) at each
    /// control step, the conditionals of one step after another.
    pub branches: Vec<Branch>,
}

/// The scan range `r` (m) in whole millimetres.
pub fn quantise_mm(r: f64) -> u16 {
    (r * 1000.0).round().clamp(0.0, u16::MAX as f64) as u16
}

impl Recording {
    /// Counts a trace row, keeping its scan when the stride says so.
    fn keep_scan(&mut self, scan: &[f64]) {
        if self.rows.is_multiple_of(self.scan_stride.max(1)) {
            self.scans.extend(scan.iter().map(|&r| quantise_mm(r)));
        }
        self.rows += 1;
    }

    /// Whether the scans are those of `rows` trace rows at the recording's stride.
    pub fn scans_cover(&self, rows: usize) -> bool {
        self.scans.len() == rows.div_ceil(self.scan_stride.max(1)) * SCAN_BEAMS
    }
}

impl Observer for Recording {
    #[inline]
    fn branch(&mut self, _slot: usize, taken: Branch) {
        self.branches.push(taken);
    }
}

enum Driver {
    Interp {
        interp: Box<Interpreter>,
        beams: Vec<bool>,
    },
    Other(Box<dyn Controller>),
}

/// A controller that records: each `reset` (the start of an episode) begins a new
/// [`Recording`].
pub struct Recorder {
    driver: Driver,
    recordings: Vec<Recording>,
    scan_stride: usize,
}

impl Recorder {
    /// Runs `e` with the reference interpreter, recording branches.
    pub fn interpreting(e: &Expr) -> Recorder {
        let program = expr::lower(e);
        Recorder {
            driver: Driver::Interp {
                beams: beam_mask(&program),
                interp: Box::new(Interpreter::new(program)),
            },
            recordings: Vec::new(),
            scan_stride: 1,
        }
    }

    /// Runs any controller, recording only what it saw.
    pub fn wrapping(c: Box<dyn Controller>) -> Recorder {
        Recorder {
            driver: Driver::Other(c),
            recordings: Vec::new(),
            scan_stride: 1,
        }
    }

    /// Keeps the scan of every `stride`-th row only, so that a long episode's recording
    /// stays small (`budget`).
    pub fn thinning_scans(mut self, stride: usize) -> Recorder {
        self.scan_stride = stride.max(1);
        self
    }

    /// The recordings, one per episode, in the order they ran.
    pub fn into_recordings(self) -> Vec<Recording> {
        self.recordings
    }

    fn current(&mut self) -> &mut Recording {
        if self.recordings.is_empty() {
            self.recordings.push(self.fresh());
        }
        self.recordings.last_mut().expect("just made")
    }

    fn fresh(&self) -> Recording {
        Recording {
            scan_stride: self.scan_stride,
            ..Recording::default()
        }
    }
}

impl Controller for Recorder {
    fn reset(&mut self) {
        let fresh = self.fresh();
        self.recordings.push(fresh);
        match &mut self.driver {
            Driver::Interp { interp, .. } => interp.reset(),
            Driver::Other(c) => c.reset(),
        }
    }

    fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64] {
        self.current().keep_scan(&inputs[SCAN..SCAN + SCAN_BEAMS]);
        let rec = self.recordings.last_mut().expect("made above");
        match &mut self.driver {
            Driver::Interp { interp, .. } => interp.step_observed(inputs, dt, rec),
            Driver::Other(c) => c.step(inputs, dt),
        }
    }

    fn beams_needed(&self) -> Option<&[bool]> {
        match &self.driver {
            Driver::Interp { beams, .. } => Some(beams),
            Driver::Other(c) => c.beams_needed(),
        }
    }

    fn failure(&self) -> Option<String> {
        match &self.driver {
            Driver::Interp { .. } => None,
            Driver::Other(c) => c.failure(),
        }
    }
}

/// Adds the scan of an episode's final state (the trace's last row, which no controller step
/// saw) to its recording, so that every trace row has a scan.
pub fn finish(map: &Map, ep: &Episode, rec: &mut Recording) {
    let Some(last) = ep.trace.as_ref().and_then(|t| t.last()) else {
        return;
    };
    if !rec.rows.is_multiple_of(rec.scan_stride.max(1)) {
        rec.rows += 1;
        return;
    }
    let mut buf = crate::inputs::new_buffer();
    let mut sim = Sim::new(map, &map.robot);
    sim.sense(ep.final_pose, [last.wheel_l, last.wheel_r], None, &mut buf);
    rec.keep_scan(&buf[SCAN..SCAN + SCAN_BEAMS]);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::JitController;
    use crate::grammar::Grammar;
    use crate::sim::EpisodeConfig;
    use std::path::Path;

    fn expr(text: &str) -> Expr {
        let g = Grammar::load(Path::new("grammars/restricted.cfg")).unwrap();
        let src = format!("# gpc tree\ngrammar = \"restricted\"\n---\n{text}\n");
        let tf = crate::files::tree_file::parse(&src, Path::new("t.tree"), &g).unwrap();
        Expr::from_tree(&g, &tf.tree)
    }

    #[test]
    fn records_without_changing_the_trajectory() {
        let e = expr(
            "ifGrDelay(min(centralThird(scan_mid)), mean(ones), plusLong(ones, ones), ones, \
             ifGreater(min(scan_left), min(scan_right), plusMinus(zeros, ones), \
             plusMinus(zeros, minusLong(zeros, ones))))",
        );
        let map =
            crate::sim::mapgen::generate(4, [6.0, 6.0], 12, crate::sim::mapgen::MapKind::Boxes)
                .unwrap();
        let cfg = EpisodeConfig {
            time_limit: 20.0,
            trace: true,
            ..EpisodeConfig::default()
        };
        let view = ControllerView::of_expr("t", &e);
        assert_eq!(view.conditionals.len(), 2);
        let mut rec = Recorder::interpreting(&e);
        let ep = Sim::new(&map, &map.robot).run(&mut rec, &cfg);
        let mut jit = JitController::new(&expr::lower(&e)).unwrap();
        let ep_jit = Sim::new(&map, &map.robot).run(&mut jit, &cfg);
        assert_eq!(ep, ep_jit, "the recording interpreter and the JIT disagree");
        let mut r = rec.into_recordings().pop().unwrap();
        let steps = ep.steps as usize;
        assert_eq!(r.branches.len(), 2 * steps);
        assert_eq!(r.scans.len(), SCAN_BEAMS * steps);
        finish(&map, &ep, &mut r);
        assert_eq!(r.scans.len(), SCAN_BEAMS * (steps + 1));
        // The timer counts down whole steps from ceil(1 s / 0.1 s) - 1 = 9 when a manoeuvre
        // starts.
        let delays: Vec<Branch> = r.branches.iter().step_by(2).copied().collect();
        for w in delays.windows(2) {
            if let [_, Branch::IfGrDelay {
                started: true,
                hold,
                then,
            }] = w
            {
                assert_eq!((*hold, *then), (9.0, false));
            }
        }
    }

    #[test]
    fn a_thinned_recording_keeps_every_nth_scan_of_the_full_one() {
        let e = expr(
            "ifGreater(min(scan_left), min(scan_right), plusMinus(zeros, ones), \
             plusMinus(zeros, minusLong(zeros, ones)))",
        );
        let map =
            crate::sim::mapgen::generate(5, [6.0, 6.0], 12, crate::sim::mapgen::MapKind::Boxes)
                .unwrap();
        let cfg = EpisodeConfig {
            time_limit: 10.0,
            trace: true,
            ..EpisodeConfig::default()
        };
        let record = |stride| {
            let mut rec = Recorder::interpreting(&e).thinning_scans(stride);
            let ep = Sim::new(&map, &map.robot).run(&mut rec, &cfg);
            let mut r = rec.into_recordings().pop().unwrap();
            finish(&map, &ep, &mut r);
            (ep, r)
        };
        let (ep, full) = record(1);
        let rows = ep.trace.as_ref().unwrap().len();
        assert!(full.scans_cover(rows));
        for stride in [2, 7, rows, rows + 3] {
            let (ep_n, thin) = record(stride);
            assert_eq!(ep_n, ep, "thinning the scans changed the episode");
            assert!(thin.scans_cover(rows), "stride {stride}");
            let every_nth: Vec<u16> = full
                .scans
                .chunks(SCAN_BEAMS)
                .step_by(stride)
                .flatten()
                .copied()
                .collect();
            assert_eq!(thin.scans, every_nth, "stride {stride}");
            assert_eq!(thin.branches, full.branches);
        }
    }

    #[test]
    fn millimetres() {
        assert_eq!(quantise_mm(5.6), 5600);
        assert_eq!(quantise_mm(0.0004), 0);
        assert_eq!(quantise_mm(0.1236), 124);
        assert_eq!(quantise_mm(1e9), u16::MAX);
    }
}
