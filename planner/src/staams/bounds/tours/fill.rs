//! The dynamic program that fills one arm's tour table.
//!
//! A table holds, per column `c` (home or a station a task ends at) and per set `X` of
//! its tasks, the least time from `c` through `X` and home, column by column
//! (`g[c * stride + X]`): a node's bound reads one column per arm, over many sets. The
//! dynamic program goes through the sets in blocks of [`LANES`]: a column's entries for
//! one block are one cache line, and every set of a block is updated at once.

use std::sync::atomic::{AtomicBool, Ordering};

use super::memory::Floats;

/// Sets in one block of a table: a column's entries for a block's sets share a cache line.
pub(super) const LANES: usize = 8;
/// Entries between the end of one column and the start of the next: columns `2^m` sets
/// apart would all fall in the same cache sets, and the build writes a line of each per
/// block.
const PAD: usize = 16;

/// The dynamic program of one arm's table (see [`super::table::ArmTours::new`]).
pub(super) struct Dp<'a> {
    /// Tabled tasks.
    pub(super) m: usize,
    /// Columns: home and each station a task ends at.
    pub(super) cols: usize,
    /// Per tabled task, its exits: (column, least processing to it from any entry).
    pub(super) own: &'a [Vec<(usize, f64)>],
    /// Per tabled task, `into[j][k * cols + c]`: the least travel from column `c`'s
    /// station into it plus its processing to its `k`-th exit.
    pub(super) into: &'a [Vec<f64>],
    /// Per tabled task, the table's bits of the tasks that must come before it.
    pub(super) local_pred: &'a [usize],
    /// The table's bits of the tasks the arm can do.
    pub(super) doable: usize,
    /// Per column, the table's bits of the tasks ending there (0 where one it leaves out
    /// does too).
    pub(super) owners: &'a [usize],
    /// Per column, the travel home.
    pub(super) home: Vec<f64>,
}

