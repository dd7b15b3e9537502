//! The closure of an overlap search: which pairs of occupancies it has looked at and which
//! it reached, and one step of it from a reached pair.
//!
//! From a pair, one arm moves on (the other stays), or both at once where neither can
//! alone. A dwell or a travel's last phase leads to the first phases of every travel out of
//! its station, about as many as the arm has stations, and most of those pairs are looked
//! at already. Those phases are numbered side by side ([`Occs`]), so each occupancy's
//! successors are a few words of a bit row ([`Succ`]), and the pairs are kept twice, by
//! rows of arm 0 and by columns of arm 1: a fan-out of either arm reads a few words of one
//! row for what is new, where a pair at a time took a read each (and missed the caches).

use super::bits::{Bits, bits};
use super::phases::{Compat, Occs};

/// Each occupancy's successors (itself left out), as `(word, bits)` of a bit row.
pub(super) struct Succ {
    start: Vec<usize>,
    words: Vec<(usize, u64)>,
}

impl Succ {
    /// The successors of every occupancy of `occs` ([`Occs::next`]).
    pub(super) fn new(occs: &Occs) -> Succ {
        let mut next = Vec::new();
        let mut s = Succ {
            start: vec![0],
            words: Vec::new(),
        };
        for i in 0..occs.count() {
            occs.next(i, &mut next);
            next.retain(|&x| x != i);
            next.sort_unstable();
            next.dedup();
            let first = s.words.len();
            for &x in &next {
                let (w, bit) = (x >> 6, 1u64 << (x & 63));
                let len = s.words.len();
                match s.words.last_mut() {
                    Some(last) if len > first && last.0 == w => last.1 |= bit,
                    _ => s.words.push((w, bit)),
                }
            }
            s.start.push(s.words.len());
        }
        s
    }

    /// Occupancy `i`'s successors.
    fn of(&self, i: usize) -> &[(usize, u64)] {
        &self.words[self.start[i]..self.start[i + 1]]
    }
}

/// The pairs looked at and reached: by rows (`[2 * (i * words[0] + j / 64)]` looked at,
/// the next word reached) and the same by columns (`[2 * (j * words[1] + i / 64)]`).
pub(super) struct Reach {
    m: [usize; 2],
    words: [usize; 2],
    rows: Vec<u64>,
    cols: Vec<u64>,
}

impl Reach {
    /// Nothing looked at, for `m[0] x m[1]` pairs.
    pub(super) fn new(m: [usize; 2]) -> Reach {
        let words = [m[1].div_ceil(64), m[0].div_ceil(64)];
        Reach {
            m,
            words,
            rows: vec![0; 2 * m[0] * words[0]],
            cols: vec![0; 2 * m[1] * words[1]],
        }
    }

    /// Marks the unlooked pair `(i, j)` looked at, and reached where `free`.
    fn mark(&mut self, i: usize, j: usize, free: bool) {
        let k = 2 * (i * self.words[0] + (j >> 6));
        let c = 2 * (j * self.words[1] + (i >> 6));
        let (bj, bi) = (1u64 << (j & 63), 1u64 << (i & 63));
        self.rows[k] |= bj;
        self.cols[c] |= bi;
        if free {
            self.rows[k + 1] |= bj;
            self.cols[c + 1] |= bi;
        }
    }

    /// Whether pair `(i, j)` can be reached (`free` says, the first time it is asked);
    /// a pair newly reached goes on `stack`.
    pub(super) fn look(
        &mut self,
        i: usize,
        j: usize,
        stack: &mut Vec<(u32, u32)>,
        free: &mut impl FnMut(usize, usize) -> bool,
    ) -> bool {
        let k = 2 * (i * self.words[0] + (j >> 6));
        let bit = 1u64 << (j & 63);
        if self.rows[k] & bit == 0 {
            let f = free(i, j);
            self.mark(i, j, f);
            if f {
                // both below the pair table's 2^25
                stack.push((i as u32, j as u32));
            }
        }
        self.rows[k + 1] & bit != 0
    }

    /// One step from the reached pair `(i, j)`: every pair one arm's move leads to, and
    /// where neither arm's move alone is free, the pairs both moves lead to.
    pub(super) fn step(
        &mut self,
        (i, j): (usize, usize),
        succ: &[Succ; 2],
        stack: &mut Vec<(u32, u32)>,
        free: &mut impl FnMut(usize, usize) -> bool,
        stuck: &mut [Vec<usize>; 2],
    ) {
        // arm 1 moves along row i, arm 0 along column j
        self.fan(1, (i, j), succ[1].of(j), stack, free, &mut stuck[1]);
        self.fan(0, (i, j), succ[0].of(i), stack, free, &mut stuck[0]);
        for &a in &stuck[0] {
            for &b in &stuck[1] {
                self.look(a, b, stack, free);
            }
        }
    }

