//! Narrow-phase tests between posed shapes: capsule–capsule and capsule–box exactly in
//! closed form (the arms are capsules, tables and trays are boxes, so these are nearly all
//! the pairs a motion check meets), every other pair through parry's GJK.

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

/// Squared distance from the segment `[p, q]` to the box `[-h, h]` (both in the box's
/// frame); 0 when they meet.
///
/// Along the segment `x(t) = p + t (q − p)` the squared distance to the box is
/// `f(t) = Σ_k max(0, x_k(t) − h_k, −h_k − x_k(t))²`, convex and piecewise quadratic with
/// breaks where some `x_k` crosses `±h_k`. Between breaks every axis is either inside its
/// slab or beyond one face, so `f` is one quadratic there and its minimum over the piece is
/// at its stationary point clamped to the piece. The least piece minimum is the exact
/// distance.
pub fn segment_box_distance_squared(
    p: &Point3<f64>,
    q: &Point3<f64>,
    h: &nalgebra::Vector3<f64>,
) -> f64 {
    let u = q - p;
    let mut breaks = [0.0; 8];
    let mut n = 0;
    breaks[n] = 0.0;
    n += 1;
    for k in 0..3 {
        if u[k] != 0.0 {
            for face in [-h[k], h[k]] {
                let t = (face - p[k]) / u[k];
                if t > 0.0 && t < 1.0 {
                    breaks[n] = t;
                    n += 1;
                }
            }
        }
    }
    breaks[n] = 1.0;
    n += 1;
    let breaks = &mut breaks[..n];
    breaks.sort_by(f64::total_cmp);
    let at = |t: f64| -> f64 {
        (0..3)
            .map(|k| {
                let x = p[k] + t * u[k];
                let e = (x - h[k]).max(-h[k] - x).max(0.0);
                e * e
            })
            .sum()
    };
    let mut best = f64::INFINITY;
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mid = 0.5 * (a + b);
        // the quadratic of this piece: the axes beyond a face at its middle
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..3 {
            let x = p[k] + mid * u[k];
            let face = if x > h[k] {
                h[k]
            } else if x < -h[k] {
                -h[k]
            } else {
                continue;
            };
            num -= u[k] * (p[k] - face);
            den += u[k] * u[k];
        }
        let t = if den > 0.0 {
            (num / den).clamp(a, b)
        } else {
            a
        };
        best = best.min(at(t));
        if best == 0.0 {
            break;
        }
    }
    best
}

/// A capsule against a box, in the box's frame: segment ends, radius, half extents.
type CapsuleInBox = (Point3<f64>, Point3<f64>, f64, nalgebra::Vector3<f64>);

/// A capsule and a cuboid of parry: the segment in the box's frame, the radius and the box's
/// half extents.
fn capsule_box(cap: &PosedShape, other: &PosedShape) -> Option<CapsuleInBox> {
    let (
        PosedShape::Capsule { a, b, radius },
        PosedShape::Parry {
            world_from_shape,
            shape,
        },
    ) = (cap, other)
    else {
        return None;
    };
    let cuboid = shape.as_cuboid()?;
    let inv = world_from_shape.inverse();
    Some((inv * a, inv * b, *radius, cuboid.half_extents))
}

