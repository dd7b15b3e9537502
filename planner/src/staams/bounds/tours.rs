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
//! Size: `2^n` sets times the stations a task can end at, per arm. Beyond [`TABLE_WIDTH`]
//! tasks (up to [`TOURS_UP_TO`]) each arm's table covers only the [`TABLE_WIDTH`] tasks
//! likeliest on its side (nearest its home against the other arm's); a task it leaves out
//! counts, on that arm, only what it must add to any tour: its processing less the
//! straight travel between its first and last stations (on metric travel, a tour through
//! `X` is at least the tour through the tabled part of `X` plus that for each other task).
//! 16 tasks in a table: 2 × 17 MB kept, twice that while a table is built, 0.13 s.

use super::super::instance::{ArmId, HOME, Instance, StationId, TaskId};
use super::chain_with;

/// At most this many tasks in one arm's table.
pub(in crate::staams) const TABLE_WIDTH: usize = 16;
/// Up to this many tasks [`Tours::new`] runs.
pub(in crate::staams) const TOURS_UP_TO: usize = 18;

/// At most this many steps in one [`Tours::split`] (14-task boards take 20-30 on average;
/// on 18 tasks, where the narrower tables leave many near ties, the budget often ends it).
const SPLIT_STEPS: u32 = 1 << 14;

/// One way a task ends: the column of its last station, and per entry station the least
/// processing from there to that last station.
type Exit = (usize, Vec<(StationId, f64)>);

/// One arm's tour table.
#[derive(Debug, Clone)]
struct ArmTours {
    /// `col[s]`: the column of station `s` (home and every station a task can end at), or
    /// `u32::MAX`.
    col: Vec<u32>,
    /// Sets per column (`2^m` for the `m` tasks of the table).
    sets: usize,
    /// `bit[t]`: task `t`'s bit in the table's sets (0 where the table leaves it out).
    bit: Vec<usize>,
    /// `extra[t]`: what a task the table leaves out adds at least to any of the arm's tours
    /// (0 for a tabled task, infinite where the arm cannot do it).
    extra: Vec<f64>,
    /// `g[c * sets + X]`: least time from column `c`'s station through exactly the tasks
    /// of `X` and home (infinite where the arm cannot do one of them, or its precedences
    /// allow no order). Column by column: a node's bound reads one column per arm.
    g: Vec<f64>,
    /// `h[X]`: the same from the start of the first task of `X` (its entry travel left
    /// out), for an arm whose next task cannot start before a given time.
    h: Vec<f64>,
}

