//! The anytime solver: constructive first plan, then branch and bound (small instances,
//! after a short local search for a good incumbent) or local search until the time limit.

use std::time::{Duration, Instant};

use super::bounds::{Bounds, TABLE_BYTES, TABLE_WIDTH, beside_seconds};
use super::clash::Occupancy;
use super::decode::{Evaluation, evaluate};
use super::error::StaamsError;
use super::exact::{Budget, branch_and_bound};
use super::explain::check;
use super::greedy::{Rule, construct};
use super::instance::{ArmId, Instance};
use super::local::{Search, improve_all, improve_all_from};
use super::schedule::Schedule;

/// Up to this many tasks the branch and bound often completes within a second (its node
/// bound has the arms' exact tours up to [`super::bounds`]' 16 tasks).
const EXACT_FAST: usize = 16;
/// The local search's time before the branch and bound, up to [`EXACT_FAST`] tasks (see
/// [`solve`]).
const LOCAL_FIRST: Duration = Duration::from_millis(50);
/// Beyond this many tasks (up to [`EXACT_FAST`]) the local search before the branch and
/// bound gets [`LOCAL_LONGER`] instead (see [`solve`]).
const LOCAL_LONGER_FROM: usize = 12;
/// The local search's time before the branch and bound on 13 to 16 tasks, at most
/// [`LOCAL_LONGER_SHARE`] of the time limit.
const LOCAL_LONGER: Duration = Duration::from_millis(500);
/// The most of the time limit [`LOCAL_LONGER`] takes: a quarter (it was a twentieth, 50
/// ms of a 1 s solve; with the hotter workers of [`super::local::HOT_HEAT`] the local
/// search finds in a quarter of a second what the branch and bound does not in the rest).
const LOCAL_LONGER_SHARE: f64 = 0.25;

/// Solver settings.
#[derive(Debug, Clone)]
pub struct SolveOptions {
    /// Wall-clock limit.
    pub time_limit: Duration,
    /// RNG seed of the local search.
    pub seed: u64,
    /// Instances with at most this many tasks get the branch and bound.
    pub exact_up_to: usize,
    /// Stop the local search after this many moves (deterministic runs); `None`: time only.
    /// With several workers, each makes this many.
    pub move_limit: Option<u64>,
    /// Local searches run at once on both arms' plan (seeds `seed`, `seed + 1`, …; the best
    /// is kept; up to 30 tasks the odd ones anneal hotter, `local::HOT_HEAT`), and threads
    /// of the branch and bound under a deadline (under a node limit it runs on one). A
    /// fixed number, not the machine's cores, so that a solve under work limits gives the
    /// same plan everywhere.
    pub workers: usize,
    /// Stop the branch and bound after this many nodes (where each arm alone is searched,
    /// each of those searches); `None`: time only. With both
    /// limits set the clock is ignored and a solve is reproducible: the same instance and
    /// options give the same plan on any machine, however loaded.
    pub node_limit: Option<u64>,
    /// The most memory both arms' tour tables may take (bytes), on instances of 17-20
    /// tasks (below they take at most a few tens of MB). The widest tables within it are
    /// built where their time fits: 20-task ones take about 0.5 GB, 19-task ones 0.25 GB,
    /// 18-task ones 0.12 GB; below what 18-task tables take none are built (the bounds
    /// are then weaker). Default 1 GB.
    pub table_memory: u64,
}

impl Default for SolveOptions {
    /// 10 s, seed 0, exact search up to 24 tasks, two local-search workers, 1 GB of tour
    /// tables.
    fn default() -> Self {
        SolveOptions {
            time_limit: Duration::from_secs(10),
            seed: 0,
            exact_up_to: 24,
            workers: 2,
            move_limit: None,
            node_limit: None,
            table_memory: TABLE_BYTES,
        }
    }
}

/// A progress report (for a progress bar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Best feasible makespan so far.
    pub incumbent: Option<f64>,
    /// Proven lower bound so far.
    pub lower_bound: f64,
    /// Seconds since the start.
    pub elapsed: f64,
}

/// The method that produced the final plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// List scheduling.
    Constructive,
    /// Local search.
    LocalSearch,
    /// Branch and bound.
    BranchAndBound,
}

