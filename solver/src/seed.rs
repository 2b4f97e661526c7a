//! The seed method: Xie & Peng (2018), "A hand-eye calibration method based on robot with
//! stationary viewpoint", China Measurement & Test 44(6).
//!
//! * [`xie_peng`] is the literal method: eq. (9) rotation from three pure flange translations,
//!   eq. (11) translation from one rotation about the flange origin. Eq. (11) is rank 2 for every
//!   single rotation (its null vector is the rotation axis seen in the camera), so by default it
//!   returns [`HandEyeError::RankDeficient`]; [`SeedOptions::allow_min_norm`] returns the
//!   minimum-norm solution instead, so benchmarks can show what the literal method does.
//! * [`xie_peng_ls`] is the corrected method: the rotation by Kabsch over K >= 2 translations and
//!   all board points, then the translation and the marker points jointly by linear least squares
//!   over every station (observable once two rotations have non-parallel axes).

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

use crate::data::{Board, PointStation, SeedProtocol};
use crate::geometry::{kabsch_pose, kabsch_rotation, nearest_rotation};
use crate::motion::solve_spd3;
use crate::{HandEyeError, HandEyeTransforms, Pose, Result, StepCondition};

/// Name of the literal method's eq. (11) step in [`crate::HandEyeSolution::conditions`].
const EQ11_STEP: &str = "eq. 11 M";

/// Settings of the seed methods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedOptions {
    /// Literal method only: solve a rank-deficient eq. (11) with the pseudo-inverse
    /// (minimum-norm solution) instead of failing. Default: `false`.
    pub allow_min_norm: bool,
    /// A translation station may differ from home in orientation by at most this, radians.
    /// Default: 1e-6.
    pub translation_angle_tol_rad: f64,
    /// Literal method only: a rotation station's flange origin may move by at most this,
    /// metres. Default: 1e-6.
    pub rotation_position_tol_m: f64,
    /// Relative singular value below which a linear step counts as rank deficient.
    /// Default: 1e-9.
    pub rank_tol: f64,
}

impl Default for SeedOptions {
    fn default() -> Self {
        Self {
            allow_min_norm: false,
            translation_angle_tol_rad: 1e-6,
            rotation_position_tol_m: 1e-6,
            rank_tol: 1e-9,
        }
    }
}

/// What a seed method returns: `(base_from_cam, flange_from_target, conditions of its linear
/// steps)`.
pub type SeedSolution = (HandEyeTransforms, Vec<StepCondition>);

/// Per board point: `(flange position in the base, point in the camera)` at each translation
/// station.
type Tracks = BTreeMap<usize, Vec<(Vector3<f64>, Vector3<f64>)>>;

/// Per board point: `(flange rotation R_i, q_ij = C_R^T P_ij - t_i)` at each station.
type RotatedObservations = BTreeMap<usize, Vec<(Matrix3<f64>, Vector3<f64>)>>;

fn station(stations: &[PointStation], index: usize) -> Result<&PointStation> {
    stations.get(index).ok_or(HandEyeError::TooFewStations {
        what: "stations (protocol index out of range)",
        got: stations.len(),
        need: index + 1,
    })
}

fn check_translations(
    stations: &[PointStation],
    protocol: &SeedProtocol,
    options: &SeedOptions,
) -> Result<()> {
    let home = station(stations, protocol.home)?;
    for &i in &protocol.translations {
        let s = station(stations, i)?;
        let angle = home
            .base_from_flange
            .rotation
            .angle_to(&s.base_from_flange.rotation);
        if angle > options.translation_angle_tol_rad {
            return Err(HandEyeError::Protocol {
                station: i,
                reason: format!(
                    "a translation station must keep the home orientation, but it is rotated \
                     by {:.4} deg (tolerance {:.4} deg)",
                    angle.to_degrees(),
                    options.translation_angle_tol_rad.to_degrees()
                ),
            });
        }
    }
    Ok(())
}

/// Centroid of the points whose ids are in `ids`.
fn centroid(s: &PointStation, ids: &[usize]) -> Point3<f64> {
    let sum = s
        .points
        .iter()
        .filter(|(id, _)| ids.binary_search(id).is_ok())
        .fold(Vector3::zeros(), |a, (_, p)| a + p.coords);
    Point3::from(sum / ids.len() as f64)
}

