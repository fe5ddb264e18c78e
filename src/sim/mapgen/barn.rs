//! BARN-style worlds: the layout of the shipped BARN worlds (maps/barn/README.md) around a
//! cylinder field grown by the cellular automaton of BARN's own generator (Perille et al. 2020).
//!
//! The shipped worlds are all alike outside the field: a 30-cell-wide corridor of 0.15 m
//! cells whose side columns and bottom row are cylinders of radius 0.075 m, lattice rows
//! 0–63, the start at (−2, 3) heading up, the goal at (−2, 13) with a 1 m radius, and the
//! field in lattice rows 34–63. Only the field differs, so only the field is generated:
//! - a 30 × 30 grid whose two side columns are filled and whose other cells are filled with
//!   probability `fill`;
//! - `smoothing` rounds of BARN's rule, all cells at once: a cell with more than 4 filled
//!   neighbours (of 8) is filled, one with fewer than 2 is emptied, others keep their state;
//!   neighbours beyond the side columns count as filled, beyond the top and bottom as empty;
//! - `fill` and `smoothing` from BARN's parameter grid, by the seed: fill 15, 20, 25 or 30 %,
//!   2, 3 or 4 rounds (`params`), so consecutive seeds cycle through all twelve pairs.
//!
//! BARN keeps a field only if a Jackal (3 × 3 cells) can cross it, and carves a corridor when
//! it cannot; here a field that a 3 × 3 window cannot cross from the bottom row to the top
//! row (4-connected) is drawn again from a derived seed instead. Without carving, the dense
//! fields stay denser than BARN's: 4–34 % of the inner cells filled (median 14 %, seeds
//! 600–659), the shipped worlds 3–25 % (median 12.5 %). So these worlds are harder than the
//! shipped ones: a controller that keeps a wide berth finds fewer ways through.

use super::super::map::{CircleObs, Map};
use super::super::motion::Pose;
use crate::sim::robot::RobotParams;
use rand::rngs::ChaCha8Rng;
use rand::RngExt;

/// The lattice spacing and cylinder diameter (m).
pub const CELL: f64 = 0.15;
/// The field's width and height in cells, its side columns included.
pub const FIELD: usize = 30;
/// Lattice rows of the whole corridor, its bottom wall row included.
const LATTICE_ROWS: usize = 64;
/// The lattice row of the field's first row.
const FIELD_ROW: usize = 34;
/// The centre of lattice cell (0, 0).
const ORIGIN: [f64; 2] = [-4.425, 0.075];
/// BARN's initial fill probabilities and smoothing rounds.
const FILLS: [f64; 4] = [0.15, 0.20, 0.25, 0.30];
const SMOOTHING: [usize; 3] = [2, 3, 4];
/// BARN's Jackal footprint in cells.
const KERNEL: usize = 3;

/// A field: `cells[row][col]`, row 0 nearest the start, true where a cylinder stands.
pub type Field = [[bool; FIELD]; FIELD];

/// The fill probability and smoothing rounds of the world of `seed`.
pub fn params(seed: u64) -> (f64, usize) {
    (
        FILLS[((seed / 3) % 4) as usize],
        SMOOTHING[(seed % 3) as usize],
    )
}

/// Grows a field from `rng`.
pub fn grow(rng: &mut ChaCha8Rng, fill: f64, smoothing: usize) -> Field {
    let mut cells = [[false; FIELD]; FIELD];
    for row in cells.iter_mut() {
        for (c, cell) in row.iter_mut().enumerate() {
            *cell = c == 0 || c == FIELD - 1 || rng.random::<f64>() < fill;
        }
    }
    for _ in 0..smoothing {
        cells = smooth(&cells);
    }
    cells
}

fn smooth(cells: &Field) -> Field {
    let mut next = *cells;
    for (r, row) in next.iter_mut().enumerate() {
        for (c, cell) in row.iter_mut().enumerate() {
            let filled = filled_neighbours(cells, r, c);
            if filled > 4 {
                *cell = true;
            } else if filled < 2 {
                *cell = false;
            }
        }
    }
    next
}

