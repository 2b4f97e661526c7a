//! Joint error: what the robot really did versus what its controller reports.
//!
//! The controller commands joints `q` and reports the flange pose of its nominal model,
//! `nominal.forward(q)`, optionally with reported-pose noise. The truth is the real arm's
//! geometry (the nominal DH parameters plus DH errors, drawn once per realisation) at the real
//! joint angles `q + offsets + encoder noise` (offsets constant, encoder noise drawn per station).
//! DH errors make the pose error smooth, systematic and pose dependent, like a real robot's
//! absolute accuracy.

use handeye_solver::Pose;
use handeye_solver::PoseSigma;
use nalgebra::{Matrix3, Matrix6, Translation3, UnitQuaternion, Vector3, Vector6};
use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::arm::{Arm, Joints};

/// 1-sigma errors of the DH parameters of the real arm against the nominal model.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DhSigma {
    /// Per link length `a` and offset `d`, metres.
    pub length_m: f64,
    /// Per twist `alpha` and joint zero `theta_offset`, radians.
    pub angle_rad: f64,
}

/// A combinable joint-error model. The default is an exact robot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointErrorModel {
    /// Encoder noise per joint, drawn per station, 1 sigma, radians.
    pub encoder_sigma_rad: [f64; 6],
    /// Constant joint offsets (real minus commanded), radians.
    pub joint_offsets_rad: [f64; 6],
    /// DH parameter errors of the real arm.
    pub dh_sigma: DhSigma,
    /// Noise on the reported flange pose (right perturbation, flange frame).
    pub reported_pose_sigma: Option<PoseSigma>,
}

/// One robot station: commanded joints, what was reported, and what really happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotStation {
    /// Commanded joints, radians.
    pub commanded: Joints,
    /// Real joints, radians.
    pub true_joints: Joints,
    /// Flange pose the controller reports, base frame.
    pub reported_base_from_flange: Pose,
    /// Flange pose that really happened, base frame.
    pub true_base_from_flange: Pose,
}

fn normal(sigma: f64) -> Option<Normal<f64>> {
    (sigma > 0.0)
        .then(|| Normal::new(0.0, sigma).ok())
        .flatten()
}

fn draw(sigma: f64, rng: &mut impl Rng) -> f64 {
    normal(sigma).map_or(0.0, |n| n.sample(rng))
}

impl JointErrorModel {
    /// Draws the real arm: the nominal one with every DH length and angle perturbed.
    pub fn realise(&self, nominal: &Arm, rng: &mut impl Rng) -> Arm {
        let mut real = nominal.clone();
        for link in &mut real.links {
            link.a_m += draw(self.dh_sigma.length_m, rng);
            link.d_m += draw(self.dh_sigma.length_m, rng);
            link.alpha_rad += draw(self.dh_sigma.angle_rad, rng);
            link.theta_offset_rad += draw(self.dh_sigma.angle_rad, rng);
        }
        real.name = format!("{} (realised)", nominal.name);
        real
    }

    /// The covariance of the flange pose reported at `commanded` joints against the true one,
    /// from what this model draws per station: encoder noise through the `nominal` arm's
    /// Jacobian (`J_b S_q J_b^T`, `J_b` the flange-frame Jacobian) plus the reported-pose noise,
    /// as a right perturbation in the flange frame (rotation, radians, then translation,
    /// metres; what [`handeye_solver::StationObservation::pose_covariance`] holds). `None` where
    /// the model draws nothing per station. Joint offsets and DH errors, constant over a
    /// realisation, are not in it.
    pub fn pose_covariance(&self, nominal: &Arm, commanded: &Joints) -> Option<Matrix6<f64>> {
        let encoder = self.encoder_sigma_rad.iter().any(|s| *s > 0.0);
        if !encoder && self.reported_pose_sigma.is_none() {
            return None;
        }
        let mut covariance = Matrix6::zeros();
        if encoder {
            let flange = nominal.forward(commanded);
            let r_t: Matrix3<f64> = flange
                .rotation
                .to_rotation_matrix()
                .into_inner()
                .transpose();
            let mut body = nominal.jacobian(commanded);
            for block in [0, 3] {
                let rows = r_t * body.fixed_view::<3, 6>(block, 0);
                body.fixed_view_mut::<3, 6>(block, 0).copy_from(&rows);
            }
            let variances = Vector6::from_iterator(self.encoder_sigma_rad.iter().map(|s| s * s));
            covariance += body * Matrix6::from_diagonal(&variances) * body.transpose();
        }
        if let Some(s) = self.reported_pose_sigma {
            let (rot, tr) = (s.rotation_rad.powi(2), s.translation_m.powi(2));
            covariance += Matrix6::from_diagonal(&Vector6::new(rot, rot, rot, tr, tr, tr));
        }
        Some(covariance)
    }

    /// One station commanded at `commanded`, with the real arm `real` (from
    /// [`JointErrorModel::realise`]); draws encoder and reported-pose noise from `rng`.
    pub fn station(
        &self,
        nominal: &Arm,
        real: &Arm,
        commanded: &Joints,
        rng: &mut impl Rng,
    ) -> RobotStation {
        let mut true_joints = *commanded;
        for i in 0..6 {
            true_joints[i] += self.joint_offsets_rad[i] + draw(self.encoder_sigma_rad[i], rng);
        }
        let mut reported = nominal.forward(commanded);
        if let Some(s) = self.reported_pose_sigma {
            let v = Vector3::from_fn(|_, _| draw(s.translation_m, rng));
            let w = Vector3::from_fn(|_, _| draw(s.rotation_rad, rng));
            reported = reported * Translation3::from(v) * UnitQuaternion::from_scaled_axis(w);
        }
        RobotStation {
            commanded: *commanded,
            true_joints,
            reported_base_from_flange: reported,
            true_base_from_flange: real.forward(&true_joints),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The model's pose covariance is what the encoder and reported-pose noise really do to the
    /// flange pose: the sample covariance of `reported^-1 * true` over many stations.
    #[test]
    fn pose_covariance_matches_the_drawn_flange_errors() {
        let arm = crate::arm::presets::by_name("kr6-r900").expect("a preset");
        let q = Joints::from([0.2, -0.3, 0.3, 0.1, 0.8, -0.2]);
        let model = JointErrorModel {
            encoder_sigma_rad: [2e-4, 3e-4, 1e-4, 4e-4, 2e-4, 5e-4],
            reported_pose_sigma: Some(PoseSigma {
                rotation_rad: 5e-5,
                translation_m: 4e-5,
            }),
            ..JointErrorModel::default()
        };
        let predicted = model.pose_covariance(&arm, &q).expect("noise per station");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let n = 20_000;
        let mut sample = Matrix6::zeros();
        for _ in 0..n {
            let station = model.station(&arm, &arm, &q, &mut rng);
            let error = station.reported_base_from_flange.inverse() * station.true_base_from_flange;
            let xi: Vector6<f64> = Vector6::from_iterator(
                error
                    .rotation
                    .scaled_axis()
                    .iter()
                    .chain(error.translation.vector.iter())
                    .copied(),
            );
            sample += xi * xi.transpose() / n as f64;
        }
        let relative = (sample - predicted).norm() / predicted.norm();
        assert!(relative < 0.05, "relative difference {relative:.4}");
        assert!(
            JointErrorModel::default()
                .pose_covariance(&arm, &q)
                .is_none()
        );
    }
}
