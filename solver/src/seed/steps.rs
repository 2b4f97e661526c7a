//! The steps the seed methods of both set-ups share: the protocol's checks, the literal
//! method's eq. (9) and eq. (11) solves, the corrected method's Kabsch rotation from the
//! translations and its elimination of the per-point unknowns, and the board pose from its
//! points.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

use super::SeedOptions;
use crate::data::{Board, PointStation, SeedProtocol};
use crate::geometry::{kabsch_pose, kabsch_rotation, nearest_rotation};
use crate::motion::solve_spd3;
use crate::{HandEyeError, Pose, Result, StepCondition};

/// Name of the literal method's eq. (11) step in [`crate::Diagnostics::conditions`].
const EQ11_STEP: &str = "eq. 11 M";

/// How the board moves in the camera frame when the flange translates by `d` (base frame) at
/// the home orientation: by `R d` eye-to-hand (the board rides the flange, `R` the camera's
/// rotation from the base), by `-R d` eye-in-hand (the camera rides the flange, `R` its rotation
/// from the base at home).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum BoardMoves {
    /// With the flange: eye-to-hand.
    WithTheFlange,
    /// Against the flange: eye-in-hand.
    AgainstTheFlange,
}

impl BoardMoves {
    /// The flange move `d` with this sign.
    fn signed(self, d: Vector3<f64>) -> Vector3<f64> {
        match self {
            BoardMoves::WithTheFlange => d,
            BoardMoves::AgainstTheFlange => -d,
        }
    }
}

/// Station `index`, or a typed error when the protocol names one past the end.
pub(super) fn station(stations: &[PointStation], index: usize) -> Result<&PointStation> {
    stations.get(index).ok_or(HandEyeError::TooFewStations {
        what: "stations (protocol index out of range)",
        got: stations.len(),
        need: index + 1,
    })
}

/// Fails unless every translation station keeps the home orientation (within tolerance).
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
pub(super) fn centroid(s: &PointStation, ids: &[usize]) -> Point3<f64> {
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

/// The board's pose in the frame of `points` (the board points by id, in the flange frame
/// eye-to-hand, in the base frame eye-in-hand): Kabsch of the board model.
pub(super) fn board_pose(board: &Board, points: &PointsById, what: &str) -> Result<Pose> {
    let model: Vec<Point3<f64>> = points.keys().map(|&id| board.points[id]).collect();
    let measured: Vec<Point3<f64>> = points.values().copied().collect();
    kabsch_pose(&model, &measured, what)
}

/// The pose with `rotation` and `translation`.
pub(super) fn to_pose(rotation: &Rotation3<f64>, translation: Vector3<f64>) -> Pose {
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

/// The literal method's five stations: home, the first three non-coplanar translations, the
/// first rotation (about the flange origin), and the board points seen at all five (the
/// paper's "marker point" is their centroid).
pub(super) struct LiteralStations<'a> {
    /// The home station.
    pub home: &'a PointStation,
    /// The rotation station.
    pub rotation: &'a PointStation,
    /// The three translation stations.
    pub translations: [&'a PointStation; 3],
    /// Ids of the board points seen at all five, sorted.
    pub ids: Vec<usize>,
}

impl<'a> LiteralStations<'a> {
    /// The five stations of `protocol`, or a typed error naming what the protocol lacks.
    pub fn of(
        stations: &'a [PointStation],
        protocol: &SeedProtocol,
        options: &SeedOptions,
    ) -> Result<Self> {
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
        let rotation = station(stations, rot_index)?;
        let shift = (rotation.base_from_flange.translation.vector
            - home.base_from_flange.translation.vector)
            .norm();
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
        let [a, b, c] = first_spanning_translations(stations, protocol)?;
        let translations = [
            station(stations, a)?,
            station(stations, b)?,
            station(stations, c)?,
        ];
        let mut all = vec![home, rotation];
        all.extend(translations);
        let ids = common_ids(&all);
        if ids.is_empty() {
            return Err(HandEyeError::Degenerate {
                reason: "no board point is seen at home, the three translations and the rotation"
                    .into(),
            });
        }
        Ok(Self {
            home,
            rotation,
            translations,
            ids,
        })
    }

    /// Eq. (9): the rotation `R` of `board_moves` from the three translations,
    /// `R = +-[dP1 dP2 dP3] [dt1 dt2 dt3]^-1` (the marker point's moves in the camera against
    /// the flange's in the base), nearest rotation. Pushes the step's condition.
    pub fn eq9(
        &self,
        board_moves: BoardMoves,
        options: &SeedOptions,
        conditions: &mut Vec<StepCondition>,
    ) -> Result<Rotation3<f64>> {
        let p0 = centroid(self.home, &self.ids);
        let t0 = self.home.base_from_flange.translation.vector;
        let [a, b, c] = self.translations;
        let dp = Matrix3::from_columns(&[
            centroid(a, &self.ids) - p0,
            centroid(b, &self.ids) - p0,
            centroid(c, &self.ids) - p0,
        ]);
        let dt = Matrix3::from_columns(&[
            a.base_from_flange.translation.vector - t0,
            b.base_from_flange.translation.vector - t0,
            c.base_from_flange.translation.vector - t0,
        ]);
        let cond = condition("eq. 9 [dt1 dt2 dt3]", &dt, options.rank_tol);
        conditions.push(cond);
        if cond.rank_deficient {
            return Err(HandEyeError::Degenerate {
                reason: "eq. (9): the three translations are coplanar".into(),
            });
        }
        let Some(dt_inv) = dt.try_inverse() else {
            return Err(HandEyeError::Degenerate {
                reason: "eq. (9): the translation matrix is singular".into(),
            });
        };
        let m = dp * dt_inv;
        let m = match board_moves {
            BoardMoves::WithTheFlange => m,
            BoardMoves::AgainstTheFlange => -m,
        };
        nearest_rotation(&m, "eq. (9) rotation")
    }
}

/// Eq. (11): `M x = b`, rank 2 for a single rotation. Pushes the step's condition; a
/// rank-deficient `M` is [`HandEyeError::RankDeficient`] unless `allow_min_norm`, which returns
/// the minimum-norm solution.
pub(super) fn eq11(
    m: &Matrix3<f64>,
    b: &Vector3<f64>,
    options: &SeedOptions,
    conditions: &mut Vec<StepCondition>,
) -> Result<Vector3<f64>> {
    let cond = condition(EQ11_STEP, m, options.rank_tol);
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
    svd.solve(b, options.rank_tol * sv[0])
        .map_err(|e| HandEyeError::Degenerate {
            reason: format!("eq. (11) pseudo-inverse failed: {e}"),
        })
}

/// Per board point: `(flange position in the base, point in the camera)` at each translation
/// station.
type Tracks = BTreeMap<usize, Vec<(Vector3<f64>, Vector3<f64>)>>;

/// Board points by id, in one frame.
pub(super) type PointsById = BTreeMap<usize, Point3<f64>>;

/// The corrected method's rotation: for every board point seen at home and at K >= 2 pure
/// translations, its camera positions centred on their mean equal `R` times the flange moves
/// centred on theirs (signed by `board_moves`); Kabsch over all points and translations gives
/// `R` (never a reflection). Returns it and the condition of the translations' spread.
pub(super) fn rotation_from_translations(
    stations: &[PointStation],
    protocol: &SeedProtocol,
    options: &SeedOptions,
    board_moves: BoardMoves,
) -> Result<(Rotation3<f64>, StepCondition)> {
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
    // Per point: its flange positions and camera positions over the translation stations.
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
            centred.push((board_moves.signed(t - mt), p - mp));
        }
    }
    let spread = condition(
        "rotation: spread of the translations",
        &spread,
        options.rank_tol,
    );
    if centred.is_empty() {
        return Err(HandEyeError::Degenerate {
            reason: "no board point is seen at two translation stations".into(),
        });
    }
    let rotation = kabsch_rotation(centred, "translations seen in the camera").map_err(|_| {
        HandEyeError::Degenerate {
            reason: "the translations are collinear: the rotation about their direction is \
                         unobservable; translate along two non-parallel directions"
                .into(),
        }
    })?;
    Ok((rotation, spread))
}

