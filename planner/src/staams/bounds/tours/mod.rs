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
//! Size: `2^n` sets times the stations a task can end at, per arm. A solve builds the
//! widest tables whose time it has ([`Tours::widest`]: every task, down to [`TABLE_WIDTH`],
//! up to [`TOURS_UP_TO`] tasks); a narrower table covers only the tasks likeliest on its
//! arm's side (nearest its home against the other arm's), and a task it leaves out counts,
//! on that arm, only what it must add to any tour: on a tour from a station its margin
//! (its processing and the least detour through it, [`margin`]), on one from its first
//! task's start its processing less the straight travel between its first and last
//! stations (on metric travel, a tour through `X` is at least the tour through the tabled
//! part of `X` plus that for each other task). 20-task board 1, one worker, 10 s: 4.1 %
//! gap with 18 tasks a table, 2.0 % with all 20 (520 MB).
//! Each table is built in place, column by column (the columns padded apart so that they
//! do not fall in the same cache sets), and leaves out the columns where no arm can stand
//! with a set still to do: 17-20 tasks take 0.03-0.8 s, about half what they took before
//! (session 24; 20-task board 3: 0.47-0.82 s against 1.08 s).

mod beside;
mod fill;
mod margin;
mod memory;
mod serial;
mod split;
mod table;
#[cfg(test)]
mod tests;

use std::sync::atomic::AtomicBool;

use super::super::instance::{ArmId, HOME, Instance, StationId, TaskId};
pub(in crate::staams) use beside::{TourBuild, beside_seconds};
use split::{Part, Place, Side, SplitSearch, left_from};
use table::{ArmTours, likeliest, predecessors};

/// At most this many tasks in one arm's table by default ([`Tours::new`]); a solve with
/// the time builds wider ones, up to every task ([`Tours::widest`]).
pub(in crate::staams) const TABLE_WIDTH: usize = 18;
/// The most memory the two arms' tables take by default (`SolveOptions::table_memory`; a
/// 20-task table of 30 columns per arm is 2 x 2^20 x 31 x 8 bytes, about 520 MB).
pub(in crate::staams) const TABLE_BYTES: u64 = 1_000_000_000;
/// Up to this many tasks [`Tours::new`] runs: the default `SolveOptions::exact_up_to`, so
/// that every branch and bound has its tables (it was 20; session 36). Beyond 20 tasks the
/// tables hold 18-20 of the tasks within the default 1 GB. On 21- and 23-task boards 0-3 at
/// 10 s they closed the gaps from 4.0-7.2 % to 0-3.6 % (21-task board 1 proven), the plans
/// the same or shorter; at 1 s, boards 0-7 of 21-24 tasks, the mean bound rose 0.26-0.68 s,
/// the mean plan moved by at most 0.15 s. At 25-26 tasks (beyond `exact_up_to`, raised to 26
/// for the test) the branch and bound's half of a 1 s solve cost the plans 0.5 %.
pub(in crate::staams) const TOURS_UP_TO: usize = 24;
/// Up to this many tasks the tables are built with the other bounds, before the local
/// search (16 tasks: 0.13 s); beyond, beside it or after it, and only where their
/// estimated time ([`Tours::build_seconds`]) fits the time left (`Bounds::start_tours`,
/// `Bounds::add_tours`).
pub(in crate::staams) const EAGER_UP_TO: usize = 16;
/// Seconds per unit of [`Tours::build_seconds`]'s work in a release build, alone on a
/// core: measured 0.5-1.0 ns on 19-20-task boards 0-3 at widths 18-20 (the least of three
/// builds each, session 26; narrower tables take the most per unit); an unoptimised build
/// (the test suite's) took 8.5-18 ns, and counts 24.
const SECONDS_PER_STEP: f64 = if cfg!(debug_assertions) { 2.4e-8 } else { 1e-9 };

/// At most this many steps in one [`Tours::split`] (14-task boards take 20-30 on average;
/// on 18 tasks, where the narrower tables leave many near ties, the budget often ends it).
const SPLIT_STEPS: u32 = 1 << 14;

