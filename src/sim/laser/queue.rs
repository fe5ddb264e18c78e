//! The sweep queue: every span of beams a set-up primitive may hit, in a near-to-far visiting
//! order, so the sweeps and the minimum search walk one flat array.

use super::maths::NBUCKETS;
use super::prims::Group;

/// One beam range of one primitive, queued for the sweep.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Item {
    pub lb: f64,
    pub idx: u32,
    pub lo: i32,
    pub hi: i32,
    /// `2·bucket + kind`: its place in the visiting order.
    pub slot: u32,
}

/// Visiting-order slots: a kind (segments, discs) in each distance bucket.
const NSLOTS: usize = 2 * NBUCKETS;

/// Which primitives a group holds, as the visiting order ranks them within a bucket.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    Segments = 0,
    Discs = 1,
}

/// The spans to sweep: `items` as pushed, counted by slot (`count`), then put in slot order
/// by a counting sort (`sorted`, by `Queue::sort`): near buckets first, and within a bucket
/// segments then discs (so the kind of the next primitive is predictable); the order only
/// affects speed. The sweeps walk one flat array, with no list to chase and no empty bucket
/// to test.
#[derive(Debug, Clone)]
pub(super) struct Queue {
    items: Vec<Item>,
    sorted: Vec<Item>,
    /// Items queued.
    pub len: usize,
    count: [u32; NSLOTS],
}

impl Queue {
    pub fn new() -> Self {
        Queue {
            items: Vec::new(),
            sorted: Vec::new(),
            len: 0,
            count: [0; NSLOTS],
        }
    }

    /// Empties the queue, with room for `cap` items.
    #[inline(always)]
    pub fn reset(&mut self, cap: usize) {
        if self.items.len() < cap {
            self.items.resize(cap, Item::default());
            self.sorted.resize(cap, Item::default());
        }
        self.len = 0;
        self.count = [0; NSLOTS];
    }

    /// Queues the non-empty spans of the first `lanes` primitives of `gr` (index `base + j`).
    #[inline(always)]
    pub fn push_group(&mut self, gr: &Group, base: usize, lanes: usize, kind: Kind) {
        for part in [0, 2] {
            let (lo, hi) = (&gr.span[part], &gr.span[part + 1]);
            if (0..lanes).all(|j| lo[j] > hi[j]) {
                continue;
            }
            // Branch-free within the group: every lane is written, only kept ones advance.
            for j in 0..lanes {
                let (k, slot) = (self.len, 2 * gr.key[j] as usize + kind as usize);
                let keep = lo[j] <= hi[j];
                self.items[k] = Item {
                    lb: gr.lb[j],
                    idx: (base + j) as u32,
                    lo: lo[j],
                    hi: hi[j],
                    slot: slot as u32,
                };
                self.count[slot] += keep as u32;
                self.len += keep as usize;
            }
        }
    }

    /// Puts the queued items in slot order (stable).
    #[inline(always)]
    pub fn sort(&mut self) {
        let mut at = [0u32; NSLOTS];
        let mut n = 0;
        for (a, &c) in at.iter_mut().zip(&self.count) {
            *a = n;
            n += c;
        }
        for it in &self.items[..self.len] {
            let a = &mut at[it.slot as usize];
            self.sorted[*a as usize] = *it;
            *a += 1;
        }
    }

    /// The queued items in visiting order (after `sort`).
    #[inline(always)]
    pub fn order(&self) -> &[Item] {
        &self.sorted[..self.len]
    }
}
