//! The branch and bound without clashes ([`without_clashes`]): a bound on every plan, and
//! another basin for the local search to start from.

use std::time::Instant;

use super::super::bounds::Bounds;
use super::super::decode::{Evaluation, evaluate};
use super::super::exact::{Budget, branch_and_bound};
use super::super::instance::Instance;
use super::super::local::{Search, improve_all};
use super::{SolveOptions, take_shorter};

/// What the branch and bound without clashes found ([`without_clashes`]).
pub(super) struct Free {
    /// A bound on every plan (`-inf` where the search did not run).
    pub(super) lower_bound: f64,
    /// Its plans, timed with the clashes, beat the incumbent.
    pub(super) improved: bool,
    pub(super) nodes: u64,
    pub(super) moves: u64,
    /// Its best plan, timed with the clashes (where feasible so): a start for the local
    /// search after it.
    pub(super) plan: Option<Evaluation>,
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
pub(super) fn without_clashes_helps(inst: &Instance, bounds: &Bounds) -> bool {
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
pub(super) fn without_clashes(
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
    let free = inst.with_clash(std::sync::Arc::new(super::super::clash::NoClash));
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
