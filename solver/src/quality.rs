//! Quality figures a user can compute without ground truth, from the stations' data and an
//! answer: the consistency residual of the stations' pose pairs, the reprojection RMS of the
//! board points, and the leave-one-station-out prediction error. A simulation measures how
//! well each predicts the true error (`handeye run`'s "which quality figures you can trust").
//!
//! The answer and the pose pairs are in the eye-to-hand form (eye-in-hand: the robot poses
//! inverted, `flange_from_cam` in `base_from_cam`, `base_from_target` in `flange_from_target`);
//! the observations as the robot and the cameras gave them.

use crate::View;
use crate::camera::Projection;
use crate::data::BoardPoint;
use crate::refine::{FitStation, fit_stations};
use crate::robust::median;
use crate::{
    Board, CalibrationData, HandEyeTransforms, PosePair, Result, SetUp, station_residuals,
};

/// The length that turns a station's rotation mismatch into a distance in the consistency
/// residual, metres (as `handeye calibrate` reports it).
pub const CONSISTENCY_LEVER_M: f64 = 0.5;

/// The median over `pairs` (robot and board poses as measured) of each station's mismatch
/// under `answer`: `T_base_ee_i T_ee_target` against `T_base_cam T_cam_target_i`, the
/// rotation's angle at [`CONSISTENCY_LEVER_M`] plus the translation's, metres; `None` without
/// stations.
pub fn consistency_residual_m(pairs: &[PosePair], answer: &HandEyeTransforms) -> Option<f64> {
    median(&station_residuals(pairs, answer, CONSISTENCY_LEVER_M))
}

/// The RMS per image coordinate of the board points' reprojection residuals under `answer`:
/// every observed point projected through `T_cam_base T_base_ee_i T_ee_target` (eye-in-hand:
/// `T_cam_ee T_ee_base_i T_base_target`) into the images that saw it (both of the pair, or one
/// camera's), against where it was seen, pixels.
pub fn reprojection_rms_px<const K: usize, P: View<K>>(
    setup: SetUp,
    data: &CalibrationData<P>,
    answer: &HandEyeTransforms,
) -> Result<f64> {
    rms_of(
        &P::projection(&data.rig)?,
        &data.board,
        fit_stations(&data.stations),
        setup,
        answer,
    )
}

/// The reprojection RMS of `stations` seen by `camera`, their robot poses inverted
/// eye-in-hand.
fn rms_of<const K: usize, C: Projection<K>>(
    camera: &C,
    board: &Board,
    stations: Vec<FitStation<'_, C::Point>>,
    setup: SetUp,
    answer: &HandEyeTransforms,
) -> Result<f64> {
    let (cam_from_base, flange_from_target) =
        (answer.base_from_cam.inverse(), answer.flange_from_target);
    let (mut sum, mut count) = (0.0, 0usize);
    for s in &stations {
        let base_from_flange = match setup {
            SetUp::EyeToHand => s.base_from_flange,
            SetUp::EyeInHand => s.base_from_flange.inverse(),
        };
        let cam_from_target = cam_from_base * base_from_flange * flange_from_target;
        for point in s.points {
            let p = cam_from_target * board.points[point.id()];
            sum += camera.residual(&p, point)?.norm_squared();
            count += K;
        }
    }
    Ok(if count == 0 {
        0.0
    } else {
        (sum / count as f64).sqrt()
    })
}

/// The leave-one-station-out prediction error: for each station `i` of `pairs`, the answer
/// `solve_without(i)` gives from the other stations, and that answer's consistency residual at
/// station `i` (as [`consistency_residual_m`] measures one); the median over the stations,
/// metres. Stations whose solve fails are skipped; `None` where every one fails.
pub fn leave_one_out_m(
    pairs: &[PosePair],
    mut solve_without: impl FnMut(usize) -> Option<HandEyeTransforms>,
) -> Option<f64> {
    let predicted: Vec<f64> = (0..pairs.len())
        .filter_map(|i| {
            let answer = solve_without(i)?;
            station_residuals(
                std::slice::from_ref(&pairs[i]),
                &answer,
                CONSISTENCY_LEVER_M,
            )
            .first()
            .copied()
        })
        .collect();
    median(&predicted)
}
