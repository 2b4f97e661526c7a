//! What the robot gets wrong (the error keys of `[robot]`): encoder noise per station, joint
//! zero offsets and DH errors drawn once per trial, noise on each reported flange pose; their
//! keys, checks and documentation, and each trial's joint-error model and real arm, drawn from
//! the trial's robot stream (stream 1). How a joint error moves the flange is
//! `handeye_sim::noise::robot::JointErrorModel`.

use handeye_sim::arm::Arm;
use handeye_sim::noise::robot::{DhSigma, JointErrorModel};
use handeye_solver::PoseSigma;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::keys::{KeyDoc, KeyProblem, Unit, check_keys};

/// The robot's errors, keys of `[robot]` itself (next to the arm's `preset` and table). The
/// controller reports the nominal model's pose at the commanded joints; the truth is the real
/// arm (nominal plus DH errors) at the real joints (commanded plus offsets plus encoder noise).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotNoiseSection {
    /// Encoder noise per joint and station, 1 sigma, degrees. Default: 0.
    pub encoder_sigma_deg: f64,
    /// Constant joint zero offsets, drawn once per trial, 1 sigma, degrees. Default: 0.
    pub joint_offset_sigma_deg: f64,
    /// DH length errors (a, d) of the real arm, drawn once per trial, 1 sigma, millimetres.
    /// Default: 0.
    pub dh_length_sigma_mm: f64,
    /// DH angle errors (alpha, theta offset), drawn once per trial, 1 sigma, degrees.
    /// Default: 0.
    pub dh_angle_sigma_deg: f64,
    /// Noise on each reported flange pose, rotation per axis (flange frame), 1 sigma, degrees.
    /// Default: 0.
    pub reported_rotation_sigma_deg: f64,
    /// Noise on each reported flange pose, translation per axis, 1 sigma, millimetres.
    /// Default: 0.
    pub reported_translation_sigma_mm: f64,
}

/// The error keys of `[robot]`, each a sigma from 0.
pub const KEYS: &[KeyDoc<RobotNoiseSection>] = &[
    sigma(
        "encoder_sigma_deg",
        Unit::Deg,
        1.0,
        "encoder noise per joint and station, 1 sigma",
        |s| s.encoder_sigma_deg,
    ),
    sigma(
        "joint_offset_sigma_deg",
        Unit::Deg,
        1.0,
        "constant joint zero offsets drawn once per trial, 1 sigma",
        |s| s.joint_offset_sigma_deg,
    ),
    sigma(
        "dh_length_sigma_mm",
        Unit::Mm,
        5.0,
        "DH a and d errors of the real arm, drawn once per trial, 1 sigma",
        |s| s.dh_length_sigma_mm,
    ),
    sigma(
        "dh_angle_sigma_deg",
        Unit::Deg,
        1.0,
        "DH alpha and theta-offset errors, drawn once per trial, 1 sigma",
        |s| s.dh_angle_sigma_deg,
    ),
    sigma(
        "reported_rotation_sigma_deg",
        Unit::Deg,
        1.0,
        "noise on each reported flange pose, rotation per flange axis, 1 sigma",
        |s| s.reported_rotation_sigma_deg,
    ),
    sigma(
        "reported_translation_sigma_mm",
        Unit::Mm,
        5.0,
        "the same, translation per axis",
        |s| s.reported_translation_sigma_mm,
    ),
];

/// A sigma of `[robot]`: 0 to `max`.
const fn sigma(
    name: &'static str,
    unit: Unit,
    max: f64,
    meaning: &'static str,
    value: fn(&RobotNoiseSection) -> f64,
) -> KeyDoc<RobotNoiseSection> {
    KeyDoc::closed(name, unit, "a sigma", (0.0, max), meaning, value)
}

/// Checks the error keys of `[robot]`: each sigma in its range.
pub fn check(section: &RobotNoiseSection) -> Result<(), KeyProblem> {
    check_keys(KEYS, section)
}

