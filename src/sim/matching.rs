//! Maximum matching in a bipartite graph (Hopcroft–Karp) and, from it, a maximum independent
//! set (König's theorem): how the map_server merge picks the chords that save the most boxes.

/// A bipartite graph: left vertices `0..left`, right vertices `0..right`, the right neighbours
/// of left vertex `u` at `adj[start[u]..start[u + 1]]`.
pub struct Bipartite {
    pub left: usize,
    pub right: usize,
    pub start: Vec<usize>,
    pub adj: Vec<u32>,
}

const NONE: u32 = u32::MAX;

/// Which vertices of each side belong to a maximum independent set.
pub struct Independent {
    pub left: Vec<bool>,
    pub right: Vec<bool>,
}

impl Bipartite {
    fn neighbours(&self, u: usize) -> &[u32] {
        &self.adj[self.start[u]..self.start[u + 1]]
    }

    /// A maximum matching: the right partner of each left vertex and the left partner of each
    /// right vertex (`u32::MAX` for none). O(E·√V); the depth-first search keeps its own stack,
    /// so long augmenting paths cannot overflow the thread's.
    pub fn max_matching(&self) -> (Vec<u32>, Vec<u32>) {
        let (mut mate_l, mut mate_r) = (vec![NONE; self.left], vec![NONE; self.right]);
        let mut dist = vec![u32::MAX; self.left];
        let mut next = vec![0usize; self.left];
        let mut stack = Vec::new();
        while self.layer(&mate_l, &mate_r, &mut dist) {
            next.copy_from_slice(&self.start[..self.left]);
            for root in 0..self.left {
                if mate_l[root] == NONE {
                    stack.clear();
                    stack.push(root);
                    self.augment(&mut stack, &mut next, &mut dist, &mut mate_l, &mut mate_r);
                }
            }
        }
        (mate_l, mate_r)
    }

    /// Breadth-first layers from the free left vertices; true if a free right vertex is reached.
    fn layer(&self, mate_l: &[u32], mate_r: &[u32], dist: &mut [u32]) -> bool {
        let mut queue = std::collections::VecDeque::new();
        for u in 0..self.left {
            dist[u] = if mate_l[u] == NONE { 0 } else { u32::MAX };
            if mate_l[u] == NONE {
                queue.push_back(u);
            }
        }
        let mut found = false;
        while let Some(u) = queue.pop_front() {
            for &v in self.neighbours(u) {
                match mate_r[v as usize] {
                    NONE => found = true,
                    w if dist[w as usize] == u32::MAX => {
                        dist[w as usize] = dist[u] + 1;
                        queue.push_back(w as usize);
                    }
                    _ => {}
                }
            }
        }
        found
    }

    /// One augmenting path along the layers from `stack[0]`, flipped if found. `next[u]` is the
    /// edge of `u` to try next; a vertex whose edges are spent leaves the layers.
    fn augment(
        &self,
        stack: &mut Vec<usize>,
        next: &mut [usize],
        dist: &mut [u32],
        mate_l: &mut [u32],
        mate_r: &mut [u32],
    ) -> bool {
        while let Some(&u) = stack.last() {
            if next[u] == self.start[u + 1] {
                dist[u] = u32::MAX;
                stack.pop();
                continue;
            }
            let v = self.adj[next[u]];
            match mate_r[v as usize] {
                NONE => {
                    for &x in stack.iter() {
                        let y = self.adj[next[x]];
                        mate_l[x] = y;
                        mate_r[y as usize] = x as u32;
                    }
                    return true;
                }
                w if dist[w as usize] == dist[u].wrapping_add(1) => stack.push(w as usize),
                _ => next[u] += 1,
            }
        }
        false
    }