impl Dp<'_> {
    /// `g` and `h` of [`super::table::ArmTours`] (`None` once `stop` is set, read every
    /// 512 blocks).
    ///
    /// Block by block of [`LANES`] sets, in the order of the sets, into a block's
    /// scratch rows (every column side by side) and then out to the columns: first each
    /// task outside the block's own bits, one pass over the block's live columns with all
    /// its lanes at once (the compiler vectorises it), from one line of each of the
    /// task's exit columns in the block without it; then lane by lane, the tasks of the
    /// block's own bits, which read earlier lanes of the block. Set by set, a build reads
    /// and writes one entry of each column at a time. Both arms' 20-task tables of boards
    /// 0-3, the least of three builds: 1.05-1.26 s set by set, 0.34-0.47 s in blocks on
    /// huge pages ([`Floats`]; kept in blocks with every column of a set side by side,
    /// the tables took 0.29-0.43 s, but the node bounds read them across all of memory).
    pub(super) fn fill(&self, stop: &AtomicBool) -> Option<(Floats, Floats, usize)> {
        let (m, cols) = (self.m, self.cols);
        let inf = f64::INFINITY;
        let full = 1usize << m;
        let blocks = full.div_ceil(LANES);
        // written block by block, each once and in full (no pass to fill it first)
        let stride = blocks * LANES + PAD;
        let mut g = Floats::new(cols * stride, 0.0);
        let mut h = Floats::new(blocks * LANES, inf);
        let mut out = vec![inf; cols * LANES];
        let mut bufs: Buffers = (Vec::with_capacity(cols), Vec::new());
        for blk in 0..blocks {
            if blk & 0x1ff == 1 && stop.load(Ordering::Relaxed) {
                return None;
            }
            let base = blk * LANES;
            out.fill(inf);
            if base & !self.doable & !(LANES - 1) == 0 {
                self.block(
                    base,
                    &g,
                    stride,
                    &mut out,
                    &mut h[base..base + LANES],
                    &mut bufs,
                );
            }
            for (c, row) in out.chunks_exact(LANES).enumerate() {
                g[c * stride + base..][..LANES].copy_from_slice(row);
            }
        }
        Some((g, h, stride))
    }

    /// The block of the sets from `base` on into `out` (`out[c * LANES + l]`: set `base +
    /// l` from column `c`, all infinite at first) and `hb`, from the blocks before it in
    /// `g`.
    fn block(
        &self,
        base: usize,
        g: &[f64],
        stride: usize,
        out: &mut [f64],
        hb: &mut [f64],
        (live, ons): &mut Buffers,
    ) {
        let (m, cols) = (self.m, self.cols);
        let inf = f64::INFINITY;
        let full = 1usize << m;
        let low = m.min(LANES.trailing_zeros() as usize);
        // the columns some set of the block has (a column whose tasks all are in the
        // block's bits above its own is left out of all its sets)
        live.clear();
        live.extend((0..cols).filter(|&c| self.owners[c] == 0 || self.owners[c] & !base != 0));
        // the tasks outside the block's own bits, first in the block's sets: the
        // reads from the blocks without them first, all at once (each a line far
        // back in memory, their waits overlap), then the passes over the columns
        ons.clear();
        for j in low..m {
            let bit = 1usize << j;
            let pred = self.local_pred[j];
            if base & bit == 0 || pred & base & !(LANES - 1) != 0 {
                continue;
            }
            for (k, &(xc, p)) in self.own[j].iter().enumerate() {
                let from = &g[xc * stride + (base ^ bit)..][..LANES];
                let mut on = [inf; LANES];
                for (l, v) in on.iter_mut().enumerate() {
                    if l & pred == 0 {
                        *v = from[l];
                    }
                }
                for (hl, &v) in hb.iter_mut().zip(&on) {
                    let w = p + v;
                    *hl = if w < *hl { w } else { *hl };
                }
                ons.push((j, k, on));
            }
        }
        for &(j, k, on) in ons.iter() {
            let into = &self.into[j][k * cols..(k + 1) * cols];
            for &c in live.iter() {
                let t = into[c];
                let row = &mut out[c * LANES..(c + 1) * LANES];
                for (r, &v) in row.iter_mut().zip(&on) {
                    let w = t + v;
                    *r = if w < *r { w } else { *r };
                }
            }
        }
        for l in 0..LANES.min(full) {
            let x = base + l;
            if x == 0 {
                for (c, &v) in self.home.iter().enumerate() {
                    out[c * LANES] = v;
                }
                hb[0] = 0.0;
                continue;
            }
            if x & !self.doable != 0 {
                for c in 0..cols {
                    out[c * LANES + l] = inf;
                }
                hb[l] = inf;
                continue;
            }
            // the tasks of the block's own bits, from earlier lanes
            for j in 0..low {
                let bit = 1usize << j;
                if x & bit == 0 || self.local_pred[j] & x != 0 {
                    continue;
                }
                let r = l ^ bit;
                for (&(xc, p), into) in self.own[j].iter().zip(self.into[j].chunks_exact(cols)) {
                    let on = out[xc * LANES + r];
                    hb[l] = hb[l].min(p + on);
                    for &c in live.iter() {
                        let w = into[c] + on;
                        let e = &mut out[c * LANES + l];
                        *e = if w < *e { w } else { *e };
                    }
                }
            }
            for &c in live.iter() {
                let o = self.owners[c];
                if o != 0 && o & !x == 0 {
                    out[c * LANES + l] = inf;
                }
            }
        }
    }
}

