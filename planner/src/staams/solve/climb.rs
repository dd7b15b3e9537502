//! The branch and bound below targets rising from the bound towards the incumbent
//! ([`climb`]), then at the incumbent's level.

use super::super::bounds::Bounds;
use super::super::decode::Evaluation;
use super::super::exact::{Budget, ExactResult, Pending, resume_branch_and_bound};
use super::super::instance::Instance;

/// What [`climb`] did.
pub(super) struct Climb {
    /// A run found a plan better than the incumbent (now in `best`).
    pub(super) improved: bool,
    /// The run at the incumbent's level finished.
    pub(super) complete: bool,
    pub(super) nodes: u64,
    pub(super) prefix_cuts: u64,
    /// What the last run left where its budget cut it, at the level it pruned at.
    pub(super) pending: Option<Pending>,
}

/// The branch and bound on `inst` within `budget`, going on from `from` where given (at
/// the level that run pruned at); from the root, below the targets of [`first_target`] and
/// [`next_target`] first, then at the incumbent's level. `best` (the incumbent) and `bound`
/// (what is proven) are updated as the runs go; `on` gets each better plan and each bound a
/// finished run below a target proves.
pub(super) fn climb(
    inst: &Instance,
    bounds: &Bounds,
    (best, bound): (&mut Evaluation, &mut f64),
    budget: Budget,
    mut from: Option<Pending>,
    on: &mut dyn FnMut(f64, f64),
) -> Climb {
    let mut out = Climb {
        improved: false,
        complete: false,
        nodes: 0,
        prefix_cuts: 0,
        pending: None,
    };
    // A run going on from another goes on at that one's level: where that was a target
    // below the incumbent, the climb goes on from there once it finishes (it stopped, and
    // the solve with it, with time left: 12-task board 5 at 1 s ended at 0.92 s with its
    // bound at the target, 20.429 against 21.921 s).
    let mut target = match &from {
        None => first_target(best.feasible_makespan(), *bound),
        Some(p) => p.level(),
    };
    let mut cap = budget.nodes;
    // the previous finished run below a target: its target and nodes
    let mut last: Option<(f64, u64)> = None;
    let lb0 = *bound;
    loop {
        if target >= best.feasible_makespan() - 1e-9 {
            target = f64::INFINITY;
        }
        let (mut r, left) = resume_branch_and_bound(
            inst,
            bounds,
            Some(best.clone()),
            Budget {
                nodes: cap,
                ..budget
            },
            from.take(),
            target,
            on,
        );
        out.pending = left;
        out.nodes += r.nodes;
        cap = cap.map(|c| c.saturating_sub(r.nodes));
        out.prefix_cuts += r.prefix_cuts;
        out.complete = r.complete && target.is_infinite();
        if let Some(b) = r.best.take()
            && b.feasible()
            && b.schedule.makespan < best.feasible_makespan() - 1e-9
        {
            *best = b;
            out.improved = true;
        }
        *bound = bound.max(r.lower_bound);
        let proven = best.feasible_makespan() <= *bound + 1e-6;
        if !r.complete || proven || target.is_infinite() {
            break;
        }
        // the bound a finished run below a target proved, on the progress bar
        if best.feasible() {
            on(best.feasible_makespan(), *bound);
        }
        let t = next_target((best.feasible_makespan(), *bound), target, &r, last, lb0);
        last = Some((target, r.nodes));
        target = t;
    }
    out
}

/// The first branch and bound's first target below the incumbent: a quarter of the way
/// from the bound to it ([`next_target`] sets the next ones).
///
/// A run below a target searches as if a plan of that makespan were known: only the nodes
/// whose bound is under it, which near the bound are few. Where it finishes without a
/// plan, the bound rises to the target (or to its open leaves' bounds), and the next target
/// is set higher; where the optimum is under the target, the run finds it in the tree of
/// the target, which may be far smaller than the incumbent's, and then prunes at it. A cut
/// run leaves its jobs at its level, and the last stage goes on from them there (it can
/// then prove no more than that level). Session 38, at 1 s, boards 0-7 x seeds 0-1 against
/// the build before, side by side (`STAAMS_SEED=S staams_probe -- N K 1`; mean makespan,
/// mean bound, proofs): 14 tasks 22.822 / 22.682 / 6 -> 22.796 / 22.718 / 9 (14/7 proven in
/// 0.63-0.65 s, 14/3 in 0.56 s), 16 tasks 24.688 / 24.609 / 10 -> 24.668 / 24.648 / 12
/// (16/1 in 0.51-0.54 s); 12 tasks 19.117 / 18.848 / 11 -> 19.104 / 18.885 / 12, 18 tasks
/// 27.657 / 27.169 / 2 -> 27.653 / 27.351 / 2, 20 tasks 29.808 / 29.054 / 0 -> 29.808 /
/// 29.307 / 1 (20/4 proven in 0.75 s).
fn first_target(ub: f64, lb: f64) -> f64 {
    if !(ub.is_finite() && lb.is_finite()) {
        return f64::INFINITY;
    }
    lb + FIRST_STEP * (ub - lb)
}

