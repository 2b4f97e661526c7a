//! What is wrong with a set of pose pairs: the mistakes most reported against hand-eye tools
//! (inverted robot or camera poses, eye-in-hand data, quaternion order, millimetres for metres,
//! a dropped frame that shifts the pairing, degenerate motions), each tested on the data.
//!
//! # Tests
//! * **Rotation angles of paired motions.** For every pair of stations, `A_j^-1 A_i X =
//!   X B_j^-1 B_i` (`A` robot, `B` board-in-camera): the two relative rotations are conjugate, so
//!   their angles are equal whatever `X` and `Y` are. The median absolute angle difference (deg)
//!   scores the data as given and under each candidate fix; a fix that scores far better names
//!   the mistake.
//! * **Translation scale.** With the rotations consistent, the data's best calibration
//!   (Park-Martin) leaves a median station residual; scaling the robot or camera translations by
//!   1000 either way and recalibrating tells millimetres from metres.
//! * **Sizes.** A median flange distance or board distance over [`CELL_SIZE_M`] is millimetres,
//!   in one stream or both (both in millimetres is consistent as given, up to scale).
//! * **Scatter.** The paired motions' screw pitches (translation along the rotation axis) are
//!   equal too; the angle and pitch mismatches measure the data's own scatter, and the best
//!   calibration's residual must be what that scatter explains ([`Diagnosis::explained_m`]).
//! * **Degeneracy.** The spread of the robot's relative rotation axes says whether the
//!   translation is observable; the cure is stations turned about the missing flange axes, and
//!   the translation condition with them added shows it works.

mod answer;

pub use answer::{AnswerMistake, BETTER_BY, SuspectAnswer, suspect_answer};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::motion::PairPolicy;
use crate::observability::Observability;
use crate::robust::station_residuals;
use crate::{HandEyeTransforms, Method, Pose, PosePair, SetUp, SolveOptions, calibrate_from_poses};

/// A mistake the data may carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mistake {
    /// The robot poses are `T_ee_base` instead of `T_base_ee`.
    RobotInverted,
    /// The camera poses are `T_target_cam` instead of `T_cam_target` (or the data is eye-in-hand:
    /// camera on the flange, board fixed).
    CameraInverted,
    /// The robot quaternions were written (x, y, z, w) but read (w, x, y, z).
    RobotQuaternionOrder,
    /// The camera quaternions likewise.
    CameraQuaternionOrder,
    /// The camera stream is shifted against the robot stream by this many frames (a dropped
    /// frame); positive: camera frame `i + k` belongs to robot frame `i`.
    ShiftedPairing(i32),
    /// The robot translations are in millimetres.
    RobotMillimetres,
    /// The camera translations are in millimetres.
    CameraMillimetres,
    /// Both streams' quaternions were written (x, y, z, w) but read (w, x, y, z).
    BothQuaternionOrder,
    /// Both streams' translations are in millimetres (the data is then consistent as given, up
    /// to scale: only the sizes tell).
    BothMillimetres,
}

impl Mistake {
    /// The mistake in words for data read as `set_up`'s. Inverting either stream of consistent
    /// data gives data that reads as the other set-up's, so an inversion is named as that
    /// set-up first: eye-to-hand data read as eye-in-hand (or the reverse) is the likelier
    /// mistake than a stream written inverted.
    pub fn in_set_up(self, set_up: SetUp) -> String {
        let stream = match self {
            Mistake::RobotInverted => "robot poses (T_ee_base given for T_base_ee)",
            Mistake::CameraInverted => "camera poses (T_target_cam given for T_cam_target)",
            _ => return self.to_string(),
        };
        let (looks, other, here) = match set_up {
            SetUp::EyeToHand => (
                "eye-in-hand data (camera on the flange, board in the cell)",
                SetUp::EyeInHand,
                "stand in the cell",
            ),
            SetUp::EyeInHand => (
                "eye-to-hand data (camera in the cell, board on the flange)",
                SetUp::EyeToHand,
                "sit on the flange",
            ),
        };
        format!(
            "these poses look like {looks}: calibrate with --setup {other}; if the camera does \
             {here}, the {stream} are inverted: invert them"
        )
    }
}

