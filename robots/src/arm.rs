//! [`Arm`]: a chain placed in a workcell, with its tool; kinematics in world frames.

use std::collections::BTreeSet;

use nalgebra::{Isometry3, Matrix6xX};

use crate::collision::{BodyShapes, CollisionShape, PosedArm};
use crate::kinematics::{IkOptions, numeric, pose_error, srs::SrsGeometry};
use crate::model::{Chain, JointLimits, ShapeModel};

/// The tool on an arm's flange.
#[derive(Debug, Clone)]
pub struct Tool {
    /// Tool name (`glue gun`).
    pub name: String,
    /// TCP pose in the flange frame. The TCP's z axis points out of the tool, towards the work.
    pub flange_from_tcp: Isometry3<f64>,
    /// What it can do (`glue`, `pick`, `place`, ...).
    pub capabilities: BTreeSet<String>,
    /// Collision shapes in the flange frame.
    pub shapes: Vec<ShapeModel>,
}

/// One arm of a workcell: a [`Chain`], its base pose in the world, home configuration and tool.
///
/// Joint vectors (`q`) have [`Arm::dof`] values in joint order; functions taking `q` panic on
/// a shorter slice (validate outside input with [`Arm::check_joints`]).
#[derive(Debug, Clone)]
pub struct Arm {
    name: String,
    chain: Chain,
    world_from_base: Isometry3<f64>,
    home: Vec<f64>,
    tool: Tool,
    srs: Option<SrsGeometry>,
    bodies: Vec<BodyShapes>,
    self_pairs: Vec<(usize, usize)>,
    /// `reach[j][b]`: bound on the distance of body b's points from joint j's axis.
    reach: Vec<Vec<f64>>,
}

