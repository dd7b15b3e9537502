//! The interface the planner service calls: problem + workcell + budget → plan, with a
//! progress callback `(incumbent makespan or NaN, lower bound)`.

use std::time::Duration;

use duet_protocol::{Plan, Problem};
use duet_robots::Workcell;

use super::{PlanOptions, plan};
pub use crate::planner_trait::{Budget, Planner};

/// STAAMS with the given base options (the time and work limits are the budget's).
#[derive(Debug, Clone, Default)]
pub struct StaamsPlanner {
    /// Options used for every call.
    pub options: PlanOptions,
}

impl Planner for StaamsPlanner {
    fn plan(
        &self,
        problem: &Problem,
        workcell: &Workcell,
        budget: &Budget,
        progress: &mut dyn FnMut(f64, f64),
    ) -> Result<Plan, String> {
        let mut o = self.options.clone();
        if budget.time_limit.is_finite() && budget.time_limit > 0.0 {
            o.solve.time_limit = Duration::from_secs_f64(budget.time_limit);
        }
        o.solve.move_limit = budget.move_limit.or(o.solve.move_limit);
        o.solve.node_limit = budget.node_limit.or(o.solve.node_limit);
        plan(problem, workcell, &o, &mut |p| {
            progress(p.incumbent.unwrap_or(f64::NAN), p.lower_bound)
        })
        .map_err(|e| e.to_string())
    }
}
