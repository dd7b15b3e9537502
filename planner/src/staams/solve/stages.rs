//! The exact stages of a solve up to `exact_up_to` tasks, where one arm alone is not the
//! question ([`super::alone`]): the branch and bound with clashes, the search without
//! them ([`super::free`]), the local search between, and the branch and bound again.

use std::time::Instant;

use super::super::bounds::{Bounds, TourBuild};
use super::super::decode::Evaluation;
use super::super::exact::{Budget, Pending};
use super::super::local::{Search, improve_all_from};
use super::climb::climb;
use super::free::{without_clashes, without_clashes_helps};
use super::{Method, Progress, Run, Standing, take_shorter};

/// The share of the time (and nodes) left that the first branch and bound gets, before
/// the search without clashes and the second local search: as the last stage goes on
/// from where it left off, a longer first stage loses nothing of its work, and the
/// proofs come sooner where the incumbent is already optimal. It was a tenth, when the
/// last stage searched from the root again. Boards 0-7 x seeds 0-1 at 1 s
/// (`STAAMS_SEED=S staams_probe -- N K 1`), 0.1 / 0.4 / 0.6, mean makespan (proofs): 12
/// tasks 19.077 (12) / 19.077 (12) / 19.120 (11); 14 tasks 22.877 (7) / 22.840 (6) /
/// 22.900 (7); 16 tasks 24.767 (4) / 24.724 (7) / 24.757 (9); 18 tasks 27.655 (2) /
/// 27.683 (2) / 27.655 (2); 20 tasks 29.844 / 29.824 / 29.863 s, bounds 28.931 / 28.978
/// / 29.002 s. At 10 s, boards 0-7, seed 0, 0.1 against 0.6: 14/1, 14/7, 16/1 and 16/6
/// proven at 7.59 / 6.56 / 8.65 / 7.52 s against 2.26 / 2.13 / 3.71 / 2.73 s, 16/0 and
/// 14/3 at 1.62 / 6.65 against 9.00 / 8.58 s (its plan found later), 20-task boards
/// the same but for 20/1 (29.52 against 29.75 s, not proven either way).
const FIRST_SHARE: f64 = 0.6;