/// Ids seen at every one of `stations`, sorted.
fn common_ids(stations: &[&PointStation]) -> Vec<usize> {
    let mut ids: Vec<usize> = stations[0].points.iter().map(|(id, _)| *id).collect();
    for s in &stations[1..] {
        ids.retain(|id| s.points.binary_search_by_key(id, |(i, _)| *i).is_ok());
    }
    ids
}

/// The condition of the step `step` with system matrix `m`, rank deficient below `rank_tol`
/// (relative smallest singular value).
fn condition(step: &'static str, m: &Matrix3<f64>, rank_tol: f64) -> StepCondition {
    let mut s = m.singular_values();
    s.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
    let relative = if s[0] > 0.0 { s[2] / s[0] } else { 0.0 };
    StepCondition {
        step,
        min_singular_value: s[2],
        relative_min_singular_value: relative,
        rank_deficient: relative < rank_tol,
    }
}

/// The board mounting from the marker points in the flange frame (Kabsch of the board model).
fn mounting(board: &Board, flange_points: &BTreeMap<usize, Point3<f64>>) -> Result<Pose> {
    let model: Vec<Point3<f64>> = flange_points.keys().map(|&id| board.points[id]).collect();
    let measured: Vec<Point3<f64>> = flange_points.values().copied().collect();
    kabsch_pose(&model, &measured, "marker points in the flange frame")
}

fn to_pose(rotation: &Rotation3<f64>, translation: Vector3<f64>) -> Pose {
    Pose::from_parts(
        translation.into(),
        UnitQuaternion::from_rotation_matrix(rotation),
    )
}

