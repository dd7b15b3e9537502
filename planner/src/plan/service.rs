//! The interface the planner service calls: problem + workcell + time limit → plan, with a
//! progress callback `(incumbent makespan or NaN, lower bound)`.

use std::time::Duration;

use duet_protocol::{Plan, Problem};
use duet_robots::Workcell;

use super::{PlanOptions, plan};
pub use crate::planner_trait::Planner;

/// STAAMS with the given base options (the time limit is replaced per call).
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
        time_limit: f64,
        progress: &mut dyn FnMut(f64, f64),
    ) -> Result<Plan, String> {
        let mut o = self.options.clone();
        if time_limit.is_finite() && time_limit > 0.0 {
            o.solve.time_limit = Duration::from_secs_f64(time_limit);
        }
        plan(problem, workcell, &o, &mut |p| {
            progress(p.incumbent.unwrap_or(f64::NAN), p.lower_bound)
        })
        .map_err(|e| e.to_string())
    }
}
