//! The paper's Fig. 6 comparison: STAAMS against the demonstrated order (taught order,
//! greedy allocation to the arm that finishes first), a single arm optimised, and a single
//! arm in the demonstrated order.

use super::decode::evaluate;
use super::error::StaamsError;
use super::greedy::{Rule, construct};
use super::instance::{ArmId, Instance};
use super::schedule::Schedule;
use super::solve::{Outcome, SolveOptions, solve};

/// One strategy's result (`None` when it has no feasible plan, e.g. no single arm can do
/// every task).
#[derive(Debug, Clone)]
pub struct Strategy {
    /// `staams`, `demonstrated`, `single-arm`, `single-arm-demonstrated`.
    pub name: &'static str,
    /// Makespan and schedule, when feasible.
    pub schedule: Option<Schedule>,
    /// The solver's outcome for optimised strategies.
    pub outcome: Option<Outcome>,
}

impl Strategy {
    /// Makespan, when feasible.
    pub fn makespan(&self) -> Option<f64> {
        self.schedule.as_ref().map(|s| s.makespan)
    }
}

/// All four strategies.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// In order: staams, demonstrated, single-arm, single-arm-demonstrated.
    pub strategies: Vec<Strategy>,
}

/// Taught order (topologically sorted), each task to the arm that finishes it first: the
/// better of the clash-aware timed allocation and the relaxed one.
fn taught(inst: &Instance, arms: Option<&[ArmId]>) -> Option<Schedule> {
    let order = super::explain::topo_order(inst).ok()?;
    let timed = if arms.is_none() {
        super::timed::timed_construct_in(inst, Some(&order))
    } else {
        None
    };
    [timed, construct(inst, Rule::Taught, arms)]
        .into_iter()
        .flatten()
        .filter_map(|s| evaluate(inst, &s).ok())
        .filter(|e| e.feasible())
        .map(|e| e.schedule)
        .min_by(|a, b| a.makespan.total_cmp(&b.makespan))
}

/// Runs the four strategies (the two optimised ones each with `opts`).
pub fn compare(inst: &Instance, opts: &SolveOptions) -> Result<Comparison, StaamsError> {
    let main = solve(inst, opts, &mut |_| {})?;
    let mut strategies = vec![
        Strategy {
            name: "staams",
            schedule: Some(main.schedule.clone()),
            outcome: Some(main),
        },
        Strategy {
            name: "demonstrated",
            schedule: taught(inst, None),
            outcome: None,
        },
    ];
    // The single arm that does best (it must be able to do every task).
    let mut single: Option<Outcome> = None;
    let mut single_taught: Option<Schedule> = None;
    for a in 0..inst.arms.len() {
        if !(0..inst.tasks.len()).all(|t| inst.can_do(t, a)) {
            continue;
        }
        let only = inst.only_arm(a);
        if let Ok(o) = solve(&only, opts, &mut |_| {})
            && single.as_ref().is_none_or(|s| o.makespan < s.makespan)
        {
            single = Some(o);
        }
        if let Some(s) = taught(&only, Some(&[a]))
            && single_taught
                .as_ref()
                .is_none_or(|b| s.makespan < b.makespan)
        {
            single_taught = Some(s);
        }
    }
    strategies.push(Strategy {
        name: "single-arm",
        schedule: single.as_ref().map(|o| o.schedule.clone()),
        outcome: single,
    });
    strategies.push(Strategy {
        name: "single-arm-demonstrated",
        schedule: single_taught,
        outcome: None,
    });
    Ok(Comparison { strategies })
}
