//! The seed's reference set-up as ground truth, and exact (noise-free) observation of any set-up:
//! the fixture of the tests, benches and examples (no library code of the workspace needs it).
//!
//! Reference: the rig of [`StereoRig::reference`] about 800 mm from an 11 x 8 board at 30 mm
//! pitch ([`Board::reference`]) held 60 mm in front of the flange; 13 stations: home, +-80 mm
//! translations along base x, y, z, and +-20 deg rotations about the tool x, y, z axes with the
//! flange origin fixed.

use nalgebra::{Translation3, UnitQuaternion, Vector3};

use crate::cramer_rao::{BoundProblem, Cameras, CramerRaoBound, RobotPoseNoise, cramer_rao_bound};
pub use crate::data::exact_observations;
use crate::data::{CalibrationData, SeedProtocol};
use crate::refine::PoseSigma;
use crate::seed_protocol::{SEED_ROTATION_RAD, SEED_TRANSLATION_M, seed_stations};
use crate::{Board, HandEyeTransforms, Pose, PosePair, Result, SetUp, StereoRig, View};

/// A complete, exactly known calibration set-up.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSetup {
    /// The stereo rig.
    pub rig: StereoRig,
    /// The board model.
    pub board: Board,
    /// The true transforms.
    pub truth: HandEyeTransforms,
    /// The true flange pose of every station, in the base frame.
    pub base_from_flange: Vec<Pose>,
    /// Roles of the stations in the seed protocol.
    pub protocol: SeedProtocol,
}

/// `n` well-spread stations around `home` for the AX=XB / AX=YB methods, without randomness:
/// station 0 is home; station k rotates about the k-th point of a Fibonacci sphere (tool frame)
/// by 50-100 % of `max_angle_rad` and shifts the flange by up to `max_shift_m` along another
/// Fibonacci direction (base frame).
pub fn spread_stations(home: &Pose, n: usize, max_angle_rad: f64, max_shift_m: f64) -> Vec<Pose> {
    let golden = (5f64.sqrt() - 1.0) / 2.0;
    let fibonacci = |k: usize, m: usize| {
        let z = 1.0 - 2.0 * (k as f64 + 0.5) / m as f64;
        let phi = 2.0 * std::f64::consts::PI * golden * k as f64;
        let r = (1.0 - z * z).sqrt();
        Vector3::new(r * phi.cos(), r * phi.sin(), z)
    };
    let m = n.max(2) - 1;
    let mut poses = Vec::with_capacity(n);
    if n > 0 {
        poses.push(*home);
    }
    for k in 0..m.min(n.saturating_sub(1)) {
        let frac = (k as f64 * golden).fract();
        let axis = fibonacci(k, m);
        let rotation =
            UnitQuaternion::from_scaled_axis(axis * (max_angle_rad * (0.5 + 0.5 * frac)));
        let shift =
            fibonacci((k * 7 + 3) % m, m) * (max_shift_m * (k as f64 * 2f64.sqrt()).fract());
        poses.push(Translation3::from(shift) * home * rotation);
    }
    poses
}

impl ReferenceSetup {
    /// The reference rig and board at `n` well-spread stations ([`spread_stations`], up to
    /// 25 deg and 50 mm), with no seed roles: the set-up for the AX=XB / AX=YB methods.
    pub fn spread(n: usize) -> Self {
        let seed = Self::seed_protocol();
        let home = seed.base_from_flange[0];
        Self {
            base_from_flange: spread_stations(&home, n, 25f64.to_radians(), 0.050),
            protocol: SeedProtocol::default(),
            ..seed
        }
    }

    /// Exact robot and board poses of every station (no triangulation).
    pub fn exact_pose_pairs(&self) -> Vec<PosePair> {
        let cam_from_base = self.truth.base_from_cam.inverse();
        self.base_from_flange
            .iter()
            .map(|a| PosePair {
                base_from_flange: *a,
                cam_from_target: cam_from_base * a * self.truth.flange_from_target,
            })
            .collect()
    }

    /// The seed's reference rig, board and 13-station protocol (80 mm, 20 deg).
    pub fn seed_protocol() -> Self {
        // Left camera 0.8 m from the board, looking along -x of the base, tilted down.
        let view = Vector3::new(-1.0, 0.0, -0.35).normalize();
        let base_from_cam = Pose::from_parts(
            Translation3::new(1.40, 0.05, 0.75),
            UnitQuaternion::face_towards(&view, &Vector3::new(0.0, 0.0, -1.0)),
        );
        // Board centred between the two cameras, its z axis facing the rig, slightly tilted.
        let cam_from_target_home = Pose::from_parts(
            Translation3::new(0.075, 0.0, 0.80),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI + 0.05, 0.08, 0.02),
        );
        let flange_from_target = Pose::from_parts(
            Translation3::new(0.010, -0.005, 0.060),
            UnitQuaternion::from_euler_angles(0.03, -0.02, std::f64::consts::FRAC_PI_2),
        );
        let home = base_from_cam * cam_from_target_home * flange_from_target.inverse();
        let (base_from_flange, protocol) =
            seed_stations(&home, SEED_TRANSLATION_M, SEED_ROTATION_RAD);
        Self {
            rig: StereoRig::reference(),
            board: Board::reference(),
            truth: HandEyeTransforms {
                base_from_cam,
                flange_from_target,
            },
            base_from_flange,
            protocol,
        }
    }

    /// Noise-free observations of every station by the stereo pair: exact projections of the
    /// visible board points ([`exact_observations`]), with the protocol roles.
    pub fn observe_exact(&self) -> Result<CalibrationData> {
        self.observe_exact_as()
    }

    /// [`ReferenceSetup::observe_exact`] by the rig's left camera alone.
    pub fn observe_exact_monocular(&self) -> Result<crate::monocular::MonoCalibrationData> {
        self.observe_exact_as()
    }

    /// Noise-free observations of every station as `P` sees them.
    fn observe_exact_as<const K: usize, P: View<K>>(&self) -> Result<CalibrationData<P>> {
        Ok(CalibrationData {
            rig: self.rig.into(),
            board: self.board.clone(),
            stations: exact_observations(
                &self.rig.into(),
                &self.board,
                &self.base_from_flange,
                &self.truth.base_from_cam,
                &self.truth.flange_from_target,
            )?,
            protocol: Some(self.protocol.clone()),
        })
    }

    /// The Cramer-Rao bound of this set-up seen by the stereo pair (see [`cramer_rao_bound`]).
    pub fn cramer_rao_bound(
        &self,
        pixel_sigma_px: f64,
        robot_pose_sigma: Option<PoseSigma>,
    ) -> Result<CramerRaoBound> {
        cramer_rao_bound(&self.bound_problem(
            Cameras::Stereo,
            pixel_sigma_px,
            robot_pose_sigma.map_or(RobotPoseNoise::Exact, RobotPoseNoise::PerAxis),
        ))
    }

    /// This set-up's problem as a Cramer-Rao bound sees it, eye-to-hand, seen by `cameras`.
    pub fn bound_problem<'a>(
        &'a self,
        cameras: Cameras,
        pixel_sigma_px: f64,
        robot: RobotPoseNoise<'a>,
    ) -> BoundProblem<'a> {
        BoundProblem {
            setup: SetUp::EyeToHand,
            cameras,
            rig: self.rig.into(),
            board: &self.board,
            true_base_from_flange: &self.base_from_flange,
            truth: self.truth,
            pixel_sigma_px,
            robot,
        }
    }
}
