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
use nalgebra::{Translation3, UnitQuaternion, Vector3};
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