impl std::fmt::Display for Mistake {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Mistake::RobotInverted => write!(
                f,
                "the robot poses are inverted (T_ee_base given for T_base_ee): invert them, or \
                 the data is the other set-up's (eye-in-hand for eye-to-hand, or the reverse)"
            ),
            Mistake::CameraInverted => write!(
                f,
                "the camera poses are inverted (T_target_cam given for T_cam_target), or the \
                 data is the other set-up's (eye-in-hand for eye-to-hand, or the reverse)"
            ),
            Mistake::RobotQuaternionOrder => write!(
                f,
                "the robot quaternions are in (x, y, z, w) order but were read as (w, x, y, z)"
            ),
            Mistake::CameraQuaternionOrder => write!(
                f,
                "the camera quaternions are in (x, y, z, w) order but were read as (w, x, y, z)"
            ),
            Mistake::ShiftedPairing(k) => write!(
                f,
                "the pairing is shifted by {k} frame(s): camera frame i{k:+} belongs to robot \
                 frame i (a dropped or extra frame)"
            ),
            Mistake::RobotMillimetres => {
                write!(
                    f,
                    "the robot translations are in millimetres: divide them by 1000"
                )
            }
            Mistake::CameraMillimetres => {
                write!(
                    f,
                    "the camera translations are in millimetres: divide them by 1000"
                )
            }
            Mistake::BothQuaternionOrder => write!(
                f,
                "the robot and camera quaternions are in (x, y, z, w) order but were read as \
                 (w, x, y, z)"
            ),
            Mistake::BothMillimetres => write!(
                f,
                "the robot and camera translations are in millimetres (median distances of \
                 over {CELL_SIZE_M} m): divide them by 1000"
            ),
        }
    }
}

/// The verdict on a data set.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnosis {
    /// Median rotation-angle mismatch of paired motions as given, degrees.
    pub angle_mismatch_deg: f64,
    /// Median station residual of the best calibration as given, metres (rotation at a 0.5 m
    /// lever plus translation), if one solved.
    pub residual_m: Option<f64>,
    /// Median difference of the paired motions' translations along their rotation axes
    /// (the screw pitch, equal for conjugate motions whatever `X` and `Y` are), metres, over
    /// the motions that turn more than [`PITCH_MIN_ANGLE_DEG`], after the best scale between
    /// the two streams' pitches (a scale between them is a mistake to find, not scatter);
    /// `None` without such motions.
    pub pitch_mismatch_m: Option<f64>,
    /// The largest median station residual the data's own scatter explains, metres:
    /// [`EXPLAINED_FACTOR`] x (0.5 m x the angle mismatch in radians + the pitch mismatch).
    /// A larger residual is inconsistent data even when no single fix names the mistake.
    pub explained_m: f64,
    /// The mistake the data most likely carries, with the median station residual after fixing
    /// it (metres); `None` when no fix explains the data far better.
    pub mistake: Option<(Mistake, f64)>,
    /// Why the motions cannot determine the calibration, and what to add; `None` when they can.
    pub degeneracy: Option<Degeneracy>,
}

impl Diagnosis {
    /// Whether the best calibration's residual is what the data's own scatter explains.
    pub fn residual_explained(&self) -> bool {
        self.residual_m.is_some_and(|r| r <= self.explained_m)
    }

    /// Whether nothing is wrong: no mistake found, motions that determine the calibration,
    /// and a residual the data's scatter explains.
    pub fn consistent(&self) -> bool {
        self.mistake.is_none() && self.degeneracy.is_none() && self.residual_explained()
    }
}

/// Median |angle(A_j^-1 A_i) - angle(B_j^-1 B_i)| over consecutive and two-apart pairs, degrees.
fn angle_mismatch(pairs: &[PosePair]) -> f64 {
    let mut d = Vec::new();
    for gap in [1, 2, 3] {
        for i in 0..pairs.len().saturating_sub(gap) {
            let (a, b) = (&pairs[i], &pairs[i + gap]);
            let robot = (b.base_from_flange.inverse() * a.base_from_flange)
                .rotation
                .angle();
            let camera = (b.cam_from_target.inverse() * a.cam_from_target)
                .rotation
                .angle();
            d.push((robot - camera).abs().to_degrees());
        }
    }
    median(d).unwrap_or(f64::INFINITY)
}

