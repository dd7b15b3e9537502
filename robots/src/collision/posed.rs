//! Shapes attached to bodies, and arms posed in the world.

use std::ops::Range;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d_f64::shape::SharedShape;

use super::narrow;
use crate::model::{ShapeGeometry, ShapeModel};

/// One collision shape in its body's frame.
#[derive(Clone)]
pub enum CollisionShape {
    /// Capsule (spheres are capsules with `a == b`): exact fast path.
    Capsule {
        /// Segment start, body frame.
        a: Point3<f64>,
        /// Segment end, body frame.
        b: Point3<f64>,
        /// Radius.
        radius: f64,
    },
    /// Any other parry shape.
    Parry {
        /// `body_from_shape`.
        body_from_shape: Isometry3<f64>,
        /// The shape.
        shape: SharedShape,
    },
}

impl std::fmt::Debug for CollisionShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CollisionShape::Capsule { a, b, radius } => f
                .debug_struct("Capsule")
                .field("a", a)
                .field("b", b)
                .field("radius", radius)
                .finish(),
            CollisionShape::Parry {
                body_from_shape,
                shape,
            } => f
                .debug_struct("Parry")
                .field("body_from_shape", body_from_shape)
                .field("shape_type", &shape.shape_type())
                .finish(),
        }
    }
}

impl CollisionShape {
    /// Builds the collision shape of a [`ShapeModel`]; `None` for a degenerate convex hull.
    pub fn from_model(model: &ShapeModel) -> Option<CollisionShape> {
        let iso = model.body_from_shape;
        Some(match &model.geometry {
            ShapeGeometry::Capsule {
                half_length,
                radius,
            } => CollisionShape::Capsule {
                a: iso * Point3::new(0.0, 0.0, -half_length),
                b: iso * Point3::new(0.0, 0.0, *half_length),
                radius: *radius,
            },
            ShapeGeometry::Sphere { radius } => CollisionShape::Capsule {
                a: iso * Point3::origin(),
                b: iso * Point3::origin(),
                radius: *radius,
            },
            ShapeGeometry::Cylinder {
                half_length,
                radius,
            } => CollisionShape::Parry {
                // parry cylinders run along y; rotate y onto z.
                body_from_shape: iso
                    * UnitQuaternion::from_axis_angle(
                        &Vector3::x_axis(),
                        std::f64::consts::FRAC_PI_2,
                    ),
                shape: SharedShape::cylinder(*half_length, *radius),
            },
            ShapeGeometry::Box { half_extents: h } => CollisionShape::Parry {
                body_from_shape: iso,
                shape: SharedShape::cuboid(h[0], h[1], h[2]),
            },
            ShapeGeometry::ConvexHull { points } => CollisionShape::Parry {
                body_from_shape: iso,
                shape: SharedShape::convex_hull(points)?,
            },
        })
    }

    fn bounding_sphere(&self) -> (Point3<f64>, f64) {
        match self {
            CollisionShape::Capsule { a, b, radius } => (
                Point3::from((a.coords + b.coords) / 2.0),
                (b - a).norm() / 2.0 + radius,
            ),
            CollisionShape::Parry {
                body_from_shape,
                shape,
            } => {
                let s = shape.compute_bounding_sphere(body_from_shape);
                (s.center, s.radius)
            }
        }
    }

    fn posed(&self, world_from_body: &Isometry3<f64>) -> PosedShape {
        match self {
            CollisionShape::Capsule { a, b, radius } => PosedShape::Capsule {
                a: world_from_body * a,
                b: world_from_body * b,
                radius: *radius,
            },
            CollisionShape::Parry {
                body_from_shape,
                shape,
            } => PosedShape::Parry {
                world_from_shape: world_from_body * body_from_shape,
                shape: shape.clone(),
            },
        }
    }
}

/// The collision shapes of one rigid body and a bounding sphere around all of them.
#[derive(Debug, Clone)]
pub struct BodyShapes {
    /// The shapes, in the body frame.
    pub shapes: Vec<CollisionShape>,
    /// Bounding-sphere centre, body frame.
    pub sphere_center: Point3<f64>,
    /// Bounding-sphere radius (0 for a body without shapes).
    pub sphere_radius: f64,
}

impl BodyShapes {
    /// Collects shapes and computes a bounding sphere (centred on the shapes' spheres' mean).
    pub fn new(shapes: Vec<CollisionShape>) -> BodyShapes {
        let spheres: Vec<(Point3<f64>, f64)> = shapes.iter().map(|s| s.bounding_sphere()).collect();
        if spheres.is_empty() {
            return BodyShapes {
                shapes,
                sphere_center: Point3::origin(),
                sphere_radius: 0.0,
            };
        }
        let n = spheres.len() as f64;
        let center = Point3::from(spheres.iter().map(|(c, _)| c.coords).sum::<Vector3<f64>>() / n);
        let radius = spheres
            .iter()
            .map(|(c, r)| (c - center).norm() + r)
            .fold(0.0, f64::max);
        BodyShapes {
            shapes,
            sphere_center: center,
            sphere_radius: radius,
        }
    }

    /// Whether the body has any shape.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }
}

/// A shape placed in the world.
#[derive(Clone)]
pub enum PosedShape {
    /// Capsule in world coordinates.
    Capsule {
        /// Segment start.
        a: Point3<f64>,
        /// Segment end.
        b: Point3<f64>,
        /// Radius.
        radius: f64,
    },
    /// A parry shape with its world pose.
    Parry {
        /// `world_from_shape`.
        world_from_shape: Isometry3<f64>,
        /// The shape.
        shape: SharedShape,
    },
}

