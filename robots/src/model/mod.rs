//! Serial-chain robot models loaded from URDF.
//!
//! A [`Chain`] is the kinematic skeleton of one arm: its movable joints in order from the base,
//! and its rigid *bodies*. Body 0 is the base link (with every link fixed to it); body `i+1`
//! is the link moved by joint `i` (with every link fixed to it). Fixed joints are folded into
//! the next joint's origin, so the chain only ever iterates over movable joints.

mod chain;
mod geometry;
mod urdf;

pub use chain::{Body, Chain, JointLimits, JointModel};
pub use geometry::{ShapeGeometry, ShapeModel};
pub use urdf::MeshResolver;
