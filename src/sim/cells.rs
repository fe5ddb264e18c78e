//! A grid's occupied cells partitioned into the fewest rectangles: how a map_server image
//! becomes boxes.
//!
//! The classical construction for rectilinear regions (Lipski et al. 1979; Ohtsuki 1982): every
//! reflex corner (a grid point with three of its four cells occupied) needs a cut; a *chord*
//! joins two reflex corners on one grid line through occupied cells and settles both with one
//! cut. The largest set of chords of which no two cross or share an end is a maximum
//! independent set of the bipartite crossing graph of horizontal and vertical chords (König,
//! via a maximum matching). Those chords are cut, then every reflex corner they leave is cut
//! horizontally until the cut meets the region's boundary or a vertical chord. Each cut then
//! removes one reflex corner, the chords two, and the faces are rectangles, as few as the cells
//! allow (checked against an exhaustive search in the tests). Time: linear in the cells, plus
//! the matching over the chords, O(E·√V) in their crossings.

use super::matching::Bipartite;

/// Partitions the occupied cells of a `w×h` grid (row 0 at the top) into the fewest rectangles.
/// Returns `(col0, row0, cols, rows)` per rectangle, ordered by top-left cell, row by row; they
/// never overlap and cover exactly the occupied cells (docs/semantics.md, "ROS maps").
pub fn merge_cells(w: usize, h: usize, occ: &[bool]) -> Vec<(usize, usize, usize, usize)> {
    let grid = Grid::new(w, h, occ);
    let Chords {
        reflex,
        horizontal,
        vertical,
    } = grid.chords();
    let chosen = Chord::crossings(&horizontal, &vertical).max_independent();
    let mut cuts = Cuts::new(w, h);
    for (v, _) in vertical.iter().zip(&chosen.left).filter(|c| *c.1) {
        cuts.vertical(v);
    }
    for (c, _) in horizontal.iter().zip(&chosen.right).filter(|c| *c.1) {
        cuts.horizontal(c);
    }
    for &(i, j, rightwards) in &reflex {
        if !cuts.settled.get(cuts.point(i, j)) {
            cuts.extend(&grid, i, j, rightwards);
        }
    }
    cuts.rectangles(&grid)
}

/// The occupancy grid; cells outside it are free.
struct Grid<'a> {
    w: usize,
    h: usize,
    occ: &'a [bool],
    /// `occ` with a free border all round, so a corner's four cells need no bounds checks.
    padded: Vec<bool>,
}

/// A grid point: `(i, j)` is the corner above-left of cell `(i, j)`.
#[derive(Clone, Copy, PartialEq)]
enum Corner {
    /// All four cells occupied: a cut may pass.
    Inside,
    /// Three occupied. The cut from it runs rightwards (else leftwards) and downwards (else
    /// upwards): away from the free cell, between occupied cells.
    Reflex { rightwards: bool, downwards: bool },
    /// Two or fewer: on the boundary or outside.
    Other,
}

impl Grid<'_> {
    fn new(w: usize, h: usize, occ: &[bool]) -> Grid<'_> {
        let mut padded = vec![false; (w + 2) * (h + 2)];
        for r in 0..h {
            padded[(r + 1) * (w + 2) + 1..][..w].copy_from_slice(&occ[r * w..][..w]);
        }
        Grid { w, h, occ, padded }
    }

    /// Cell `(r − 1, c − 1)`: the shift makes the row and column before the grid free.
    fn occupied(&self, r: usize, c: usize) -> bool {
        self.padded[r * (self.w + 2) + c]
    }

    fn corner(&self, i: usize, j: usize) -> Corner {
        let cells = [
            self.occupied(i, j),
            self.occupied(i, j + 1),
            self.occupied(i + 1, j),
            self.occupied(i + 1, j + 1),
        ];
        match cells {
            [true, true, true, true] => Corner::Inside,
            // Exactly one free: the cut runs away from its column and from its row.
            [ul, ur, dl, dr] if ul as u8 + ur as u8 + dl as u8 + dr as u8 == 3 => Corner::Reflex {
                rightwards: ur && dr,
                downwards: !(ul && ur),
            },
            _ => Corner::Other,
        }
    }

    /// One pass in the image's row order; the walks along chords cover each grid edge at most
    /// once per direction.
    fn chords(&self) -> Chords {
        let (mut reflex, mut horizontal, mut vertical) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..=self.h {
            for j in 0..=self.w {
                let Corner::Reflex {
                    rightwards,
                    downwards,
                } = self.corner(i, j)
                else {
                    continue;
                };
                reflex.push((i, j, rightwards));
                if rightwards {
                    let end = chord_end(j, |k| self.corner(i, k));
                    horizontal.extend(end.map(|end| Chord::new(i, j, end)));
                }
                if downwards {
                    let end = chord_end(i, |k| self.corner(k, j));
                    vertical.extend(end.map(|end| Chord::new(j, i, end)));
                }
            }
        }
        vertical.sort_unstable_by_key(|c| (c.line, c.from));
        Chords {
            reflex,
            horizontal,
            vertical,
        }
    }
}