/// [`capsule_box`] in either order.
fn either_capsule_box(a: &PosedShape, b: &PosedShape) -> Option<CapsuleInBox> {
    capsule_box(a, b).or_else(|| capsule_box(b, a))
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
        _ if let Some((p, q, r, h)) = either_capsule_box(a, b) => {
            let reach = r + margin.max(0.0);
            segment_box_distance_squared(&p, &q, &h) <= reach * reach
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
        _ if let Some((p, q, r, h)) = either_capsule_box(a, b) => {
            (segment_box_distance_squared(&p, &q, &h).sqrt() - r).max(0.0)
        }
        _ => {
            let (mut ca, mut cb) = (None, None);
            let (ia, sa) = parts(a, &mut ca);
            let (ib, sb) = parts(b, &mut cb);
            // Unsupported pairs cannot occur for the shapes we build; treat as touching.
            query::distance(&ia, sa, &ib, sb).unwrap_or(0.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};
    use parry3d_f64::shape::SharedShape;
    use rand::{Rng, SeedableRng};

    fn parry_distance(a: &PosedShape, b: &PosedShape) -> f64 {
        let (mut ca, mut cb) = (None, None);
        let (ia, sa) = parts(a, &mut ca);
        let (ib, sb) = parts(b, &mut cb);
        query::distance(&ia, sa, &ib, sb).unwrap()
    }

    /// The segment–box distance by ternary search on the convex `f(t)` (a slow reference).
    fn reference_distance(p: &Point3<f64>, q: &Point3<f64>, h: &Vector3<f64>) -> f64 {
        let f = |t: f64| {
            let x = p + (q - p) * t;
            (0..3)
                .map(|k| {
                    let e = (x[k] - h[k]).max(-h[k] - x[k]).max(0.0);
                    e * e
                })
                .sum::<f64>()
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..200 {
            let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
            if f(m1) <= f(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        f(0.5 * (lo + hi)).min(f(0.0)).min(f(1.0)).sqrt()
    }

    #[test]
    fn capsule_box_distance_is_exact_and_agrees_with_parry_on_random_poses() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut touching = 0;
        for i in 0..4000 {
            let mut v = |s: f64| {
                Vector3::new(
                    rng.random_range(-s..s),
                    rng.random_range(-s..s),
                    rng.random_range(-s..s),
                )
            };
            let h = v(0.4).abs() + Vector3::repeat(0.01);
            let world_from_box =
                Isometry3::from_parts(v(0.5).into(), UnitQuaternion::from_scaled_axis(v(3.0)));
            // every fifth capsule is a sphere (a == b)
            let a = Point3::from(v(0.8));
            let b = if i % 5 == 0 { a } else { Point3::from(v(0.8)) };
            let cap = PosedShape::Capsule { a, b, radius: 0.05 };
            let boxed = PosedShape::Parry {
                world_from_shape: world_from_box,
                shape: SharedShape::cuboid(h.x, h.y, h.z),
            };
            let inv = world_from_box.inverse();
            let expected = (reference_distance(&(inv * a), &(inv * b), &h) - 0.05).max(0.0);
            // parry's GJK stops within its tolerance (from above)
            let gjk = parry_distance(&cap, &boxed);
            assert!(
                (gjk - expected).abs() < 1e-4,
                "case {i}: parry {gjk} vs {expected}"
            );
            for (x, y) in [(&cap, &boxed), (&boxed, &cap)] {
                let d = distance(x, y);
                assert!(
                    (d - expected).abs() < 1e-9,
                    "case {i}: {d} vs reference {expected}"
                );
                for margin in [0.0, 0.02] {
                    if (expected - margin).abs() > 1e-7 {
                        assert_eq!(within(x, y, margin), expected <= margin, "case {i}");
                    }
                }
            }
            touching += usize::from(expected == 0.0);
        }
        // both sides of contact were exercised
        assert!(touching > 200 && touching < 3800, "{touching}");
    }

    #[test]
    fn a_segment_along_a_face_or_through_the_box() {
        let h = Vector3::new(1.0, 1.0, 1.0);
        let d = segment_box_distance_squared(
            &Point3::new(-3.0, 0.0, 2.0),
            &Point3::new(3.0, 0.0, 2.0),
            &h,
        );
        assert!((d - 1.0).abs() < 1e-12, "{d}");
        let d = segment_box_distance_squared(
            &Point3::new(-3.0, 0.0, 0.0),
            &Point3::new(3.0, 0.0, 0.0),
            &h,
        );
        assert_eq!(d, 0.0);
        // a point (degenerate segment) off a corner
        let d = segment_box_distance_squared(
            &Point3::new(2.0, 2.0, 2.0),
            &Point3::new(2.0, 2.0, 2.0),
            &h,
        );
        assert!((d - 3.0).abs() < 1e-12, "{d}");
    }
}