/// Filled cells among the 8 around `(r, c)`: beyond a side column every cell counts as
/// filled (the corridor's walls), beyond the top or bottom row none does.
fn filled_neighbours(cells: &Field, r: usize, c: usize) -> usize {
    let mut filled = 0;
    for rr in r as i64 - 1..=r as i64 + 1 {
        for cc in c as i64 - 1..=c as i64 + 1 {
            let beside = cc < 0 || cc >= FIELD as i64;
            let inside = (0..FIELD as i64).contains(&rr) && !beside;
            let centre = rr == r as i64 && cc == c as i64;
            if !centre && (beside || (inside && cells[rr as usize][cc as usize])) {
                filled += 1;
            }
        }
    }
    filled
}

/// Whether a 3 × 3 window of free cells can move (4-connected) from the field's bottom row of
/// windows to its top row.
pub fn crossable(cells: &Field) -> bool {
    let n = FIELD - KERNEL + 1;
    let free = |r: usize, c: usize| (r..r + KERNEL).all(|i| (c..c + KERNEL).all(|j| !cells[i][j]));
    let mut seen = vec![false; n * n];
    let mut stack: Vec<(usize, usize)> = (0..n).filter(|&c| free(0, c)).map(|c| (0, c)).collect();
    for &(r, c) in &stack {
        seen[r * n + c] = true;
    }
    while let Some((r, c)) = stack.pop() {
        if r == n - 1 {
            return true;
        }
        let mut visit = |rr: usize, cc: usize| {
            if !seen[rr * n + cc] && free(rr, cc) {
                seen[rr * n + cc] = true;
                stack.push((rr, cc));
            }
        };
        if r > 0 {
            visit(r - 1, c);
        }
        visit(r + 1, c);
        if c > 0 {
            visit(r, c - 1);
        }
        if c + 1 < n {
            visit(r, c + 1);
        }
    }
    false
}

