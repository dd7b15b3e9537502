//! Narrow-phase tests between posed shapes.

use nalgebra::Point3;
use parry3d_f64::query;

use nalgebra::Isometry3;
use parry3d_f64::shape::{Capsule, Shape};

use super::posed::PosedShape;

/// The parry view of a posed shape: its world pose and the shape (capsules are built on the
/// caller's stack in `slot`).
fn parts<'a>(s: &'a PosedShape, slot: &'a mut Option<Capsule>) -> (Isometry3<f64>, &'a dyn Shape) {
    match s {
        PosedShape::Capsule { a, b, radius } => {
            let cap: &Capsule = slot.insert(Capsule::new(*a, *b, *radius));
            (Isometry3::identity(), cap)
        }
        PosedShape::Parry {
            world_from_shape,
            shape,
        } => (*world_from_shape, shape.as_ref()),
    }
}

/// Squared distance between segments `[p1, q1]` and `[p2, q2]` (Ericson, Real-Time Collision
/// Detection, 5.1.9).
pub fn segment_distance_squared(
    p1: &Point3<f64>,
    q1: &Point3<f64>,
    p2: &Point3<f64>,
    q2: &Point3<f64>,
) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let eps = 1e-18;
    let (s, t);
    if a <= eps && e <= eps {
        return r.dot(&r);
    }
    if a <= eps {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > eps {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    (c1 - c2).norm_squared()
}

/// Whether two posed shapes are within `margin` of each other (touching counts).
pub(crate) fn within(a: &PosedShape, b: &PosedShape, margin: f64) -> bool {
    match (a, b) {
        (
            PosedShape::Capsule {
                a: a1,
                b: b1,
                radius: r1,
            },
            PosedShape::Capsule {
                a: a2,
                b: b2,
                radius: r2,
            },
        ) => {
            let reach = r1 + r2 + margin;
            segment_distance_squared(a1, b1, a2, b2) <= reach * reach
        }
        _ => {
            if margin <= 0.0 {
                let (mut ca, mut cb) = (None, None);
                let (ia, sa) = parts(a, &mut ca);
                let (ib, sb) = parts(b, &mut cb);
                query::intersection_test(&ia, sa, &ib, sb).unwrap_or(true)
            } else {
                distance(a, b) <= margin
            }
        }
    }
}

/// Distance between two posed shapes (0 when they overlap).
pub(crate) fn distance(a: &PosedShape, b: &PosedShape) -> f64 {
    match (a, b) {
        (
            PosedShape::Capsule {
                a: a1,
                b: b1,
                radius: r1,
            },
            PosedShape::Capsule {
                a: a2,
                b: b2,
                radius: r2,
            },
        ) => (segment_distance_squared(a1, b1, a2, b2).sqrt() - r1 - r2).max(0.0),
        _ => {
            let (mut ca, mut cb) = (None, None);
            let (ia, sa) = parts(a, &mut ca);
            let (ib, sb) = parts(b, &mut cb);
            // Unsupported pairs cannot occur for the shapes we build; treat as touching.
            query::distance(&ia, sa, &ib, sb).unwrap_or(0.0)
        }
    }
}
