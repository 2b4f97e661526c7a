//! The seed method eye-in-hand: the stereo rig on the flange at `flange_from_cam = (R_x, t_x)`,
//! the board fixed in the cell, its point `j` at `w_j` in the base. Station `i` (flange pose
//! `(R_i, t_i)`) sees the point at `P_ij` in the camera, so `w_j = R_i (R_x P_ij + t_x) + t_i`.
//!
//! * Pure translations (`R_i = R_0`): `P_ij - P_0j = -Q (t_i - t_0)` with `Q = (R_0 R_x)^T`, the
//!   camera's rotation from the base at home; `t_x` and `w_j` cancel, and `R_x = R_0^T Q^T`.
//! * Rotations: `q_ij = R_i R_x P_ij + t_i` obeys `q_ij = w_j - R_i t_x`, linear in `t_x` and
//!   the board points, whose elimination leaves a 3x3 system in `t_x` of full rank iff the
//!   rotations have two non-parallel axes (one rotation: `(R_1 - R_0) t_x = q_0 - q_1`, rank 2,
//!   the literal eq. 11).
//!
//! The derivation is in `docs/methods.md`, "The seed method eye-in-hand".

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use super::steps::{
    BoardMoves, LinearObservation, LiteralStations, PointsById, board_pose, centroid,
    eliminate_points, eq11, rotation_from_translations, station, to_pose, translation_unobservable,
};
use super::{SeedOptions, SeedSolution};
use crate::data::{Board, PointStation, SeedProtocol};
use crate::{EyeInHandTransforms, Result};

/// What the board points are, for the board's Kabsch fit.
const BASE_POINTS: &str = "board points in the base frame";

/// The flange rotation of `s`, as a matrix.
fn flange_rotation(s: &PointStation) -> Rotation3<f64> {
    s.base_from_flange.rotation.to_rotation_matrix()
}

/// `R_x` from `Q` (the camera's rotation from the base at the home station).
fn camera_on_flange(
    home: &PointStation,
    cam_from_base_rotation: &Rotation3<f64>,
) -> Rotation3<f64> {
    flange_rotation(home).inverse() * cam_from_base_rotation.inverse()
}

/// The literal seed method eye-in-hand on the first three non-coplanar translations and the
/// first rotation (about the flange origin) of `protocol`:
///
/// * eq. (9): `Q = -[dP1 dP2 dP3] [dt1 dt2 dt3]^-1` (nearest rotation), `R_x = R_0^T Q^T`;
/// * eq. (11): `(R_1 - R_0) t_x = q_0 - q_1`, `q_i = R_i R_x P_i + t_i` at the marker point
///   (the centroid of the board points seen at all five stations): rank 2 for every rotation,
///   so [`crate::HandEyeError::RankDeficient`] unless [`SeedOptions::allow_min_norm`].
///
/// The board points in the base follow from the home station, and `base_from_target` by Kabsch
/// of the board model. Returns both unknowns and the conditions of its linear steps.
pub fn xie_peng_eye_in_hand(
    stations: &[PointStation],
    protocol: &SeedProtocol,
    board: &Board,
    options: &SeedOptions,
) -> Result<SeedSolution<EyeInHandTransforms>> {
    let five = LiteralStations::of(stations, protocol, options)?;
    let (home, rot) = (five.home, five.rotation);
    let mut conditions = Vec::new();
    let q = five.eq9(BoardMoves::AgainstTheFlange, options, &mut conditions)?;
    let rx = camera_on_flange(home, &q);
    let marker = |s: &PointStation| {
        flange_rotation(s) * (rx * centroid(s, &five.ids).coords)
            + s.base_from_flange.translation.vector
    };
    let m = flange_rotation(rot).matrix() - flange_rotation(home).matrix();
    let tx = eq11(&m, &(marker(home) - marker(rot)), options, &mut conditions)?;
    let (r0, t0) = (
        flange_rotation(home),
        home.base_from_flange.translation.vector,
    );
    let base_points: PointsById = home
        .points
        .iter()
        .map(|(id, p)| (*id, Point3::from(r0 * (rx * p.coords + tx) + t0)))
        .collect();
    let transforms = EyeInHandTransforms {
        flange_from_cam: to_pose(&rx, tx),
        base_from_target: board_pose(board, &base_points, BASE_POINTS)?,
    };
    Ok((transforms, conditions))
}

/// The corrected seed method eye-in-hand.
///
/// 1. Rotation: Kabsch of every board point's centred camera positions over home and K >= 2
///    pure translations against the reversed flange moves gives `Q`, and `R_x = R_0^T Q^T`.
/// 2. Translation: `q_ij = R_i R_x P_ij + t_i = w_j - R_i t_x`; eliminating the board points
///    `w_j` in closed form leaves a 3x3 least squares in `t_x` over every station, of full rank
///    iff the rotations have two non-parallel axes; otherwise `R_x` is returned inside
///    [`crate::HandEyeError::TranslationUnobservable`] (as the eye-to-hand form's
///    `base_from_cam_rotation`).
/// 3. `base_from_target` by Kabsch of the board model on the `w_j`.
pub fn xie_peng_ls_eye_in_hand(
    stations: &[PointStation],
    protocol: &SeedProtocol,
    board: &Board,
    options: &SeedOptions,
) -> Result<SeedSolution<EyeInHandTransforms>> {
    let (q, spread) =
        rotation_from_translations(stations, protocol, options, BoardMoves::AgainstTheFlange)?;
    let mut conditions = vec![spread];
    let rx = camera_on_flange(station(stations, protocol.home)?, &q);
    // q_ij = I w_j + (-R_i) t_x.
    let mut per_point: BTreeMap<usize, Vec<LinearObservation>> = BTreeMap::new();
    for s in stations {
        let r = flange_rotation(s).into_inner();
        let t = s.base_from_flange.translation.vector;
        for (id, p) in &s.points {
            per_point.entry(*id).or_default().push((
                Matrix3::identity(),
                -r,
                r * (rx * p.coords) + t,
            ));
        }
    }
    let (tx, base_points): (Vector3<f64>, _) =
        eliminate_points(&per_point, options, &mut conditions)
            .map_err(translation_unobservable(rx))?;
    let transforms = EyeInHandTransforms {
        flange_from_cam: to_pose(&rx, tx),
        base_from_target: board_pose(board, &base_points, BASE_POINTS)?,
    };
    Ok((transforms, conditions))
}
