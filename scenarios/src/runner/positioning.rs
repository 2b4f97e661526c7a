//! The seed's positioning test (eq. 12) and its Table 1 layout.

use handeye_solver::pnp::{Pinhole, board_pose};
use handeye_solver::{Board, HandEyeTransforms, ObservedPoint, Pose, SetUp, StereoRig};
use nalgebra::{Point2, Point3};

use super::observed::Observed;
use super::*;

/// The seed's positioning test (eq. 12) at each observed test station, distances in
/// millimetres. Eye-to-hand: the camera's point mapped into the base by the estimate (`A =
/// T_base_cam p`), against where the robot says the point is (`B = T_base_ee T_ee_target b`).
/// Eye-in-hand: the hand camera's point mapped into the base by the robot's pose and the
/// estimate (`A = T_base_ee T_ee_cam p`), against the board's true point (`B = T_base_target
/// b`). `estimate` and `truth` are in the eye-to-hand form; `exact` uses the noise-free
/// observation and the true flange pose (the calibration's own error only). With one camera
/// (`cameras` 1) the camera's points are where the station's PnP board pose from the left view
/// puts the board's points (what a monocular user measures with), with two they are
/// triangulated.
pub(super) fn positioning(
    (setup, rig, board, cameras): (SetUp, &StereoRig, &Board, u32),
    estimate: &HandEyeTransforms,
    truth: &HandEyeTransforms,
    stations: &[Observed],
    exact: bool,
) -> Vec<Vec<f64>> {
    stations
        .iter()
        .filter_map(|o| {
            let (points, flange) = if exact {
                (&o.exact, o.robot.true_base_from_flange)
            } else {
                (
                    &o.seen.as_ref().ok()?.points,
                    o.robot.reported_base_from_flange,
                )
            };
            let cam_from_target = match cameras {
                1 => Some(left_view_pose(rig, board, points)?),
                _ => None,
            };
            Some(
                points
                    .iter()
                    .filter_map(|p| {
                        let in_cam = match cam_from_target {
                            Some(pose) => pose * board.points[p.id],
                            None => rig.triangulate(&p.pixel).ok()?,
                        };
                        let (a, b) = match setup {
                            SetUp::EyeToHand => (
                                estimate.base_from_cam * in_cam,
                                flange * estimate.flange_from_target * board.points[p.id],
                            ),
                            SetUp::EyeInHand => (
                                flange * estimate.base_from_cam * in_cam,
                                truth.flange_from_target * board.points[p.id],
                            ),
                        };
                        Some((a - b).norm() * 1e3)
                    })
                    .collect(),
            )
        })
        .collect()
}

/// The board's pose in the left camera from its view of `points` (PnP); `None` where there
/// is none (too few points).
fn left_view_pose(rig: &StereoRig, board: &Board, points: &[ObservedPoint]) -> Option<Pose> {
    let model: Vec<Point3<f64>> = points.iter().map(|p| board.points[p.id]).collect();
    let image: Vec<Point2<f64>> = points.iter().map(|p| p.pixel.left).collect();
    board_pose(&Pinhole::left_of(rig), &model, &image, None)
        .ok()
        .map(|p| p.cam_from_target)
}

pub(super) fn table(method: &str, fixed: &[Vec<f64>], varied: &[Vec<f64>]) -> PositioningTable {
    let (fixed_mm, varied_mm) = (fixed.concat(), varied.concat());
    PositioningTable {
        method: method.into(),
        calibration_orientation: fixed.iter().filter_map(|g| GroupStats::of(g)).collect(),
        calibration_orientation_all: GroupStats::of(&fixed_mm),
        varied_orientation: varied.iter().filter_map(|g| GroupStats::of(g)).collect(),
        varied_orientation_all: GroupStats::of(&varied_mm),
        calibration_orientation_mm: fixed_mm,
        varied_orientation_mm: varied_mm,
    }
}