/// One observation of a board point by the corrected method's linear model
/// `q = A e + B v`: `(A, B, q)`, with `A` orthogonal, `e` the point's own unknown and `v` the
/// unknown all points share.
pub(super) type LinearObservation = (Matrix3<f64>, Matrix3<f64>, Vector3<f64>);

/// The corrected method's translation step: eliminates each point's `e` in closed form
/// (`e = a - S v` with `a` the mean of `A^T q`, `S` that of `A^T B`), solves the reduced 3x3
/// least squares in `v` over every point seen at two or more stations, and returns `v` and every
/// such point's `e`. Pushes the condition of the reduced normal matrix; where it is singular the
/// error is [`HandEyeError::Degenerate`] (the caller names what is unobservable).
pub(super) fn eliminate_points(
    per_point: &BTreeMap<usize, Vec<LinearObservation>>,
    options: &SeedOptions,
    conditions: &mut Vec<StepCondition>,
) -> Result<(Vector3<f64>, PointsById)> {
    let mut h = Matrix3::zeros();
    let mut g = Vector3::zeros();
    let mut eliminated = Vec::with_capacity(per_point.len());
    let mut terms = 0usize;
    for (id, obs) in per_point.iter().filter(|(_, o)| o.len() >= 2) {
        let n = obs.len() as f64;
        let s_mean = obs
            .iter()
            .fold(Matrix3::zeros(), |acc, (a, b, _)| acc + a.transpose() * b)
            / n;
        let a_mean = obs
            .iter()
            .fold(Vector3::zeros(), |acc, (a, _, q)| acc + a.transpose() * q)
            / n;
        for (a, b, q) in obs {
            let c = b - a * s_mean;
            h += c.transpose() * c;
            g += c.transpose() * (q - a * a_mean);
            terms += 1;
        }
        eliminated.push((*id, a_mean, s_mean));
    }
    conditions.push(condition(
        "translation: reduced normal matrix",
        &h,
        options.rank_tol,
    ));
    let v = solve_spd3(&h, &g, terms, "the reduced translation system")?;
    let points = eliminated
        .into_iter()
        .map(|(id, a, s)| (id, Point3::from(a - s * v)))
        .collect();
    Ok((v, points))
}

/// The error of a translation step whose reduced system is singular: the rotation found (the
/// eye-to-hand form's `base_from_cam` rotation) and why the translation is not.
pub(super) fn translation_unobservable(
    rotation: Rotation3<f64>,
) -> impl FnOnce(HandEyeError) -> HandEyeError {
    move |e| match e {
        HandEyeError::Degenerate { reason } => HandEyeError::TranslationUnobservable {
            base_from_cam_rotation: rotation,
            reason: format!(
                "{reason} (the component of the translation along a single rotation axis is \
                 unobservable)"
            ),
        },
        other => other,
    }
}
