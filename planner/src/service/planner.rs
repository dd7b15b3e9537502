//! The planning function the service calls for a job (see [`crate::planner_trait`]).

pub use crate::planner_trait::{Budget, NoPlanner, Planner};