/// How far a [`Tours::split`] searches.
#[derive(Debug, Clone, Copy)]
pub(in crate::staams) struct Aim {
    /// A value at which the caller's bound stands anyway: the search ends at the first
    /// split that comes to it (the result is then at most `stop`).
    pub(in crate::staams) stop: f64,
    /// Where the caller prunes: splits ending there or later are not searched, and the
    /// result is at most `cap` (equal to it where no split ends sooner).
    pub(in crate::staams) cap: f64,
}

impl Aim {
    /// The least over every split.
    pub(in crate::staams) const EXACT: Aim = Aim {
        stop: f64::NEG_INFINITY,
        cap: f64::INFINITY,
    };
}

/// What the tables count for a tour: its travels and its actions' times. The tour bounds
/// count the instance's own ([`Plain`], on its metric closure); the serial bound counts
/// only the shares of them that cannot overlap the other arm (`staams/serial`).
pub(in crate::staams) trait Costs: Sync {
    /// Arm `a`'s travel `p → q`; tables need it metric (closed under stops): a task the
    /// table leaves out counts what it must add to any tour on that assumption.
    fn travel(&self, a: ArmId, p: StationId, q: StationId) -> f64;
    /// Action `k` of task `t` on arm `a` at station `s`.
    fn duration(&self, t: TaskId, k: usize, a: ArmId, s: StationId) -> f64;
}

/// The instance's own travels and durations.
struct Plain<'a>(&'a Instance);

impl Costs for Plain<'_> {
    fn travel(&self, a: ArmId, p: StationId, q: StationId) -> f64 {
        self.0.arms[a].travel(p, q)
    }

    fn duration(&self, t: TaskId, k: usize, _: ArmId, _: StationId) -> f64 {
        self.0.duration(t, k)
    }
}

/// Every task arm `a` can do with each station its last action can take there: the
/// stations a table's columns stand for.
fn last_stations(inst: &Instance, a: usize) -> impl Iterator<Item = (TaskId, StationId)> + '_ {
    (0..inst.tasks.len())
        .filter(move |&t| inst.can_do(t, a) && !inst.tasks[t].actions.is_empty())
        .flat_map(move |t| {
            let k = inst.tasks[t].actions.len() - 1;
            inst.stations(t, a, k).iter().map(move |&s| (t, s))
        })
}