/// A block's live columns and its reads from earlier blocks, kept from block to block.
type Buffers = (Vec<usize>, Vec<(usize, usize, [f64; LANES])>);

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use std::sync::atomic::AtomicBool;

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::Dp;

    /// The recurrence set by set, as written: `g[X]` from column `c` is the least over the
    /// tasks `j` of `X` that none of `X` must precede of the way into `j` to an exit and
    /// on from there through the rest; left out (infinite) where the arm cannot do a task
    /// of `X`, or where every task ending at `c` is in `X`.
    fn plain(dp: &Dp) -> (Vec<Vec<f64>>, Vec<f64>) {
        let inf = f64::INFINITY;
        let full = 1usize << dp.m;
        let mut g = vec![vec![inf; full]; dp.cols];
        let mut h = vec![inf; full];
        for (c, &v) in dp.home.iter().enumerate() {
            g[c][0] = v;
        }
        h[0] = 0.0;
        for x in 1..full {
            if x & !dp.doable != 0 {
                continue;
            }
            for j in (0..dp.m).filter(|&j| x >> j & 1 == 1 && dp.local_pred[j] & x == 0) {
                let rest = x ^ 1 << j;
                for (k, &(xc, p)) in dp.own[j].iter().enumerate() {
                    let on = g[xc][rest];
                    h[x] = h[x].min(p + on);
                    let into = &dp.into[j][k * dp.cols..(k + 1) * dp.cols];
                    for ((gc, &o), &t) in g.iter_mut().zip(dp.owners).zip(into) {
                        if o == 0 || o & !x != 0 {
                            gc[x] = gc[x].min(t + on);
                        }
                    }
                }
            }
        }
        (g, h)
    }

    /// On random inputs of 0 to 11 tasks (fewer sets than a block, one block, many), with
    /// random exits, precedences, tasks the arm cannot do and columns shared with tasks the
    /// table leaves out, the blocked build gives every entry of the plain recurrence.
    #[test]
    fn the_blocked_build_is_the_plain_recurrence() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut checked = 0;
        for case in 0..300 {
            let m = case % 12;
            let cols = rng.random_range(1..=9);
            let own: Vec<Vec<(usize, f64)>> = (0..m)
                .map(|_| {
                    let ways = if rng.random_bool(0.1) {
                        0
                    } else {
                        rng.random_range(1..=3)
                    };
                    (0..ways)
                        .map(|_| {
                            (
                                rng.random_range(1..cols.max(2)).min(cols - 1),
                                rng.random_range(1.0..3.0),
                            )
                        })
                        .collect()
                })
                .collect();
            let into: Vec<Vec<f64>> = own
                .iter()
                .map(|ways| {
                    (0..ways.len() * cols)
                        .map(|_| rng.random_range(1.0..5.0))
                        .collect()
                })
                .collect();
            // precedences among the tasks of a random order, as a transitive closure
            let mut order: Vec<usize> = (0..m).collect();
            for i in (1..m).rev() {
                order.swap(i, rng.random_range(0..=i));
            }
            let mut local_pred = vec![0usize; m];
            for (i, &t) in order.iter().enumerate() {
                for &u in &order[..i] {
                    if rng.random_bool(0.15) {
                        local_pred[t] |= 1 << u | local_pred[u];
                    }
                }
            }
            let doable = (0..m)
                .filter(|&j| !own[j].is_empty())
                .fold(0, |s, j| s | 1 << j);
            let mut owners = vec![0usize; cols];
            for (j, ways) in own.iter().enumerate() {
                for &(xc, _) in ways {
                    owners[xc] |= 1 << j;
                }
            }
            for o in owners.iter_mut() {
                if rng.random_bool(0.2) {
                    *o = 0;
                }
            }
            let dp = Dp {
                m,
                cols,
                own: &own,
                into: &into,
                local_pred: &local_pred,
                doable,
                owners: &owners,
                home: (0..cols).map(|_| rng.random_range(0.5..2.0)).collect(),
            };
            let (g, h, stride) = dp.fill(&AtomicBool::new(false)).unwrap();
            let (want_g, want_h) = plain(&dp);
            for x in 0..1usize << m {
                assert_eq!(h[x], want_h[x], "case {case} set {x:b}: h");
                for c in 0..cols {
                    assert_eq!(
                        g[c * stride + x],
                        want_g[c][x],
                        "case {case} set {x:b} column {c}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 100_000, "{checked}");
    }
}
