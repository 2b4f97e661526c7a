//! The seed method as published, eye-to-hand: the board on the flange, the stereo rig fixed.

use std::collections::BTreeMap;

use nalgebra::{Point3, Rotation3, Vector3};

use super::steps::{
    BoardMoves, LinearObservation, LiteralStations, PointsById, board_pose, centroid,
    eliminate_points, eq11, rotation_from_translations, to_pose, translation_unobservable,
};
use super::{SeedOptions, SeedSolution};
use crate::data::{Board, PointStation, SeedProtocol};
use crate::{HandEyeTransforms, Result};

/// What the marker points are, for the board's Kabsch fit.
const FLANGE_POINTS: &str = "marker points in the flange frame";

/// The unknowns from `cam_from_base` (`cam_r`, `cam_t`) and the marker points in the flange
/// frame (the board mounting by Kabsch of the board model).
fn answer(
    cam_r: &Rotation3<f64>,
    cam_t: Vector3<f64>,
    board: &Board,
    flange_points: &PointsById,
) -> Result<HandEyeTransforms> {
    Ok(HandEyeTransforms {
        base_from_cam: to_pose(cam_r, cam_t).inverse(),
        flange_from_target: board_pose(board, flange_points, FLANGE_POINTS)?,
    })
}

/// The literal seed method (eqs. 9 and 11) on the first three non-coplanar translations and the
/// first rotation of `protocol`. The "marker point" of the paper is the centroid of the board points
/// seen at all five stations. Returns both unknowns and the conditions of its linear steps.
pub fn xie_peng(
    stations: &[PointStation],
    protocol: &SeedProtocol,
    board: &Board,
    options: &SeedOptions,
) -> Result<SeedSolution> {
    let five = LiteralStations::of(stations, protocol, options)?;
    let (home, rot) = (five.home, five.rotation);
    let mut conditions = Vec::new();
    // Eq. (9): C_R = [dP1 dP2 dP3] [dt1 dt2 dt3]^-1.
    let cam_r = five.eq9(BoardMoves::WithTheFlange, options, &mut conditions)?;

    // Eq. (11): (R1^-1 - R0^-1) C_R^-1 C_t = R1^-1 C_R^-1 P1 - R0^-1 C_R^-1 P0 - R1^-1 t1 + R0^-1 t0.
    let t0 = home.base_from_flange.translation.vector;
    let p0 = centroid(home, &five.ids);
    let r0_inv = home
        .base_from_flange
        .rotation
        .inverse()
        .to_rotation_matrix();
    let r1_inv = rot.base_from_flange.rotation.inverse().to_rotation_matrix();
    let cr_inv = cam_r.inverse();
    let m = (r1_inv.matrix() - r0_inv.matrix()) * cr_inv.matrix();
    let p1 = centroid(rot, &five.ids);
    let b = r1_inv * (cr_inv * p1.coords)
        - r0_inv * (cr_inv * p0.coords)
        - r1_inv * rot.base_from_flange.translation.vector
        + r0_inv * t0;
    let cam_t = eq11(&m, &b, options, &mut conditions)?;

    // Marker points in the flange frame from the home station, then the board mounting.
    let flange_points: PointsById = home
        .points
        .iter()
        .map(|(id, p)| {
            let base = cr_inv * (p.coords - cam_t);
            (*id, Point3::from(r0_inv * (base - t0)))
        })
        .collect();
    Ok((answer(&cam_r, cam_t, board, &flange_points)?, conditions))
}

/// The corrected seed method.
///
/// 1. Rotation: for every board point seen at home and at K >= 2 pure translations, its camera
///    positions centred on their mean equal `C_R` times the flange positions centred on theirs;
///    Kabsch over all points and translations gives `C_R` (never a reflection).
/// 2. Translation: with `q_ij = C_R^T P_ij - t_i` the model is `q_ij = R_i E_P_j + u`,
///    `u = C_R^T C_t`. Eliminating the marker points `E_P_j` in closed form leaves a 3x3 least
///    squares in `u` over every station, of full rank iff the rotations have two non-parallel
///    axes; otherwise the rotation is returned inside
///    [`crate::HandEyeError::TranslationUnobservable`].
/// 3. The marker points follow, and the board mounting by Kabsch of the board model.
pub fn xie_peng_ls(
    stations: &[PointStation],
    protocol: &SeedProtocol,
    board: &Board,
    options: &SeedOptions,
) -> Result<SeedSolution> {
    let (cam_r, spread) =
        rotation_from_translations(stations, protocol, options, BoardMoves::WithTheFlange)?;
    let mut conditions = vec![spread];
    let cr_inv = cam_r.inverse();

    // Translation: q_ij = R_i E_P_j + I u; eliminate the marker points point by point.
    let mut per_point: BTreeMap<usize, Vec<LinearObservation>> = BTreeMap::new();
    for s in stations {
        let r = s
            .base_from_flange
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let t = s.base_from_flange.translation.vector;
        for (id, p) in &s.points {
            per_point.entry(*id).or_default().push((
                r,
                nalgebra::Matrix3::identity(),
                cr_inv * p.coords - t,
            ));
        }
    }
    let (u, flange_points): (Vector3<f64>, _) =
        eliminate_points(&per_point, options, &mut conditions)
            .map_err(translation_unobservable(cr_inv))?;
    let cam_t = cam_r * u;
    Ok((answer(&cam_r, cam_t, board, &flange_points)?, conditions))
}
