//! Lower bounds on the optimal makespan, valid for the full problem (they relax clashes
//! and `max_gap`s, never add anything).
//!
//! - *Processing*: per task and arm, the least time of its actions plus the travels between
//!   them (a small shortest path over the candidate stations).
//! - *Critical path*: along the precedences, earliest heads (travel from home) plus the
//!   least processing and return home after the last task.
//! - *Load*: every task is entered by one travel (from home or another task's last
//!   station), so the arms' total busy time is at least the sum over tasks of the least
//!   entry-travel-plus-processing, plus one return home; the makespan is at least that
//!   divided by the number of arms, and at least each arm's forced work.
//! - *Tours* (up to 18 tasks, [`tours`]): each arm's exact tour through every set of tasks
//!   (its own precedences kept; beyond 16 tasks, through the 16 likeliest on its side, the
//!   others relaxed), and the least over the sets of the later arm's return.

mod slots;
mod tours;
mod travel;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::explain::topo_order;
use super::instance::{ArmId, HOME, Instance, StationId, TaskId};
use slots::slot_excess;
pub(in crate::staams) use tours::TourBuild;
pub(in crate::staams) use tours::{Aim, Costs, Tours};
pub(in crate::staams) use tours::{Candidate, TABLE_BYTES, TABLE_WIDTH, beside_seconds};
pub(in crate::staams) use travel::{hk_graph, never_next, two_arm_travel};

/// Precomputed per-task quantities and the static bound.
#[derive(Debug, Clone)]
pub struct Bounds {
    /// `[t][a]` least processing (durations + internal travel); infinite if arm can't.
    pub proc_time: Vec<Vec<f64>>,
    /// `[t][a]` `(first station, least processing from it)`.
    pub from_first: Vec<Vec<Vec<(StationId, f64)>>>,
    /// `[t][a]` least entry travel + processing.
    pub cost: Vec<Vec<f64>>,
    /// `[t][a]` least travel from a last station of `t` home.
    pub exit: Vec<Vec<f64>>,
    /// `[t]` least time from the start of `t` until the makespan.
    pub tail: Vec<f64>,
    /// `[t]` successors.
    pub succs: Vec<Vec<TaskId>>,
    /// Tasks in topological order.
    pub topo: Vec<TaskId>,
    /// `[a]` least return home from any task's last station.
    pub ret_min: Vec<f64>,
    /// `[a][u][t]` least travel from a last station of `u` into `t` plus `t`'s processing.
    pub edge: Vec<Vec<Vec<f64>>>,
    /// `[u][t]` least travel (any arm) between a last station of `u` and a first station
    /// of `t`, in either direction (symmetric, for spanning-tree bounds).
    pub hop: Vec<Vec<f64>>,
    /// `[u][t]` least travel (any arm) from a last station of `u` to a first station of `t`.
    pub io: Vec<Vec<f64>>,
    /// The static lower bound.
    pub lower_bound: f64,
    /// The serial bound of the case where both arms work ((`staams/serial`)), when the
    /// arms' clashes leave little room to work at once.
    pub serial: Option<f64>,
    /// The least bound of the cases where one arm does everything (infinite if none can).
    pub single_arm: f64,
    /// What one pick per storage slot adds to the both-arms load (before it is halved): the
    /// least assignment of each storage's picks to distinct slots over each pick's best.
    pub slot_excess: f64,
    /// Degree penalties of the Held–Karp ascent on both arms' hops (forest form), per entry
    /// (`2t`) and exit (`2t + 1`) node; empty unless both arms work. Any penalties give a
    /// valid bound, so the branch and bound reuses these on the tasks left at a node.
    pub node_pi: Vec<f64>,
    /// Both arms' exact tours over every set of tasks, on instances of up to
    /// [`tours::TOURS_UP_TO`] tasks with two arms that both work ([`Tours`]).
    pub(in crate::staams) tours: Option<Arc<Tours>>,
}