/// The solver's answer.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The schedule.
    pub schedule: Schedule,
    /// Its makespan.
    pub makespan: f64,
    /// Proven lower bound on the optimal makespan.
    pub lower_bound: f64,
    /// `makespan == lower_bound` (within 1e-6): proven optimal.
    pub optimal: bool,
    /// Seconds to the first feasible plan.
    pub time_to_first: f64,
    /// Seconds used.
    pub solve_time: f64,
    /// What found the final plan.
    pub method: Method,
    /// Branch-and-bound nodes.
    pub nodes: u64,
    /// Children of those nodes that the clash-aware bound of their prefix pruned (the
    /// waits the prefix's clashes force, which the relaxed bounds do not see).
    pub prefix_cuts: u64,
    /// Local-search moves.
    pub moves: u64,
    /// True when the branch and bound ran to completion.
    pub exact_complete: bool,
}

impl Outcome {
    /// Relative gap `(makespan - lower_bound) / makespan`.
    pub fn gap(&self) -> f64 {
        if self.makespan <= 0.0 {
            0.0
        } else {
            (self.makespan - self.lower_bound).max(0.0) / self.makespan
        }
    }
}

/// Missed `max_gap`s of an evaluation, as text.
fn missed(inst: &Instance, ev: &Evaluation) -> String {
    if ev.feasible() {
        return String::new();
    }
    let s = &ev.schedule;
    let n = inst.tasks.len();
    let mut st = vec![f64::INFINITY; n];
    let mut en = vec![f64::NEG_INFINITY; n];
    for e in &s.entries {
        st[e.task] = st[e.task].min(e.start);
        en[e.task] = en[e.task].max(e.end);
    }
    let mut reasons: Vec<String> = inst
        .precedences
        .iter()
        .filter_map(|p| {
            let g = p.max_gap?;
            let (fe, ts) = super::decode::gap_of(&st, &en, &p.first, &p.then);
            (ts - fe > g + 1e-6).then(|| {
                format!(
                    "constraint `{}` needs {:.2} s > max_gap {g} s",
                    p.label,
                    ts - fe
                )
            })
        })
        .collect();
    for (a, tl) in s.timelines.iter().enumerate() {
        for seg in tl {
            if let Occupancy::Travel(f, t) = seg.occupancy
                && inst.arms[a].travel(f, t) >= super::instance::UNUSABLE_TRAVEL
            {
                let at = |s: usize| {
                    inst.location_of(a, s)
                        .map_or("home".to_string(), |l| inst.locations[l].name.clone())
                };
                reasons.push(format!(
                    "arm `{}` must travel {} -> {} on a path that cannot be time-scaled",
                    inst.arms[a].name,
                    at(f),
                    at(t)
                ));
            }
        }
    }
    reasons.join("; ")
}

/// Takes `found` as the incumbent where it is cheaper (a local search's result).
fn take_shorter(found: Evaluation, best: &mut Evaluation) -> bool {
    let shorter = found.cost() < best.cost() - 1e-9;
    if shorter {
        *best = found;
    }
    shorter
}

/// Takes a one-arm instance's plan `one` into `best` when, timed on the full instance
/// `inst` (the other arm at home), it is better; true when it was.
fn lift(inst: &Instance, one: &Evaluation, best: &mut Evaluation) -> bool {
    match evaluate(inst, &one.schedule.sequences) {
        Ok(ev) => take_shorter(ev, best),
        Err(_) => false,
    }
}

/// What the branch and bound without clashes found ([`without_clashes`]).
struct Free {
    /// A bound on every plan (`-inf` where the search did not run).
    lower_bound: f64,
    /// Its plans, timed with the clashes, beat the incumbent.
    improved: bool,
    nodes: u64,
    moves: u64,
    /// Its best plan, timed with the clashes (where feasible so): a start for the local
    /// search after it.
    plan: Option<Evaluation>,
}

/// Up to this many tasks the branch and bound is cut for [`without_clashes`]: on 14- and
/// 17-task boards 0-7 at 1 s (`staams_probe -- N K 1`, against the build before) it raised
/// the bounds of 14/1, 14/3, 17/2 and 17/6 by 0.16-0.47 s and kept the proofs of 14/2,
/// 14/4, 14/5 and 17/5 (17/2 was proven in one of the old build's five runs, in none of
/// three), where on 20-task boards at 10 s it raised board 1's by 0.09 s, lost 0.18 s on
/// board 6 (the search without clashes did not finish) and slowed the proofs of boards 0
/// and 4 from 5.8 and 7.2 s to 7.1 and 9.1 s.
const FREE_UP_TO: usize = 18;

