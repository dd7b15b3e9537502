//! The planning function a job runs: problem, workcell (with the target's detected frames)
//! and budget (time limit, optional work limits) in, plan out. The STAAMS planner ([`crate::plan::StaamsPlanner`])
//! implements it; the planner service takes any implementation as a trait object.

use duet_protocol::{Plan, Problem};
use duet_robots::Workcell;

/// How much a job may solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Seconds of solving (the anytime solver stops there with its best plan).
    pub time_limit: f64,
    /// Stop the local search after this many moves.
    pub move_limit: Option<u64>,
    /// Stop the branch and bound after this many nodes. With `move_limit` too the clock
    /// plays no part (`time_limit` is ignored), so the plan is the same on any machine.
    pub node_limit: Option<u64>,
}

impl Budget {
    /// A time limit only.
    pub fn seconds(time_limit: f64) -> Budget {
        Budget {
            time_limit,
            move_limit: None,
            node_limit: None,
        }
    }
}

/// Plans a problem for a workcell whose detected frames are already the target's.
pub trait Planner: Send + Sync {
    /// Plans `problem` for `workcell` within `budget`, calling
    /// `progress(makespan, lower_bound)` whenever the best plan or bound improves. The
    /// error text names what was wrong (it is shown in the job's status).
    fn plan(
        &self,
        problem: &Problem,
        workcell: &Workcell,
        budget: &Budget,
        progress: &mut dyn FnMut(f64, f64),
    ) -> Result<Plan, String>;
}

/// Any closure with the right signature is a planner.
impl<F> Planner for F
where
    F: Fn(&Problem, &Workcell, &Budget, &mut dyn FnMut(f64, f64)) -> Result<Plan, String>
        + Send
        + Sync,
{
    fn plan(
        &self,
        problem: &Problem,
        workcell: &Workcell,
        budget: &Budget,
        progress: &mut dyn FnMut(f64, f64),
    ) -> Result<Plan, String> {
        self(problem, workcell, budget, progress)
    }
}

/// A planner that refuses every job (the default until a real one is wired in).
pub struct NoPlanner;

impl Planner for NoPlanner {
    fn plan(
        &self,
        _problem: &Problem,
        _workcell: &Workcell,
        _budget: &Budget,
        _progress: &mut dyn FnMut(f64, f64),
    ) -> Result<Plan, String> {
        Err("this planner instance has no planning function configured".into())
    }
}