/// Per last station of task `t` on arm `a`: the least `entry(first station)` plus the
/// task's actions (`dur(action, station)`) and the travels between them.
pub(super) fn chain_with(
    inst: &Instance,
    t: TaskId,
    a: ArmId,
    entry: &dyn Fn(StationId) -> f64,
    travel: &dyn Fn(StationId, StationId) -> f64,
    dur: &dyn Fn(usize, StationId) -> f64,
) -> Vec<(StationId, f64)> {
    let mut cur: Vec<(StationId, f64)> = inst
        .stations(t, a, 0)
        .iter()
        .map(|&s| (s, entry(s) + dur(0, s)))
        .collect();
    for k in 1..inst.tasks[t].actions.len() {
        cur = inst
            .stations(t, a, k)
            .iter()
            .map(|&s| {
                let best = cur
                    .iter()
                    .map(|&(p, c)| c + travel(p, s))
                    .fold(f64::INFINITY, f64::min);
                (s, best + dur(k, s))
            })
            .collect();
    }
    cur
}

/// [`chain_with`] on the arm's travel times and the actions' durations.
fn chain(
    inst: &Instance,
    t: TaskId,
    a: ArmId,
    entry: &dyn Fn(StationId) -> f64,
) -> Vec<(StationId, f64)> {
    let arm = &inst.arms[a];
    chain_with(inst, t, a, entry, &|p, q| arm.travel(p, q), &|k, _| {
        inst.duration(t, k)
    })
}

impl Bounds {
    /// Precomputes the bounds of `inst` (which must pass [`super::explain::check`]).
    pub fn new(inst: &Instance) -> Bounds {
        Self::with_upper(inst, None)
    }

    /// [`Bounds::new`], steering the Held–Karp ascent with a known plan's makespan.
    pub fn with_upper(orig: &Instance, upper: Option<f64>) -> Bounds {
        Self::with_closure(orig, &orig.metric_closure(), upper)
    }

    /// The width of the widest tour tables that `fits` ([`Tours::widest`]: by width,
    /// estimated build time and memory) where they are still to build: where
    /// [`Bounds::with_closure`] left them out (more than [`tours::EAGER_UP_TO`] tasks, up
    /// to [`tours::TOURS_UP_TO`], both arms with work); `closed`: the metric closure the
    /// bounds were built on.
    pub(in crate::staams) fn tours_wanted(
        &self,
        closed: &Instance,
        fits: impl Fn(&Candidate) -> bool,
    ) -> Option<usize> {
        let n = closed.tasks.len();
        let both_work =
            closed.arms.len() == 2 && n >= 2 && (0..2).all(|a| (0..n).any(|t| closed.can_do(t, a)));
        if self.tours.is_some() || !both_work {
            return None;
        }
        Tours::widest(closed, fits).map(|c| c.width)
    }

    /// Builds the widest tables [`Bounds::tours_wanted`] estimates at most half of
    /// `seconds` and `bytes` of memory for, and lifts the bound to their root bound
    /// ([`Bounds::set_tours`]).
    pub(in crate::staams) fn add_tours(&mut self, closed: &Instance, seconds: f64, bytes: u64) {
        if let Some(w) = self.tours_wanted(closed, |c| {
            c.seconds <= seconds / 2.0 && c.bytes <= bytes as f64
        }) && let Some(t) = Tours::with_width(closed, w, &AtomicBool::new(false))
        {
            self.set_tours(t);
        }
    }

    /// Starts building the widest tables that are wanted and whose width and estimated
    /// build time `fits` ([`Bounds::tours_wanted`]) on a thread of their own;
    /// [`Bounds::finish_tours`] takes them in.
    pub(in crate::staams) fn start_tours(
        &self,
        closed: &Instance,
        fits: impl Fn(&Candidate) -> bool,
    ) -> Option<TourBuild> {
        let w = self.tours_wanted(closed, fits)?;
        TourBuild::start(closed, w)
    }

    /// Waits for `build` ([`Bounds::start_tours`]) until `deadline` (for as long as it
    /// takes where there is none) and takes its tables in if they are done by then.
    pub(in crate::staams) fn finish_tours(&mut self, build: TourBuild, deadline: Option<Instant>) {
        if let Some(t) = build.finish_by(deadline) {
            self.set_tours(t);
        }
    }

    /// The root bound of the tour tables alone (both arms at home, every split of the
    /// tasks searched) with at most `width` tasks in one arm's table, built on `closed`, a
    /// metric closure ([`Instance::metric_closure`]); `None` where there are none (two arms
    /// and 1-20 tasks). What the benchmarks time (`tour_tables/N-S` in
    /// `benches/staams.rs`).
    pub fn tour_root(closed: &Instance, width: usize) -> Option<f64> {
        Tours::with_width(closed, width, &AtomicBool::new(false)).map(|t| t.root())
    }

