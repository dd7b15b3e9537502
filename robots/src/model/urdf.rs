//! URDF → [`Chain`]: walk from the root link to the tip, folding fixed joints.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Point3, Unit, Vector3};

use super::chain::{Body, Chain, JointLimits, JointModel, isometry_from_xyz_rpy};
use super::geometry::{ShapeGeometry, ShapeModel};
use crate::RobotsError;

/// Returns the bytes of a mesh file named in a URDF `<mesh filename=...>` (the file name as
/// written). Meshes become the convex hull of their vertices (STL ascii/binary or OBJ).
pub type MeshResolver<'a> = dyn Fn(&str) -> Result<Vec<u8>, String> + 'a;

impl Chain {
    /// Parses URDF text into a serial chain. `label` names the URDF in errors; `meshes`
    /// resolves mesh file names. Revolute and continuous joints move; fixed joints are folded;
    /// other joint types are rejected. The chain runs from the root link to the single leaf
    /// reached through movable joints (side branches of fixed links join their body).
    pub fn from_urdf_str(
        text: &str,
        label: &str,
        meshes: &MeshResolver<'_>,
    ) -> Result<Chain, RobotsError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| RobotsError::UrdfParse {
            robot: label.to_string(),
            message: e.to_string(),
        })?;
        let model_err = |element: String, message: String| RobotsError::UrdfModel {
            robot: label.to_string(),
            element,
            message,
        };
        let links: BTreeMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let mut children: BTreeMap<&str, Vec<&urdf_rs::Joint>> = BTreeMap::new();
        for j in &robot.joints {
            if !links.contains_key(j.parent.link.as_str()) {
                return Err(model_err(
                    format!("joint \"{}\"", j.name),
                    format!("parent link \"{}\" does not exist", j.parent.link),
                ));
            }
            if !links.contains_key(j.child.link.as_str()) {
                return Err(model_err(
                    format!("joint \"{}\"", j.name),
                    format!("child link \"{}\" does not exist", j.child.link),
                ));
            }
            children.entry(j.parent.link.as_str()).or_default().push(j);
        }
        let is_child: Vec<&str> = robot.joints.iter().map(|j| j.child.link.as_str()).collect();
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !is_child.contains(n))
            .collect();
        let [root] = roots.as_slice() else {
            return Err(model_err(
                "robot".into(),
                format!("expected one root link, found {roots:?}"),
            ));
        };

        fn has_movable(
            link: &str,
            children: &BTreeMap<&str, Vec<&urdf_rs::Joint>>,
            depth: usize,
        ) -> bool {
            depth < 256
                && children.get(link).is_some_and(|js| {
                    js.iter().any(|j| {
                        j.joint_type != urdf_rs::JointType::Fixed
                            || has_movable(&j.child.link, children, depth + 1)
                    })
                })
        }

        let mut joints = Vec::new();
        let mut bodies = vec![Body {
            name: root.to_string(),
            shapes: Vec::new(),
        }];
        // Pose of the current link in the current body frame.
        let mut body_from_link = Isometry3::identity();
        let mut link: &str = root;
        for _ in 0..1024 {
            let link_model = links[link];
            // Collision shapes of this link, and of fixed side branches.
            add_link_shapes(label, link_model, &body_from_link, meshes, &mut bodies)?;
            let kids = children.get(link).cloned().unwrap_or_default();
            let (mut main, mut side): (Vec<&urdf_rs::Joint>, Vec<&urdf_rs::Joint>) =
                kids.into_iter().partition(|j| {
                    j.joint_type != urdf_rs::JointType::Fixed
                        || has_movable(&j.child.link, &children, 0)
                });
            if main.is_empty() && !side.is_empty() {
                // Past the last movable joint: the first fixed child continues to the flange.
                main.push(side.remove(0));
            }
            for s in side {
                attach_fixed_subtree(
                    label,
                    s,
                    &body_from_link,
                    &links,
                    &children,
                    meshes,
                    &mut bodies,
                )?;
            }
            let next = match main.as_slice() {
                [] => {
                    // Leaf: this link is the flange.
                    let last_body_from_flange = body_from_link;
                    return Ok(Chain {
                        name: robot.name.clone(),
                        joints,
                        bodies,
                        last_body_from_flange,
                    });
                }
                [one] => *one,
                many => {
                    return Err(model_err(
                        format!("link \"{link}\""),
                        format!(
                            "the chain branches into {} moving joints; a serial arm is expected",
                            many.len()
                        ),
                    ));
                }
            };
            let origin = isometry_from_xyz_rpy(*next.origin.xyz, *next.origin.rpy);
            match next.joint_type {
                urdf_rs::JointType::Fixed => {
                    body_from_link *= origin;
                }
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    let axis = Vector3::from(*next.axis.xyz);
                    if axis.norm() < 1e-9 {
                        return Err(model_err(
                            format!("joint \"{}\"", next.name),
                            "axis is zero".into(),
                        ));
                    }
                    let continuous = next.joint_type == urdf_rs::JointType::Continuous;
                    let l = &next.limit;
                    let (lower, upper) = if continuous {
                        (-std::f64::consts::PI, std::f64::consts::PI)
                    } else {
                        (l.lower, l.upper)
                    };
                    if !(lower.is_finite() && upper.is_finite() && lower < upper) {
                        return Err(model_err(
                            format!("joint \"{}\"", next.name),
                            format!("position limits [{lower}, {upper}] are not a finite range"),
                        ));
                    }
                    if !(l.velocity.is_finite() && l.velocity > 0.0) {
                        return Err(model_err(
                            format!("joint \"{}\"", next.name),
                            format!("velocity limit {} must be positive", l.velocity),
                        ));
                    }
                    if !(l.acceleration.is_finite() && l.acceleration > 0.0) {
                        return Err(model_err(
                            format!("joint \"{}\"", next.name),
                            "an acceleration limit is required (URDF 1.2 <limit acceleration=...>)"
                                .into(),
                        ));
                    }
                    joints.push(JointModel {
                        name: next.name.clone(),
                        parent_from_joint: body_from_link * origin,
                        axis: Unit::new_normalize(axis),
                        limits: JointLimits {
                            lower,
                            upper,
                            velocity: l.velocity,
                            acceleration: l.acceleration,
                        },
                    });
                    bodies.push(Body {
                        name: next.child.link.clone(),
                        shapes: Vec::new(),
                    });
                    body_from_link = Isometry3::identity();
                }
                ref other => {
                    return Err(model_err(
                        format!("joint \"{}\"", next.name),
                        format!(
                            "joint type {other:?} is not supported (revolute, continuous, fixed)"
                        ),
                    ));
                }
            }
            link = next.child.link.as_str();
        }
        Err(model_err(
            "robot".into(),
            "chain deeper than 1024 links".into(),
        ))
    }
}

