//! The seed's reference set-up as ground truth, and exact (noise-free) observation of any set-up.
//!
//! Reference: the rig of [`StereoRig::reference`] about 800 mm from an 11 x 8 board at 30 mm
//! pitch ([`Board::reference`]) held 60 mm in front of the flange; 13 stations: home, +-80 mm
//! translations along base x, y, z, and +-20 deg rotations about the tool x, y, z axes with the
//! flange origin fixed.

use nalgebra::{Translation3, UnitQuaternion, Vector3};

use crate::data::{CalibrationData, ObservedPoint, SeedProtocol, StationObservation};
use crate::refine::{CramerRaoBound, PoseSigma, cramer_rao_bound};
use crate::{Board, HandEyeTransforms, Pose, Result, StereoRig};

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

/// The seed protocol around `home`: home, then translations of `+-translation_m` along base x,
/// y and z (orientation kept), then rotations of `+-rotation_rad` about the tool's own x, y and
/// z axes (flange origin kept). 13 stations.
pub fn seed_stations(home: &Pose, translation_m: f64, rotation_rad: f64) -> (Vec<Pose>, SeedProtocol) {
    let mut poses = vec![*home];
    let mut protocol = SeedProtocol {
        home: 0,
        ..SeedProtocol::default()
    };
    for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
        for sign in [1.0, -1.0] {
            protocol.translations.push(poses.len());
            poses.push(Translation3::from(axis * (sign * translation_m)) * home);
        }
    }
    for axis in [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()] {
        for sign in [1.0, -1.0] {
            protocol.rotations.push(poses.len());
            poses.push(home * UnitQuaternion::from_axis_angle(&axis, sign * rotation_rad));
        }
    }
    (poses, protocol)
}

impl ReferenceSetup {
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
        let (base_from_flange, protocol) = seed_stations(&home, 0.080, 20f64.to_radians());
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

    /// Noise-free observations of every station: exact projections of the visible board points.
    pub fn observe_exact(&self) -> Result<CalibrationData> {
        Ok(CalibrationData {
            rig: self.rig,
            board: self.board.clone(),
            stations: observe(
                &self.rig,
                &self.board,
                &self.base_from_flange,
                &self.truth.base_from_cam,
                &self.truth.flange_from_target,
            )?,
            protocol: Some(self.protocol.clone()),
        })
    }

    /// The Cramer-Rao bound of this set-up (see [`cramer_rao_bound`]).
    pub fn cramer_rao_bound(
        &self,
        pixel_sigma_px: f64,
        robot_pose_sigma: Option<PoseSigma>,
    ) -> Result<CramerRaoBound> {
        cramer_rao_bound(
            &self.rig,
            &self.board,
            &self.base_from_flange,
            &self.truth.base_from_cam,
            &self.truth.flange_from_target,
            pixel_sigma_px,
            robot_pose_sigma,
        )
    }
}

/// Exact stereo observations of the board at each flange pose: every board point in front of
/// the rig, inside both images and on the face of the board turned towards the camera (the
/// target's +z axis), with its exact projections. The reported robot poses equal the true ones.
pub fn observe(
    rig: &StereoRig,
    board: &Board,
    base_from_flange: &[Pose],
    base_from_cam: &Pose,
    flange_from_target: &Pose,
) -> Result<Vec<StationObservation>> {
    let cam_from_base = base_from_cam.inverse();
    base_from_flange
        .iter()
        .map(|a| {
            let cam_from_target = cam_from_base * a * flange_from_target;
            let normal = cam_from_target.rotation * Vector3::z();
            let mut points = Vec::with_capacity(board.points.len());
            for (id, b) in board.points.iter().enumerate() {
                let p = cam_from_target * b;
                if p.z <= 0.0 || normal.dot(&p.coords) >= 0.0 {
                    continue;
                }
                let pixel = rig.project(&p)?;
                if rig.sees(&pixel) {
                    points.push(ObservedPoint { id, pixel });
                }
            }
            Ok(StationObservation {
                base_from_flange: *a,
                points,
            })
        })
        .collect()
}