/// Motions that turn less than this have too ill-defined an axis for their pitch, degrees.
pub const PITCH_MIN_ANGLE_DEG: f64 = 10.0;

/// How many times the residual that the invariants' scatter predicts a consistent set may
/// show. On 600 consistent sets simulated by handeye (13 and 20 stations, pixel, encoder and
/// reported-pose noise) the median station residual was 1.7 times the prediction (the median
/// of a 3-D residual of two poses against a 1-D difference of four), 3.7 times at most.
pub const EXPLAINED_FACTOR: f64 = 5.0;

/// Residuals below this always count as explained, metres (a noise-free set's rounding).
const EXPLAINED_FLOOR_M: f64 = 1e-6;

/// A median flange distance from the base, or board distance from the camera, above this is
/// no cell's size but millimetres read as metres, metres.
pub const CELL_SIZE_M: f64 = 10.0;

/// Median |pitch(A_j^-1 A_i) - s pitch(B_j^-1 B_i)| over the station pairs whose motions turn
/// over [`PITCH_MIN_ANGLE_DEG`], metres, with `s` the least-squares scale between the two
/// streams' pitches: the scatter of the pitches, which a scale between the streams (a board of
/// another size, another unit) does not inflate, so that the residual such a scale leaves is
/// not explained away by the very mismatch it makes.
fn pitch_mismatch(pairs: &[PosePair]) -> Option<f64> {
    let pitch = |m: &Pose| {
        m.rotation
            .axis_angle()
            .filter(|(_, angle)| *angle > PITCH_MIN_ANGLE_DEG.to_radians())
            .map(|(axis, _)| m.translation.vector.dot(&axis))
    };
    let mut pitches = Vec::new();
    for i in 0..pairs.len() {
        for j in i + 1..pairs.len() {
            let (a, b) = (&pairs[i], &pairs[j]);
            let robot = pitch(&(b.base_from_flange.inverse() * a.base_from_flange));
            let camera = pitch(&(b.cam_from_target.inverse() * a.cam_from_target));
            if let (Some(r), Some(c)) = (robot, camera) {
                pitches.push((r, c));
            }
        }
    }
    let (rc, cc) = pitches
        .iter()
        .fold((0.0, 0.0), |(rc, cc), (r, c)| (rc + r * c, cc + c * c));
    let scale = if cc > 0.0 { rc / cc } else { 1.0 };
    median(pitches.iter().map(|(r, c)| (r - scale * c).abs()).collect())
}

/// The median of `values`; `None` when empty.
fn median(mut values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    Some(values[values.len() / 2])
}

/// The median translation length of `poses`, metres.
fn median_distance<'a>(poses: impl Iterator<Item = &'a Pose>) -> f64 {
    median(poses.map(|p| p.translation.vector.norm()).collect()).unwrap_or(0.0)
}

/// The quaternion read as (w, x, y, z) from a file that stored (x, y, z, w), put right.
fn reorder(p: &Pose) -> Pose {
    let q = p.rotation.quaternion();
    // Read w = file x, read x = file y, read y = file z, read z = file w.
    let fixed = Quaternion::new(q.k, q.w, q.i, q.j);
    Pose::from_parts(p.translation, UnitQuaternion::from_quaternion(fixed))
}

fn map(
    pairs: &[PosePair],
    robot: impl Fn(&Pose) -> Pose,
    camera: impl Fn(&Pose) -> Pose,
) -> Vec<PosePair> {
    pairs
        .iter()
        .map(|p| PosePair {
            base_from_flange: robot(&p.base_from_flange),
            cam_from_target: camera(&p.cam_from_target),
        })
        .collect()
}

fn shifted(pairs: &[PosePair], k: i32) -> Vec<PosePair> {
    let n = pairs.len() as i32;
    (0..n)
        .filter(|i| (0..n).contains(&(i + k)))
        .map(|i| PosePair {
            base_from_flange: pairs[i as usize].base_from_flange,
            cam_from_target: pairs[(i + k) as usize].cam_from_target,
        })
        .collect()
}

fn scaled(p: &Pose, s: f64) -> Pose {
    let mut out = *p;
    out.translation.vector *= s;
    out
}

/// The lever that turns a station's rotation residual into metres.
const LEVER_M: f64 = 0.5;