/// Every shape of an arm (or of the static environment) placed in the world, grouped by body,
/// with world bounding spheres for the broad phase.
#[derive(Clone, Default)]
pub struct PosedArm {
    /// Per body: bounding-sphere centre (world) and radius.
    pub spheres: Vec<(Point3<f64>, f64)>,
    /// Axis-aligned box around all body spheres (min, max corners).
    aabb: (Point3<f64>, Point3<f64>),
    shapes: Vec<PosedShape>,
    ranges: Vec<Range<usize>>,
}

impl std::fmt::Debug for PosedArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PosedArm")
            .field("spheres", &self.spheres)
            .finish()
    }
}

impl PosedArm {
    /// Places `bodies` at `world_from_body` poses (same length).
    pub fn new(bodies: &[BodyShapes], world_from_body: &[Isometry3<f64>]) -> PosedArm {
        let mut out = PosedArm::default();
        out.update(bodies, world_from_body);
        out
    }

    /// Re-places the bodies, reusing allocations.
    pub fn update(&mut self, bodies: &[BodyShapes], world_from_body: &[Isometry3<f64>]) {
        self.spheres.clear();
        self.shapes.clear();
        self.ranges.clear();
        for (body, pose) in bodies.iter().zip(world_from_body) {
            self.spheres
                .push((pose * body.sphere_center, body.sphere_radius));
            let start = self.shapes.len();
            self.shapes
                .extend(body.shapes.iter().map(|s| s.posed(pose)));
            self.ranges.push(start..self.shapes.len());
        }
        let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut hi = Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for ((c, r), range) in self.spheres.iter().zip(&self.ranges) {
            if range.is_empty() {
                continue;
            }
            for k in 0..3 {
                lo[k] = lo[k].min(c[k] - r);
                hi[k] = hi[k].max(c[k] + r);
            }
        }
        self.aabb = (lo, hi);
    }

    /// Squared distance from `p` to this arm's bounding box.
    fn box_distance_squared(&self, p: &Point3<f64>) -> f64 {
        let (lo, hi) = &self.aabb;
        let mut d = 0.0;
        for k in 0..3 {
            let e = (lo[k] - p[k]).max(0.0).max(p[k] - hi[k]);
            d += e * e;
        }
        d
    }

    /// Number of bodies.
    pub fn body_count(&self) -> usize {
        self.ranges.len()
    }

    /// Whether body `i` of `self` and body `j` of `other` are within `margin` (touching counts).
    pub fn bodies_within(&self, i: usize, other: &PosedArm, j: usize, margin: f64) -> bool {
        let (ci, ri) = self.spheres[i];
        let (cj, rj) = other.spheres[j];
        let reach = ri + rj + margin;
        if self.ranges[i].is_empty()
            || other.ranges[j].is_empty()
            || (ci - cj).norm_squared() > reach * reach
        {
            return false;
        }
        self.shapes[self.ranges[i].clone()].iter().any(|a| {
            other.shapes[other.ranges[j].clone()]
                .iter()
                .any(|b| narrow::within(a, b, margin))
        })
    }

    /// Distance between body `i` of `self` and body `j` of `other` (∞ when either is empty).
    pub fn bodies_distance(&self, i: usize, other: &PosedArm, j: usize) -> f64 {
        let mut best = f64::INFINITY;
        for a in &self.shapes[self.ranges[i].clone()] {
            for b in &other.shapes[other.ranges[j].clone()] {
                best = best.min(narrow::distance(a, b));
            }
        }
        best
    }

    /// Whether any body of `self` is within `margins_self[i] + margins_other[j]` of any body
    /// of `other` (pass empty slices for zero margins).
    pub fn clashes_with(
        &self,
        margins_self: &[f64],
        other: &PosedArm,
        margins_other: &[f64],
    ) -> bool {
        let other_max = margins_other.iter().copied().fold(0.0, f64::max);
        for i in 0..self.body_count() {
            let mi = margins_self.get(i).copied().unwrap_or(0.0);
            // Broad phase: this body's sphere against the other arm's box.
            let (ci, ri) = self.spheres[i];
            let reach = ri + mi + other_max;
            if self.ranges[i].is_empty() || other.box_distance_squared(&ci) > reach * reach {
                continue;
            }
            for j in 0..other.body_count() {
                let mj = margins_other.get(j).copied().unwrap_or(0.0);
                if self.bodies_within(i, other, j, mi + mj) {
                    return true;
                }
            }
        }
        false
    }

    /// Smallest distance between any body of `self` and any body of `other`.
    pub fn distance_to(&self, other: &PosedArm) -> f64 {
        let mut best = f64::INFINITY;
        for i in 0..self.body_count() {
            for j in 0..other.body_count() {
                best = best.min(self.bodies_distance(i, other, j));
            }
        }
        best
    }

    /// Whether any listed pair of own bodies touches (self-collision).
    pub fn self_clash(&self, pairs: &[(usize, usize)]) -> bool {
        pairs
            .iter()
            .any(|&(i, j)| self.bodies_within(i, self, j, 0.0))
    }

    /// Smallest distance over the listed pairs of own bodies.
    pub fn self_distance(&self, pairs: &[(usize, usize)]) -> f64 {
        pairs
            .iter()
            .map(|&(i, j)| self.bodies_distance(i, self, j))
            .fold(f64::INFINITY, f64::min)
    }
}