/// The share of the gap that the first target and each step after it take at least.
const FIRST_STEP: f64 = 0.25;
/// The share of the gap from the first bound to the incumbent within which no target is
/// set ([`next_target`]).
const NEAR: f64 = 0.25;
/// A run below a target is followed by one whose target would search at least this many
/// times its nodes of the subtrees it pruned.
const GROWTH: u64 = 2;

/// After a finished run below `target` (`r`): the next target, at which the subtrees that
/// run pruned would take at least [`GROWTH`] times its nodes (by their bounds), at least
/// [`FIRST_STEP`] of the gap left beyond the bound, and at least twice the last step where
/// that took fewer than [`GROWTH`] times the nodes of the run before (`last`: its target
/// and nodes; the pruned subtrees' bounds stop at the level their search was cut at, so
/// they say more would be searched than is); none (the incumbent's level) where that is
/// not [`NEAR`] of the gap from the first bound `lb0` below the incumbent: a run just
/// below it searches nearly what the incumbent's would.
fn next_target(
    (ub, lb): (f64, f64),
    target: f64,
    r: &ExactResult,
    last: Option<(f64, u64)>,
    lb0: f64,
) -> f64 {
    let mut least = lb.max(target) + FIRST_STEP * (ub - lb.max(target));
    if let Some((t, n)) = last
        && r.nodes < GROWTH * n
    {
        least = least.max(target + 2.0 * (target - t));
    }
    match r.above.reaching(GROWTH * r.nodes.max(1)) {
        Some(t) if t.max(least) <= ub - NEAR * (ub - lb0) => t.max(least),
        _ => f64::INFINITY,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::super::exact::{Budget, resume_branch_and_bound};
    use super::super::super::{Bounds, GeneratorConfig, generate};
    use super::super::first::first_plan;
    use super::climb;
    use std::time::{Duration, Instant};

    /// A run cut below a target leaves its jobs at the target's level; a climb going on
    /// from them finishes them, and then goes on climbing to the optimum with the budget
    /// left: proven. (It stopped once they were finished, its bound at the target.)
    #[test]
    fn a_climb_from_a_run_cut_below_a_target_goes_on_to_the_optimum() {
        let mut cut_below = 0;
        for seed in 0..4 {
            let inst = generate(&GeneratorConfig {
                tasks: 10,
                seed,
                ..GeneratorConfig::default()
            })
            .unwrap()
            .instance;
            let bounds = Bounds::new(&inst);
            let budget = |nodes| Budget {
                deadline: Instant::now() + Duration::from_secs(60),
                nodes: Some(nodes),
                workers: 1,
            };
            let first = first_plan(&inst).unwrap();
            let full = resume_branch_and_bound(
                &inst,
                &bounds,
                Some(first.clone()),
                budget(50_000_000),
                None,
                f64::INFINITY,
                &mut |_, _| {},
            )
            .0;
            assert!(full.complete, "seed {seed}");
            let opt = full
                .best
                .as_ref()
                .map_or(first.schedule.makespan, |b| b.schedule.makespan);
            let target = opt - 0.05;
            let (r, left) = resume_branch_and_bound(
                &inst,
                &bounds,
                Some(first.clone()),
                budget(5),
                None,
                target,
                &mut |_, _| {},
            );
            let Some(left) = left else {
                assert!(r.complete, "seed {seed}");
                continue;
            };
            assert!((left.level() - target).abs() < 1e-9, "seed {seed}");
            cut_below += 1;
            let (mut best, mut bound) = (first, bounds.lower_bound.max(r.lower_bound));
            climb(
                &inst,
                &bounds,
                (&mut best, &mut bound),
                budget(50_000_000),
                Some(left),
                &mut |_, _| {},
            );
            let m = best.feasible_makespan();
            assert!(
                (m - opt).abs() < 1e-9 && (bound - opt).abs() < 1e-9,
                "seed {seed}: {m} proven to {bound}, optimum {opt}"
            );
        }
        assert!(
            cut_below >= 3,
            "{cut_below} of 4 runs cut below their target"
        );
    }
}