/// Where the cut from a reflex corner at `start` along a grid line ends, if that is another
/// reflex corner (a chord); `corner_at(k)` is the corner `k` points along the line. The walk
/// always ends: the grid has free cells beyond its edges.
fn chord_end(start: usize, corner_at: impl Fn(usize) -> Corner) -> Option<usize> {
    let (end, corner) = (start + 1..)
        .map(|k| (k, corner_at(k)))
        .find(|(_, c)| *c != Corner::Inside)?;
    matches!(corner, Corner::Reflex { .. }).then_some(end)
}

/// A grid's reflex corners and its chords.
struct Chords {
    /// Every reflex corner `(i, j, rightwards)`, in row order.
    reflex: Vec<(usize, usize, bool)>,
    /// Horizontal chords, ordered by row line, then along it.
    horizontal: Vec<Chord>,
    /// Vertical chords, ordered by column line, then along it.
    vertical: Vec<Chord>,
}

/// A segment of grid line `line` from point `from` to point `to` along it, both reflex corners.
struct Chord {
    line: usize,
    from: usize,
    to: usize,
}

impl Chord {
    fn new(line: usize, from: usize, to: usize) -> Chord {
        Chord { line, from, to }
    }

    /// The crossing graph: vertical chords on the left, horizontal ones on the right, an edge
    /// where two cross or share an end (a chord's inner points are `Inside` corners, so two
    /// chords never meet in a T).
    fn crossings(horizontal: &[Chord], vertical: &[Chord]) -> Bipartite {
        let (mut start, mut adj) = (vec![0], Vec::new());
        for v in vertical {
            for i in v.from..=v.to {
                // The horizontal chords on row line `i` are disjoint and ordered along it.
                let first = horizontal.partition_point(|c| c.line < i);
                let row = &horizontal[first..];
                let row = &row[..row.partition_point(|c| c.line == i)];
                let k = row.partition_point(|c| c.from <= v.line);
                if k > 0 && row[k - 1].to >= v.line {
                    adj.push((first + k - 1) as u32);
                }
            }
            start.push(adj.len());
        }
        Bipartite {
            left: vertical.len(),
            right: horizontal.len(),
            start,
            adj,
        }
    }
}

/// A set of small integers, one bit each.
struct Bits(Vec<u64>);

impl Bits {
    fn new(n: usize) -> Bits {
        Bits(vec![0; n.div_ceil(64)])
    }
    fn set(&mut self, k: usize) {
        self.0[k / 64] |= 1 << (k % 64);
    }
    fn get(&self, k: usize) -> bool {
        self.0[k / 64] >> (k % 64) & 1 == 1
    }
}

/// The cuts drawn so far: grid edges between occupied cells, and the reflex corners settled.
struct Cuts {
    w: usize,
    h: usize,
    /// Edge on row line `i` from point `j` to `j + 1`: bit `i·w + j`.
    across: Bits,
    /// Edge on column line `j` from point `i` to `i + 1`: bit `i·(w + 1) + j`.
    down: Bits,
    /// Reflex corner `(i, j)` at an end of a chosen chord: bit `i·(w + 1) + j`.
    settled: Bits,
}

impl Cuts {
    fn new(w: usize, h: usize) -> Cuts {
        Cuts {
            w,
            h,
            across: Bits::new((h + 1) * w),
            down: Bits::new(h * (w + 1)),
            settled: Bits::new((h + 1) * (w + 1)),
        }
    }

