//! One arm's table of exact tours over the sets of its tasks, and the choice of the
//! tasks it covers.

use std::sync::atomic::AtomicBool;

use super::super::super::instance::{ArmId, HOME, Instance, StationId, TaskId};
use super::super::chain_with;
use super::Costs;
use super::fill::Dp;
use super::margin::{Exit, Margins};
use super::memory::Floats;

/// One arm's tour table.
#[derive(Debug, Clone)]
pub(super) struct ArmTours {
    /// `col[s]`: the column of station `s` (home and every station a task can end at), or
    /// `u32::MAX`.
    pub(super) col: Vec<u32>,
    /// Entries from one column's start to the next (its sets and a pad).
    pub(super) stride: usize,
    /// Sets per column (`2^m` for the `m` tasks of the table).
    pub(super) sets: usize,
    /// `bit[t]`: task `t`'s bit in the table's sets (0 where the table leaves it out).
    pub(super) bit: Vec<usize>,
    /// `extra[t]`: what a task the table leaves out adds at least to any of the arm's tours
    /// (0 for a tabled task, infinite where the arm cannot do it), from the start of the
    /// tour's first task as from a station.
    pub(super) extra: Vec<f64>,
    /// `gextra[t]`: the same from a station ([`Margins::any`], at least `extra[t]`): a
    /// tour from the start of its first task leaves out the travel into it, which a task
    /// taken out first saves no share of.
    pub(super) gextra: Vec<f64>,
    /// `alone[t]`: for a task the table leaves out, its least tour alone (home, its
    /// actions, home; infinite where the arm cannot do it); 0 for a tabled task. An arm
    /// whose table's set is empty but that has tasks left out travels at least this for
    /// one of them, plus what each of the others adds (`gextra`).
    pub(super) alone: Vec<f64>,
    /// `g[c * stride + X]`: least time from column `c`'s station through exactly the
    /// tasks of `X` and home (infinite where the arm cannot do one of them, or its
    /// precedences allow no order). Column by column: a node's bound reads one column per
    /// arm ([`Dp::fill`] writes it).
    pub(super) g: Floats,
    /// `h[X]`: the same from the start of the first task of `X` (its entry travel left
    /// out), for an arm whose next task cannot start before a given time.
    pub(super) h: Floats,
    /// What each task adds at least to any of the arm's tours ([`Margins`]).
    pub(super) margins: Margins,
    /// `owners[c]`: the table's bits of the tasks ending at column `c`'s station, 0 where
    /// a task the table leaves out ends there too: `g[X]` is left out (infinite) from
    /// column `c` where `X` holds every one of them.
    pub(super) owners: Vec<usize>,
}