    /// Arm `arm` moves from `(i, j)` to each of `words` (its successors), the other arm
    /// staying: the pairs not looked at yet are looked at, and `stuck` gets the
    /// successors whose pair is not reached.
    fn fan(
        &mut self,
        arm: usize,
        (i, j): (usize, usize),
        words: &[(usize, u64)],
        stack: &mut Vec<(u32, u32)>,
        free: &mut impl FnMut(usize, usize) -> bool,
        stuck: &mut Vec<usize>,
    ) {
        stuck.clear();
        for &(w, mask) in words {
            // arm 1's successors are in row i, arm 0's in column j
            let k = if arm == 1 {
                2 * (i * self.words[0] + w)
            } else {
                2 * (j * self.words[1] + w)
            };
            let looked = if arm == 1 { self.rows[k] } else { self.cols[k] };
            for b in bits(mask & !looked) {
                let (a, c) = if arm == 1 {
                    (i, w * 64 + b)
                } else {
                    (w * 64 + b, j)
                };
                let f = free(a, c);
                self.mark(a, c, f);
                if f {
                    stack.push((a as u32, c as u32));
                }
            }
            let reached = if arm == 1 {
                self.rows[k + 1]
            } else {
                self.cols[k + 1]
            };
            stuck.extend(bits(mask & !reached).map(|b| w * 64 + b));
        }
    }

    /// The pairs reached: the rows' second words, which are laid out as [`Bits`] rows.
    pub(super) fn pairs(&self) -> Bits {
        let reached = self.rows.iter().skip(1).step_by(2).copied().collect();
        Bits::from_words(self.m[0], self.m[1], reached)
    }
}

/// Whether a pair can be reached: both in the region and under way at once.
pub(super) fn free_pairs<'a>(
    inside: &'a [Vec<bool>; 2],
    compat: &'a mut Compat<'_>,
) -> impl FnMut(usize, usize) -> bool + 'a {
    move |i, j| inside[0][i] && inside[1][j] && compat.ok(i, j)
}

#[cfg(test)]
mod tests {
    use std::collections::VecDeque;

    use rand::{Rng, SeedableRng};

    use super::*;

    /// The closure a pair at a time, as the search was first written.
    fn plain(
        m: [usize; 2],
        next: &[Vec<Vec<usize>>; 2],
        free: &dyn Fn(usize, usize) -> bool,
        starts: &[(usize, usize)],
    ) -> Vec<Vec<bool>> {
        let mut state = vec![vec![0u8; m[1]]; m[0]];
        let mut queue = VecDeque::new();
        let mut push = |i: usize, j: usize, queue: &mut VecDeque<(usize, usize)>| {
            if state[i][j] == 0 {
                state[i][j] = if free(i, j) { 2 } else { 1 };
                if state[i][j] == 2 {
                    queue.push_back((i, j));
                }
            }
            state[i][j] == 2
        };
        for &(i, j) in starts {
            push(i, j, &mut queue);
        }
        while let Some((i, j)) = queue.pop_front() {
            let ni: Vec<usize> = next[0][i]
                .iter()
                .copied()
                .filter(|&a| a != i && !push(a, j, &mut queue))
                .collect();
            let nj: Vec<usize> = next[1][j]
                .iter()
                .copied()
                .filter(|&b| b != j && !push(i, b, &mut queue))
                .collect();
            for &a in &ni {
                for &b in &nj {
                    push(a, b, &mut queue);
                }
            }
        }
        state
            .into_iter()
            .map(|r| r.into_iter().map(|s| s == 2).collect())
            .collect()
    }

    /// Random successor graphs and free pairs (rows over 64 bits wide, so that fan-outs
    /// span words): the word-wise closure reaches exactly what the plain one does.
    #[test]
    fn the_word_wise_closure_reaches_what_a_pair_at_a_time_does() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..60 {
            let m = [rng.random_range(1..150), rng.random_range(1..150)];
            let next: [Vec<Vec<usize>>; 2] = [0, 1].map(|a| {
                (0..m[a])
                    .map(|_| {
                        let k = rng.random_range(0..6);
                        let mut v: Vec<usize> = (0..k).map(|_| rng.random_range(0..m[a])).collect();
                        v.sort_unstable();
                        v.dedup();
                        v
                    })
                    .collect()
            });
            let density = rng.random_range(0.2..0.9);
            let table: Vec<Vec<bool>> = (0..m[0])
                .map(|_| (0..m[1]).map(|_| rng.random_bool(density)).collect())
                .collect();
            let starts: Vec<(usize, usize)> = (0..3)
                .map(|_| (rng.random_range(0..m[0]), rng.random_range(0..m[1])))
                .collect();
            let want = plain(m, &next, &|i, j| table[i][j], &starts);
            let succ = [0, 1].map(|a| {
                let mut s = Succ {
                    start: vec![0],
                    words: Vec::new(),
                };
                for out in &next[a] {
                    for &x in out {
                        s.words.push((x >> 6, 1 << (x & 63)));
                    }
                    s.start.push(s.words.len());
                }
                s
            });
            let mut r = Reach::new(m);
            let mut stack = Vec::new();
            let mut free = |i: usize, j: usize| table[i][j];
            for &(i, j) in &starts {
                r.look(i, j, &mut stack, &mut free);
            }
            let mut stuck = [Vec::new(), Vec::new()];
            while let Some((i, j)) = stack.pop() {
                r.step(
                    (i as usize, j as usize),
                    &succ,
                    &mut stack,
                    &mut free,
                    &mut stuck,
                );
            }
            let got = r.pairs();
            for (i, row) in want.iter().enumerate() {
                for (j, &w) in row.iter().enumerate() {
                    assert_eq!(got.get(i, j), w, "pair ({i}, {j}) of {m:?}");
                }
            }
        }
    }
}
