//! Calibration with one camera: the rig's left camera alone sees the board. Each station's
//! board pose comes from its view by PnP ([`crate::pnp::board_pose`]); the pose methods solve on
//! those poses, the seed methods on the board points those poses put in the camera frame (what a
//! monocular user of the seed method would do: the depth of every point comes from the board's
//! model, not from a second view), and `ml-refine` on the monocular reprojection error, whose
//! Cramer-Rao bound [`cramer_rao_bound_monocular`] gives.
//!
//! The unknowns and frames are those of [`crate::calibrate`] (eye-to-hand: `base_from_cam` of
//! the left camera, `flange_from_target`). Eye-in-hand ([`calibrate_monocular_eye_in_hand`]:
//! `flange_from_cam`, `base_from_target`) the seed methods take their eye-in-hand form on the
//! PnP points and the rest go through the data's eye-to-hand form as [`crate::eye_in_hand`]
//! does; [`cramer_rao_bound_monocular_eye_in_hand`] is their bound.

use nalgebra::{Matrix2, Matrix6, Point2, Point3, Vector3};

use crate::Mat12;
use crate::cramer_rao::{CramerRaoBound, bound_with, check_pixel_sigma, informations_of};
use crate::data::{BoardPoint, PointStation, PosePair, Station};
use crate::eye_in_hand::{
    EyeInHandBound, EyeInHandSolution, EyeInHandTransforms, eye_to_hand_form, form_options,
    in_eye_to_hand_form, inverted_robot_pose,
};
use crate::pnp::{PlanarPose, board_pose};
use crate::refine::fit_stations;
use crate::seed::{xie_peng, xie_peng_eye_in_hand, xie_peng_ls, xie_peng_ls_eye_in_hand};
use crate::solve::{finished, refine_start, refined_solution};
use crate::{
    Board, CalibrationData, Diagnostics, HandEyeError, HandEyeSolution, HandEyeTransforms, Method,
    ObservedPoint, Pose, Result, RobotPoseNoise, SolveOptions, StereoRig, calibrate_from_poses,
};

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

/// A monocular calibration's answer and the board pose of every station (with the other planar
/// solution, so flips and ambiguous views can be counted).
#[derive(Debug, Clone, PartialEq)]
pub struct MonoSolution {
    /// The calibration.
    pub solution: HandEyeSolution,
    /// Each station's board pose from its view, in station order.
    pub board_poses: Vec<PlanarPose>,
}

/// An eye-in-hand monocular calibration's answer and the board pose of every station.
#[derive(Debug, Clone, PartialEq)]
pub struct MonoEyeInHandSolution {
    /// The calibration: `flange_from_cam` and `base_from_target`.
    pub solution: EyeInHandSolution,
    /// Each station's board pose from its view, in station order.
    pub board_poses: Vec<PlanarPose>,
}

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
        Ok(pose_pairs(self, &self.board_poses()?))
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
        board_pose(
            &self.rig.left_camera(),
            &board,
            &image,
            covariances.as_deref(),
        )
        .map_err(|e| HandEyeError::Protocol {
            station,
            reason: format!("no board pose from its view: {e}"),
        })
    }
}

/// Calibrates with `method` from one camera's views: the board poses by PnP, then as described
/// in the module docs.
///
/// # Errors
/// A station whose view gives no board pose (fewer than four points, a degenerate view), and
/// every error of the method itself.
///
/// # Example
/// ```
/// use handeye_solver::monocular::calibrate_monocular;
/// use handeye_solver::{Method, SolveOptions, reference::ReferenceSetup};
///
/// let setup = ReferenceSetup::seed_protocol();
/// let data = setup.observe_exact_monocular()?;
/// let mono = calibrate_monocular(Method::TsaiLenz, &data, &SolveOptions::default())?;
/// let err = mono.solution.errors_against(&setup.truth);
/// assert!(err.base_cam_rot_deg < 1e-7 && err.base_cam_trans_mm < 1e-6, "{err:?}");
/// # Ok::<(), handeye_solver::HandEyeError>(())
/// ```
pub fn calibrate_monocular(
    method: Method,
    data: &MonoCalibrationData,
    options: &SolveOptions,
) -> Result<MonoSolution> {
    let board_poses = data.board_poses()?;
    let pairs = pose_pairs(data, &board_poses);
    let solution = solve(method, data, &pairs, options)?;
    Ok(MonoSolution {
        solution,
        board_poses,
    })
}

