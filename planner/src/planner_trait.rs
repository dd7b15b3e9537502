//! The planning function a job runs: problem, workcell (with the target's detected frames)
//! and time limit in, plan out. The STAAMS planner ([`crate::plan::StaamsPlanner`])
//! implements it; the planner service takes any implementation as a trait object.

use duet_protocol::{Plan, Problem};
use duet_robots::Workcell;

/// Plans a problem for a workcell whose detected frames are already the target's.
pub trait Planner: Send + Sync {
    /// Plans `problem` for `workcell` within `time_limit` seconds, calling
    /// `progress(makespan, lower_bound)` whenever the best plan or bound improves. The
    /// error text names what was wrong (it is shown in the job's status).
    fn plan(
        &self,
        problem: &Problem,
        workcell: &Workcell,
        time_limit: f64,
        progress: &mut dyn FnMut(f64, f64),
    ) -> Result<Plan, String>;
}

/// Any closure with the right signature is a planner.
impl<F> Planner for F
where
    F: Fn(&Problem, &Workcell, f64, &mut dyn FnMut(f64, f64)) -> Result<Plan, String> + Send + Sync,
{
    fn plan(
        &self,
        problem: &Problem,
        workcell: &Workcell,
        time_limit: f64,
        progress: &mut dyn FnMut(f64, f64),
    ) -> Result<Plan, String> {
        self(problem, workcell, time_limit, progress)
    }
}

/// A planner that refuses every job (the default until a real one is wired in).
pub struct NoPlanner;

impl Planner for NoPlanner {
    fn plan(
        &self,
        _problem: &Problem,
        _workcell: &Workcell,
        _time_limit: f64,
        _progress: &mut dyn FnMut(f64, f64),
    ) -> Result<Plan, String> {
        Err("this planner instance has no planning function configured".into())
    }
}