/// The first three translations of `protocol` whose moves are not coplanar (eq. 9 inverts them),
/// in protocol order: the reference protocol's +-x, +-y, +-z gives +x, +y, +z.
fn first_spanning_translations(
    stations: &[PointStation],
    protocol: &SeedProtocol,
) -> Result<[usize; 3]> {
    let t0 = station(stations, protocol.home)?
        .base_from_flange
        .translation
        .vector;
    let mut chosen: Vec<(usize, Vector3<f64>)> = Vec::with_capacity(3);
    for &i in &protocol.translations {
        let d = station(stations, i)?.base_from_flange.translation.vector - t0;
        let independent = match chosen.as_slice() {
            [] => d.norm() > 0.0,
            [(_, a)] => a.cross(&d).norm() > 1e-6 * a.norm() * d.norm(),
            [(_, a), (_, b)] => a.cross(b).normalize().dot(&d).abs() > 1e-6 * d.norm(),
            _ => false,
        };
        if independent {
            chosen.push((i, d));
        }
        if chosen.len() == 3 {
            return Ok([chosen[0].0, chosen[1].0, chosen[2].0]);
        }
    }
    Err(HandEyeError::Degenerate {
        reason: "eq. (9) needs three non-coplanar translations; the protocol's translations are \
                 coplanar"
            .into(),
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
    if protocol.translations.len() < 3 {
        return Err(HandEyeError::TooFewStations {
            what: "translation stations (eq. 9 needs three)",
            got: protocol.translations.len(),
            need: 3,
        });
    }
    let Some(&rot_index) = protocol.rotations.first() else {
        return Err(HandEyeError::TooFewStations {
            what: "rotation stations (eq. 11 needs one)",
            got: 0,
            need: 1,
        });
    };
    check_translations(stations, protocol, options)?;
    let home = station(stations, protocol.home)?;
    let rot = station(stations, rot_index)?;
    let shift =
        (rot.base_from_flange.translation.vector - home.base_from_flange.translation.vector).norm();
    if shift > options.rotation_position_tol_m {
        return Err(HandEyeError::Protocol {
            station: rot_index,
            reason: format!(
                "eq. (11) needs a rotation about the flange origin, but the origin moved by \
                 {:.4} mm",
                shift * 1e3
            ),
        });
    }
    let trans: Vec<&PointStation> = first_spanning_translations(stations, protocol)?
        .iter()
        .map(|&i| station(stations, i))
        .collect::<Result<_>>()?;
    let mut all = vec![home, rot];
    all.extend(&trans);
    let ids = common_ids(&all);
    if ids.is_empty() {
        return Err(HandEyeError::Degenerate {
            reason: "no board point is seen at home, the three translations and the rotation"
                .into(),
        });
    }
    // Eq. (9): C_R = [dP1 dP2 dP3] [dt1 dt2 dt3]^-1.
    let p0 = centroid(home, &ids);
    let t0 = home.base_from_flange.translation.vector;
    let dp = Matrix3::from_columns(&[
        centroid(trans[0], &ids) - p0,
        centroid(trans[1], &ids) - p0,
        centroid(trans[2], &ids) - p0,
    ]);
    let dt = Matrix3::from_columns(&[
        trans[0].base_from_flange.translation.vector - t0,
        trans[1].base_from_flange.translation.vector - t0,
        trans[2].base_from_flange.translation.vector - t0,
    ]);
    let mut conditions = vec![condition("eq. 9 [dt1 dt2 dt3]", &dt, options.rank_tol)];
    if conditions[0].rank_deficient {
        return Err(HandEyeError::Degenerate {
            reason: "eq. (9): the three translations are coplanar".into(),
        });
    }
    let Some(dt_inv) = dt.try_inverse() else {
        return Err(HandEyeError::Degenerate {
            reason: "eq. (9): the translation matrix is singular".into(),
        });
    };
    let cam_r = nearest_rotation(&(dp * dt_inv), "eq. (9) rotation")?;

    // Eq. (11): (R1^-1 - R0^-1) C_R^-1 C_t = R1^-1 C_R^-1 P1 - R0^-1 C_R^-1 P0 - R1^-1 t1 + R0^-1 t0.
    let r0_inv = home
        .base_from_flange
        .rotation
        .inverse()
        .to_rotation_matrix();
    let r1_inv = rot.base_from_flange.rotation.inverse().to_rotation_matrix();
    let cr_inv = cam_r.inverse();
    let m = (r1_inv.matrix() - r0_inv.matrix()) * cr_inv.matrix();
    let p1 = centroid(rot, &ids);
    let b = r1_inv * (cr_inv * p1.coords)
        - r0_inv * (cr_inv * p0.coords)
        - r1_inv * rot.base_from_flange.translation.vector
        + r0_inv * t0;
    let cond = condition(EQ11_STEP, &m, options.rank_tol);
    conditions.push(cond);
    let svd = m.svd(true, true);
    let mut sv = [
        svd.singular_values[0],
        svd.singular_values[1],
        svd.singular_values[2],
    ];
    sv.sort_by(|a, b| b.total_cmp(a));
    if cond.rank_deficient && !options.allow_min_norm {
        return Err(HandEyeError::RankDeficient {
            step: "eq. (11)",
            singular_values: sv,
        });
    }
    let cam_t = svd
        .solve(&b, options.rank_tol * sv[0])
        .map_err(|e| HandEyeError::Degenerate {
            reason: format!("eq. (11) pseudo-inverse failed: {e}"),
        })?;

    // Marker points in the flange frame from the home station, then the board mounting.
    let flange_points: BTreeMap<usize, Point3<f64>> = home
        .points
        .iter()
        .map(|(id, p)| {
            let base = cr_inv * (p.coords - cam_t);
            (*id, Point3::from(r0_inv * (base - t0)))
        })
        .collect();
    let flange_from_target = mounting(board, &flange_points)?;
    let cam_from_base = to_pose(&cam_r, cam_t);
    let transforms = HandEyeTransforms {
        base_from_cam: cam_from_base.inverse(),
        flange_from_target,
    };
    Ok((transforms, conditions))
}

/// The corrected seed method.
///
/// 1. Rotation: for every board point seen at home and at K >= 2 pure translations, its camera
///    positions centred on their mean equal `C_R` times the flange positions centred on theirs;
///    Kabsch over all points and translations gives `C_R` (never a reflection).
/// 2. Translation: with `q_ij = C_R^T P_ij - t_i` the model is `q_ij = R_i E_P_j + u`,
///    `u = C_R^T C_t`. Eliminating the marker points `E_P_j` in closed form leaves a 3x3 least
///    squares in `u` over every station, of full rank iff the rotations have two non-parallel
///    axes; otherwise the rotation is returned inside [`HandEyeError::TranslationUnobservable`].
/// 3. The marker points follow, and the board mounting by Kabsch of the board model.
pub fn xie_peng_ls(
    stations: &[PointStation],
    protocol: &SeedProtocol,
    board: &Board,
    options: &SeedOptions,
) -> Result<SeedSolution> {
    if protocol.translations.len() < 2 {
        return Err(HandEyeError::TooFewStations {
            what: "translation stations",
            got: protocol.translations.len(),
            need: 2,
        });
    }
    check_translations(stations, protocol, options)?;
    let mut translation_set = vec![protocol.home];
    translation_set.extend(&protocol.translations);
    // Per point: its camera positions and flange positions over the translation stations.
    let mut tracks = Tracks::new();
    for &i in &translation_set {
        let s = station(stations, i)?;
        let t = s.base_from_flange.translation.vector;
        for (id, p) in &s.points {
            tracks.entry(*id).or_default().push((t, p.coords));
        }
    }
    let mut spread = Matrix3::zeros();
    let mut centred = Vec::new();
    for track in tracks.values().filter(|t| t.len() >= 2) {
        let n = track.len() as f64;
        let mt = track.iter().fold(Vector3::zeros(), |a, (t, _)| a + t) / n;
        let mp = track.iter().fold(Vector3::zeros(), |a, (_, p)| a + p) / n;
        for (t, p) in track {
            spread += (t - mt) * (t - mt).transpose();
            centred.push((t - mt, p - mp));
        }
    }
    let mut conditions = vec![condition(
        "rotation: spread of the translations",
        &spread,
        options.rank_tol,
    )];
    if centred.is_empty() {
        return Err(HandEyeError::Degenerate {
            reason: "no board point is seen at two translation stations".into(),
        });
    }
    let cam_r = kabsch_rotation(centred, "translations seen in the camera").map_err(|_| {
        HandEyeError::Degenerate {
            reason: "the translations are collinear: the rotation about their direction is \
                     unobservable; translate along two non-parallel directions"
                .into(),
        }
    })?;
    let cr_inv = cam_r.inverse();

    // Translation: eliminate the marker points point by point.
    let mut per_point = RotatedObservations::new();
    for s in stations {
        let r = s
            .base_from_flange
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let t = s.base_from_flange.translation.vector;
        for (id, p) in &s.points {
            per_point
                .entry(*id)
                .or_default()
                .push((r, cr_inv * p.coords - t));
        }
    }
    let mut h = Matrix3::zeros();
    let mut g = Vector3::zeros();
    let mut eliminated = Vec::with_capacity(per_point.len());
    let mut terms = 0usize;
    for (id, obs) in per_point.iter().filter(|(_, o)| o.len() >= 2) {
        let n = obs.len() as f64;
        let s_mean = obs
            .iter()
            .fold(Matrix3::zeros(), |a, (r, _)| a + r.transpose())
            / n;
        let a = obs
            .iter()
            .fold(Vector3::zeros(), |acc, (r, q)| acc + r.transpose() * q)
            / n;
        for (r, q) in obs {
            let c = Matrix3::identity() - r * s_mean;
            h += c.transpose() * c;
            g += c.transpose() * (q - r * a);
            terms += 1;
        }
        eliminated.push((*id, a, s_mean));
    }
    conditions.push(condition(
        "translation: reduced normal matrix",
        &h,
        options.rank_tol,
    ));
    let u = solve_spd3(&h, &g, terms, "the reduced translation system").map_err(|e| match e {
        HandEyeError::Degenerate { reason } => HandEyeError::TranslationUnobservable {
            base_from_cam_rotation: cr_inv,
            reason: format!(
                "{reason} (the component of the translation along a single rotation axis is \
                 unobservable)"
            ),
        },
        other => other,
    })?;
    let cam_t = cam_r * u;
    let flange_points: BTreeMap<usize, Point3<f64>> = eliminated
        .into_iter()
        .map(|(id, a, s_mean)| (id, Point3::from(a - s_mean * u)))
        .collect();
    let flange_from_target = mounting(board, &flange_points)?;
    let cam_from_base = to_pose(&cam_r, cam_t);
    let transforms = HandEyeTransforms {
        base_from_cam: cam_from_base.inverse(),
        flange_from_target,
    };
    Ok((transforms, conditions))
}
