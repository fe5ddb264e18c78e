//! A grid's occupied cells merged into rectangles: how a map_server image becomes boxes.

/// Merges the occupied cells of a `w×h` grid (row 0 at the top) into rectangles: runs of cells
/// in a row, extended downwards while the next row has exactly the same run (a greedy merge,
/// not the fewest rectangles, which is a harder problem; docs/semantics.md, "ROS maps").
/// Returns `(col0, row0, cols, rows)` per rectangle, in the order they close. Linear in the
/// cells: the open rectangle a run continues is found by its first column.
pub fn merge_cells(w: usize, h: usize, occ: &[bool]) -> Vec<(usize, usize, usize, usize)> {
    let mut done = Vec::new();
    // Open rectangles: (c0, c1, r0, rows), at most one starting at each column.
    let mut open: Vec<(usize, usize, usize, usize)> = Vec::new();
    // `at[c]`: the place in `open` of the rectangle starting at column `c`, where one does.
    let mut at = vec![usize::MAX; w];
    let mut runs = Vec::new();
    for r in 0..h {
        let row = &occ[r * w..(r + 1) * w];
        runs.clear();
        let mut c = 0;
        while c < w {
            if row[c] {
                let s = c;
                while c < w && row[c] {
                    c += 1;
                }
                runs.push((s, c));
            } else {
                c += 1;
            }
        }
        let mut next = Vec::with_capacity(runs.len());
        for &(s, e) in &runs {
            let i = at[s];
            if i < open.len() && open[i].0 == s && open[i].1 == e {
                let mut o = open.swap_remove(i);
                if let Some(moved) = open.get(i) {
                    at[moved.0] = i;
                }
                o.3 += 1;
                next.push(o);
            } else {
                next.push((s, e, r, 1));
            }
        }
        done.extend(open.drain(..).map(|o| (o.0, o.2, o.1 - o.0, o.3)));
        open = next;
        for (i, o) in open.iter().enumerate() {
            at[o.0] = i;
        }
    }
    done.extend(open.into_iter().map(|o| (o.0, o.2, o.1 - o.0, o.3)));
    done
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merge_rectangles() {
        // 4x3: a 2x2 block and a single cell.
        #[rustfmt::skip]
        let occ = [
            true, true, false, false,
            true, true, false, true,
            false, false, false, false,
        ];
        let mut r = merge_cells(4, 3, &occ);
        r.sort();
        assert_eq!(r, vec![(0, 0, 2, 2), (3, 1, 1, 1)]);
    }

    /// The merge as first written: each run looks for the rectangle it continues by a search
    /// of the open ones (quadratic in the runs of a row).
    fn merge_by_search(w: usize, h: usize, occ: &[bool]) -> Vec<(usize, usize, usize, usize)> {
        let (mut done, mut open) = (Vec::new(), Vec::<(usize, usize, usize, usize)>::new());
        for r in 0..h {
            let row = &occ[r * w..(r + 1) * w];
            let mut next = Vec::new();
            let mut c = 0;
            while c < w {
                let s = c;
                while c < w && row[c] {
                    c += 1;
                }
                if c == s {
                    c += 1;
                    continue;
                }
                match open.iter().position(|o| o.0 == s && o.1 == c) {
                    Some(i) => {
                        let mut o = open.swap_remove(i);
                        o.3 += 1;
                        next.push(o);
                    }
                    None => next.push((s, c, r, 1)),
                }
            }
            done.extend(open.drain(..).map(|o| (o.0, o.2, o.1 - o.0, o.3)));
            open = next;
        }
        done.extend(open.into_iter().map(|o| (o.0, o.2, o.1 - o.0, o.3)));
        done
    }

    proptest::proptest! {
        /// The linear merge gives the same rectangles in the same order (so a map's boxes, and
        /// everything simulated on it, are what they were), and they cover exactly the
        /// occupied cells.
        #[test]
        fn the_linear_merge_is_the_search_merge(
            w in 1usize..40,
            h in 1usize..40,
            seed: u64,
            density in 0.0..1.0f64,
            stripes: bool,
        ) {
            use rand::{RngExt, SeedableRng};
            let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed);
            // Stripes make long vertical runs, which the merge extends.
            let col: Vec<bool> = (0..w).map(|_| rng.random_bool(density)).collect();
            let occ: Vec<bool> = (0..w * h)
                .map(|k| if stripes && rng.random_bool(0.9) { col[k % w] } else { rng.random_bool(density) })
                .collect();
            let got = merge_cells(w, h, &occ);
            proptest::prop_assert_eq!(&got, &merge_by_search(w, h, &occ));
            let mut cover = vec![0u8; w * h];
            for &(c0, r0, nc, nr) in &got {
                for r in r0..r0 + nr {
                    for c in c0..c0 + nc {
                        cover[r * w + c] += 1;
                    }
                }
            }
            proptest::prop_assert!(cover.iter().zip(&occ).all(|(&n, &o)| n == o as u8));
        }
    }
}
