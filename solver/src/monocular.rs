//! Calibration with one camera: the rig's left camera alone sees the board, and
//! [`MonoCalibrationData`] (a [`CalibrationData`] of [`MonoPoint`]s) goes to the same
//! [`crate::calibrate`], [`crate::eye_in_hand::calibrate_eye_in_hand`] and [`crate::ml_refine`]
//! as the pair's. Each station's board pose comes from its view by PnP
//! ([`crate::pnp::board_pose`]); the pose methods solve on those poses, the seed methods on the
//! board points those poses put in the camera frame (what a monocular user of the seed method
//! would do: the depth of every point comes from the board's model, not from a second view),
//! and `ml-refine` on the monocular reprojection error, whose Cramer-Rao bound
//! [`crate::cramer_rao_bound`] gives for a [`crate::BoundProblem`] seen by
//! [`crate::Cameras::Left`].
//!
//! The unknowns and frames are those of [`crate::calibrate`] (eye-to-hand: `base_from_cam` of
//! the left camera, `flange_from_target`). Eye-in-hand (`flange_from_cam`, `base_from_target`)
//! the seed methods take their eye-in-hand form on the PnP points and the rest go through the
//! data's eye-to-hand form as [`crate::eye_in_hand`] does, with the same bound eye-in-hand.
//!
//! # Example
//! ```
//! use handeye_solver::{Method, SolveOptions, calibrate, reference::ReferenceSetup};
//!
//! let setup = ReferenceSetup::seed_protocol();
//! let data = setup.observe_exact_monocular()?;
//! let solution = calibrate(Method::TsaiLenz, &data, &SolveOptions::default())?;
//! let err = solution.errors_against(&setup.truth);
//! assert!(err.base_cam_rot_deg < 1e-7 && err.base_cam_trans_mm < 1e-6, "{err:?}");
//! # Ok::<(), handeye_solver::HandEyeError>(())
//! ```

use nalgebra::{Matrix2, Point2, Point3};

use crate::camera::Camera;
use crate::data::{BoardPoint, PointStation, PosePair, Station};
use crate::pnp::{PlanarPose, board_pose};
use crate::{CalibrationData, HandEyeError, ObservedPoint, Result, Rig, View};

/// One board point seen by the camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonoPoint {
    /// Index into [`Board::points`].
    pub id: usize,
    /// Its position in the image, pixels.
    pub pixel: Point2<f64>,
    /// The detector's covariance of `pixel` (px^2) where it gives one.
    pub covariance: Option<Matrix2<f64>>,
}

impl BoardPoint for MonoPoint {
    fn id(&self) -> usize {
        self.id
    }
}

/// One station of one camera: the reported flange pose and the board points the camera saw
/// there.
pub type MonoStation = Station<MonoPoint>;

/// Everything a monocular calibration consumes: the data type of the pair with one camera's
/// points (the rig's left camera saw the board; its baseline and right camera are not used).
pub type MonoCalibrationData = CalibrationData<MonoPoint>;

impl MonoPoint {
    /// The left image of a point both cameras saw: its left position and covariance.
    pub fn left_of(point: &ObservedPoint) -> Self {
        Self {
            id: point.id,
            pixel: point.pixel.left,
            covariance: point.pixel_covariance.map(|c| c.left),
        }
    }
}

impl MonoCalibrationData {
    /// What the left camera of stereo `data` saw: each point's left image position and
    /// covariance, the same stations, pose covariances and seed roles. The points are those
    /// both cameras saw, so the two calibrations of one data set differ by the second view
    /// alone.
    pub fn left_view_of(data: &CalibrationData) -> Self {
        Self {
            rig: data.rig,
            board: data.board.clone(),
            stations: data
                .stations
                .iter()
                .map(|s| MonoStation {
                    base_from_flange: s.base_from_flange,
                    points: s.points.iter().map(MonoPoint::left_of).collect(),
                    pose_covariance: s.pose_covariance,
                })
                .collect(),
            protocol: data.protocol.clone(),
        }
    }

    /// The board pose of every station from its view (PnP, each point weighted by its
    /// covariance where every point of the station has one); an error names the station.
    pub fn board_poses(&self) -> Result<Vec<PlanarPose>> {
        self.validate()?;
        (0..self.stations.len())
            .map(|i| self.station_board_pose(i))
            .collect()
    }

    /// Each station's robot pose with its board pose from the view ([`Self::board_poses`]): the
    /// pairs the pose methods solve.
    pub fn pose_pairs(&self) -> Result<Vec<PosePair>> {
        Ok(self
            .stations
            .iter()
            .zip(self.board_poses()?)
            .map(|(s, p)| PosePair {
                base_from_flange: s.base_from_flange,
                cam_from_target: p.cam_from_target,
            })
            .collect())
    }

    /// The board pose of station `station` from its view, as [`MonoCalibrationData::board_poses`]
    /// gives it (the data taken as valid: see [`MonoCalibrationData::validate`]); an error
    /// names the station.
    pub fn station_board_pose(&self, station: usize) -> Result<PlanarPose> {
        let s = self
            .stations
            .get(station)
            .ok_or_else(|| HandEyeError::Mismatch {
                what: format!("station {station} of {}", self.stations.len()),
            })?;
        let board: Vec<Point3<f64>> = s
            .points
            .iter()
            .map(|p| {
                self.board
                    .points
                    .get(p.id)
                    .copied()
                    .ok_or_else(|| HandEyeError::Protocol {
                        station,
                        reason: format!("point id {} is not on the board", p.id),
                    })
            })
            .collect::<Result<_>>()?;
        let image: Vec<Point2<f64>> = s.points.iter().map(|p| p.pixel).collect();
        let covariances: Option<Vec<Matrix2<f64>>> =
            s.points.iter().map(|p| p.covariance).collect();
        board_pose(&self.rig.left, &board, &image, covariances.as_deref()).map_err(|e| {
            HandEyeError::Protocol {
                station,
                reason: format!("no board pose from its view: {e}"),
            }
        })
    }
}

impl View<2> for MonoPoint {
    type Projection = Camera;

    fn projection(rig: &Rig) -> Result<Camera> {
        Ok(rig.left)
    }

    /// The board points each station's PnP board pose puts in the camera frame.
    fn point_stations(data: &MonoCalibrationData) -> Result<Vec<PointStation>> {
        let pairs = data.pose_pairs()?;
        Ok(data
            .stations
            .iter()
            .zip(&pairs)
            .map(|(s, pair)| {
                let mut points: Vec<(usize, Point3<f64>)> = s
                    .points
                    .iter()
                    .map(|p| (p.id, pair.cam_from_target * data.board.points[p.id]))
                    .collect();
                points.sort_by_key(|(id, _)| *id);
                PointStation {
                    base_from_flange: s.base_from_flange,
                    points,
                }
            })
            .collect())
    }

    fn pose_pairs(data: &MonoCalibrationData) -> Result<Vec<PosePair>> {
        data.pose_pairs()
    }

    fn exact_point(camera: &Camera, id: usize, p_cam: &Point3<f64>) -> Result<Option<Self>> {
        let pixel = camera.project(p_cam)?;
        Ok(camera.intrinsics.contains(&pixel).then_some(MonoPoint {
            id,
            pixel,
            covariance: None,
        }))
    }
}