fn attach_fixed_subtree(
    label: &str,
    joint: &urdf_rs::Joint,
    body_from_parent: &Isometry3<f64>,
    links: &BTreeMap<&str, &urdf_rs::Link>,
    children: &BTreeMap<&str, Vec<&urdf_rs::Joint>>,
    meshes: &MeshResolver<'_>,
    bodies: &mut [Body],
) -> Result<(), RobotsError> {
    let body_from_link =
        body_from_parent * isometry_from_xyz_rpy(*joint.origin.xyz, *joint.origin.rpy);
    let link = links[joint.child.link.as_str()];
    add_link_shapes(label, link, &body_from_link, meshes, bodies)?;
    for j in children.get(link.name.as_str()).into_iter().flatten() {
        attach_fixed_subtree(label, j, &body_from_link, links, children, meshes, bodies)?;
    }
    Ok(())
}

fn add_link_shapes(
    label: &str,
    link: &urdf_rs::Link,
    body_from_link: &Isometry3<f64>,
    meshes: &MeshResolver<'_>,
    bodies: &mut [Body],
) -> Result<(), RobotsError> {
    let Some(body) = bodies.last_mut() else {
        return Ok(());
    };
    for c in &link.collision {
        let link_from_shape = isometry_from_xyz_rpy(*c.origin.xyz, *c.origin.rpy);
        let err = |m: String| RobotsError::UrdfModel {
            robot: label.to_string(),
            element: format!("link \"{}\" collision", link.name),
            message: m,
        };
        let positive = |v: f64, what: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(err(format!("{what} {v} must be positive")))
            }
        };
        let geometry = match &c.geometry {
            urdf_rs::Geometry::Box { size } => ShapeGeometry::Box {
                half_extents: [
                    positive(size[0], "box size")? / 2.0,
                    positive(size[1], "box size")? / 2.0,
                    positive(size[2], "box size")? / 2.0,
                ],
            },
            urdf_rs::Geometry::Cylinder { radius, length } => ShapeGeometry::Cylinder {
                half_length: positive(*length, "cylinder length")? / 2.0,
                radius: positive(*radius, "cylinder radius")?,
            },
            urdf_rs::Geometry::Capsule { radius, length } => ShapeGeometry::Capsule {
                half_length: positive(*length, "capsule length")? / 2.0,
                radius: positive(*radius, "capsule radius")?,
            },
            urdf_rs::Geometry::Sphere { radius } => ShapeGeometry::Sphere {
                radius: positive(*radius, "sphere radius")?,
            },
            urdf_rs::Geometry::Mesh { filename, scale } => {
                let bytes = meshes(filename).map_err(|m| err(format!("mesh {filename}: {m}")))?;
                let s = scale.map(|s| *s).unwrap_or([1.0; 3]);
                let points: Vec<Point3<f64>> = mesh_vertices(filename, &bytes)
                    .map_err(|m| err(format!("mesh {filename}: {m}")))?
                    .into_iter()
                    .map(|p| Point3::new(p[0] * s[0], p[1] * s[1], p[2] * s[2]))
                    .collect();
                if points.len() < 4 {
                    return Err(err(format!("mesh {filename} has fewer than 4 vertices")));
                }
                ShapeGeometry::ConvexHull { points }
            }
        };
        body.shapes.push(ShapeModel {
            body_from_shape: body_from_link * link_from_shape,
            geometry,
        });
    }
    Ok(())
}

