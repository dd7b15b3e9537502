//! Collision geometry as written in URDF and workcell files (before it becomes parry shapes).

use nalgebra::{Isometry3, Point3};

/// A primitive or convex shape, in its own frame. Cylinders and capsules run along z, as in
/// URDF (parry's run along y; the collision module rotates them).
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeGeometry {
    /// Segment from `(0,0,-half_length)` to `(0,0,half_length)` swept by a ball of `radius`.
    Capsule {
        /// Half of the segment length (URDF `length / 2`).
        half_length: f64,
        /// Radius.
        radius: f64,
    },
    /// Cylinder along z.
    Cylinder {
        /// Half of the height.
        half_length: f64,
        /// Radius.
        radius: f64,
    },
    /// Box with the given half extents.
    Box {
        /// Half extents along x, y, z.
        half_extents: [f64; 3],
    },
    /// Ball.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// Convex hull of these points (URDF meshes become their hull).
    ConvexHull {
        /// The mesh vertices (scaled).
        points: Vec<Point3<f64>>,
    },
}

/// A shape placed in a body (or world) frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeModel {
    /// Pose of the shape frame in the owning frame (`body_from_shape`).
    pub body_from_shape: Isometry3<f64>,
    /// The geometry.
    pub geometry: ShapeGeometry,
}

impl ShapeModel {
    /// Radius of a ball around the owning frame's origin containing the shape.
    pub fn bounding_radius_about_origin(&self) -> f64 {
        let c = self.body_from_shape.translation.vector.norm();
        let r = match &self.geometry {
            ShapeGeometry::Capsule {
                half_length,
                radius,
            } => half_length + radius,
            ShapeGeometry::Cylinder {
                half_length,
                radius,
            } => (half_length * half_length + radius * radius).sqrt(),
            ShapeGeometry::Box { half_extents: h } => {
                (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt()
            }
            ShapeGeometry::Sphere { radius } => *radius,
            ShapeGeometry::ConvexHull { points } => {
                let far = points
                    .iter()
                    .map(|p| (self.body_from_shape * p).coords.norm())
                    .fold(0.0, f64::max);
                return far;
            }
        };
        c + r
    }
}