    /// A maximum independent set: by König, the complement of the minimum vertex cover built
    /// from a maximum matching — the left vertices reachable from a free left vertex by
    /// alternating paths, and the right vertices not reachable.
    pub fn max_independent(&self) -> Independent {
        let (mate_l, mate_r) = self.max_matching();
        let mut reach_l = vec![false; self.left];
        let mut reach_r = vec![false; self.right];
        let mut todo: Vec<usize> = (0..self.left).filter(|&u| mate_l[u] == NONE).collect();
        for &u in &todo {
            reach_l[u] = true;
        }
        while let Some(u) = todo.pop() {
            for &v in self.neighbours(u) {
                if !reach_r[v as usize] {
                    reach_r[v as usize] = true;
                    // A reachable right vertex is matched, or the matching would not be maximum.
                    let w = mate_r[v as usize] as usize;
                    if !reach_l[w] {
                        reach_l[w] = true;
                        todo.push(w);
                    }
                }
            }
        }
        Independent {
            left: reach_l,
            right: reach_r.into_iter().map(|r| !r).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(left: usize, right: usize, edges: &[(u32, u32)]) -> Bipartite {
        let mut start = vec![0; left + 1];
        for &(u, _) in edges {
            start[u as usize + 1] += 1;
        }
        for u in 0..left {
            start[u + 1] += start[u];
        }
        let mut adj = vec![0; edges.len()];
        let mut fill = start.clone();
        for &(u, v) in edges {
            adj[fill[u as usize]] = v;
            fill[u as usize] += 1;
        }
        Bipartite {
            left,
            right,
            start,
            adj,
        }
    }

    /// The largest matching by trying every subset of edges (small graphs only).
    fn brute_matching(edges: &[(u32, u32)]) -> usize {
        (0u32..1 << edges.len())
            .filter(|m| {
                let chosen: Vec<_> = (0..edges.len()).filter(|&i| m >> i & 1 == 1).collect();
                chosen.iter().enumerate().all(|(a, &i)| {
                    chosen[a + 1..]
                        .iter()
                        .all(|&j| edges[i].0 != edges[j].0 && edges[i].1 != edges[j].1)
                })
            })
            .map(|m| m.count_ones() as usize)
            .max()
            .unwrap_or(0)
    }

    proptest::proptest! {
        /// The matching is as large as the largest found by brute force and is a matching; the
        /// independent set has no edge inside it and has left + right − matching vertices.
        #[test]
        fn matching_and_independent_set_are_maximum(
            left in 1usize..6,
            right in 1usize..6,
            raw in proptest::collection::vec((0u32..6, 0u32..6), 0..12),
        ) {
            let mut edges: Vec<_> = raw
                .into_iter()
                .map(|(u, v)| (u % left as u32, v % right as u32))
                .collect();
            edges.sort();
            edges.dedup();
            let g = graph(left, right, &edges);
            let (ml, mr) = g.max_matching();
            let size = ml.iter().filter(|&&v| v != NONE).count();
            proptest::prop_assert_eq!(size, brute_matching(&edges));
            for (u, &v) in ml.iter().enumerate() {
                if v != NONE {
                    proptest::prop_assert_eq!(mr[v as usize], u as u32);
                    proptest::prop_assert!(edges.contains(&(u as u32, v)));
                }
            }
            let ind = g.max_independent();
            for &(u, v) in &edges {
                proptest::prop_assert!(!(ind.left[u as usize] && ind.right[v as usize]));
            }
            let n = ind.left.iter().chain(&ind.right).filter(|&&x| x).count();
            proptest::prop_assert_eq!(n, left + right - size);
        }
    }

    /// A path of 20,000 alternating edges, matched the wrong way to start with by the layers:
    /// the search's own stack takes the long augmenting paths.
    #[test]
    fn long_paths_do_not_overflow() {
        let n = 20_000u32;
        let mut edges = Vec::new();
        for u in 0..n {
            edges.push((u, u));
            if u + 1 < n {
                edges.push((u, u + 1));
            }
        }
        let g = graph(n as usize, n as usize, &edges);
        let (ml, _) = g.max_matching();
        assert!(ml.iter().all(|&v| v != NONE));
    }
}