/// Vertices of an OBJ (`v x y z` lines), ASCII STL (`vertex x y z`) or binary STL file.
pub(crate) fn mesh_vertices(name: &str, bytes: &[u8]) -> Result<Vec<[f64; 3]>, String> {
    let lower = name.to_ascii_lowercase();
    let text = std::str::from_utf8(bytes).ok();
    let parse3 =
        |it: &mut std::str::SplitWhitespace<'_>, line: usize| -> Result<[f64; 3], String> {
            let mut v = [0.0; 3];
            for x in &mut v {
                *x = it
                    .next()
                    .and_then(|s| s.parse::<f64>().ok())
                    .ok_or_else(|| format!("line {line}: expected three numbers"))?;
            }
            Ok(v)
        };
    if lower.ends_with(".obj") {
        let text = text.ok_or("OBJ is not UTF-8")?;
        let mut out = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let mut it = line.split_whitespace();
            if it.next() == Some("v") {
                out.push(parse3(&mut it, i + 1)?);
            }
        }
        return Ok(out);
    }
    if let Some(text) = text.filter(|t| t.trim_start().starts_with("solid") && t.contains("vertex"))
    {
        let mut out = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let mut it = line.split_whitespace();
            if it.next() == Some("vertex") {
                out.push(parse3(&mut it, i + 1)?);
            }
        }
        return Ok(out);
    }
    // Binary STL: 80-byte header, u32 count, 50 bytes per triangle.
    if bytes.len() < 84 {
        return Err("not an OBJ or STL file".into());
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    if bytes.len() < 84 + 50 * n {
        return Err(format!(
            "binary STL declares {n} triangles but is truncated"
        ));
    }
    let f =
        |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64;
    let mut out = Vec::with_capacity(3 * n);
    for t in 0..n {
        let base = 84 + 50 * t + 12;
        for v in 0..3 {
            let o = base + 12 * v;
            out.push([f(o), f(o + 4), f(o + 8)]);
        }
    }
    Ok(out)
}
