//! The anytime solver: constructive first plan, then branch and bound (small instances,
//! after a short local search for a good incumbent) or local search until the time limit.
//!
//! [`solve`] runs the local searches (each arm alone where one arm can do everything, then
//! both arms) and hands over to the exact searches: the first plan is [`first`]'s, each arm
//! alone is searched exactly by [`alone`] where the serial bound rules out plans with both
//! arms working, and the stages of [`stages`] (with [`free`]'s search without clashes)
//! search both arms.

use std::time::{Duration, Instant};

use super::bounds::{Bounds, TABLE_BYTES, TABLE_WIDTH, beside_seconds};
use super::decode::{Evaluation, evaluate};
use super::error::StaamsError;
use super::explain::check;
use super::greedy::{Rule, construct};
use super::instance::{ArmId, Instance};
use super::local::{Search, improve_all};
use super::schedule::Schedule;
use alone::prove_alone;

mod alone;
mod climb;
mod first;
mod free;
mod stages;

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
    /// The most memory both arms' tour tables may take (bytes), on instances of 17-24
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

/// Where a solve stands: its incumbent, what found it, the bound proven so far, and the
/// work done.
struct Standing {
    best: Evaluation,
    method: Method,
    lb: f64,
    /// Seconds to the first feasible plan, once there is one.
    time_to_first: Option<f64>,
    moves: u64,
    nodes: u64,
    prefix_cuts: u64,
    /// The branch and bound ran to its end (or the incumbent met the bound).
    exact_complete: bool,
}

impl Standing {
    /// The incumbent meets the bound: nothing is left to prove.
    fn proven(&self) -> bool {
        self.best.feasible() && self.best.schedule.makespan <= self.lb + 1e-6
    }
}

