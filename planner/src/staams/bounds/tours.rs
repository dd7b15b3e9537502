//! Exact one-arm tours over every subset of the tasks, and the two-arm bound they give.
//!
//! For each arm, a dynamic program over (set of tasks still to do, station the arm is at)
//! gives `g[X][s]`: the least time for that arm alone to go from station `s` through exactly
//! the tasks of `X` (each at its best stations, in an order its own precedences allow) and
//! home. Clashes, `max_gap`s, the precedences between the two arms' tasks and the one pick
//! per storage slot are relaxed, so from arm positions `s_a` free at `τ_a` with tasks `R`
//! left, `min over X ⊆ R of max(τ_0 + g_0[X][s_0], τ_1 + g_1[R \ X][s_1])` bounds the
//! makespan ([`Tours::split`]). At the root that is the optimum of the problem without
//! those, where the load bound of [`super::Bounds`] only has the average of the arms' loads
//! and a spanning-tree bound on their travel (14-task boards 0–3: 21.2–24.0 s against
//! 22.6–24.0 s for the best plans known, where the load bound said 20.3–21.2 s).
//!
//! Size: `2^n` sets times the stations a task can end at, per arm, so it runs up to
//! [`TOURS_UP_TO`] tasks (16 tasks: 2 × 17 MB kept, twice that while a table is built,
//! 0.13 s).

use super::super::instance::{ArmId, HOME, Instance, StationId};
use super::chain_with;

/// Up to this many tasks [`Tours::new`] runs.
pub(in crate::staams) const TOURS_UP_TO: usize = 16;

/// One way a task ends: the column of its last station, and per entry station the least
/// processing from there to that last station.
type Exit = (usize, Vec<(StationId, f64)>);

/// One arm's tour table.
#[derive(Debug, Clone)]
struct ArmTours {
    /// `col[s]`: the column of station `s` (home and every station a task can end at), or
    /// `u32::MAX`.
    col: Vec<u32>,
    /// Sets per column (`2^n`).
    sets: usize,
    /// `g[c * sets + X]`: least time from column `c`'s station through exactly the tasks
    /// of `X` and home (infinite where the arm cannot do one of them, or its precedences
    /// allow no order). Column by column: a node's bound reads one column per arm.
    g: Vec<f64>,
    /// `h[X]`: the same from the start of the first task of `X` (its entry travel left
    /// out), for an arm whose next task cannot start before a given time.
    h: Vec<f64>,
}