/// The exact stages on `run.inst` after the local search, from `st` (updated): the tour
/// tables first (those `tour_build` builds beside the local search, or else built now
/// where they fit half of the time left), then the stages below until the deadline, a
/// proof, or the incumbent at the bound.
pub(super) fn exact(
    run: &Run,
    bounds: &mut Bounds,
    tour_build: Option<TourBuild>,
    st: &mut Standing,
    progress: &mut dyn FnMut(&Progress),
) {
    let Run {
        inst,
        closed,
        opts,
        t0,
        deadline,
        reproducible,
    } = *run;
    // The tables built beside the local search, or (one worker) built only now, where
    // they fit half of the time left.
    match tour_build {
        Some(build) if reproducible => bounds.finish_tours(build, None),
        Some(build) => bounds.finish_tours(build, Some(deadline)),
        None if reproducible => bounds.add_tours(closed, f64::INFINITY, opts.table_memory),
        None => bounds.add_tours(
            closed,
            deadline
                .saturating_duration_since(Instant::now())
                .as_secs_f64(),
            opts.table_memory,
        ),
    }
    st.lb = st.lb.max(bounds.lower_bound);
    // The search with clashes first, for [`FIRST_SHARE`] of the time (and nodes) left,
    // below targets under the incumbent first ([`climb`]):
    // it proves the small boards in milliseconds. Where it does not finish, the search
    // without them ([`without_clashes`]) for up to a quarter of the time then left, and
    // the local search again for half of the time then left, and the search with
    // clashes again, with the rest, going on from where the first left off
    // ([`resume_branch_and_bound`]; session 37: from the start, it cut the tree into jobs
    // again, 0.05-0.12 s of the 0.25 s it had at 1 s on 14-16 tasks; at 3 s, 16-task
    // boards 3, 5 and 7 and 14/3, 16/2 were proven 0.03-0.25 s sooner, in 1-25 % fewer
    // nodes, two runs each against the build before).
    // The local search in between (session 31): where the branch and bound has not
    // finished by then it rarely does, and the plan is what the user gets; a better
    // incumbent also prunes more. With the hotter workers of `local::HOT_HEAT` and
    // the longer first local search, 14- and 16-task boards 0-7 x seeds 0-1 at 1 s,
    // mean makespans: 23.46 -> 22.93 and 25.11 -> 24.76 s, 14/4 and 16/0 proven in
    // both seeds (before: neither), the other proofs kept.
    // Running the branch and bound beside the local search instead (session 35: after
    // the first tenth, one thread of each until the deadline, the search pruning at the
    // local search's plans as they come, so nothing is searched twice) changed nothing
    // beyond the scatter: 14- and 16-task boards 0-7 x seeds 0-1 at 1 s, mean makespans
    // 22.892 / 24.751 s here against 22.850 / 24.747 s with a hot worker beside (7 + 4
    // proofs against 8 + 4), and in a second run 22.847 / 24.743 against 22.858 / 24.758
    // (6 + 5 against 7 + 4); with a cold worker, two workers, or two search threads, no
    // better. The bounds, not the time split, hold the proofs back.
    let mut used = 0;
    let stages = if without_clashes_helps(inst, bounds) {
        0..4
    } else {
        3..4
    };
    let mut free_plan: Option<Evaluation> = None;
    // What the first stage's branch and bound left, for the last to go on from.
    let mut pending: Option<Pending> = None;
    for stage in stages {
        let now = Instant::now();
        let left = deadline.saturating_duration_since(now);
        let nodes_left = opts.node_limit.map(|n| n.saturating_sub(used));
        if stage == 2 {
            let search = Search {
                inst,
                closed,
                deadline: now + left / 2,
                move_limit: opts.move_limit.map(|m| m / 2),
                seed: opts.seed + 4,
                stop_at: st.lb,
            };
            let lb = st.lb;
            // Only what beats the incumbent: the hot workers' own plans start above it.
            let mut shown = st.best.feasible_makespan();
            let mut on_best = |e: &Evaluation| {
                if e.feasible() && e.schedule.makespan < shown - 1e-9 {
                    shown = e.schedule.makespan;
                    progress(&Progress {
                        incumbent: Some(shown),
                        lower_bound: lb,
                        elapsed: t0.elapsed().as_secs_f64(),
                    })
                }
            };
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
                improve_all_from(&search, st.best.clone(), odd, opts.workers, &mut on_best);
            st.moves += m;
            if take_shorter(b, &mut st.best) {
                st.method = Method::LocalSearch;
            }
        } else if stage == 1 {
            let end = now + left / 4;
            let free = without_clashes(inst, closed, bounds, &mut st.best, end, opts);
            free_plan = free.plan;
            st.moves += free.moves;
            used += free.nodes;
            if free.improved {
                st.method = Method::BranchAndBound;
            }
            st.lb = st.lb.max(free.lower_bound);
        } else {
            // what is proven so far (the search's own bound only once it ends)
            let known = st.lb;
            let mut on = |ub: f64, l: f64| {
                progress(&Progress {
                    incumbent: Some(ub),
                    lower_bound: l.max(known).min(ub),
                    elapsed: t0.elapsed().as_secs_f64(),
                })
            };
            let (end, cap) = if stage == 0 {
                (
                    now + left.mul_f64(FIRST_SHARE),
                    nodes_left.map(|n| (n as f64 * FIRST_SHARE) as u64),
                )
            } else {
                (deadline, nodes_left)
            };
            // The first search goes below targets under the incumbent first
            // ([`climb`]); a cut run's jobs are what a later one goes on from, at the
            // level it pruned at.
            let c = climb(
                inst,
                bounds,
                (&mut st.best, &mut st.lb),
                Budget {
                    deadline: end,
                    nodes: cap,
                    workers: opts.workers,
                },
                // (a later run goes on from the first's jobs: it does not climb again)
                pending.take(),
                &mut on,
            );
            pending = c.pending;
            used += c.nodes;
            st.prefix_cuts += c.prefix_cuts;
            st.exact_complete = c.complete;
            if c.improved {
                st.method = Method::BranchAndBound;
                st.time_to_first.get_or_insert(t0.elapsed().as_secs_f64());
            }
        }
        if st.exact_complete || st.proven() {
            st.exact_complete = true;
            break;
        }
    }
    st.nodes = used;
}