/// A width of tour tables a build may take ([`Tours::widest`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(in crate::staams) struct Candidate {
    /// At most this many tasks in one arm's table.
    pub(in crate::staams) width: usize,
    /// The estimated build time, alone on a core ([`Tours::build_seconds`]).
    pub(in crate::staams) seconds: f64,
    /// The memory both arms' tables take.
    pub(in crate::staams) bytes: f64,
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
        Tours::with_width(inst, TABLE_WIDTH, &AtomicBool::new(false))
    }

    /// About how long [`Tours::new`] takes on `inst` (`None` where it builds nothing): per
    /// arm, its sets times its tasks times the columns it fills for the average set (home,
    /// and each station a task ends at, left out of the sets holding every tabled task
    /// that ends there: see [`ArmTours::new`]), the loops of the dynamic program.
    pub(in crate::staams) fn build_seconds(inst: &Instance, width: usize) -> Option<f64> {
        let n = inst.tasks.len();
        if inst.arms.len() != 2 || n > TOURS_UP_TO || n == 0 {
            return None;
        }
        Some(Tours::work_seconds(inst, width))
    }

    /// [`Tours::build_seconds`] of any two-arm instance.
    fn work_seconds(inst: &Instance, width: usize) -> f64 {
        let steps: f64 = (0..2)
            .map(|a| {
                let tabled = likeliest(inst, a, width);
                // per station some task ends at: how many tabled tasks end there, and
                // whether one the table leaves out does too
                let mut ends: Vec<(StationId, bool)> = last_stations(inst, a)
                    .map(|(t, s)| (s, tabled.binary_search(&t).is_ok()))
                    .collect();
                ends.sort_unstable();
                let mut columns = 1.0;
                for same in ends.chunk_by(|x, y| x.0 == y.0) {
                    let owners = same.iter().filter(|e| e.1).count();
                    columns += if owners < same.len() {
                        1.0
                    } else {
                        1.0 - 0.5f64.powi(owners as i32)
                    };
                }
                let m = tabled.len();
                (1u64 << m) as f64 * columns * m.max(1) as f64
            })
            .sum();
        steps * SECONDS_PER_STEP
    }

    /// The memory the two arms' tables of at most `width` tasks take: per arm, its sets
    /// times its columns (home and each station a task ends at) and one more for `h`.
    fn bytes(inst: &Instance, width: usize) -> f64 {
        (0..2)
            .map(|a| {
                let mut ends: Vec<StationId> = last_stations(inst, a)
                    .map(|(_, s)| s)
                    .filter(|&s| s != HOME)
                    .collect();
                ends.sort_unstable();
                ends.dedup();
                let sets = (1u64 << likeliest(inst, a, width).len()) as f64;
                8.0 * sets * (ends.len() + 2) as f64
            })
            .sum()
    }

    /// The widest tables worth building on `inst` (two arms, at most [`TOURS_UP_TO`]
    /// tasks): of every width from all the tasks down to [`TABLE_WIDTH`], the first that
    /// `fits` (its width, estimated build time, [`Tours::build_seconds`], and memory).
    /// Each task more in a table doubles it, and a task left out adds only its margin
    /// where its tours would count (20-task board 1, one worker, 10 s: 4.1 % gap with 18
    /// tasks a table, 2.0 % with 20).
    pub(in crate::staams) fn widest(
        inst: &Instance,
        fits: impl Fn(&Candidate) -> bool,
    ) -> Option<Candidate> {
        let n = inst.tasks.len();
        let widest = n.min(TOURS_UP_TO);
        let narrowest = n.min(TABLE_WIDTH);
        (narrowest..=widest).rev().find_map(|width| {
            let c = Candidate {
                width,
                seconds: Tours::build_seconds(inst, width)?,
                bytes: Tours::bytes(inst, width),
            };
            fits(&c).then_some(c)
        })
    }

    /// The tables with at most `width` tasks in one arm's table (`None` once `stop` is set:
    /// for a build on a thread of its own, whose caller may find it needs no tables).
    pub(in crate::staams) fn with_width(
        inst: &Instance,
        width: usize,
        stop: &AtomicBool,
    ) -> Option<Tours> {
        let n = inst.tasks.len();
        if inst.arms.len() != 2 || n > TOURS_UP_TO || n == 0 {
            return None;
        }
        Tours::with_tabled(inst, [0, 1].map(|a| likeliest(inst, a, width)), stop)
    }

    /// The tables of arm `a` over the tasks of `tabled[a]` (`None` once `stop` is set).
    fn with_tabled(inst: &Instance, tabled: [Vec<TaskId>; 2], stop: &AtomicBool) -> Option<Tours> {
        Tours::with_costs(inst, &Plain(inst), tabled, stop)
    }

    /// [`Tours::with_tabled`] on `costs`.
    fn with_costs(
        inst: &Instance,
        costs: &dyn Costs,
        tabled: [Vec<TaskId>; 2],
        stop: &AtomicBool,
    ) -> Option<Tours> {
        let n = inst.tasks.len();
        let pred = predecessors(inst);
        // The two arms' tables at once, arm 1's on a thread of its own: 16-task boards
        // built them in 0.01-0.08 s on one core before the local search (a panic there is
        // raised again: the build is deterministic).
        let (first, second) = std::thread::scope(|scope| {
            let other = scope.spawn(|| ArmTours::new(inst, costs, 1, &pred, &tabled[1], stop));
            let mine = ArmTours::new(inst, costs, 0, &pred, &tabled[0], stop);
            let theirs = other
                .join()
                .unwrap_or_else(|e| std::panic::resume_unwind(e));
            (mine, theirs)
        });
        let arms = [first?, second?];
        let places = (0..n)
            .map(|t| Place {
                bit: [arms[0].bit[t], arms[1].bit[t]],
                extra: [arms[0].extra[t], arms[1].extra[t]],
                gextra: [arms[0].gextra[t], arms[1].gextra[t]],
                margin: [0.0; 2],
            })
            .collect();
        Some(Tours {
            arms,
            places,
            all: (1 << n) - 1,
        })
    }

    /// The least over the splits of `rest` (bit `t`: task `t` left) of the later arm's
    /// end, each arm `a` leaving station `at[a]` at `time[a]` through its part and home,
    /// where no task of `rest` starts before `floor`, searched as far as `aim` asks.
    pub(in crate::staams) fn split(
        &self,
        rest: usize,
        at: [StationId; 2],
        time: [f64; 2],
        floor: f64,
        aim: Aim,
    ) -> f64 {
        self.split_within(rest, at, time, floor, aim, SPLIT_STEPS)
    }

    /// [`Tours::split`] in at most `steps` steps: the splits not searched by then count
    /// with their partial ends, so the result is still a bound.
    fn split_within(
        &self,
        rest: usize,
        at: [StationId; 2],
        time: [f64; 2],
        floor: f64,
        aim: Aim,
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
        // The largest tasks first (the most the two arms' ends come to with the task alone):
        // deciding those early lifts the partial splits' ends soonest. Most calls at 17-20
        // tasks are proofs that no split beats the incumbent, which must search every
        // partial split under it whatever the order of the two children; against the tasks
        // the arms differ most on first (the order before), 18-20-task boards 0-3, the
        // first 60 nodes: 1.1 to 2.5 times fewer steps, 2.3 on 19-task board 1.
        let mut keyed = [(0.0f64, 0u8); TOURS_UP_TO];
        let mut m = 0;
        let mut local = [0usize; 2];
        for t in 0..TOURS_UP_TO {
            if rest >> t & 1 == 1 {
                local[0] |= self.places[t].bit[0];
                local[1] |= self.places[t].bit[1];
                let one = |a: usize| side[a].end(Part::EMPTY.with(&self.places[t], a));
                keyed[m] = (-(one(0) + one(1)), t as u8);
                m += 1;
            }
        }
        // no arm stands where only tasks still to do end (the tables leave those out)
        if !(a0.serves(at[0], local[0]) && a1.serves(at[1], local[1])) {
            return f64::NEG_INFINITY;
        }
        keyed[..m].sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let cols = [a0.col[at[0]] as usize, a1.col[at[1]] as usize];
        let mut tasks = [Place::default(); TOURS_UP_TO];
        for (slot, k) in tasks.iter_mut().zip(&keyed[..m]) {
            let t = k.1 as usize;
            let mut p = self.places[t];
            for (a, arm) in self.arms.iter().enumerate() {
                p.margin[a] = if p.bit[a] != 0 {
                    arm.margins.of(t, cols[a])
                } else {
                    p.gextra[a]
                };
            }
            *slot = p;
        }
        let mut left = [[0.0; 3]; TOURS_UP_TO + 1];
        left_from(&tasks[..m], &mut left[..=m]);
        let mut search = SplitSearch {
            side,
            tasks: &tasks[..m],
            left: &left[..=m],
            best: aim.cap,
            stop: aim.stop,
            steps,
            open: f64::INFINITY,
        };
        search.go(0, [Part::EMPTY; 2]);
        search.best.min(search.open)
    }

    /// The bound at the root: both arms at home at time 0, every task left, every split
    /// searched (computed once: at most `2^(n+1)` steps, 1-2 ms on 19-20 tasks, where the
    /// node bound's budget cut it at a third to two thirds of its value on half the boards).
    pub(in crate::staams) fn root(&self) -> f64 {
        self.split_within(
            self.all,
            [HOME, HOME],
            [0.0, 0.0],
            0.0,
            Aim::EXACT,
            u32::MAX,
        )
    }

    /// One arm's tour from `s` through the tasks of `x`, and from the start of its
    /// first task (for tests).
    #[cfg(test)]
    fn arm(&self, a: ArmId, x: usize, s: StationId) -> (f64, f64) {
        (self.arms[a].from(x, s), self.arms[a].first_on(x))
    }
}