/// Median of `station_residuals` of `t` on `pairs` (rotation at a [`LEVER_M`] lever plus
/// translation), metres; `None` without stations or for a non-finite one.
fn median_station_residual(pairs: &[PosePair], t: &HandEyeTransforms) -> Option<f64> {
    let r = station_residuals(pairs, t, LEVER_M);
    if r.iter().any(|x| !x.is_finite()) {
        return None;
    }
    median(r)
}

/// Median station residual of the Park-Martin calibration of `pairs`, metres.
fn residual(pairs: &[PosePair]) -> Option<f64> {
    let s = calibrate_from_poses(Method::ParkMartin, pairs, &SolveOptions::default()).ok()?;
    median_station_residual(pairs, &s.transforms)
}

/// Why a set of stations cannot determine the calibration, and which stations would cure it.
#[derive(Debug, Clone, PartialEq)]
pub struct Degeneracy {
    /// What is missing from the motions, in words.
    pub problem: String,
    /// Condition of the stacked translation system of the data as given (0 = unobservable,
    /// 1 = ideal), all station pairs.
    pub translation_condition: f64,
    /// Stations to add, `T_base_ee` (metres): the first station's flange turned by
    /// [`SUGGESTED_TURN_DEG`] about the flange-frame axes the motions lack. A turn about the
    /// flange moves the board, so check that each stays in the camera's view.
    pub add_stations: Vec<Pose>,
    /// The translation condition with [`Degeneracy::add_stations`] added.
    pub condition_after: f64,
}

/// Rotation of each suggested station against the first, degrees: large enough to condition
/// the translation, small enough to keep a board in view in most set-ups.
pub const SUGGESTED_TURN_DEG: f64 = 20.0;

/// Observability of every pair of the flange poses `flanges` (`T_base_ee`).
fn flange_observability(flanges: &[Pose]) -> Observability {
    let rotations = PairPolicy::All
        .pairs(flanges.len())
        .into_iter()
        .map(|(i, j)| flanges[i].rotation * flanges[j].rotation.inverse());
    Observability::of_flange_rotations(rotations, 1f64.to_radians())
}

/// Whether the robot's relative motions leave the translation unobservable (no rotation, or
/// every rotation about one flange-frame axis), and the stations that would cure it.
fn degeneracy(pairs: &[PosePair]) -> Option<Degeneracy> {
    let flanges: Vec<Pose> = pairs.iter().map(|p| p.base_from_flange).collect();
    let mut axes: Vec<Vector3<f64>> = Vec::new();
    for i in 0..flanges.len() {
        for j in i + 1..flanges.len() {
            let m = flanges[j].inverse() * flanges[i];
            if let Some((axis, angle)) = m.rotation.axis_angle()
                && angle > 1f64.to_radians()
            {
                axes.push(axis.into_inner());
            }
        }
    }
    let (problem, missing) = match axes.first() {
        None => (
            "the robot only translates (no motion rotates over 1 deg): the rotation of the \
             calibration and its translation are unobservable; rotate the flange about two \
             different axes"
                .to_string(),
            [Vector3::x(), Vector3::y()],
        ),
        Some(&a) => {
            // Largest angle of any motion's axis from the first one's (either sign): under
            // 5 deg, every motion turns about one axis.
            let spread = axes
                .iter()
                .map(|b| a.dot(b).abs().clamp(0.0, 1.0).acos())
                .fold(0.0f64, f64::max)
                .to_degrees();
            if spread >= 5.0 {
                return None;
            }
            // Two flange-frame axes perpendicular to the one the motions share.
            let u = a.cross(&if a.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            });
            let u = u.normalize();
            (
                format!(
                    "every motion rotates about one axis (flange frame ({:.2}, {:.2}, {:.2}), \
                     spread {spread:.1} deg): the translation along it is unobservable; rotate \
                     the flange about an axis perpendicular to it",
                    a.x, a.y, a.z
                ),
                [u, a.cross(&u)],
            )
        }
    };
    let turn = SUGGESTED_TURN_DEG.to_radians();
    let add_stations: Vec<Pose> = missing
        .iter()
        .map(|axis| flanges[0] * UnitQuaternion::from_scaled_axis(axis * turn))
        .collect();
    let cured: Vec<Pose> = flanges.iter().chain(&add_stations).copied().collect();
    Some(Degeneracy {
        problem,
        translation_condition: flange_observability(&flanges).translation_condition,
        add_stations,
        condition_after: flange_observability(&cured).translation_condition,
    })
}

