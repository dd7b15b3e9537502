//! The branch and bound on each arm alone ([`prove_alone`]), where the serial bound says no
//! plan with both arms working beats the incumbent.

use std::time::Instant;

use super::super::bounds::Bounds;
use super::super::decode::Evaluation;
use super::super::exact::{Budget, branch_and_bound};
use super::super::instance::Instance;
use super::{Progress, SolveOptions, lift};

/// What the branch and bound on each arm alone found ([`prove_alone`]).
pub(super) struct Alone {
    /// The least of the arms' proven bounds (infinite when no arm can do everything).
    pub(super) lower_bound: f64,
    /// Every arm's search finished.
    pub(super) complete: bool,
    /// A search found a better plan than the incumbent.
    pub(super) improved: bool,
    pub(super) nodes: u64,
}

/// The branch and bound on each arm's one-arm instance (`ones`)
/// in turn, each with its own bounds and the time left shared out, from the incumbent
/// `best` (which a better one-arm plan replaces); each search gets `opts.node_limit`.
/// Progress shows the bound `known` before.
/// With the other arm at home for good, a clash is a fixed fact about a station or a
/// travel rather than a question of timing, so the search's pruning rules are exact there.
pub(super) fn prove_alone(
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