/// The world around `cells`, named `gen-barn-SEED`.
pub fn world(seed: u64, cells: &Field) -> Map {
    let mut lattice = vec![[false; FIELD]; LATTICE_ROWS];
    for (r, row) in lattice.iter_mut().enumerate() {
        row[0] = true;
        row[FIELD - 1] = true;
        if r == 0 {
            row.fill(true);
        }
    }
    for (r, row) in cells.iter().enumerate() {
        for (c, &filled) in row.iter().enumerate() {
            lattice[FIELD_ROW + r][c] |= filled;
        }
    }
    let circles = lattice
        .iter()
        .enumerate()
        .flat_map(|(r, row)| {
            row.iter()
                .enumerate()
                .filter(|c| *c.1)
                .map(move |(c, _)| CircleObs {
                    center: [ORIGIN[0] + c as f64 * CELL, ORIGIN[1] + r as f64 * CELL],
                    radius: CELL / 2.0,
                })
        })
        .collect();
    Map {
        name: format!("gen-barn-{seed}"),
        bounds: [-5.425, -0.925, 0.925, 14.0],
        walls: false,
        start: Pose {
            x: -2.0,
            y: 3.0,
            theta: 1.57,
        },
        goal: [-2.0, 13.0],
        goal_radius: 1.0,
        robot: RobotParams::default(),
        boxes: Vec::new(),
        circles,
        polygons: Vec::new(),
        wall_lines: Vec::new(),
        source: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use std::collections::BTreeSet;

    fn lattice_cell(c: &CircleObs) -> (i64, i64) {
        let col = ((c.center[0] - ORIGIN[0]) / CELL).round() as i64;
        let row = ((c.center[1] - ORIGIN[1]) / CELL).round() as i64;
        (row, col)
    }

    #[test]
    fn outside_the_field_a_world_is_a_shipped_barn_world() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/barn");
        let shipped = Map::from_barn_file(&dir.join("barn_1.json")).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let ours = world(5, &grow(&mut rng, 0.25, 3));
        let outside = |m: &Map| -> BTreeSet<(i64, i64)> {
            m.circles
                .iter()
                .map(lattice_cell)
                .filter(|&(r, c)| r < FIELD_ROW as i64 || c == 0 || c == FIELD as i64 - 1)
                .collect()
        };
        assert_eq!(outside(&ours), outside(&shipped));
        assert_eq!(ours.bounds, shipped.bounds);
        assert_eq!(ours.start, shipped.start);
        assert_eq!(
            (ours.goal, ours.goal_radius),
            (shipped.goal, shipped.goal_radius)
        );
        assert!(ours.circles.iter().all(|c| c.radius == 0.075));
        for c in &shipped.circles {
            let (r, col) = lattice_cell(c);
            let back = [ORIGIN[0] + col as f64 * CELL, ORIGIN[1] + r as f64 * CELL];
            assert!((back[0] - c.center[0]).abs() < 1e-9 && (back[1] - c.center[1]).abs() < 1e-9);
            assert!(r < LATTICE_ROWS as i64, "{r}");
        }
    }

    #[test]
    fn the_smoothing_rule_by_hand() {
        let mut f = [[false; FIELD]; FIELD];
        // A lone cell (0 filled neighbours) empties; a cell with 5 filled neighbours fills;
        // the side columns (3 neighbours beyond the side, 2 along it) stay filled.
        f[10][10] = true;
        for (r, c) in [(20, 19), (20, 21), (21, 19), (21, 20), (21, 21)] {
            f[r][c] = true;
        }
        for row in f.iter_mut() {
            row[0] = true;
            row[FIELD - 1] = true;
        }
        let g = smooth(&f);
        assert!(!g[10][10]);
        assert!(g[20][20]);
        assert!((1..FIELD - 1).all(|r| g[r][0] && g[r][FIELD - 1]));
        // Four neighbours: unchanged either way.
        let mut h = [[false; FIELD]; FIELD];
        for (r, c) in [(5, 5), (5, 7), (7, 5), (7, 7)] {
            h[r][c] = true;
        }
        assert!(!smooth(&h)[6][6]);
        h[6][6] = true;
        assert!(smooth(&h)[6][6]);
    }

    #[test]
    fn a_jackal_needs_three_free_cells() {
        let walled = |gap: usize| {
            let mut f = [[false; FIELD]; FIELD];
            for row in f.iter_mut() {
                row[0] = true;
                row[FIELD - 1] = true;
            }
            for (c, cell) in f[15].iter_mut().enumerate() {
                *cell = !(10..10 + gap).contains(&c);
            }
            f
        };
        assert!(!crossable(&walled(0)));
        assert!(!crossable(&walled(2)));
        assert!(crossable(&walled(3)));
        let open = walled(FIELD);
        assert!(crossable(&open));
    }

    #[test]
    fn seeds_cycle_through_the_parameter_grid_and_fields_look_like_barn() {
        let pairs: BTreeSet<(u64, usize)> = (0..12)
            .map(|s| {
                let (f, k) = params(s);
                ((f * 100.0).round() as u64, k)
            })
            .collect();
        assert_eq!(pairs.len(), 12);
        for seed in 0..24 {
            let m =
                super::super::generate(seed, [8.0, 8.0], 20, super::super::MapKind::Barn).unwrap();
            assert_eq!(m.name, format!("gen-barn-{seed}"));
            let inner = m
                .circles
                .iter()
                .map(lattice_cell)
                .filter(|&(r, c)| r >= FIELD_ROW as i64 && c > 0 && c < FIELD as i64 - 1)
                .count();
            let share = inner as f64 / ((FIELD - 2) * FIELD) as f64;
            assert!((0.02..0.40).contains(&share), "seed {seed}: {share}");
            assert!(super::super::solvable(&m));
        }
    }
}