/// The robot's error model of a scenario, in radians and metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotNoise {
    /// What is drawn per station (encoder, reported-pose noise) and the DH sigmas; no joint
    /// offsets (a trial draws its own).
    per_station: JointErrorModel,
    /// The joint zero offsets' sigma, radians.
    joint_offset_sigma_rad: f64,
}

impl RobotNoise {
    /// The model of `section`.
    pub fn of(section: &RobotNoiseSection) -> Self {
        let s = section;
        let reported_pose_sigma = (s.reported_rotation_sigma_deg > 0.0
            || s.reported_translation_sigma_mm > 0.0)
            .then(|| PoseSigma {
                rotation_rad: s.reported_rotation_sigma_deg.to_radians(),
                translation_m: s.reported_translation_sigma_mm * 1e-3,
            });
        Self {
            per_station: JointErrorModel {
                encoder_sigma_rad: [s.encoder_sigma_deg.to_radians(); 6],
                joint_offsets_rad: [0.0; 6],
                dh_sigma: DhSigma {
                    length_m: s.dh_length_sigma_mm * 1e-3,
                    angle_rad: s.dh_angle_sigma_deg.to_radians(),
                },
                reported_pose_sigma,
            },
            joint_offset_sigma_rad: s.joint_offset_sigma_deg.to_radians(),
        }
    }

    /// The noise drawn per station, as the methods are told it (each station's pose
    /// covariance, the Cramer-Rao bound): joint offsets and DH errors, constant over a trial,
    /// are not in it.
    pub fn per_station(&self) -> &JointErrorModel {
        &self.per_station
    }

    /// A trial's joint-error model (its joint offsets drawn) and real arm (`nominal` with its
    /// DH errors drawn), from the trial's robot stream: the offsets first (nothing drawn
    /// without their sigma), then the DH errors link by link.
    pub(crate) fn trial(&self, nominal: &Arm, rng: &mut ChaCha8Rng) -> (JointErrorModel, Arm) {
        let mut model = self.per_station;
        if let Some(n) = Normal::new(0.0, self.joint_offset_sigma_rad)
            .ok()
            .filter(|_| self.joint_offset_sigma_rad > 0.0)
        {
            model.joint_offsets_rad = std::array::from_fn(|_| n.sample(rng));
        }
        let real = model.realise(nominal, rng);
        (model, real)
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    /// Without errors a trial's robot is the nominal one and nothing is drawn; with joint
    /// offsets each trial draws its own, in degrees as the key says.
    #[test]
    fn a_trial_draws_joint_offsets_only_where_the_file_has_them() {
        let arm = handeye_sim::arm::presets::by_name("kr6-r900").expect("a preset");
        let exact = RobotNoise::of(&RobotNoiseSection::default());
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (model, real) = exact.trial(&arm, &mut rng);
        assert_eq!(model, JointErrorModel::default());
        assert_eq!(real.links, arm.links);
        assert_eq!(rng, ChaCha8Rng::seed_from_u64(3), "nothing drawn");
        let offsets = RobotNoise::of(&RobotNoiseSection {
            joint_offset_sigma_deg: 0.5,
            ..RobotNoiseSection::default()
        });
        let drawn: Vec<f64> = (0..200)
            .flat_map(|_| offsets.trial(&arm, &mut rng).0.joint_offsets_rad)
            .collect();
        let rms = (drawn.iter().map(|x| x * x).sum::<f64>() / drawn.len() as f64).sqrt();
        assert!(
            (rms.to_degrees() - 0.5).abs() < 0.05,
            "rms offset {} deg",
            rms.to_degrees()
        );
    }

    /// A sigma out of range names its key and unit.
    #[test]
    fn an_out_of_range_sigma_names_its_key_and_unit() {
        let problem = check(&RobotNoiseSection {
            dh_length_sigma_mm: 6.0,
            ..RobotNoiseSection::default()
        })
        .unwrap_err();
        assert_eq!(problem.key, "dh_length_sigma_mm");
        assert_eq!(problem.message, "expected a sigma from 0 to 5 mm, got 6");
    }
}
