//! The error enum of the STAAMS solver: every variant names the OVCs, locations or
//! constraint at fault, so an infeasible problem comes with its explanation.

/// Everything that can go wrong while building or solving a STAAMS instance.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StaamsError {
    /// The instance has no arm, or more than two.
    #[error("an instance needs one or two arms, got {count}")]
    ArmCount {
        /// Number of arms given.
        count: usize,
    },
    /// A name refers to nothing.
    #[error("{what} `{name}` is unknown")]
    Unknown {
        /// Kind of thing (`arm`, `location`, `OVC`).
        what: &'static str,
        /// The name.
        name: String,
    },
    /// An index is out of range.
    #[error("{what} index {index} is out of range (have {len})")]
    Index {
        /// Kind of thing.
        what: &'static str,
        /// The index.
        index: usize,
        /// Number of such things.
        len: usize,
    },
    /// A travel time is negative or not finite.
    #[error(
        "arm `{arm}`: travel time {value} from station {from} to {to} is not a finite non-negative number"
    )]
    BadTravel {
        /// Arm name.
        arm: String,
        /// Station index.
        from: usize,
        /// Station index.
        to: usize,
        /// The value.
        value: f64,
    },
    /// A duration is malformed.
    #[error("OVC `{ovc}` action {action}: duration [{min}, {max}] is not 0 <= min <= max")]
    BadDuration {
        /// OVC name.
        ovc: String,
        /// Action index.
        action: usize,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// No arm can do an OVC (not allowed, no tool, or a location out of reach).
    #[error("no arm can do OVC `{ovc}`: {reason}")]
    NoArmForOvc {
        /// OVC name.
        ovc: String,
        /// Why, per arm.
        reason: String,
    },
    /// The precedences contain a cycle.
    #[error("the ordering constraints form a cycle: {}", cycle.join(" -> "))]
    PrecedenceCycle {
        /// OVC names along the cycle.
        cycle: Vec<String>,
    },
    /// A `max_gap` can never be met.
    #[error(
        "constraint `{constraint}`: max_gap {max_gap} s is shorter than the fastest move {needed} s from {from} to {to}"
    )]
    MaxGapTooShort {
        /// The constraint, as `first -> then`.
        constraint: String,
        /// Its `max_gap`.
        max_gap: f64,
        /// The least time between the end of `first` and the start of `then`.
        needed: f64,
        /// Location (or OVC) where `first` ends.
        from: String,
        /// Location (or OVC) where `then` starts.
        to: String,
    },
    /// More actions need a storage than it has slots.
    #[error("storage `{storage}` has {slots} slots but {needed} actions must use one")]
    StorageExhausted {
        /// Storage name.
        storage: String,
        /// Its slot count.
        slots: usize,
        /// Actions that can only use it.
        needed: usize,
    },
    /// The solver found no feasible schedule in its time limit.
    #[error("no feasible schedule found within {seconds} s: {reason}")]
    NoSolution {
        /// Time spent.
        seconds: f64,
        /// The last obstacle met (a clash, a max gap).
        reason: String,
    },
    /// A location could not be grounded in the workcell.
    #[error("location `{location}`: {reason}")]
    Grounding {
        /// Location name.
        location: String,
        /// Why.
        reason: String,
    },
    /// A schedule breaks a rule (from the validator).
    #[error("invalid schedule: {0}")]
    Invalid(String),
}