impl ArmTours {
    /// The tour table of arm `a` over the tasks of `tabled`, on `costs`; `pred[t]`: the
    /// tasks that must (transitively) end before `t` starts. `None` once `stop` is set
    /// (read every 4096 sets).
    #[allow(clippy::needless_range_loop)]
    pub(super) fn new(
        inst: &Instance,
        costs: &dyn Costs,
        a: ArmId,
        pred: &[u32],
        tabled: &[TaskId],
        stop: &AtomicBool,
    ) -> Option<ArmTours> {
        let n = inst.tasks.len();
        let inf = f64::INFINITY;
        let arm = &inst.arms[a];
        let travel = |p: StationId, q: StationId| costs.travel(a, p, q);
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
                    chain_with(inst, t, a, &only, &travel, &|k, s| {
                        costs.duration(t, k, a, s)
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
        let margins = Margins::new(inst, costs, a, &exits, &station_of, pred);
        // The table's own numbering of its tasks, and what each task left out adds: on
        // metric travel, taking task t (entered at e, left at x after processing p) out of
        // a tour saves at least p - travel(e, x).
        let mut bit = vec![0usize; n];
        for (i, &t) in tabled.iter().enumerate() {
            bit[t] = 1 << i;
        }
        // the least over a left-out task's ways through it (entry, exit, processing) of
        // `f`; 0 for a tabled task
        let least_way = |t: TaskId, f: &dyn Fn(StationId, StationId, f64) -> f64| -> f64 {
            if bit[t] != 0 {
                return 0.0;
            }
            exits[t]
                .iter()
                .flat_map(|(x, from)| from.iter().map(|&(e, p)| f(e, station_of[*x], p)))
                .fold(inf, f64::min)
        };
        let extra: Vec<f64> = (0..n)
            .map(|t| least_way(t, &|e, x, p| (p - travel(e, x)).max(0.0)))
            .collect();
        let gextra: Vec<f64> = (0..n)
            .map(|t| {
                if bit[t] == 0 {
                    extra[t].max(margins.any[t])
                } else {
                    0.0
                }
            })
            .collect();
        let alone: Vec<f64> = (0..n)
            .map(|t| least_way(t, &|e, x, p| travel(HOME, e) + p + travel(x, HOME)))
            .collect();
        let local_pred: Vec<usize> = tabled
            .iter()
            .map(|&t| {
                (0..n)
                    .filter(|&u| pred[t] >> u & 1 == 1)
                    .fold(0, |m, u| m | bit[u])
            })
            .collect();
        // into[j][k * cols + c]: the least travel from column c's station into tabled
        // task j plus its processing to its k-th exit, exit by exit
        let into: Vec<Vec<f64>> = tabled
            .iter()
            .map(|&t| {
                exits[t]
                    .iter()
                    .flat_map(|(_, from)| {
                        station_of.iter().map(move |&s| {
                            from.iter()
                                .map(|&(e, p)| travel(s, e) + p)
                                .fold(inf, f64::min)
                        })
                    })
                    .collect()
            })
            .collect();
        let m = tabled.len();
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
        let doable: usize = (0..m)
            .filter(|&j| !exits[tabled[j]].is_empty())
            .fold(0, |s, j| s | 1 << j);
        // The tabled tasks ending at each column's station: a column where only tasks of
        // `X` end is never where an arm with `X` still to do stands (it stands where its
        // last task ended, or at home), so `g[X]` is left out there (infinite; [`Tours::split`]
        // gives no bound from such a state). About half the columns of the average set.
        let mut owners = vec![0usize; cols];
        for (j, &t) in tabled.iter().enumerate() {
            for (xc, _) in &exits[t] {
                owners[*xc] |= 1 << j;
            }
        }
        for (t, ways) in exits.iter().enumerate() {
            if bit[t] == 0 {
                for (xc, _) in ways {
                    owners[*xc] = 0;
                }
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
            home: station_of.iter().map(|&s| travel(s, HOME)).collect(),
        };
        let (g, h, stride) = dp.fill(stop)?;
        Some(ArmTours {
            col,
            stride,
            sets: 1 << m,
            bit,
            extra,
            gextra,
            alone,
            g,
            h,
            margins,
            owners,
        })
    }

    /// The column of station `s`: `g[X]` from there for every set `X` (`None` where `s`
    /// is neither home nor a station a task ends at).
    pub(super) fn column(&self, s: StationId) -> Option<&[f64]> {
        let c = *self.col.get(s)? as usize;
        (c != u32::MAX as usize).then(|| &self.g[c * self.stride..c * self.stride + self.sets])
    }

    /// Whether the table has `g[X]` from `s` for every `X` within `local` (the table's
    /// bits of the tasks still to do): where every task ending at `s` is still to do, the
    /// arm cannot be standing there.
    pub(super) fn serves(&self, s: StationId, local: usize) -> bool {
        let c = self.col.get(s).map_or(u32::MAX, |&c| c) as usize;
        self.owners
            .get(c)
            .is_some_and(|&o| o == 0 || o & !local != 0)
    }

    /// The least time from `s` through the tasks of `x` (bit `t`: task `t`) and home: the
    /// table's entry for its tasks plus what each task it leaves out adds (infinite where
    /// `s` is not a column).
    #[cfg(test)]
    pub(super) fn from(&self, x: usize, s: StationId) -> f64 {
        let (local, extra) = self.local(x, &self.gextra);
        self.column(s).map_or(f64::INFINITY, |g| g[local] + extra)
    }

    /// The same from the start of the first task of `x`.
    #[cfg(test)]
    pub(super) fn first_on(&self, x: usize) -> f64 {
        let (local, extra) = self.local(x, &self.extra);
        self.h[local] + extra
    }

    /// The table's set for the tasks of `x`, and what those it leaves out add (`extra`:
    /// [`ArmTours::extra`] or [`ArmTours::gextra`]).
    #[cfg(test)]
    fn local(&self, x: usize, extra: &[f64]) -> (usize, f64) {
        (0..self.bit.len())
            .filter(|&t| x >> t & 1 == 1)
            .fold((0, 0.0), |(l, e), t| (l | self.bit[t], e + extra[t]))
    }
}

/// The (at most) `width` tasks likeliest on arm `a`'s side, in task order: those the
/// other arm cannot do, then those whose round trip from `a`'s home is shortest against
/// the other arm's (the tasks `a` cannot do are never taken).
pub(super) fn likeliest(inst: &Instance, a: ArmId, width: usize) -> Vec<TaskId> {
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
pub(super) fn predecessors(inst: &Instance) -> Vec<u32> {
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