/// Where [`without_clashes`] may tell more than the search with clashes: two arms that may
/// clash, no serial bound (where the arms take turns, a bound without clashes is far below
/// it), at most [`FREE_UP_TO`] tasks.
fn without_clashes_helps(inst: &Instance, bounds: &Bounds) -> bool {
    inst.arms.len() == 2
        && !inst.clash_oracle().never()
        && bounds.serial.is_none()
        && inst.tasks.len() <= FREE_UP_TO
}

/// The share of [`without_clashes`]'s time that its local search takes first.
const FREE_LOCAL: u32 = 2;

/// The branch and bound on `inst` without its clashes, until `deadline` (and for a quarter
/// of the node limit): every plan is a plan without clashes, no shorter, so what that
/// search proves bounds every plan. Without clashes its two dominance rules hold (a state
/// no earlier than one visited, a storage-free chain ending sooner), which the search
/// with clashes cannot use, and it settles in a few thousand nodes what the search with
/// clashes does not settle in millions; where the clashes cost the best plan nothing,
/// that proves it. Its plans are timed again with the clashes, and kept where they beat
/// `best`. Only where [`without_clashes_helps`].
fn without_clashes(
    inst: &Instance,
    closed: &Instance,
    bounds: &Bounds,
    best: &mut Evaluation,
    deadline: Instant,
    opts: &SolveOptions,
) -> Free {
    let mut out = Free {
        lower_bound: f64::NEG_INFINITY,
        improved: false,
        nodes: 0,
        moves: 0,
        plan: None,
    };
    if !without_clashes_helps(inst, bounds) {
        return out;
    }
    let free = inst.with_clash(std::sync::Arc::new(super::clash::NoClash));
    let share = deadline.saturating_duration_since(Instant::now());
    // Its own incumbent first, from a short local search without the clashes: against
    // the plan with them (a few percent longer) the search prunes little, and its tours
    // take longer per node (14-task board 1: 18 893 nodes from the plan with clashes).
    let mut moves = 0;
    let start = match evaluate(&free, &best.schedule.sequences) {
        Ok(ev) if ev.feasible() => {
            let search = Search {
                inst: &free,
                closed,
                deadline: Instant::now() + share / FREE_LOCAL,
                move_limit: opts.move_limit.map(|m| m / u64::from(4 * FREE_LOCAL)),
                seed: opts.seed + 3,
                stop_at: bounds.lower_bound,
            };
            let (b, m) = improve_all(&search, ev, opts.workers, &mut |_| {});
            moves = m;
            Some(b)
        }
        _ => None,
    };
    let r = branch_and_bound(
        &free,
        bounds,
        start,
        Budget {
            deadline,
            nodes: opts.node_limit.map(|n| n / 4),
            workers: opts.workers,
        },
        &mut |_, _| {},
    );
    out.nodes = r.nodes;
    out.moves = moves;
    out.lower_bound = r.lower_bound;
    if let Some(b) = r.best {
        // timed once with the clashes: the incumbent where shorter (as `lift`), and the
        // next local search's start where feasible
        if let Ok(ev) = evaluate(inst, &b.schedule.sequences) {
            out.plan = ev.feasible().then(|| ev.clone());
            out.improved = take_shorter(ev, best);
        }
    }
    tracing::debug!(
        nodes = r.nodes,
        complete = r.complete,
        bound = r.lower_bound,
        "branch and bound without clashes"
    );
    out
}

/// What the branch and bound on each arm alone found ([`prove_alone`]).
struct Alone {
    /// The least of the arms' proven bounds (infinite when no arm can do everything).
    lower_bound: f64,
    /// Every arm's search finished.
    complete: bool,
    /// A search found a better plan than the incumbent.
    improved: bool,
    nodes: u64,
}

