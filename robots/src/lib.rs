//! # duet-robots: arms, workcells, kinematics, collision, roadmaps
//!
//! What the STAAMS scheduler needs to know about the robots, and nothing about tasks.
//!
//! ## Concepts
//! - **Frames in names.** `world_from_tcp = world_from_base * base_from_flange * flange_from_tcp`.
//!   Every pose argument says its frames. Angles in radians, lengths in metres.
//! - **[`Chain`]** (from URDF): movable joints and rigid bodies; body 0 is the base, body
//!   `i + 1` is moved by joint `i`. Fixed joints fold away. Limits carry position, velocity
//!   and acceleration (URDF 1.2 `acceleration=`).
//! - **[`Arm`]**: a chain placed in a workcell with its [`Tool`]: [`Arm::fk`] (world_from_tcp),
//!   [`Arm::jacobian`], [`Arm::ik`] (several distinct in-limit solutions covering the arm
//!   angle, nearest to the seed first), [`Arm::travel_time`].
//! - **[`Workcell`]** (from TOML, see [`workcell`] for the format): arms, obstacles, detected
//!   frames; collision queries ([`Workcell::config_free`], [`Workcell::arms_collide`],
//!   [`Workcell::motion_free`], [`Workcell::clearance`]) and
//!   [`Workcell::ground_location`] for problem locations.
//! - **[`Roadmaps`]**: one [`Roadmap`] per arm (IK seeds of the targets and their approach
//!   poses + seeded random samples, collision-free edges, shortest paths by travel time) and a
//!   [`CollisionTable`] between the arms' vertices that is sound for paths too (see
//!   [`roadmap`]). Built in parallel, cached on disk under a BLAKE3 key.
//!
//! ## Example
//! ```
//! use duet_robots::Workcell;
//! let cell = Workcell::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../workcells/bench.toml")).unwrap();
//! let left = &cell.arms()[0];
//! let world_from_tcp = left.fk(left.home());
//! let solutions = left.ik(&world_from_tcp, left.home());
//! assert!(!solutions.is_empty());
//! assert!(cell.config_free(0, &solutions[0]));
//! ```

mod arm;
pub mod collision;
mod error;
pub mod kinematics;
pub mod model;
pub mod roadmap;
pub mod trajectory_check;
pub mod workcell;

pub use arm::{Arm, Tool};
pub use error::RobotsError;
pub use kinematics::IkOptions;
pub use model::{Chain, JointLimits};
pub use roadmap::{
    CollisionTable, IkCount, Roadmap, RoadmapOptions, Roadmaps, Target, TargetReach,
};
pub use workcell::{Obstacle, Workcell, isometry_from_pose, pose_from_isometry};