    /// The bit of grid point `(i, j)` in `settled`, and of the edge below it in `down`.
    fn point(&self, i: usize, j: usize) -> usize {
        i * (self.w + 1) + j
    }

    fn horizontal(&mut self, c: &Chord) {
        for j in c.from..c.to {
            self.across.set(c.line * self.w + j);
        }
        self.settled.set(self.point(c.line, c.from));
        self.settled.set(self.point(c.line, c.to));
    }

    fn vertical(&mut self, c: &Chord) {
        for i in c.from..c.to {
            self.down.set(self.point(i, c.line));
        }
        self.settled.set(self.point(c.from, c.line));
        self.settled.set(self.point(c.to, c.line));
    }

    /// Cuts from reflex corner `(i, j)` along its row line until the boundary or a vertical cut.
    fn extend(&mut self, grid: &Grid, i: usize, mut j: usize, rightwards: bool) {
        loop {
            let edge = if rightwards { j } else { j - 1 };
            self.across.set(i * self.w + edge);
            j = if rightwards { j + 1 } else { j - 1 };
            let crossed = (i > 0 && self.down.get(self.point(i - 1, j)))
                || (i < self.h && self.down.get(self.point(i, j)));
            if crossed || grid.corner(i, j) != Corner::Inside {
                return;
            }
        }
    }