/// [`calibrate_monocular`] on eye-in-hand data (the left camera on the flange, the board fixed
/// in the cell; each station's reported `base_from_flange` and the camera's view): the board
/// poses by PnP, the seed methods in their eye-in-hand form on the points those poses put in
/// the camera frame (the data's seed protocol as it is), the pose methods on the poses'
/// eye-to-hand form, and `ml-refine` on the monocular reprojection error of the data's
/// eye-to-hand form (robot poses inverted, their covariances carried by the adjoint), starting
/// as [`crate::eye_in_hand::calibrate_eye_in_hand`]'s does.
///
/// # Errors
/// As [`calibrate_monocular`].
///
/// # Example
/// ```
/// use handeye_solver::monocular::calibrate_monocular_eye_in_hand;
/// use handeye_solver::{Method, SolveOptions, reference::ReferenceSetup};
///
/// let setup = ReferenceSetup::seed_protocol();
/// let data = setup.observe_exact_monocular()?;
/// // The reference cell's robot poses inverted are an eye-in-hand cell whose `flange_from_cam`
/// // is the reference `base_from_cam` (the duality `handeye_solver::eye_in_hand` describes).
/// let mut hand = data.clone();
/// for s in &mut hand.stations {
///     s.base_from_flange = s.base_from_flange.inverse();
/// }
/// hand.protocol = None;
/// let answer = calibrate_monocular_eye_in_hand(Method::TsaiLenz, &hand, &SolveOptions::default())?;
/// let gap = answer.solution.transforms.flange_from_cam.translation.vector
///     - setup.truth.base_from_cam.translation.vector;
/// assert!(gap.norm() < 1e-9, "{gap}");
/// # Ok::<(), handeye_solver::HandEyeError>(())
/// ```
pub fn calibrate_monocular_eye_in_hand(
    method: Method,
    data: &MonoCalibrationData,
    options: &SolveOptions,
) -> Result<MonoEyeInHandSolution> {
    let board_poses = data.board_poses()?;
    let pairs = pose_pairs(data, &board_poses);
    // The seed methods in their own form, on the data as it is; the others on its eye-to-hand
    // form (ml-refine and its closed-form start share it).
    let own_form = |method: Method| {
        let solve = if method == Method::XiePeng {
            xie_peng_eye_in_hand
        } else {
            xie_peng_ls_eye_in_hand
        };
        let protocol = data.seed_protocol()?;
        let stations = pnp_point_stations(data, &pairs);
        let (transforms, conditions) = solve(&stations, &protocol, &data.board, &options.seed)?;
        finished(
            method,
            transforms.eye_to_hand_form(),
            Diagnostics {
                conditions,
                ..Diagnostics::default()
            },
        )
    };
    let solution = match method {
        Method::XiePeng | Method::XiePengLs => own_form(method)?,
        _ => {
            let (default, form_options) = form_options(options);
            let form_pairs = eye_to_hand_form(&pairs);
            let from_poses = |method| calibrate_from_poses(method, &form_pairs, &form_options);
            if method == Method::MlRefine {
                let start = refine_start(&form_options, |start| match start {
                    Method::XiePeng | Method::XiePengLs => own_form(start),
                    _ => from_poses(start),
                })?;
                let form = eye_to_hand_form_of_mono(data, default);
                let refined = crate::ml_refine(&form, &start.transforms, &form_options.refine)?;
                refined_solution(refined, start)?
            } else {
                from_poses(method)?
            }
        }
    };
    Ok(MonoEyeInHandSolution {
        solution: EyeInHandSolution {
            method,
            transforms: EyeInHandTransforms::from_eye_to_hand_form(&solution.transforms),
            diagnostics: solution.diagnostics,
        },
        board_poses,
    })
}

/// The eye-to-hand form of eye-in-hand `data` (as
/// [`crate::eye_in_hand::eye_to_hand_form_of_data`] makes it of stereo data), a station without
/// a pose covariance taking `default`'s.
fn eye_to_hand_form_of_mono(
    data: &MonoCalibrationData,
    default: Option<Matrix6<f64>>,
) -> MonoCalibrationData {
    let mut form = data.clone();
    form.protocol = None;
    for station in &mut form.stations {
        (station.base_from_flange, station.pose_covariance) = inverted_robot_pose(
            &station.base_from_flange,
            station.pose_covariance.or(default),
        );
    }
    form
}

/// Each station's reported robot pose with its board pose.
fn pose_pairs(data: &MonoCalibrationData, board_poses: &[PlanarPose]) -> Vec<PosePair> {
    data.stations
        .iter()
        .zip(board_poses)
        .map(|(s, p)| PosePair {
            base_from_flange: s.base_from_flange,
            cam_from_target: p.cam_from_target,
        })
        .collect()
}

/// The board points each station's board pose (`pairs`) puts in the camera frame, by id: what
/// the seed methods take from one camera.
fn pnp_point_stations(data: &MonoCalibrationData, pairs: &[PosePair]) -> Vec<PointStation> {
    data.stations
        .iter()
        .zip(pairs)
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
        .collect()
}

