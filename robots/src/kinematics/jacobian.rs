//! Geometric Jacobian and pose error.

use nalgebra::{Isometry3, Matrix6xX, Vector3, Vector6};

use crate::model::Chain;

impl Chain {
    /// Geometric Jacobian (6 × dof) of the point `flange_from_tcp` at `q`, in the base frame:
    /// rows 0–2 linear velocity of the TCP, rows 3–5 angular velocity. Also returns
    /// `base_from_tcp`.
    pub fn jacobian(
        &self,
        q: &[f64],
        flange_from_tcp: &Isometry3<f64>,
    ) -> (Isometry3<f64>, Matrix6xX<f64>) {
        let mut frames = Vec::with_capacity(self.dof());
        let base_from_flange = self.joint_frames(q, &mut frames);
        let base_from_tcp = base_from_flange * flange_from_tcp;
        let p = base_from_tcp.translation.vector;
        let mut j = Matrix6xX::zeros(self.dof());
        for (i, (frame, joint)) in frames.iter().zip(&self.joints).enumerate() {
            let z: Vector3<f64> = frame.rotation * joint.axis.into_inner();
            let lin = z.cross(&(p - frame.translation.vector));
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
        }
        (base_from_tcp, j)
    }
}

/// Error twist from `current` to `target` (both in the same frame): translation difference
/// and the rotation vector of `target.rotation * current.rotation⁻¹`.
pub fn pose_error(current: &Isometry3<f64>, target: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}
