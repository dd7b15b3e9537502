//! Collision checking with parry (parry3d-f64 0.25.3, on nalgebra 0.34 like the kinematics,
//! so poses pass straight through without conversion).
//!
//! - [`BodyShapes`]: the collision shapes of one rigid body, with a bounding sphere for the
//!   broad phase. Capsules and spheres take a fast exact path (segment–segment distance);
//!   every other pair goes to parry's `intersection_test`/`distance`.
//! - [`PosedArm`]: all shapes of an arm placed in the world for one configuration. Roadmaps
//!   keep one per vertex, so arm-vs-arm checks need no forward kinematics.
//! - Margins: every test takes a padding (metres) per body; two bodies clash when their
//!   distance is at most the sum of their paddings (zero padding = touching or overlapping).

mod narrow;
mod posed;

pub use narrow::segment_distance_squared;
pub use posed::{BodyShapes, CollisionShape, PosedArm, PosedShape};

/// Joint-space resolution of motion checks: consecutive checked configurations differ by at
/// most this much in every joint (1°)...
pub const MOTION_MAX_JOINT_STEP: f64 = std::f64::consts::PI / 180.0;
/// ...and no point of the arm (tool included) moves more than this between them (1 cm),
/// by the bound `Σ_j reach(j, body) · |Δq_j|` of [`crate::model::Chain::reach_bound`].
pub const MOTION_MAX_POINT_STEP: f64 = 0.01;