    /// The faces the cuts leave, each found from its top-left cell in row-major order.
    fn rectangles(&self, grid: &Grid) -> Vec<(usize, usize, usize, usize)> {
        let (w, h) = (self.w, self.h);
        // `covered[c]`: the first row of column `c` below the rectangles placed so far.
        let mut covered = vec![0usize; w];
        let mut out = Vec::new();
        for r in 0..h {
            for c in 0..w {
                if !grid.occ[r * w + c] || covered[c] > r {
                    continue;
                }
                let cols = (c + 1..w)
                    .find(|&k| !grid.occ[r * w + k] || self.down.get(self.point(r, k)))
                    .unwrap_or(w)
                    - c;
                let rows = (r + 1..h)
                    .find(|&m| !grid.occ[m * w + c] || self.across.get(m * w + c))
                    .unwrap_or(h)
                    - r;
                covered[c..c + cols].fill(r + rows);
                out.push((c, r, cols, rows));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    #[test]
    fn an_l_and_a_block() {
        // 5x3: an L of three cells and a 2x2 block.
        #[rustfmt::skip]
        let occ = [
            true, true, false, true, true,
            true, false, false, true, true,
            false, false, false, false, false,
        ];
        assert_eq!(
            merge_cells(5, 3, &occ),
            vec![(0, 0, 2, 1), (3, 0, 2, 2), (0, 1, 1, 1)]
        );
    }

    /// A plus sign: the row merge makes three boxes of it, and so must the fewest (a cross has
    /// four reflex corners, two chords that cross: one of them is cut).
    #[test]
    fn a_cross_is_three_boxes() {
        let mut occ = [false; 9];
        for k in [1, 3, 4, 5, 7] {
            occ[k] = true;
        }
        assert_eq!(merge_cells(3, 3, &occ).len(), 3);
    }

    /// A notch on the right: the row merge makes three boxes (the rows differ), the fewest two.
    #[test]
    fn a_notched_block_is_two_boxes() {
        #[rustfmt::skip]
        let occ = [
            true, true, false,
            true, true, true,
            true, true, false,
        ];
        assert_eq!(by_rows(3, 3, &occ), 3);
        assert_eq!(merge_cells(3, 3, &occ), vec![(0, 0, 2, 3), (2, 1, 1, 1)]);
    }

    /// A frame with a hole: four boxes, and a comb whose teeth the row merge splits row by row.
    #[test]
    fn a_frame_and_a_comb() {
        let frame: Vec<bool> = (0..25)
            .map(|k| !(6..=18).contains(&k) || k % 5 == 0 || k % 5 == 4 || k / 5 == 0)
            .collect();
        assert_eq!(merge_cells(5, 5, &frame).len(), 4);
        // Teeth down from a back: the back and one box a tooth.
        let comb: Vec<bool> = (0..35).map(|k| k < 7 || k % 7 % 2 == 0).collect();
        assert_eq!(merge_cells(7, 5, &comb).len(), 5);
    }

    /// The fewest rectangles, by trying every rectangle at the first uncovered cell.
    fn fewest(w: usize, h: usize, occ: &[bool]) -> usize {
        fn go(
            w: usize,
            h: usize,
            occ: &[bool],
            covered: u64,
            memo: &mut HashMap<u64, usize>,
        ) -> usize {
            let Some(k) = (0..w * h).find(|&k| occ[k] && covered >> k & 1 == 0) else {
                return 0;
            };
            if let Some(&n) = memo.get(&covered) {
                return n;
            }
            let (r, c) = (k / w, k % w);
            let free = |rr: usize, cc: usize| occ[rr * w + cc] && covered >> (rr * w + cc) & 1 == 0;
            let mut best = usize::MAX;
            let mut cols = 0;
            while c + cols < w && free(r, c + cols) {
                cols += 1;
                let mut rows = 0;
                while r + rows < h && (c..c + cols).all(|cc| free(r + rows, cc)) {
                    rows += 1;
                    let mut m = covered;
                    for rr in r..r + rows {
                        for cc in c..c + cols {
                            m |= 1 << (rr * w + cc);
                        }
                    }
                    best = best.min(1 + go(w, h, occ, m, memo));
                }
            }
            memo.insert(covered, best);
            best
        }
        go(w, h, occ, 0, &mut HashMap::new())
    }

    /// The row merge: runs of a row, extended downwards while the next row has the same run.
    fn by_rows(w: usize, h: usize, occ: &[bool]) -> usize {
        let runs = |r: usize| {
            let mut v = Vec::new();
            let mut c = 0;
            while c < w {
                let s = c;
                while c < w && occ[r * w + c] {
                    c += 1;
                }
                if c > s {
                    v.push((s, c));
                }
                c += 1;
            }
            v
        };
        (0..h)
            .map(|r| {
                let above = if r == 0 { Vec::new() } else { runs(r - 1) };
                runs(r).iter().filter(|run| !above.contains(run)).count()
            })
            .sum()
    }

    fn random_grid(w: usize, h: usize, seed: u64, density: f64, blocky: bool) -> Vec<bool> {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed);
        let mut occ = vec![false; w * h];
        if blocky {
            // Overlapping rectangles: walls, rooms and holes rather than noise.
            for _ in 0..(w * h / 6).max(1) {
                let (c, r) = (rng.random_range(0..w), rng.random_range(0..h));
                let (cw, rh) = (rng.random_range(1..=w - c), rng.random_range(1..=h - r));
                let on = rng.random_bool(density);
                for rr in r..r + rh {
                    occ[rr * w + c..rr * w + c + cw].fill(on);
                }
            }
        } else {
            occ.iter_mut().for_each(|o| *o = rng.random_bool(density));
        }
        occ
    }

    fn assert_exact_cover(
        w: usize,
        h: usize,
        occ: &[bool],
        rects: &[(usize, usize, usize, usize)],
    ) {
        let mut cover = vec![0u8; w * h];
        for &(c0, r0, nc, nr) in rects {
            assert!(nc > 0 && nr > 0 && c0 + nc <= w && r0 + nr <= h);
            for r in r0..r0 + nr {
                for c in c0..c0 + nc {
                    cover[r * w + c] += 1;
                }
            }
        }
        assert!(
            cover.iter().zip(occ).all(|(&n, &o)| n == o as u8),
            "{rects:?} on {occ:?}"
        );
    }

    proptest::proptest! {
        /// The merge covers exactly the occupied cells with never more rectangles than the row
        /// merge, and on grids of up to 36 cells with as few as an exhaustive search finds.
        #[test]
        fn the_merge_is_the_fewest_rectangles(
            (w, h) in proptest::prop_oneof![(1usize..7, 1usize..7), (1usize..60, 1usize..60)],
            seed: u64,
            density in 0.0..1.0f64,
            blocky: bool,
        ) {
            let occ = random_grid(w, h, seed, density, blocky);
            let got = merge_cells(w, h, &occ);
            assert_exact_cover(w, h, &occ, &got);
            proptest::prop_assert!(got.len() <= by_rows(w, h, &occ));
            if w * h <= 36 {
                proptest::prop_assert_eq!(got.len(), fewest(w, h, &occ));
            }
        }
    }
}