impl ArmTours {
    /// The tour table of arm `a`; `pred[t]`: the tasks that must (transitively) end
    /// before `t` starts.
    #[allow(clippy::needless_range_loop)]
    fn new(inst: &Instance, a: ArmId, pred: &[u32]) -> ArmTours {
        let n = inst.tasks.len();
        let inf = f64::INFINITY;
        let arm = &inst.arms[a];
        // Columns: home first, then each station some task ends at.
        let mut col = vec![u32::MAX; arm.stations.len()];
        let mut station_of: Vec<StationId> = vec![HOME];
        col[HOME] = 0;
        // Per task: its exits (column, and per entry station the least processing from it).
        let mut exits: Vec<Vec<Exit>> = vec![Vec::new(); n];
        for t in 0..n {
            if !inst.can_do(t, a) || inst.tasks[t].actions.is_empty() {
                continue;
            }
            let entries = inst.stations(t, a, 0);
            // per entry, the least processing to each last station
            let per_entry: Vec<Vec<(StationId, f64)>> = entries
                .iter()
                .map(|&e| {
                    let only = |s| if s == e { 0.0 } else { inf };
                    chain_with(inst, t, a, &only, &|p, q| arm.travel(p, q), &|k, _| {
                        inst.duration(t, k)
                    })
                })
                .collect();
            let k = inst.tasks[t].actions.len() - 1;
            for (xi, &x) in inst.stations(t, a, k).iter().enumerate() {
                if col[x] == u32::MAX {
                    col[x] = station_of.len() as u32;
                    station_of.push(x);
                }
                let from = entries
                    .iter()
                    .zip(&per_entry)
                    .map(|(&e, ends)| (e, ends.get(xi).map_or(inf, |c| c.1)))
                    .filter(|c| c.1.is_finite())
                    .collect();
                exits[t].push((col[x] as usize, from));
            }
        }
        let cols = station_of.len();
        // into[c][t]: per exit of t, the least travel from column c's station into t plus
        // its processing to that exit
        let into: Vec<Vec<Vec<(usize, f64)>>> = station_of
            .iter()
            .map(|&s| {
                exits
                    .iter()
                    .map(|xs| {
                        xs.iter()
                            .map(|(x, from)| {
                                let c = from
                                    .iter()
                                    .map(|&(e, p)| arm.travel(s, e) + p)
                                    .fold(inf, f64::min);
                                (*x, c)
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let full = 1usize << n;
        // per task, the least processing to each exit column, from any entry
        let own: Vec<Vec<(usize, f64)>> = exits
            .iter()
            .map(|xs| {
                xs.iter()
                    .map(|(x, from)| (*x, from.iter().map(|e| e.1).fold(inf, f64::min)))
                    .collect()
            })
            .collect();
        let mut g = vec![inf; full * cols];
        let mut h = vec![inf; full];
        h[0] = 0.0;
        for c in 0..cols {
            g[c] = arm.travel(station_of[c], HOME);
        }
        let doable: u32 = (0..n)
            .filter(|&t| !exits[t].is_empty())
            .fold(0, |m, t| m | 1 << t);
        for x in 1..full {
            if x as u32 & !doable != 0 {
                continue;
            }
            // the first task j of X: none of X must come before it
            for j in 0..n {
                let bit = 1usize << j;
                if x & bit == 0 || pred[j] as usize & x != 0 {
                    continue;
                }
                let rest = (x ^ bit) * cols;
                for &(xc, p) in &own[j] {
                    h[x] = h[x].min(p + g[rest + xc]);
                }
                for c in 0..cols {
                    let mut best = g[x * cols + c];
                    for &(xc, v) in &into[c][j] {
                        let total = v + g[rest + xc];
                        if total < best {
                            best = total;
                        }
                    }
                    g[x * cols + c] = best;
                }
            }
        }
        // built set by set (a set's row reads the rows of smaller sets), read column by column
        let mut by_col = vec![inf; full * cols];
        for (x, row) in g.chunks_exact(cols).enumerate() {
            for (c, &v) in row.iter().enumerate() {
                by_col[c * full + x] = v;
            }
        }
        ArmTours {
            col,
            sets: full,
            g: by_col,
            h,
        }
    }

    /// The column of station `s`: `g[X]` from there for every set `X` (`None` where `s`
    /// is neither home nor a station a task ends at).
    fn column(&self, s: StationId) -> Option<&[f64]> {
        let c = *self.col.get(s)? as usize;
        (c != u32::MAX as usize).then(|| &self.g[c * self.sets..(c + 1) * self.sets])
    }

    /// `g[X]` from station `s` (infinite where `s` is not a column).
    #[cfg(test)]
    fn from(&self, x: usize, s: StationId) -> f64 {
        self.column(s).map_or(f64::INFINITY, |g| g[x])
    }
}

/// Both arms' tour tables (see the module doc).
#[derive(Debug, Clone)]
pub(in crate::staams) struct Tours {
    arms: [ArmTours; 2],
}

impl Tours {
    /// The tables of a two-arm instance of at most [`TOURS_UP_TO`] tasks (else `None`).
    pub(in crate::staams) fn new(inst: &Instance) -> Option<Tours> {
        let n = inst.tasks.len();
        if inst.arms.len() != 2 || n > TOURS_UP_TO || n == 0 {
            return None;
        }
        let pred = predecessors(inst);
        let arms = [ArmTours::new(inst, 0, &pred), ArmTours::new(inst, 1, &pred)];
        Some(Tours { arms })
    }

    /// The least over the splits of `rest` (bit `t`: task `t` left) of the later arm's
    /// end, each arm `a` leaving station `at[a]` at `time[a]` through its part and home,
    /// where no task of `rest` starts before `floor`; `stop`: a value at which the caller's
    /// bound stands anyway, so the search of the splits ends as soon as one comes to it
    /// (the result is then at most `stop`).
    pub(in crate::staams) fn split(
        &self,
        rest: usize,
        at: [StationId; 2],
        time: [f64; 2],
        floor: f64,
        stop: f64,
    ) -> f64 {
        let [a0, a1] = &self.arms;
        let (Some(g0), Some(g1)) = (a0.column(at[0]), a1.column(at[1])) else {
            return f64::NEG_INFINITY;
        };
        let side = [
            Side {
                g: g0,
                h: &a0.h,
                time: time[0],
                floor,
            },
            Side {
                g: g1,
                h: &a1.h,
                time: time[1],
                floor,
            },
        ];
        // The tasks the arms differ most on first: deciding those early lifts the partial
        // splits' ends soonest (random states of 14-task boards: 2 to 5.6 times fewer
        // steps than in task order).
        let mut keyed = [(0.0f64, 0u8); TOURS_UP_TO];
        let mut m = 0;
        for t in 0..TOURS_UP_TO {
            if rest >> t & 1 == 1 {
                let b = 1usize << t;
                keyed[m] = (-(side[0].end(b) - side[1].end(b)).abs(), t as u8);
                m += 1;
            }
        }
        keyed[..m].sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut tasks = [0u8; TOURS_UP_TO];
        for (slot, k) in tasks.iter_mut().zip(&keyed[..m]) {
            *slot = k.1;
        }
        let mut search = SplitSearch {
            side,
            tasks: &tasks[..m],
            best: f64::INFINITY,
            stop,
        };
        search.go(0, [0, 0]);
        search.best
    }

    /// The bound at the root: both arms at home at time 0, every task left.
    pub(in crate::staams) fn root(&self) -> f64 {
        // every task left: the sets run from 0 to all tasks' bits
        let all = self.arms[0].sets - 1;
        self.split(all, [HOME, HOME], [0.0, 0.0], 0.0, f64::NEG_INFINITY)
    }

    /// One arm's tour from `s` through the tasks of `x`, and from the start of its
    /// first task (for tests).
    #[cfg(test)]
    fn arm(&self, a: ArmId, x: usize, s: StationId) -> (f64, f64) {
        (self.arms[a].from(x, s), self.arms[a].h[x])
    }
}

/// `pred[t]`: bit `u` set where `u` must (transitively) end before `t` starts.
fn predecessors(inst: &Instance) -> Vec<u32> {
    let n = inst.tasks.len();
    let mut pred = vec![0u32; n];
    // until nothing changes (n is at most TOURS_UP_TO)
    loop {
        let mut changed = false;
        for t in 0..n {
            let mut m = pred[t];
            for &p in inst.preds(t) {
                if p < n && p != t {
                    m |= (1u32 << p) | pred[p];
                }
            }
            if m != pred[t] {
                pred[t] = m;
                changed = true;
            }
        }
        if !changed {
            return pred;
        }
    }
}

/// One arm's side of [`Tours::split`]: its tour column, its tours from the first task's
/// start, when it is free, and the time before which no task starts.
struct Side<'a> {
    g: &'a [f64],
    h: &'a [f64],
    time: f64,
    floor: f64,
}

impl Side<'_> {
    /// The arm's least end with the tasks of `x`.
    fn end(&self, x: usize) -> f64 {
        let v = self.time + self.g[x];
        if x == 0 {
            v
        } else {
            v.max(self.floor + self.h[x])
        }
    }
}

/// The least over the splits of `tasks` of the later arm's end, by branch and bound over
/// the tasks one by one: an arm's end only grows with its set (its tours, on metric
/// travel, are no shorter with one task more), so a partial split's two ends bound every
/// split that completes it.
struct SplitSearch<'a> {
    side: [Side<'a>; 2],
    tasks: &'a [u8],
    best: f64,
    stop: f64,
}

impl SplitSearch<'_> {
    /// Tasks from `i` on still to place; `sets[a]`: arm `a`'s so far.
    fn go(&mut self, i: usize, sets: [usize; 2]) {
        let Some(&t) = self.tasks.get(i) else {
            let v = self.side[0].end(sets[0]).max(self.side[1].end(sets[1]));
            self.best = self.best.min(v);
            return;
        };
        let bit = 1usize << t;
        let to0 = [sets[0] | bit, sets[1]];
        let to1 = [sets[0], sets[1] | bit];
        let low = |s: [usize; 2]| self.side[0].end(s[0]).max(self.side[1].end(s[1]));
        let (l0, l1) = (low(to0), low(to1));
        let order = if l0 <= l1 {
            [(l0, to0), (l1, to1)]
        } else {
            [(l1, to1), (l0, to0)]
        };
        for (l, s) in order {
            if l < self.best && self.best > self.stop {
                self.go(i + 1, s);
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::super::super::instance::{ArmId, HOME, Instance, StationId};
    use super::{Tours, predecessors};
    use crate::staams::{GeneratorConfig, generate};

    /// Every station chain of `t` on arm `a` with its time from its first station to its
    /// last (the actions' durations and the travels between them).
    fn chains(inst: &Instance, t: usize, a: ArmId) -> Vec<(StationId, StationId, f64)> {
        let arm = &inst.arms[a];
        let mut out = vec![(usize::MAX, usize::MAX, 0.0)];
        for k in 0..inst.tasks[t].actions.len() {
            let mut next = Vec::new();
            for &(first, last, c) in &out {
                for &s in inst.stations(t, a, k) {
                    let hop = if last == usize::MAX {
                        0.0
                    } else {
                        arm.travel(last, s)
                    };
                    let first = if first == usize::MAX { s } else { first };
                    next.push((first, s, c + hop + inst.duration(t, k)));
                }
            }
            out = next;
        }
        out
    }

    /// The least time from `at` through the tasks of `left` and home, over every order
    /// the precedences allow and every station chain, tried one by one; with `entry`
    /// false the first task's entry travel is left out.
    fn brute(
        inst: &Instance,
        a: ArmId,
        pred: &[u32],
        at: StationId,
        left: u32,
        entry: bool,
    ) -> f64 {
        let arm = &inst.arms[a];
        if left == 0 {
            return arm.travel(at, HOME);
        }
        let mut best = f64::INFINITY;
        for t in 0..inst.tasks.len() {
            if left >> t & 1 == 0 || pred[t] & left != 0 {
                continue;
            }
            if !inst.can_do(t, a) {
                return f64::INFINITY;
            }
            for (first, last, c) in chains(inst, t, a) {
                let go = if entry { arm.travel(at, first) } else { 0.0 };
                best = best.min(go + c + brute(inst, a, pred, last, left & !(1 << t), true));
            }
        }
        best
    }

    /// On small generated boards (glue points, bolts from storages, orderings), every
    /// entry of both arms' tables is the least over every order and station chain, from
    /// home and from every station a task ends at; and the root bound is the least split.
    #[test]
    fn the_tables_are_the_least_tours_over_every_order() {
        let mut checked = 0;
        for seed in 0..6u64 {
            let g = generate(&GeneratorConfig {
                tasks: 5,
                seed,
                ..GeneratorConfig::default()
            })
            .unwrap();
            let inst = g.instance.metric_closure();
            let tours = Tours::new(&inst).unwrap();
            let pred = predecessors(&inst);
            let n = inst.tasks.len();
            for a in 0..2 {
                let mut from: Vec<StationId> = vec![HOME];
                for t in 0..n {
                    if inst.can_do(t, a) {
                        let k = inst.tasks[t].actions.len() - 1;
                        from.extend_from_slice(inst.stations(t, a, k));
                    }
                }
                for x in 0..1u32 << n {
                    for &s in &from {
                        let (g, _) = tours.arm(a, x as usize, s);
                        let want = brute(&inst, a, &pred, s, x, true);
                        assert!(
                            (g - want).abs() < 1e-9 || g == want,
                            "seed {seed} arm {a} set {x:b} from {s}: {g} against {want}"
                        );
                        checked += 1;
                    }
                    let (_, h) = tours.arm(a, x as usize, HOME);
                    let want = if x == 0 {
                        0.0
                    } else {
                        brute(&inst, a, &pred, HOME, x, false)
                    };
                    assert!(
                        (h - want).abs() < 1e-9 || h == want,
                        "seed {seed} arm {a} set {x:b} from its first task: {h} against {want}"
                    );
                }
            }
            let full = (1u32 << n) - 1;
            let root = (0..=full)
                .map(|x| {
                    brute(&inst, 0, &pred, HOME, x, true).max(brute(
                        &inst,
                        1,
                        &pred,
                        HOME,
                        full & !x,
                        true,
                    ))
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                (tours.root() - root).abs() < 1e-9,
                "seed {seed}: root {} against {root}",
                tours.root()
            );
        }
        assert!(checked >= 2000, "{checked} entries");
    }

    /// At random arm positions, times, floors and task sets, the split's branch and bound
    /// gives the least over every split tried one by one, and with a `stop` it ends at or
    /// below `stop` only where the least is there too.
    #[test]
    fn the_split_is_the_least_over_every_split() {
        let g = generate(&GeneratorConfig {
            tasks: 9,
            seed: 3,
            ..GeneratorConfig::default()
        })
        .unwrap();
        let inst = g.instance.metric_closure();
        let tours = Tours::new(&inst).unwrap();
        let n = inst.tasks.len();
        let ends: Vec<Vec<StationId>> = (0..2)
            .map(|a| {
                let mut v = vec![HOME];
                for t in 0..n {
                    if inst.can_do(t, a) {
                        v.extend_from_slice(inst.stations(t, a, inst.tasks[t].actions.len() - 1));
                    }
                }
                v
            })
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..300 {
            let rest = rng.random_range(0..1usize << n);
            let at = [0, 1].map(|a| ends[a][rng.random_range(0..ends[a].len())]);
            let time = [rng.random_range(0.0..8.0), rng.random_range(0.0..8.0)];
            let floor = rng.random_range(0.0..10.0);
            let end = |a: usize, x: usize| {
                let (g, h) = tours.arm(a, x, at[a]);
                if x == 0 {
                    time[a] + g
                } else {
                    (time[a] + g).max(floor + h)
                }
            };
            let mut want = f64::INFINITY;
            let mut x = rest;
            loop {
                want = want.min(end(0, x).max(end(1, rest ^ x)));
                if x == 0 {
                    break;
                }
                x = (x - 1) & rest;
            }
            let got = tours.split(rest, at, time, floor, f64::NEG_INFINITY);
            assert!(
                (got - want).abs() < 1e-9,
                "set {rest:b}: {got} against {want}"
            );
            let stop = want + rng.random_range(-2.0..2.0);
            let early = tours.split(rest, at, time, floor, stop);
            assert!(
                early >= want - 1e-9,
                "set {rest:b}: {early} below the least {want}"
            );
            if early > stop + 1e-9 {
                assert!(
                    (early - want).abs() < 1e-9,
                    "set {rest:b}: {early} against {want}"
                );
            }
        }
    }
}