impl Arm {
    /// Assembles an arm. The tool's shapes join the last body. Self-collision pairs: all body
    /// pairs except those sharing a joint (adjacent) and those already touching in the zero
    /// configuration (built to touch, like a flange on its link).
    pub fn new(
        name: String,
        chain: Chain,
        world_from_base: Isometry3<f64>,
        home: Vec<f64>,
        tool: Tool,
    ) -> Arm {
        let srs = SrsGeometry::detect(&chain);
        let last = chain.bodies.len() - 1;
        let mut bodies: Vec<BodyShapes> = chain
            .bodies
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let mut shapes: Vec<CollisionShape> = b
                    .shapes
                    .iter()
                    .filter_map(CollisionShape::from_model)
                    .collect();
                if i == last {
                    for s in &tool.shapes {
                        let in_body = ShapeModel {
                            body_from_shape: chain.last_body_from_flange * s.body_from_shape,
                            geometry: s.geometry.clone(),
                        };
                        shapes.extend(CollisionShape::from_model(&in_body));
                    }
                }
                BodyShapes::new(shapes)
            })
            .collect();
        bodies.shrink_to_fit();
        let radii: Vec<f64> = bodies
            .iter()
            .map(|b| b.sphere_center.coords.norm() + b.sphere_radius)
            .collect();
        let n = chain.dof();
        let reach = (0..n)
            .map(|j| {
                (0..=n)
                    .map(|b| {
                        if b > j {
                            chain.reach_bound(j, b, radii[b])
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        let mut arm = Arm {
            name,
            chain,
            world_from_base,
            home,
            tool,
            srs,
            bodies,
            self_pairs: Vec::new(),
            reach,
        };
        let zero = arm.posed(&vec![0.0; n]);
        for i in 0..=n {
            for j in (i + 2)..=n {
                if !arm.bodies[i].is_empty()
                    && !arm.bodies[j].is_empty()
                    && !zero.bodies_within(i, &zero, j, 0.0)
                {
                    arm.self_pairs.push((i, j));
                }
            }
        }
        arm
    }

    /// Arm name in the workcell (`left`).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }
    /// The kinematic chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }
    /// Joint names in order.
    pub fn joint_names(&self) -> Vec<String> {
        self.chain.joints.iter().map(|j| j.name.clone()).collect()
    }
    /// Joint limits in order.
    pub fn limits(&self) -> Vec<JointLimits> {
        self.chain.joints.iter().map(|j| j.limits).collect()
    }
    /// Base pose in the world.
    pub fn world_from_base(&self) -> &Isometry3<f64> {
        &self.world_from_base
    }
    /// Home configuration.
    pub fn home(&self) -> &[f64] {
        &self.home
    }
    /// The tool.
    pub fn tool(&self) -> &Tool {
        &self.tool
    }
    /// Whether the closed-form (arm-angle) IK applies to this arm.
    pub fn has_closed_form_ik(&self) -> bool {
        self.srs.is_some()
    }
    /// Body pairs checked for self-collision.
    pub fn self_collision_pairs(&self) -> &[(usize, usize)] {
        &self.self_pairs
    }
    /// Collision shapes per body (body 0 = base; the tool joins the last body).
    pub fn bodies(&self) -> &[BodyShapes] {
        &self.bodies
    }

    /// `Ok` when `q` has one finite in-limit value per joint; the error names the first
    /// offending joint.
    pub fn check_joints(&self, q: &[f64]) -> Result<(), String> {
        if q.len() != self.dof() {
            return Err(format!(
                "{} values, the arm has {} joints",
                q.len(),
                self.dof()
            ));
        }
        for (v, j) in q.iter().zip(&self.chain.joints) {
            if !v.is_finite() || *v < j.limits.lower || *v > j.limits.upper {
                return Err(format!(
                    "joint {} = {v} is outside [{}, {}]",
                    j.name, j.limits.lower, j.limits.upper
                ));
            }
        }
        Ok(())
    }

    /// Forward kinematics: `world_from_tcp` at `q`.
    pub fn fk(&self, q: &[f64]) -> Isometry3<f64> {
        self.world_from_base * self.chain.base_from_flange(q) * self.tool.flange_from_tcp
    }

    /// `world_from_flange` at `q`.
    pub fn world_from_flange(&self, q: &[f64]) -> Isometry3<f64> {
        self.world_from_base * self.chain.base_from_flange(q)
    }

    /// Geometric Jacobian of the TCP in the world frame (rows: linear x y z, angular x y z).
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        let (_, j) = self.chain.jacobian(q, &self.tool.flange_from_tcp);
        let r = self.world_from_base.rotation.to_rotation_matrix();
        let mut out = j.clone();
        for c in 0..j.ncols() {
            let lin = r * j.fixed_view::<3, 1>(0, c);
            let ang = r * j.fixed_view::<3, 1>(3, c);
            out.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
            out.fixed_view_mut::<3, 1>(3, c).copy_from(&ang);
        }
        out
    }

    /// Every body's pose in the world at `q` (`world_from_body`, body 0 = base).
    pub fn world_from_bodies(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut out = vec![Isometry3::identity(); self.dof() + 1];
        self.chain.body_poses(q, &mut out);
        for p in &mut out {
            *p = self.world_from_base * *p;
        }
        out
    }

    /// All collision shapes placed in the world at `q`.
    pub fn posed(&self, q: &[f64]) -> PosedArm {
        PosedArm::new(&self.bodies, &self.world_from_bodies(q))
    }

    /// Re-places `out` at `q` (no allocation after the first call).
    pub fn pose_into(&self, q: &[f64], scratch: &mut Vec<Isometry3<f64>>, out: &mut PosedArm) {
        scratch.resize(self.dof() + 1, Isometry3::identity());
        self.chain.body_poses(q, scratch);
        for p in scratch.iter_mut() {
            *p = self.world_from_base * *p;
        }
        out.update(&self.bodies, scratch);
    }

    /// Upper bound on how far any point of body `b` moves when the arm moves linearly in joint
    /// space by `dq` (`Σ_{j<b} reach(j, b) |dq_j|`).
    pub fn body_displacement_bound(&self, b: usize, dq: &[f64]) -> f64 {
        (0..b.min(self.dof()))
            .map(|j| self.reach[j][b] * dq[j].abs())
            .sum()
    }

    /// Upper bound on how far any point of the arm (tool included) moves along `dq`.
    pub fn displacement_bound(&self, dq: &[f64]) -> f64 {
        (1..=self.dof())
            .map(|b| self.body_displacement_bound(b, dq))
            .fold(0.0, f64::max)
    }

    /// Shortest time to move by `dq` with every joint on a trapezoidal (or triangular) speed
    /// profile at its velocity and acceleration limits, all joints arriving together:
    /// `max_j t_j`, `t_j = d/v + v/a` if `d ≥ v²/a`, else `2 √(d/a)`.
    pub fn travel_time(&self, dq: &[f64]) -> f64 {
        self.chain
            .joints
            .iter()
            .zip(dq)
            .map(|(j, d)| {
                let d = d.abs();
                let (v, a) = (j.limits.velocity, j.limits.acceleration);
                if d >= v * v / a {
                    d / v + v / a
                } else {
                    2.0 * (d / a).sqrt()
                }
            })
            .fold(0.0, f64::max)
    }

    /// Inverse kinematics with default [`IkOptions`]: several distinct in-limit solutions for
    /// `world_from_tcp`, nearest to `seed` first (Euclidean joint distance). Empty when the
    /// pose is unreachable within the limits. Collision is not checked here.
    pub fn ik(&self, world_from_tcp: &Isometry3<f64>, seed: &[f64]) -> Vec<Vec<f64>> {
        self.ik_with(world_from_tcp, seed, &IkOptions::default())
    }

    /// Inverse kinematics with explicit options. For SRS arms the closed form runs over
    /// `arm_angle_samples` arm angles plus the seed's own; if nothing is within limits it
    /// retries at `fine_arm_angle_samples`, then numerically. Other arms use the numeric solver.
    pub fn ik_with(
        &self,
        world_from_tcp: &Isometry3<f64>,
        seed: &[f64],
        opt: &IkOptions,
    ) -> Vec<Vec<f64>> {
        let base_from_flange =
            self.world_from_base.inverse() * world_from_tcp * self.tool.flange_from_tcp.inverse();
        let mut sols: Vec<Vec<f64>> = Vec::new();
        let exact = |q: &[f64]| {
            let e = pose_error(&self.chain.base_from_flange(q), &base_from_flange);
            e.fixed_rows::<3>(0).norm() < 1e-7 && e.fixed_rows::<3>(3).norm() < 1e-7
        };
        if let Some(srs) = &self.srs {
            for samples in [opt.arm_angle_samples, opt.fine_arm_angle_samples] {
                let mut psis: Vec<f64> = (0..samples)
                    .map(|k| {
                        -std::f64::consts::PI
                            + 2.0 * std::f64::consts::PI * k as f64 / samples as f64
                    })
                    .collect();
                if seed.len() == 7 {
                    psis.push(srs.arm_angle(seed));
                }
                let mut cands = Vec::with_capacity(psis.len() * 8);
                srs.solve(&base_from_flange, &psis, &mut cands);
                for (q, singular) in cands {
                    // Closed-form solutions are exact; near singularities verify by FK.
                    if self.chain.within_limits(&q, 0.0) && (!singular || exact(&q)) {
                        push_distinct(&mut sols, q.to_vec(), opt.distinct_tolerance);
                    }
                }
                if !sols.is_empty() {
                    break;
                }
            }
        }
        if sols.is_empty() {
            let start = if seed.len() == self.dof() {
                seed.to_vec()
            } else {
                self.home.clone()
            };
            for q in numeric::solve(
                &self.chain,
                &base_from_flange,
                &start,
                opt.numeric_restarts,
                opt.tolerance,
                opt.max_solutions.min(8),
            ) {
                if exact(&q) {
                    push_distinct(&mut sols, q, opt.distinct_tolerance);
                }
            }
        }
        let dist = |q: &Vec<f64>| -> f64 {
            if seed.len() != q.len() {
                return 0.0;
            }
            q.iter().zip(seed).map(|(a, b)| (a - b) * (a - b)).sum()
        };
        sols.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        sols.truncate(opt.max_solutions);
        sols
    }
}

fn push_distinct(sols: &mut Vec<Vec<f64>>, q: Vec<f64>, tol: f64) {
    if !sols
        .iter()
        .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < tol))
    {
        sols.push(q);
    }
}
