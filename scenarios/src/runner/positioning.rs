//! The seed's positioning test (eq. 12) and its Table 1 layout.

use handeye_solver::pnp::board_pose;
use handeye_solver::{Board, HandEyeTransforms, Rig, SetUp};
use nalgebra::{Point2, Point3};

use super::observed::Observed;
use super::*;
use crate::observer::SeenPoints;

/// The seed's positioning test (eq. 12) at each observed test station, distances in
/// millimetres. Eye-to-hand: the camera's point mapped into the base by the estimate (`A =
/// T_base_cam p`), against where the robot says the point is (`B = T_base_ee T_ee_target b`).
/// Eye-in-hand: the hand camera's point mapped into the base by the robot's pose and the
/// estimate (`A = T_base_ee T_ee_cam p`), against the board's true point (`B = T_base_target
/// b`). `estimate` and `truth` are in the eye-to-hand form; `exact` uses the noise-free
/// observation and the true flange pose (the calibration's own error only). The camera's
/// points are triangulated from two cameras; from one, they are where the station's PnP board
/// pose from the left view puts the board's points (what a monocular user measures with).
pub(super) fn positioning(
    (setup, rig, board): (SetUp, &Rig, &Board),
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
            Some(
                measured_points(rig, board, points)?
                    .into_iter()
                    .map(|(id, in_cam)| {
                        let (a, b) = match setup {
                            SetUp::EyeToHand => (
                                estimate.base_from_cam * in_cam,
                                flange * estimate.flange_from_target * board.points[id],
                            ),
                            SetUp::EyeInHand => (
                                flange * estimate.base_from_cam * in_cam,
                                truth.flange_from_target * board.points[id],
                            ),
                        };
                        (a - b).norm() * 1e3
                    })
                    .collect(),
            )
        })
        .collect()
}

/// The board points the camera measured at one station (by id, left camera frame, metres):
/// triangulated from a pair, or where the left view's PnP board pose puts them; `None` where
/// one view gives no pose (too few points).
fn measured_points(
    rig: &Rig,
    board: &Board,
    points: &SeenPoints,
) -> Option<Vec<(usize, Point3<f64>)>> {
    match points {
        SeenPoints::Pair(points) => {
            let pair = rig.camera_pair().ok()?;
            Some(
                points
                    .iter()
                    .filter_map(|p| Some((p.id, pair.triangulate(&p.pixel).ok()?)))
                    .collect(),
            )
        }
        SeenPoints::Left(points) => {
            let model: Vec<Point3<f64>> = points.iter().map(|p| board.points[p.id]).collect();
            let image: Vec<Point2<f64>> = points.iter().map(|p| p.pixel).collect();
            let pose = board_pose(&rig.left, &model, &image, None)
                .ok()?
                .cam_from_target;
            Some(
                points
                    .iter()
                    .map(|p| (p.id, pose * board.points[p.id]))
                    .collect(),
            )
        }
    }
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