/// `method` on the stations' PnP board poses `pairs`.
fn solve(
    method: Method,
    data: &MonoCalibrationData,
    pairs: &[PosePair],
    options: &SolveOptions,
) -> Result<HandEyeSolution> {
    match method {
        Method::XiePeng | Method::XiePengLs => {
            let stations = pnp_point_stations(data, pairs);
            let solve = if method == Method::XiePeng {
                xie_peng
            } else {
                xie_peng_ls
            };
            let protocol = data.seed_protocol()?;
            let (transforms, conditions) = solve(&stations, &protocol, &data.board, &options.seed)?;
            finished(
                method,
                transforms,
                Diagnostics {
                    conditions,
                    ..Diagnostics::default()
                },
            )
        }
        Method::MlRefine => {
            let start = refine_start(options, |m| solve(m, data, pairs, options))?;
            let refined = crate::ml_refine(data, &start.transforms, &options.refine)?;
            refined_solution(refined, start)
        }
        _ => calibrate_from_poses(method, pairs, options),
    }
}

/// Exact monocular observations of the board at each flange pose: every board point in front
/// of the camera, inside its image and on the board's face turned towards it, at its exact
/// pixel. The reported robot poses equal the true ones.
pub fn exact_monocular_observations(
    rig: &StereoRig,
    board: &Board,
    base_from_flange: &[Pose],
    base_from_cam: &Pose,
    flange_from_target: &Pose,
) -> Result<Vec<MonoStation>> {
    let cam_from_base = base_from_cam.inverse();
    let camera = rig.left_camera();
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
                let pixel = camera.project(&p)?;
                if camera.intrinsics.contains(&pixel) {
                    points.push(MonoPoint {
                        id,
                        pixel,
                        covariance: None,
                    });
                }
            }
            Ok(MonoStation {
                base_from_flange: *a,
                points,
                pose_covariance: None,
            })
        })
        .collect()
}

/// The Cramer-Rao bound on `base_from_cam` and `flange_from_target` with the rig's left camera
/// alone, as [`crate::cramer_rao_bound`] gives it for the stereo rig: `pixel_sigma_px` per image
/// coordinate, `robot` pose noise, the points the camera sees.
pub fn cramer_rao_bound_monocular(
    rig: &StereoRig,
    board: &Board,
    true_base_from_flange: &[Pose],
    true_base_from_cam: &Pose,
    true_flange_from_target: &Pose,
    pixel_sigma_px: f64,
    robot: RobotPoseNoise<'_>,
) -> Result<CramerRaoBound> {
    let truth = HandEyeTransforms {
        base_from_cam: *true_base_from_cam,
        flange_from_target: *true_flange_from_target,
    };
    bound_with(
        monocular_informations,
        (rig, board),
        true_base_from_flange,
        &truth,
        pixel_sigma_px,
        robot,
    )
}

/// The Fisher information of each station of [`cramer_rao_bound_monocular`]'s problem.
pub(crate) fn monocular_informations(
    rig: &StereoRig,
    board: &Board,
    true_base_from_flange: &[Pose],
    truth: &HandEyeTransforms,
    pixel_sigma_px: f64,
    robot: RobotPoseNoise<'_>,
) -> Result<Vec<Mat12>> {
    check_pixel_sigma(pixel_sigma_px)?;
    let stations = exact_monocular_observations(
        rig,
        board,
        true_base_from_flange,
        &truth.base_from_cam,
        &truth.flange_from_target,
    )?;
    informations_of(
        &rig.left_camera(),
        board,
        &fit_stations(&stations),
        robot,
        truth,
        pixel_sigma_px,
    )
}

/// [`cramer_rao_bound_monocular`] eye-in-hand: the bound on `flange_from_cam` and
/// `base_from_target` with the rig's left camera alone on the flange, computed in the
/// eye-to-hand form (robot poses inverted, their noise carried by the adjoint) as
/// [`crate::eye_in_hand::cramer_rao_bound_eye_in_hand`] computes the stereo one.
pub fn cramer_rao_bound_monocular_eye_in_hand(
    rig: &StereoRig,
    board: &Board,
    true_base_from_flange: &[Pose],
    truth: &EyeInHandTransforms,
    pixel_sigma_px: f64,
    robot: RobotPoseNoise<'_>,
) -> Result<EyeInHandBound> {
    in_eye_to_hand_form(
        true_base_from_flange,
        &truth.eye_to_hand_form(),
        robot,
        |inverted, form, robot| {
            cramer_rao_bound_monocular(
                rig,
                board,
                inverted,
                &form.base_from_cam,
                &form.flange_from_target,
                pixel_sigma_px,
                robot,
            )
        },
    )
    .map(EyeInHandBound::from)
}