impl ArmTours {
    /// The tour table of arm `a` over the tasks of `tabled`; `pred[t]`: the tasks that
    /// must (transitively) end before `t` starts.
    #[allow(clippy::needless_range_loop)]
    fn new(inst: &Instance, a: ArmId, pred: &[u32], tabled: &[TaskId]) -> ArmTours {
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
        // The table's own numbering of its tasks, and what each task left out adds: on
        // metric travel, taking task t (entered at e, left at x after processing p) out of
        // a tour saves at least p - travel(e, x).
        let mut bit = vec![0usize; n];
        for (i, &t) in tabled.iter().enumerate() {
            bit[t] = 1 << i;
        }
        let extra: Vec<f64> = (0..n)
            .map(|t| {
                if bit[t] != 0 {
                    return 0.0;
                }
                exits[t]
                    .iter()
                    .flat_map(|(x, from)| {
                        from.iter()
                            .map(|&(e, p)| (p - arm.travel(e, station_of[*x])).max(0.0))
                    })
                    .fold(inf, f64::min)
            })
            .collect();
        let local_pred: Vec<usize> = tabled
            .iter()
            .map(|&t| {
                (0..n)
                    .filter(|&u| pred[t] >> u & 1 == 1)
                    .fold(0, |m, u| m | bit[u])
            })
            .collect();
        // into[c][j]: per exit of tabled task j, the least travel from column c's station
        // into it plus its processing to that exit
        let into: Vec<Vec<Vec<(usize, f64)>>> = station_of
            .iter()
            .map(|&s| {
                tabled
                    .iter()
                    .map(|&t| {
                        exits[t]
                            .iter()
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
        let m = tabled.len();
        let full = 1usize << m;
        // per tabled task, the least processing to each exit column, from any entry
        let own: Vec<Vec<(usize, f64)>> = tabled
            .iter()
            .map(|&t| {
                exits[t]
                    .iter()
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
        let doable: usize = (0..m)
            .filter(|&j| !exits[tabled[j]].is_empty())
            .fold(0, |s, j| s | 1 << j);
        for x in 1..full {
            if x & !doable != 0 {
                continue;
            }
            // the first task j of X: none of X must come before it
            for j in 0..m {
                let bit = 1usize << j;
                if x & bit == 0 || local_pred[j] & x != 0 {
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
            bit,
            extra,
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

    /// The least time from `s` through the tasks of `x` (bit `t`: task `t`) and home: the
    /// table's entry for its tasks plus what each task it leaves out adds (infinite where
    /// `s` is not a column).
    #[cfg(test)]
    fn from(&self, x: usize, s: StationId) -> f64 {
        let (local, extra) = self.local(x);
        self.column(s).map_or(f64::INFINITY, |g| g[local] + extra)
    }

    /// The same from the start of the first task of `x`.
    #[cfg(test)]
    fn first_on(&self, x: usize) -> f64 {
        let (local, extra) = self.local(x);
        self.h[local] + extra
    }

    /// The table's set for the tasks of `x`, and what those it leaves out add.
    #[cfg(test)]
    fn local(&self, x: usize) -> (usize, f64) {
        (0..self.bit.len())
            .filter(|&t| x >> t & 1 == 1)
            .fold((0, 0.0), |(l, e), t| (l | self.bit[t], e + self.extra[t]))
    }
}

/// Both arms' tour tables (see the module doc).
#[derive(Debug, Clone)]
pub(in crate::staams) struct Tours {
    arms: [ArmTours; 2],
    /// Per task, its bits in the two tables and what it adds where left out.
    places: Vec<Place>,
    /// Every task's bit.
    all: usize,
}

impl Tours {
    /// The tables of a two-arm instance of at most [`TOURS_UP_TO`] tasks (else `None`).
    pub(in crate::staams) fn new(inst: &Instance) -> Option<Tours> {
        Tours::with_width(inst, TABLE_WIDTH)
    }

    /// [`Tours::new`] with at most `width` tasks in one arm's table.
    fn with_width(inst: &Instance, width: usize) -> Option<Tours> {
        let n = inst.tasks.len();
        if inst.arms.len() != 2 || n > TOURS_UP_TO || n == 0 {
            return None;
        }
        Some(Tours::with_tabled(
            inst,
            [0, 1].map(|a| likeliest(inst, a, width)),
        ))
    }

    /// The tables of arm `a` over the tasks of `tabled[a]`.
    fn with_tabled(inst: &Instance, tabled: [Vec<TaskId>; 2]) -> Tours {
        let n = inst.tasks.len();
        let pred = predecessors(inst);
        let arms = [0, 1].map(|a| ArmTours::new(inst, a, &pred, &tabled[a]));
        let places = (0..n)
            .map(|t| Place {
                bit: [arms[0].bit[t], arms[1].bit[t]],
                extra: [arms[0].extra[t], arms[1].extra[t]],
            })
            .collect();
        Tours {
            arms,
            places,
            all: (1 << n) - 1,
        }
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
        self.split_within(rest, at, time, floor, stop, SPLIT_STEPS)
    }

    /// [`Tours::split`] in at most `steps` steps: the splits not searched by then count
    /// with their partial ends, so the result is still a bound.
    fn split_within(
        &self,
        rest: usize,
        at: [StationId; 2],
        time: [f64; 2],
        floor: f64,
        stop: f64,
        steps: u32,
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
                let one = |a: usize| side[a].end(Part::EMPTY.with(&self.places[t], a));
                keyed[m] = (-(one(0) - one(1)).abs(), t as u8);
                m += 1;
            }
        }
        keyed[..m].sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut tasks = [Place::default(); TOURS_UP_TO];
        for (slot, k) in tasks.iter_mut().zip(&keyed[..m]) {
            *slot = self.places[k.1 as usize];
        }
        let mut search = SplitSearch {
            side,
            tasks: &tasks[..m],
            best: f64::INFINITY,
            stop,
            steps,
            open: f64::INFINITY,
        };
        search.go(0, [Part::EMPTY; 2]);
        search.best.min(search.open)
    }

    /// The bound at the root: both arms at home at time 0, every task left.
    pub(in crate::staams) fn root(&self) -> f64 {
        self.split(self.all, [HOME, HOME], [0.0, 0.0], 0.0, f64::NEG_INFINITY)
    }

    /// One arm's tour from `s` through the tasks of `x`, and from the start of its
    /// first task (for tests).
    #[cfg(test)]
    fn arm(&self, a: ArmId, x: usize, s: StationId) -> (f64, f64) {
        (self.arms[a].from(x, s), self.arms[a].first_on(x))
    }
}

/// The (at most) `width` tasks likeliest on arm `a`'s side, in task order: those the
/// other arm cannot do, then those whose round trip from `a`'s home is shortest against
/// the other arm's (the tasks `a` cannot do are never taken).
fn likeliest(inst: &Instance, a: ArmId, width: usize) -> Vec<TaskId> {
    let n = inst.tasks.len();
    if n <= width {
        return (0..n).collect();
    }
    // the travel from home to the task's first stations and from its last ones back
    let round = |t: TaskId, b: ArmId| {
        if !inst.can_do(t, b) || inst.tasks[t].actions.is_empty() {
            return f64::INFINITY;
        }
        let arm = &inst.arms[b];
        let last = inst.tasks[t].actions.len() - 1;
        let go = inst.stations(t, b, 0).iter().map(|&s| arm.travel(HOME, s));
        let back = inst
            .stations(t, b, last)
            .iter()
            .map(|&s| arm.travel(s, HOME));
        go.fold(f64::INFINITY, f64::min) + back.fold(f64::INFINITY, f64::min)
    };
    let mut key: Vec<(f64, TaskId)> = (0..n)
        .filter(|&t| inst.can_do(t, a))
        .map(|t| {
            let (own, other) = (round(t, a), round(t, 1 - a));
            let k = if other.is_finite() {
                own - other
            } else {
                f64::NEG_INFINITY
            };
            (k, t)
        })
        .collect();
    key.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let mut out: Vec<TaskId> = key.iter().take(width).map(|k| k.1).collect();
    out.sort_unstable();
    out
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

/// One task as the split sees it: its bit in each arm's table, and what it adds on an arm
/// whose table leaves it out.
#[derive(Debug, Clone, Copy, Default)]
struct Place {
    bit: [usize; 2],
    extra: [f64; 2],
}

/// One arm's part of a split: its table's set, what its tasks outside the table add, and
/// whether it has any task.
#[derive(Debug, Clone, Copy)]
struct Part {
    set: usize,
    extra: f64,
    any: bool,
}

impl Part {
    const EMPTY: Part = Part {
        set: 0,
        extra: 0.0,
        any: false,
    };

    /// This part with task `p` on arm `a`.
    fn with(self, p: &Place, a: usize) -> Part {
        Part {
            set: self.set | p.bit[a],
            extra: self.extra + p.extra[a],
            any: true,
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
    /// The arm's least end with the tasks of `p`.
    fn end(&self, p: Part) -> f64 {
        let v = self.time + self.g[p.set];
        if p.any {
            v.max(self.floor + self.h[p.set]) + p.extra
        } else {
            v
        }
    }
}

/// The least over the splits of `tasks` of the later arm's end, by branch and bound over
/// the tasks one by one: an arm's end only grows with its set (its tours, on metric
/// travel, are no shorter with one task more), so a partial split's two ends bound every
/// split that completes it.
struct SplitSearch<'a> {
    side: [Side<'a>; 2],
    tasks: &'a [Place],
    best: f64,
    stop: f64,
    /// Steps left; once none are, the partial splits not yet searched count with their
    /// own ends (`open`: the least of those), so the result stays a bound.
    steps: u32,
    open: f64,
}

impl SplitSearch<'_> {
    /// Tasks from `i` on still to place; `parts[a]`: arm `a`'s so far.
    fn go(&mut self, i: usize, parts: [Part; 2]) {
        let Some(p) = self.tasks.get(i) else {
            let v = self.side[0].end(parts[0]).max(self.side[1].end(parts[1]));
            self.best = self.best.min(v);
            return;
        };
        let to0 = [parts[0].with(p, 0), parts[1]];
        let to1 = [parts[0], parts[1].with(p, 1)];
        let low = |s: [Part; 2]| self.side[0].end(s[0]).max(self.side[1].end(s[1]));
        let (l0, l1) = (low(to0), low(to1));
        let order = if l0 <= l1 {
            [(l0, to0), (l1, to1)]
        } else {
            [(l1, to1), (l0, to0)]
        };
        for (l, s) in order {
            if l < self.best && self.best > self.stop {
                if self.steps == 0 {
                    self.open = self.open.min(l);
                } else {
                    self.steps -= 1;
                    self.go(i + 1, s);
                }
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
    use super::{Tours, likeliest, predecessors};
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

    /// Every station an arm can start a split from: home and each task's last stations.
    fn ends(inst: &Instance, a: ArmId) -> Vec<StationId> {
        let mut v = vec![HOME];
        for t in 0..inst.tasks.len() {
            if inst.can_do(t, a) {
                v.extend_from_slice(inst.stations(t, a, inst.tasks[t].actions.len() - 1));
            }
        }
        v
    }

    /// Tables narrower than the board: every entry is at most the exact tour (checked
    /// against enumeration above) and equal to it on the sets of tabled tasks only, and
    /// every split from random states, searched out or cut short by its step budget, is at
    /// most the exact tables' split.
    #[test]
    fn narrow_tables_bound_the_exact_tours() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut equal, mut below, mut cut) = (0, 0, 0);
        for seed in 0..4u64 {
            let g = generate(&GeneratorConfig {
                tasks: 8,
                seed,
                ..GeneratorConfig::default()
            })
            .unwrap();
            let inst = g.instance.metric_closure();
            let n = inst.tasks.len();
            let exact = Tours::new(&inst).unwrap();
            // the tasks likeliest on each arm's side, and every other task: a task left
            // out then lies among the tabled ones
            let likely = [0, 1].map(|a| likeliest(&inst, a, 5));
            for (a, tabled) in likely.iter().enumerate() {
                let doable = (0..n).filter(|&t| inst.can_do(t, a)).count();
                assert_eq!(tabled.len(), doable.min(5), "seed {seed} arm {a}");
            }
            let odd = [0, 1].map(|a| (a..n).step_by(2).collect::<Vec<_>>());
            for (way, tabled) in [likely, odd].into_iter().enumerate() {
                let narrow = Tours::with_tabled(&inst, tabled.clone());
                for (a, own) in tabled.iter().enumerate() {
                    let inside = own.iter().fold(0usize, |m, &t| m | 1 << t);
                    for x in 0..1usize << n {
                        for &s in &ends(&inst, a) {
                            let (g, h) = narrow.arm(a, x, s);
                            let (eg, eh) = exact.arm(a, x, s);
                            assert!(
                                g <= eg + 1e-9 && h <= eh + 1e-9,
                                "seed {seed} way {way} arm {a} set {x:b} from {s}: {g}, {h} above {eg}, {eh}"
                            );
                            if x & !inside == 0 {
                                assert!(
                                    (g == eg || (g - eg).abs() < 1e-9)
                                        && (h == eh || (h - eh).abs() < 1e-9),
                                    "seed {seed} arm {a} set {x:b}: {g}, {h} against {eg}, {eh}"
                                );
                                equal += 1;
                            } else if g < eg - 1e-9 {
                                below += 1;
                            }
                        }
                    }
                }
                for _ in 0..200 {
                    let rest = rng.random_range(0..1usize << n);
                    let at = [0, 1].map(|a| {
                        let e = ends(&inst, a);
                        e[rng.random_range(0..e.len())]
                    });
                    let time = [rng.random_range(0.0..8.0), rng.random_range(0.0..8.0)];
                    let floor = rng.random_range(0.0..10.0);
                    let want = exact.split(rest, at, time, floor, f64::NEG_INFINITY);
                    let got = narrow.split(rest, at, time, floor, f64::NEG_INFINITY);
                    assert!(
                        got <= want + 1e-9,
                        "seed {seed} way {way} set {rest:b}: {got} above {want}"
                    );
                    let short = exact.split_within(rest, at, time, floor, f64::NEG_INFINITY, 3);
                    assert!(
                        short <= want + 1e-9,
                        "seed {seed} set {rest:b}: cut short {short} above {want}"
                    );
                    if short < want - 1e-9 {
                        cut += 1;
                    }
                }
            }
        }
        // the narrow tables do leave something out, and the budget does cut searches short
        assert!(equal > 1000 && below > 1000, "{equal} equal, {below} below");
        assert!(cut > 50, "{cut} cut short");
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