/// The branch and bound on each arm's one-arm instance (`ones`)
/// in turn, each with its own bounds and the time left shared out, from the incumbent
/// `best` (which a better one-arm plan replaces); each search gets `opts.node_limit`.
/// Progress shows the bound `known` before.
/// With the other arm at home for good, a clash is a fixed fact about a station or a
/// travel rather than a question of timing, so the search's pruning rules are exact there.
fn prove_alone(
    inst: &Instance,
    ones: &[Instance],
    best: &mut Evaluation,
    (t0, deadline): (Instant, Instant),
    known: f64,
    opts: &SolveOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Alone {
    let mut out = Alone {
        lower_bound: f64::INFINITY,
        complete: true,
        improved: false,
        nodes: 0,
    };
    for (k, one) in ones.iter().enumerate() {
        let closed = one.metric_closure();
        let bounds = Bounds::with_closure(one, &closed, Some(best.schedule.makespan));
        let left = (ones.len() - k) as u32;
        let share = deadline.saturating_duration_since(Instant::now()) / left;
        // One arm's bound is not the problem's until every case is settled: the bar shows
        // the one known before.
        let mut on = |ub: f64, _: f64| {
            progress(&Progress {
                incumbent: Some(ub),
                lower_bound: known.min(ub),
                elapsed: t0.elapsed().as_secs_f64(),
            })
        };
        let r = branch_and_bound(
            one,
            &bounds,
            Some(best.clone()),
            Budget {
                deadline: Instant::now() + share,
                nodes: opts.node_limit,
                workers: opts.workers,
            },
            &mut on,
        );
        out.nodes += r.nodes;
        out.complete &= r.complete;
        out.lower_bound = out.lower_bound.min(r.lower_bound);
        if let Some(b) = r.best
            && b.feasible()
            && b.schedule.makespan < best.schedule.makespan - 1e-9
            && lift(inst, &b, best)
        {
            out.improved = true;
        }
        let arm = (0..one.arms.len()).find(|&a| (0..one.tasks.len()).all(|t| one.can_do(t, a)));
        tracing::debug!(
            arm = ?arm,
            nodes = r.nodes,
            complete = r.complete,
            bound = r.lower_bound,
            "one-arm branch and bound"
        );
    }
    out
}

/// Where one arm can do everything and the serial bound says a second arm gains little
/// (its both-arms case within 10 % of one arm's bound), the share of the local search
/// left after the one-arm searches that the two-arm search gets before the arm of a
/// one-arm incumbent goes on alone (a half elsewhere). Bench showcase 1 at 2 s through
/// `duet plan`, eleven runs each, alternating: 54.88 s in nine against five with a half
/// (mean 54.885 against 54.966 s; its single-arm baseline, 2 s on one arm, 54.88 s);
/// cell-b 1, bench 2 and cell-b 2 the same or better in five pairs each. Through
/// `plan_showcases` (`staams::compare` on its own grounding) four pairs were within the
/// scatter.
const TWO_ARM_PART_LITTLE: f64 = 0.25;

/// How many pairs of occupancies the serial bound's search of split travels may reach
/// (per region, each on a thread of its own): a million per second of the time limit up
/// to 1 s, 2.2 million per second beyond, within 0.1-8 million; with both work limits,
/// where the time limit is to play no part, the default 2 million. The showcase cells'
/// searches end at 1.8-4.4 million, so a 2 s solve (3.2 million) gets every one of them:
/// bench showcases 3 and 4 at 2 s, 58.00 / 46.89 -> 67.06 / 59.04 s, at the price of
/// 0.82-0.92 s of static bounds, searches, covers, loads and tour tables (their plans
/// converge well before the deadline). Below 1 s the rate stays low: a 0.3 s solve, where
/// the searches give up, is the teach-to-trajectories path.
fn serial_states(opts: &SolveOptions) -> usize {
    if opts.move_limit.is_some() && opts.node_limit.is_some() {
        return super::serial::STATES;
    }
    let t = opts.time_limit.as_secs_f64();
    let states = if t <= 1.0 {
        t * 1_000_000.0
    } else {
        1_000_000.0 + (t - 1.0) * 2_200_000.0
    };
    states.clamp(100_000.0, 8_000_000.0) as usize
}

/// Solves `inst` for minimum makespan within `opts.time_limit`, reporting progress.
pub fn solve(
    inst: &Instance,
    opts: &SolveOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Outcome, StaamsError> {
    let t0 = Instant::now();
    let deadline = t0 + opts.time_limit;
    check(inst)?;
    let mut best: Option<Evaluation> = None;
    let mut reason = String::from("no arm sequence could be timed");
    // Every baseline's plan is a candidate, so the result is never worse than them.
    let order = super::explain::topo_order(inst).ok();
    let mut candidates = vec![
        super::timed::timed_construct(inst),
        order
            .as_deref()
            .and_then(|o| super::timed::timed_construct_in(inst, Some(o))),
        construct(inst, Rule::EarliestCompletion, None),
        construct(inst, Rule::Taught, None),
    ];
    for a in 0..inst.arms.len() {
        candidates.push(construct(inst, Rule::Taught, Some(&[a])));
        candidates.push(construct(inst, Rule::EarliestCompletion, Some(&[a])));
    }
    for seqs in candidates {
        let Some(seqs) = seqs else {
            continue;
        };
        match evaluate(inst, &seqs) {
            Ok(ev) => {
                if best.as_ref().is_none_or(|b| ev.cost() < b.cost()) {
                    best = Some(ev);
                }
            }
            Err(e) => reason = format!("{e:?}"),
        }
    }
    let Some(mut best) = best else {
        return Err(StaamsError::NoSolution {
            seconds: t0.elapsed().as_secs_f64(),
            reason,
        });
    };
    let mut time_to_first = if best.feasible() {
        Some(t0.elapsed().as_secs_f64())
    } else {
        None
    };
    // The local searches' travel-only bounds use the closure too; the one-arm instances
    // below have the same arms and durations.
    let closed = inst.metric_closure();
    let mut bounds = Bounds::with_closure_budget(
        inst,
        &closed,
        Some(best.schedule.makespan),
        serial_states(opts),
        opts.table_memory,
    );
    let mut lb = bounds.lower_bound;
    let mut method = Method::Constructive;
    let report = |inc: Option<f64>, lb: f64, progress: &mut dyn FnMut(&Progress)| {
        progress(&Progress {
            incumbent: inc,
            lower_bound: lb,
            elapsed: t0.elapsed().as_secs_f64(),
        })
    };
    report(
        best.feasible().then_some(best.schedule.makespan),
        lb.min(best.schedule.makespan),
        progress,
    );
    let small = inst.tasks.len() <= opts.exact_up_to;
    // The branch and bound proves small instances fast, the faster the better its first
    // incumbent: the local search gets 50 ms from its own start (at most 5 % of the time).
    // It had 30 ms from the solve's start, most of which the set-up above takes (60-90 ms
    // on 10-task boards), so it made ~64 moves and the branch and bound started 10-20 %
    // above the optimum: seed 7 then took 1.6 s, against 0.65 s (`staams_probe 10 7 10`).
    // From 13 tasks on it gets up to 0.5 s: the branch and bound prunes against its plan,
    // and one a few percent worse leaves it searching subtrees whose leaves all clash
    // (14-task boards 0-7 at 10 s, one run each: five proven with 0.5 s, four with 50 ms,
    // seeds 0 and 3 left at 2.2 and 6.1 %).
    // Beyond 16 tasks the branch and bound rarely finishes (its tours there are relaxed
    // ones, up to 18 tasks, or none), and the local search's incumbent is what the user
    // gets, so it gets half of the time. On 17-task boards 0-5 at 10 s, 0.5 s instead lost
    // more than it gained: board 2's proof was lost to a worse plan, board 5's took 350
    // times the nodes.
    let ls_deadline = if small && inst.tasks.len() <= EXACT_FAST {
        let (first, share) = if inst.tasks.len() > LOCAL_LONGER_FROM {
            (LOCAL_LONGER, LOCAL_LONGER_SHARE)
        } else {
            (LOCAL_FIRST, 0.05)
        };
        (Instant::now() + opts.time_limit.mul_f64(share).min(first)).min(deadline)
    } else if small {
        (t0 + opts.time_limit.mul_f64(0.5)).min(deadline)
    } else {
        deadline
    };
    // Beyond `tours::EAGER_UP_TO` tasks the tour tables (17-20 tasks: 0.1-0.8 s) are
    // built on a thread of their own beside the local search, where the solve has a second
    // worker and their estimated time, slowed by the local search's workers while they
    // run, fits the time left; else after it (below). The branch and bound waits for them
    // until the deadline: at 19-20 tasks it searches a few hundred nodes a second, and
    // without them its bound seldom rises.
    // With both work limits the clock plays no part (see `SolveOptions::node_limit`): the
    // widest tables are built whatever the time left, and waited for.
    let reproducible = opts.move_limit.is_some() && opts.node_limit.is_some();
    let memory = opts.table_memory as f64;
    let tour_build = if small && opts.workers > 1 && reproducible {
        bounds.start_tours(&closed, |c| c.bytes <= memory)
    } else if small && opts.workers > 1 {
        let now = Instant::now();
        let busy = ls_deadline.saturating_duration_since(now).as_secs_f64();
        let left = deadline.saturating_duration_since(now).as_secs_f64();
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        // a table wider than the default must leave the search as much time as it takes:
        // on 20-task board 2 at 1 s a 19-task table estimated at 0.65 s came too late
        // for the search to read it at all, where the default one lifts the bound
        bounds.start_tours(&closed, |c| {
            let end = beside_seconds(c.seconds, busy, opts.workers, cores);
            c.bytes <= memory
                && end
                    <= if c.width > TABLE_WIDTH {
                        left / 2.0
                    } else {
                        left
                    }
        })
    } else {
        None
    };
    let mut moves = 0;
    // Where one arm can do everything, each such arm alone gets an eighth of the local
    // search (a quarter where the serial bound says a second arm gains little: its
    // both-arms case within 10 % of one arm's bound). The two-arm search rarely empties an
    // arm, and on crowded cells the one-arm plan may be the best there is. Once the serial
    // bound of the both-arms case reaches the incumbent, no plan using both arms can do
    // better: the one-arm searches go on with all of the local search left.
    let capable: Vec<ArmId> = (0..inst.arms.len())
        .filter(|&a| (0..inst.tasks.len()).all(|t| inst.can_do(t, a)))
        .collect();
    let beaten = |best: &Evaluation| {
        best.feasible()
            && bounds
                .serial
                .is_some_and(|s| s >= best.schedule.makespan - 1e-9)
    };
    let mut one_arm_only = false;
    // The serial bound says a second arm gains little: its both-arms case is within 10 %
    // of one arm's bound.
    let little = bounds.serial.is_some_and(|s| s >= 0.9 * bounds.single_arm);
    // Where even the one-arm bound reaches a feasible incumbent, no one-arm plan can do
    // better: the two-arm search gets all the time, in one annealing run (200-task boards
    // 1-3 x seeds 0-3, 10 s: mean makespan 276.24 s against 276.68 s with the one-arm
    // searches, better on 7 of 12), and no one-arm instance is built.
    let hopeless = best.feasible() && bounds.single_arm >= best.schedule.makespan - 1e-9;
    let ones: Vec<Instance> = if hopeless {
        Vec::new()
    } else {
        capable.iter().map(|&a| inst.only_arm(a)).collect()
    };
    let mut starts: Vec<Option<Evaluation>> = Vec::new();
    if !capable.is_empty() && !hopeless {
        starts = capable
            .iter()
            .zip(&ones)
            .map(|(&a, one)| {
                construct(one, Rule::EarliestCompletion, Some(&[a]))
                    .and_then(|s| evaluate(one, &s).ok())
            })
            .collect();
        let first: u32 = if little { 4 } else { 8 };
        for round in 0..2 {
            if round == 1 {
                one_arm_only = beaten(&best);
                if !one_arm_only {
                    break;
                }
            }
            let share = if round == 0 {
                first
            } else {
                capable.len() as u32
            };
            let span = ls_deadline.saturating_duration_since(Instant::now());
            for (k, one) in ones.iter().enumerate() {
                let Some(start) = starts[k].take() else {
                    continue;
                };
                let search = Search {
                    inst: one,
                    closed: &closed,
                    deadline: Instant::now() + span / share,
                    move_limit: opts.move_limit.map(|m| m / u64::from(share)),
                    seed: opts.seed + round,
                    stop_at: lb,
                };
                let (b, m) = improve_all(&search, start, opts.workers, &mut |_| {});
                moves += m;
                if lift(inst, &b, &mut best) {
                    method = Method::LocalSearch;
                    report(Some(best.schedule.makespan), lb, progress);
                }
                starts[k] = Some(b);
            }
        }
    }
    if !one_arm_only {
        let mut first = time_to_first;
        let mut on_best = |e: &Evaluation| {
            if first.is_none() {
                first = Some(t0.elapsed().as_secs_f64());
            }
            report(Some(e.schedule.makespan), lb, progress);
        };
        // Where one arm can do everything, the two-arm search gets a part of its time
        // first: if it found nothing better than a one-arm plan by then, that arm's own
        // search goes on with the rest (the second arm does not help there, and the
        // one-arm search's moves are the ones that count), else the two-arm search does.
        // The part is a half, a quarter where a second arm gains little
        // ([`TWO_ARM_PART_LITTLE`]).
        let halves = starts.iter().any(Option::is_some);
        let part_of = if little { TWO_ARM_PART_LITTLE } else { 0.5 };
        let now = Instant::now();
        let mid = if halves {
            now + ls_deadline.saturating_duration_since(now).mul_f64(part_of)
        } else {
            ls_deadline
        };
        let part = |m: u64| {
            if halves {
                (m as f64 * part_of) as u64
            } else {
                m
            }
        };
        let rest = |m: u64| if halves { m - part(m) } else { m };
        let search = Search {
            inst,
            closed: &closed,
            deadline: mid,
            move_limit: opts.move_limit.map(part),
            seed: opts.seed,
            stop_at: lb,
        };
        let (b, m) = improve_all(&search, best.clone(), opts.workers, &mut on_best);
        moves += m;
        if take_shorter(b, &mut best) {
            method = Method::LocalSearch;
        }
        // The arm of a one-arm incumbent, among the capable ones.
        let used: Vec<ArmId> = (0..inst.arms.len())
            .filter(|&a| !best.schedule.sequences.arms[a].is_empty())
            .collect();
        let one = match used.as_slice() {
            [a] => capable.iter().position(|c| c == a),
            _ => None,
        };
        if halves && !(best.feasible() && best.schedule.makespan <= lb + 1e-9) {
            let search = Search {
                deadline: ls_deadline,
                move_limit: opts.move_limit.map(rest),
                seed: opts.seed + 2,
                ..search
            };
            if let Some(k) = one
                && let Some(start) = starts.get_mut(k).and_then(Option::take)
            {
                let search = Search {
                    inst: &ones[k],
                    ..search
                };
                let (b, m) = improve_all(&search, start, opts.workers, &mut |_| {});
                moves += m;
                if lift(inst, &b, &mut best) {
                    method = Method::LocalSearch;
                    on_best(&best);
                }
            } else {
                let (b, m) = improve_all(&search, best.clone(), opts.workers, &mut on_best);
                moves += m;
                if take_shorter(b, &mut best) {
                    method = Method::LocalSearch;
                }
            }
        }
        time_to_first = first;
    }
    let mut nodes = 0;
    let mut prefix_cuts = 0;
    let mut exact_complete = false;
    // The serial bound may rule out plans with both arms only once the two-arm search has
    // found a better plan (`one_arm_only` was decided before it).
    let one_arm_only = one_arm_only || (!ones.is_empty() && beaten(&best));
    // The tables serve only the two-arm branch and bound: else their build stops here.
    let tour_build = tour_build
        .filter(|_| !(one_arm_only || best.feasible() && best.schedule.makespan <= lb + 1e-6));
    if small && one_arm_only && !(best.feasible() && best.schedule.makespan <= lb + 1e-6) {
        // No plan with both arms working beats the incumbent (the serial bound): what is
        // left to prove is each arm alone, a search without the other arm's branches.
        let alone = prove_alone(inst, &ones, &mut best, (t0, deadline), lb, opts, progress);
        nodes = alone.nodes;
        exact_complete = alone.complete;
        if alone.improved {
            method = Method::BranchAndBound;
        }
        if let Some(serial) = bounds.serial {
            lb = lb.max(serial.min(alone.lower_bound));
        }
    } else if small && !(best.feasible() && best.schedule.makespan <= lb + 1e-6) {
        // The tables built beside the local search, or (one worker) built only now, where
        // they fit half of the time left.
        match tour_build {
            Some(build) if reproducible => bounds.finish_tours(build, None),
            Some(build) => bounds.finish_tours(build, Some(deadline)),
            None if reproducible => bounds.add_tours(&closed, f64::INFINITY, opts.table_memory),
            None => bounds.add_tours(
                &closed,
                deadline
                    .saturating_duration_since(Instant::now())
                    .as_secs_f64(),
                opts.table_memory,
            ),
        }
        lb = lb.max(bounds.lower_bound);
        // The search with clashes first, for a tenth of the time (and nodes) left: it
        // proves the small boards in milliseconds. Where it does not finish, the search
        // without them ([`without_clashes`]) for up to a quarter of the time then left, and
        // the local search again for half of the time then left, and the search with
        // clashes again, with the rest (from the start: its first tenth is done again).
        // The local search in between (session 31): where the branch and bound has not
        // finished by then it rarely does, and the plan is what the user gets; a better
        // incumbent also prunes more. With the hotter workers of `local::HOT_HEAT` and
        // the longer first local search, 14- and 16-task boards 0-7 x seeds 0-1 at 1 s,
        // mean makespans: 23.46 -> 22.93 and 25.11 -> 24.76 s, 14/4 and 16/0 proven in
        // both seeds (before: neither), the other proofs kept.
        let mut used = 0;
        let stages = if without_clashes_helps(inst, &bounds) {
            0..4
        } else {
            3..4
        };
        let mut free_plan: Option<Evaluation> = None;
        for stage in stages {
            let now = Instant::now();
            let left = deadline.saturating_duration_since(now);
            let nodes_left = opts.node_limit.map(|n| n.saturating_sub(used));
            if stage == 2 {
                let search = Search {
                    inst,
                    closed: &closed,
                    deadline: now + left / 2,
                    move_limit: opts.move_limit.map(|m| m / 2),
                    seed: opts.seed + 4,
                    stop_at: lb,
                };
                let mut on_best = |e: &Evaluation| report(Some(e.schedule.makespan), lb, progress);
                // The hot workers start from the best plan without clashes (timed with
                // them), another basin than the incumbent's, the cold ones from the
                // incumbent (session 32). At 1 s, boards 0-7, against all from the
                // incumbent, side by side: 12 tasks 19.222 -> 19.110 s mean (seeds 0-3;
                // board 2 proven at 19.723 s in two of four seeds, before in none), 14
                // tasks 22.848 -> 22.855 (seeds 0-3), 16 tasks 24.769 -> 24.735 (seeds 0-1,
                // boards 0 and 2 proven once more each). Under 20 000 moves and nodes
                // 12-task board 2 goes 21.726 -> 19.723 s, proven.
                let odd = free_plan.take();
                let (b, m) =
                    improve_all_from(&search, best.clone(), odd, opts.workers, &mut on_best);
                moves += m;
                if take_shorter(b, &mut best) {
                    method = Method::LocalSearch;
                }
            } else if stage == 1 {
                let end = now + left / 4;
                let free = without_clashes(inst, &closed, &bounds, &mut best, end, opts);
                free_plan = free.plan;
                moves += free.moves;
                used += free.nodes;
                if free.improved {
                    method = Method::BranchAndBound;
                }
                lb = lb.max(free.lower_bound);
            } else {
                // what is proven so far (the search's own bound only once it ends)
                let known = lb;
                let mut on = |ub: f64, l: f64| {
                    progress(&Progress {
                        incumbent: Some(ub),
                        lower_bound: l.max(known).min(ub),
                        elapsed: t0.elapsed().as_secs_f64(),
                    })
                };
                let (end, cap) = if stage == 0 {
                    (now + left / 10, nodes_left.map(|n| n / 10))
                } else {
                    (deadline, nodes_left)
                };
                let r = branch_and_bound(
                    inst,
                    &bounds,
                    Some(best.clone()),
                    Budget {
                        deadline: end,
                        nodes: cap,
                        workers: opts.workers,
                    },
                    &mut on,
                );
                used += r.nodes;
                prefix_cuts += r.prefix_cuts;
                exact_complete = r.complete;
                if let Some(b) = r.best
                    && b.feasible()
                    && (!best.feasible() || b.schedule.makespan < best.schedule.makespan - 1e-9)
                {
                    best = b;
                    method = Method::BranchAndBound;
                    time_to_first.get_or_insert(t0.elapsed().as_secs_f64());
                }
                lb = lb.max(r.lower_bound);
            }
            if exact_complete || best.feasible() && best.schedule.makespan <= lb + 1e-6 {
                exact_complete = true;
                break;
            }
        }
        nodes = used;
    }
    if !best.feasible() {
        return Err(StaamsError::NoSolution {
            seconds: t0.elapsed().as_secs_f64(),
            reason: missed(inst, &best),
        });
    }
    let makespan = best.schedule.makespan;
    let lb = lb.min(makespan);
    report(Some(makespan), lb, progress);
    Ok(Outcome {
        makespan,
        lower_bound: lb,
        optimal: makespan - lb <= 1e-6,
        time_to_first: time_to_first.unwrap_or(t0.elapsed().as_secs_f64()),
        solve_time: t0.elapsed().as_secs_f64(),
        method,
        nodes,
        prefix_cuts,
        moves,
        exact_complete,
        schedule: best.schedule,
    })
}