    /// Takes in the tables of the instance the bounds were built on, and lifts the bound
    /// to their root bound.
    fn set_tours(&mut self, tours: Tours) {
        self.lower_bound = self.lower_bound.max(tours.root());
        self.tours = Some(Arc::new(tours));
    }

    /// [`Bounds::with_upper`] on `closed`, the metric closure of `orig`
    /// ([`Instance::metric_closure`]), for a caller that needs the closure too.
    pub fn with_closure(orig: &Instance, closed: &Instance, upper: Option<f64>) -> Bounds {
        Self::with_closure_within(orig, closed, upper, super::serial::STATES)
    }

    /// [`Bounds::with_closure`], the serial bound's search of the pairs of occupancies
    /// within `serial_states` per region (with split travels it can run to millions;
    /// [`Bounds::with_closure`] allows 2 million).
    pub fn with_closure_within(
        orig: &Instance,
        closed: &Instance,
        upper: Option<f64>,
        serial_states: usize,
    ) -> Bounds {
        Self::with_closure_budget(orig, closed, upper, serial_states, TABLE_BYTES)
    }

    /// [`Bounds::with_closure_within`], the serial bound's tour tables within
    /// `table_bytes` of memory (both regions' at once; `SolveOptions::table_memory`).
    #[allow(clippy::needless_range_loop)]
    pub fn with_closure_budget(
        orig: &Instance,
        closed: &Instance,
        upper: Option<f64>,
        serial_states: usize,
        table_bytes: u64,
    ) -> Bounds {
        // every bound below reasons about routes, so it needs the triangle inequality
        let inst = closed;
        let n = inst.tasks.len();
        let na = inst.arms.len();
        let inf = f64::INFINITY;
        let topo = topo_order(inst).unwrap_or_else(|_| (0..n).collect());
        let mut succs = vec![Vec::new(); n];
        for t in 0..n {
            for &p in inst.preds(t) {
                succs[p].push(t);
            }
        }
        let never = never_next(inst, &topo);
        let mut proc_time = vec![vec![inf; na]; n];
        let mut from_first = vec![vec![Vec::new(); na]; n];
        let mut cost = vec![vec![inf; na]; n];
        let mut exit = vec![vec![inf; na]; n];
        let mut ret_min = vec![inf; na];
        for a in 0..na {
            // Possible predecessor stations on arm a: home and every task's last stations.
            let mut lasts: Vec<(TaskId, StationId)> = vec![(usize::MAX, HOME)];
            for t in 0..n {
                if inst.can_do(t, a) {
                    let k = inst.tasks[t].actions.len().saturating_sub(1);
                    for &s in inst.stations(t, a, k) {
                        lasts.push((t, s));
                    }
                }
            }
            let arm = &inst.arms[a];
            for t in 0..n {
                if !inst.can_do(t, a) || inst.tasks[t].actions.is_empty() {
                    if inst.tasks[t].actions.is_empty() {
                        proc_time[t][a] = 0.0;
                        cost[t][a] = 0.0;
                        exit[t][a] = 0.0;
                    }
                    continue;
                }
                let zero = |_: StationId| 0.0;
                let ends = chain(inst, t, a, &zero);
                proc_time[t][a] = ends.iter().map(|e| e.1).fold(inf, f64::min);
                exit[t][a] = ends
                    .iter()
                    .map(|e| arm.travel(e.0, HOME))
                    .fold(inf, f64::min);
                ret_min[a] = ret_min[a].min(exit[t][a]);
                let entry = |s: StationId| {
                    lasts
                        .iter()
                        .filter(|(u, _)| *u != t && !(*u < n && never[*u][t]))
                        .map(|&(_, p)| arm.travel(p, s))
                        .fold(inf, f64::min)
                };
                let ends = chain(inst, t, a, &entry);
                cost[t][a] = ends.iter().map(|e| e.1).fold(inf, f64::min);
                from_first[t][a] = inst
                    .stations(t, a, 0)
                    .iter()
                    .map(|&s0| {
                        let only = |s: StationId| if s == s0 { 0.0 } else { inf };
                        let c = chain(inst, t, a, &only)
                            .iter()
                            .map(|e| e.1)
                            .fold(inf, f64::min);
                        (s0, c)
                    })
                    .collect();
            }
        }
        let mut edge = vec![vec![vec![inf; n]; n]; na];
        for a in 0..na {
            let arm = &inst.arms[a];
            for u in 0..n {
                if !inst.can_do(u, a) || inst.tasks[u].actions.is_empty() {
                    continue;
                }
                let k = inst.tasks[u].actions.len() - 1;
                let lasts = inst.stations(u, a, k);
                for t in 0..n {
                    if t == u || !inst.can_do(t, a) || never[u][t] {
                        continue;
                    }
                    edge[a][u][t] = from_first[t][a]
                        .iter()
                        .flat_map(|&(s0, pf)| lasts.iter().map(move |&l| arm.travel(l, s0) + pf))
                        .fold(inf, f64::min);
                }
            }
        }
        let mut hop = vec![vec![inf; n]; n];
        for a in 0..na {
            let arm = &inst.arms[a];
            for u in 0..n {
                if !inst.can_do(u, a) || inst.tasks[u].actions.is_empty() {
                    continue;
                }
                let lasts = inst.stations(u, a, inst.tasks[u].actions.len() - 1);
                for t in 0..n {
                    if t == u || !inst.can_do(t, a) || never[u][t] {
                        continue;
                    }
                    let d = inst
                        .stations(t, a, 0)
                        .iter()
                        .flat_map(|&s0| lasts.iter().map(move |&l| arm.travel(l, s0)))
                        .fold(inf, f64::min);
                    hop[u][t] = hop[u][t].min(d);
                }
            }
        }
        let io = hop.clone();
        for u in 0..n {
            for t in 0..u {
                let m = hop[u][t].min(hop[t][u]);
                hop[u][t] = m;
                hop[t][u] = m;
            }
        }
        let pmin: Vec<f64> = proc_time
            .iter()
            .map(|r| r.iter().copied().fold(inf, f64::min))
            .collect();
        let exit_min: Vec<f64> = exit
            .iter()
            .map(|r| r.iter().copied().fold(inf, f64::min))
            .collect();
        let mut tail = vec![0.0; n];
        for &t in topo.iter().rev() {
            let after = succs[t]
                .iter()
                .map(|&s| tail[s])
                .fold(exit_min[t], f64::max);
            tail[t] = pmin[t] + after;
        }
        let mut head = vec![0.0f64; n];
        let mut lb: f64 = 0.0;
        for &t in &topo {
            let reach = (0..na)
                .filter(|&a| inst.can_do(t, a))
                .flat_map(|a| {
                    inst.stations(t, a, 0)
                        .iter()
                        .map(move |&s| inst.arms[a].travel(HOME, s))
                })
                .fold(inf, f64::min);
            let reach = if reach.is_finite() { reach } else { 0.0 };
            let h = inst
                .preds(t)
                .iter()
                .map(|&p| head[p] + pmin[p])
                .fold(reach, f64::max);
            head[t] = h;
            lb = lb.max(h + tail[t]);
        }
        // Load, split by case: both arms work (two tasks are entered from home, two
        // returns), or a single arm does everything.
        let mut serial = None;
        let mut single = inf;
        let mut slots = 0.0;
        let mut node_pi = Vec::new();
        let mut tours_table = None;
        if n > 0 {
            let home_in = |t: TaskId, a: ArmId| {
                let arm = &inst.arms[a];
                from_first[t][a]
                    .iter()
                    .map(|&(s0, pf)| arm.travel(HOME, s0) + pf)
                    .fold(inf, f64::min)
            };
            let base: Vec<f64> = (0..n)
                .map(|t| {
                    (0..na)
                        .filter(|&a| inst.can_do(t, a))
                        .map(|a| cost[t][a])
                        .fold(inf, f64::min)
                })
                .collect();
            let mut cases = inf;
            if na == 2 && (0..na).all(|a| (0..n).any(|t| inst.can_do(t, a))) {
                let mut extra: Vec<f64> = (0..n)
                    .map(|t| {
                        (0..na)
                            .filter(|&a| inst.can_do(t, a))
                            .map(|a| home_in(t, a))
                            .fold(inf, f64::min)
                            - base[t]
                    })
                    .collect();
                extra.sort_by(f64::total_cmp);
                let two: f64 = extra.iter().take(2).map(|x| x.max(0.0)).sum();
                let total: f64 = base.iter().sum::<f64>() + two + ret_min.iter().sum::<f64>();
                let mut both = total / 2.0;
                // Each arm also carries at least its forced tasks.
                both = both.max(forced_load(inst, &cost, &ret_min));
                cases = cases.min(both);
            }
            // One arm alone: it enters every task and goes home once.
            let mut loads = vec![inf; na];
            for a in 0..na {
                if (0..n).all(|t| inst.can_do(t, a)) {
                    let sum: f64 = (0..n).map(|t| cost[t][a]).sum();
                    let first = (0..n)
                        .map(|t| home_in(t, a) - cost[t][a])
                        .fold(inf, f64::min)
                        .max(0.0);
                    loads[a] = sum + first + ret_min[a];
                    cases = cases.min(loads[a]);
                }
            }
            // The same two cases with the Held–Karp travel bound over entry/exit nodes.
            let sum_p: f64 = pmin.iter().sum();
            // Single-arm cases: one arm does everything, on its own travel times. Where the
            // load bound of the case already reaches the known plan, the case cannot win and
            // that bound stands for it (200 tasks: two of the four Held–Karp ascents, a
            // fifth of a second).
            for a in 0..na {
                if (0..n).all(|t| inst.can_do(t, a)) {
                    if upper.is_some_and(|u| loads[a] >= u) {
                        single = single.min(loads[a]);
                        continue;
                    }
                    let p: f64 = (0..n).map(|t| proc_time[t][a]).sum();
                    let (wa, ha) = hk_graph(inst, &never, &|x, f, t| {
                        if x == a {
                            inst.arms[a].travel(f, t)
                        } else {
                            inf
                        }
                    });
                    single = single.min(
                        p + super::heldkarp::travel_bound(
                            &wa,
                            &ha,
                            1,
                            1,
                            super::heldkarp::iterations(n),
                            upper.map(|u| 2.0 * u - p),
                        ),
                    );
                }
            }
            let mut hk = single;
            let both_work = na == 2 && (0..na).all(|a| (0..n).any(|t| inst.can_do(t, a))) && n >= 2;
            if both_work {
                let travel;
                (travel, node_pi) = two_arm_travel(
                    inst,
                    &never,
                    &|a, p, q| inst.arms[a].travel(p, q),
                    upper.map(|u| 2.0 * u - sum_p),
                );
                slots = slot_excess(inst, &from_first, &pmin);
                let mut both = (sum_p + slots + travel) / 2.0;
                both = both.max(forced_load(inst, &cost, &ret_min));
                hk = hk.min(both);
                // Where the arms can hardly work at once, their loads add up.
                serial = super::serial::bound(orig, &never, upper, serial_states, table_bytes);
                if let Some(v) = serial {
                    lb = lb.max(v.min(single));
                }
            }
            // Beyond one table's width the tables cost more than the local search can
            // spare; the caller adds them where it needs them ([`Bounds::add_tours`]).
            if both_work && n <= tours::EAGER_UP_TO {
                tours_table = Tours::new(inst).map(Arc::new);
                if let Some(t) = &tours_table {
                    lb = lb.max(t.root());
                }
            }
            if cases.is_finite() {
                lb = lb.max(cases);
            }
            if hk.is_finite() {
                lb = lb.max(hk);
            }
        }
        Bounds {
            proc_time,
            from_first,
            cost,
            exit,
            tail,
            succs,
            topo,
            ret_min,
            edge,
            hop,
            io,
            lower_bound: lb,
            serial,
            single_arm: single,
            slot_excess: slots,
            node_pi,
            tours: tours_table,
        }
    }
}

/// The largest load of one arm's forced tasks (those only it can do) plus its cheapest
/// return home: a lower bound on the makespan whatever the allocation of the others.
fn forced_load(inst: &Instance, cost: &[Vec<f64>], ret_min: &[f64]) -> f64 {
    let mut best = 0.0_f64;
    for (a, ret) in ret_min.iter().enumerate() {
        let forced: Vec<TaskId> = (0..cost.len())
            .filter(|&t| inst.capable_arms(t) == [a])
            .collect();
        if !forced.is_empty() {
            let f: f64 = forced.iter().map(|&t| cost[t][a]).sum();
            best = best.max(f + ret);
        }
    }
    best
}