/// What the stages of a solve share: the instance and its metric closure, the options, the
/// start and the deadline, and whether both work limits make it reproducible.
struct Run<'a> {
    inst: &'a Instance,
    closed: &'a Instance,
    opts: &'a SolveOptions,
    t0: Instant,
    deadline: Instant,
    reproducible: bool,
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
    let best = first::first_plan(inst).map_err(|reason| StaamsError::NoSolution {
        seconds: t0.elapsed().as_secs_f64(),
        reason,
    })?;
    let time_to_first = if best.feasible() {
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
    let mut st = Standing {
        best,
        method: Method::Constructive,
        lb: bounds.lower_bound,
        time_to_first,
        moves: 0,
        nodes: 0,
        prefix_cuts: 0,
        exact_complete: false,
    };
    let report = |inc: Option<f64>, lb: f64, progress: &mut dyn FnMut(&Progress)| {
        progress(&Progress {
            incumbent: inc,
            lower_bound: lb,
            elapsed: t0.elapsed().as_secs_f64(),
        })
    };
    report(
        st.best.feasible().then_some(st.best.schedule.makespan),
        st.lb.min(st.best.schedule.makespan),
        progress,
    );
    let small = inst.tasks.len() <= opts.exact_up_to;
    // The serial bound says a second arm gains little: its both-arms case is within 10 %
    // of one arm's bound.
    let little = bounds.serial.is_some_and(|s| s >= 0.9 * bounds.single_arm);
    // There, beyond [`EXACT_FAST`] tasks, the branch and bound on both arms is not run: the
    // arms take turns, its bound does not rise above the serial one, and the local search
    // gets its time (below). Bench showcase 1 at 2 s (`duet plan … --time-limit 2`), ten
    // runs each, alternating: the best plan known (54.875 s, one arm's) in all ten,
    // against six of ten with half of the time for the branch and bound (54.875-54.931
    // s); the bounds of showcases 1 and 2 at both cells, split travels or whole, the same.
    let two_arm_exact = small && !(little && inst.tasks.len() > EXACT_FAST);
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
    // Beyond `tours::EAGER_UP_TO` tasks the tour tables (17-24 tasks: 0.1-0.8 s) are
    // built on a thread of their own beside the local search, where the solve has a second
    // worker and their estimated time, slowed by the local search's workers while they
    // run, fits the time left; else after it (below). The branch and bound waits for them
    // until the deadline: at 19-20 tasks it searches a few hundred nodes a second, and
    // without them its bound seldom rises.
    // With both work limits the clock plays no part (see `SolveOptions::node_limit`): the
    // widest tables are built whatever the time left, and waited for.
    let reproducible = opts.move_limit.is_some() && opts.node_limit.is_some();
    let memory = opts.table_memory as f64;
    let tour_build = if !two_arm_exact {
        None
    } else if opts.workers > 1 && reproducible {
        bounds.start_tours(&closed, |c| c.bytes <= memory)
    } else if opts.workers > 1 {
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
    // Where even the one-arm bound reaches a feasible incumbent, no one-arm plan can do
    // better: the two-arm search gets all the time, in one annealing run (200-task boards
    // 1-3 x seeds 0-3, 10 s: mean makespan 276.24 s against 276.68 s with the one-arm
    // searches, better on 7 of 12), and no one-arm instance is built.
    let hopeless = st.best.feasible() && bounds.single_arm >= st.best.schedule.makespan - 1e-9;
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
                one_arm_only = beaten(&st.best);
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
                    stop_at: st.lb,
                };
                let (b, m) = improve_all(&search, start, opts.workers, &mut |_| {});
                st.moves += m;
                if lift(inst, &b, &mut st.best) {
                    st.method = Method::LocalSearch;
                    report(Some(st.best.schedule.makespan), st.lb, progress);
                }
                starts[k] = Some(b);
            }
        }
    }
    if !one_arm_only {
        let mut first = st.time_to_first;
        let mut on_best = |e: &Evaluation| {
            if first.is_none() {
                first = Some(t0.elapsed().as_secs_f64());
            }
            report(Some(e.schedule.makespan), st.lb, progress);
        };
        // Where one arm can do everything, the two-arm search gets a part of its time
        // first: if it found nothing better than a one-arm plan by then, that arm's own
        // search goes on with the rest (the second arm does not help there, and the
        // one-arm search's moves are the ones that count), else the two-arm search does.
        // The part is a half, a quarter where a second arm gains little
        // ([`TWO_ARM_PART_LITTLE`]).
        // Where the branch and bound on both arms does not run (`two_arm_exact`), they
        // search until the deadline, or until a plan reaches the serial bound: then no plan
        // with both arms working beats it, and each arm alone is searched exactly in the
        // time left (below; with whole travels that proves bench showcase 2).
        let (ls_deadline, stop_at) = if two_arm_exact {
            (ls_deadline, st.lb)
        } else {
            (deadline, bounds.serial.map_or(st.lb, |s| s.max(st.lb)))
        };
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
            stop_at,
        };
        let (b, m) = improve_all(&search, st.best.clone(), opts.workers, &mut on_best);
        st.moves += m;
        if take_shorter(b, &mut st.best) {
            st.method = Method::LocalSearch;
        }
        // The arm of a one-arm incumbent, among the capable ones.
        let used: Vec<ArmId> = (0..inst.arms.len())
            .filter(|&a| !st.best.schedule.sequences.arms[a].is_empty())
            .collect();
        let one = match used.as_slice() {
            [a] => capable.iter().position(|c| c == a),
            _ => None,
        };
        if halves && !(st.best.feasible() && st.best.schedule.makespan <= stop_at + 1e-9) {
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
                st.moves += m;
                if lift(inst, &b, &mut st.best) {
                    st.method = Method::LocalSearch;
                    on_best(&st.best);
                }
            } else {
                let (b, m) = improve_all(&search, st.best.clone(), opts.workers, &mut on_best);
                st.moves += m;
                if take_shorter(b, &mut st.best) {
                    st.method = Method::LocalSearch;
                }
            }
        }
        st.time_to_first = first;
    }
    // The serial bound may rule out plans with both arms only once the two-arm search has
    // found a better plan (`one_arm_only` was decided before it).
    let one_arm_only = one_arm_only || (!ones.is_empty() && beaten(&st.best));
    // The tables serve only the two-arm branch and bound: else their build stops here.
    let tour_build = tour_build.filter(|_| !(one_arm_only || st.proven()));
    if small && one_arm_only && !st.proven() {
        // No plan with both arms working beats the incumbent (the serial bound): what is
        // left to prove is each arm alone, a search without the other arm's branches.
        let alone = prove_alone(
            inst,
            &ones,
            &mut st.best,
            (t0, deadline),
            st.lb,
            opts,
            progress,
        );
        st.nodes = alone.nodes;
        st.exact_complete = alone.complete;
        if alone.improved {
            st.method = Method::BranchAndBound;
        }
        if let Some(serial) = bounds.serial {
            st.lb = st.lb.max(serial.min(alone.lower_bound));
        }
    } else if two_arm_exact && !st.proven() {
        let run = Run {
            inst,
            closed: &closed,
            opts,
            t0,
            deadline,
            reproducible,
        };
        stages::exact(&run, &mut bounds, tour_build, &mut st, progress);
    }
    if !st.best.feasible() {
        return Err(StaamsError::NoSolution {
            seconds: t0.elapsed().as_secs_f64(),
            reason: first::missed(inst, &st.best),
        });
    }
    let makespan = st.best.schedule.makespan;
    let lb = st.lb.min(makespan);
    report(Some(makespan), lb, progress);
    Ok(Outcome {
        makespan,
        lower_bound: lb,
        optimal: makespan - lb <= 1e-6,
        time_to_first: st.time_to_first.unwrap_or(t0.elapsed().as_secs_f64()),
        solve_time: t0.elapsed().as_secs_f64(),
        method: st.method,
        nodes: st.nodes,
        prefix_cuts: st.prefix_cuts,
        moves: st.moves,
        exact_complete: st.exact_complete,
        schedule: st.best.schedule,
    })
}