/// Diagnoses eye-to-hand `pairs` (at least 4): [`diagnose_as`] eye-to-hand.
pub fn diagnose(pairs: &[PosePair]) -> Diagnosis {
    diagnose_as(SetUp::EyeToHand, pairs)
}

/// Diagnoses `given` (at least 4), the streams as `setup`'s data gives them (`T_base_ee` and
/// `T_cam_target`): each candidate fix is made on the streams as given, where the mistake was
/// made, and the data then put in the eye-to-hand form the tests work on. (Eye-in-hand, the form
/// inverts each robot pose: reordering an inverted pose's quaternion is not undoing the order of
/// the pose written, so a fix made on the form would miss the mistake.)
pub fn diagnose_as(setup: SetUp, given: &[PosePair]) -> Diagnosis {
    let form = |p: Vec<PosePair>| match setup {
        SetUp::EyeToHand => p,
        SetUp::EyeInHand => crate::eye_in_hand::eye_to_hand_form(&p),
    };
    let pairs = &form(given.to_vec());
    let given_angle = angle_mismatch(pairs);
    let id = |p: &Pose| *p;
    let inv = |p: &Pose| p.inverse();
    let milli = |p: &Pose| scaled(p, 1e-3);
    let mut candidates: Vec<(Mistake, Vec<PosePair>)> = vec![
        (Mistake::RobotInverted, form(map(given, inv, id))),
        (Mistake::CameraInverted, form(map(given, id, inv))),
        (Mistake::RobotQuaternionOrder, form(map(given, reorder, id))),
        (
            Mistake::CameraQuaternionOrder,
            form(map(given, id, reorder)),
        ),
        (Mistake::RobotMillimetres, form(map(given, milli, id))),
        (Mistake::CameraMillimetres, form(map(given, id, milli))),
        (
            Mistake::BothQuaternionOrder,
            form(map(given, reorder, reorder)),
        ),
    ];
    for k in [-3i32, -2, -1, 1, 2, 3] {
        if given.len() as i32 - k.abs() >= 4 {
            candidates.push((Mistake::ShiftedPairing(k), form(shifted(given, k))));
        }
    }
    let residual_m = residual(pairs);
    // Each stream's own evidence first: sizes no cell has are millimetres, whatever the
    // agreement of the two streams (millimetres in both agree perfectly, up to scale).
    let robot_mm = median_distance(pairs.iter().map(|p| &p.base_from_flange)) > CELL_SIZE_M;
    let camera_mm = median_distance(pairs.iter().map(|p| &p.cam_from_target)) > CELL_SIZE_M;
    let by_size = match (robot_mm, camera_mm) {
        (true, true) => Some(Mistake::BothMillimetres),
        (true, false) => Some(Mistake::RobotMillimetres),
        (false, true) => Some(Mistake::CameraMillimetres),
        (false, false) => None,
    };
    let mistake = match by_size {
        Some(m) => {
            // Scaling a translation commutes with the form's inversion.
            let fixed = match m {
                Mistake::BothMillimetres => map(pairs, milli, milli),
                Mistake::RobotMillimetres => map(pairs, milli, id),
                _ => map(pairs, id, milli),
            };
            residual(&fixed).map(|r| (m, r))
        }
        // Then the agreement: a fix must explain the data far better than the data as given.
        None => candidates
            .iter()
            .filter_map(|(m, data)| residual(data).map(|r| (*m, r)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|(_, r)| residual_m.is_none_or(|given| *r < 0.2 * given)),
    };
    let pitch_mismatch_m = pitch_mismatch(pairs);
    let explained_m = EXPLAINED_FACTOR
        * (0.5 * given_angle.to_radians() + pitch_mismatch_m.unwrap_or(0.0))
        + EXPLAINED_FLOOR_M;
    Diagnosis {
        angle_mismatch_deg: given_angle,
        residual_m,
        pitch_mismatch_m,
        explained_m,
        mistake,
        degeneracy: degeneracy(pairs),
    }
}
