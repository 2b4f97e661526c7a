//! Tsai & Lenz (1989), "A new technique for fully autonomous and efficient 3D robotics hand/eye
//! calibration", IEEE T-RA 5(3): rotation from modified Rodrigues vectors, then translation by
//! linear least squares. This is OpenCV 5.1's `CALIB_HAND_EYE_TSAI`, answer for answer.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::geometry::skew;
use crate::motion::{Motion, axxb_translation, solve_spd3};
use crate::{HandEyeError, Pose, Result};

/// OpenCV keeps a motion only when both modified Rodrigues vectors have a length in [0.3, 1.7]
/// (`2 sin(theta/2)`: rotations between 17.3 and 116.4 degrees): smaller rotations carry a noisy
/// axis, larger ones approach the half turn where the vector's sign flips. As squared lengths of
/// the quaternion's vector part `sin(theta/2) k`: [0.15^2, 0.85^2].
const INFORMATIVE_HALF_LENGTH_SQUARED: std::ops::RangeInclusive<f64> = 0.0225..=0.7225;

/// Whether a rotation's modified Rodrigues vector has a length OpenCV's Tsai keeps.
fn informative(q: &UnitQuaternion<f64>) -> bool {
    INFORMATIVE_HALF_LENGTH_SQUARED.contains(&q.imag().norm_squared())
}

/// The modified Rodrigues vector `2 sin(theta/2) k` of a rotation (angle in [0, pi]).
fn modified_rodrigues(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let v = q.imag() * 2.0;
    if q.w < 0.0 { -v } else { v }
}

/// Solves `A X = X B` for `X = base_from_cam` by Tsai-Lenz as OpenCV 5.1 does.
///
/// Each motion whose two modified Rodrigues vectors `P_A`, `P_B` both have a length in
/// [0.3, 1.7] gives `[P_A + P_B]x g = P_B - P_A` for the vector `g = tan(theta_X/2) k_X`; the
/// stacked system is solved by least squares, `R_X` follows from `P_X = 2 g / sqrt(1 + |g|^2)`,
/// and the translation from `(R_A - I) t_X = R_X t_B - t_A` over the same motions.
///
/// handeye's remedies, applied only where OpenCV's answer is not sound:
/// * the motions that pass the length test do not determine `R_X` (fewer than two of them,
///   where OpenCV logs an error and returns the identity, or all about one axis, where its
///   least squares is singular): every motion rotating by at least `min_rotation_rad` is used
///   instead;
/// * `R_X` within about 1 degree of a half turn, where `g` diverges (`|g| >= 100`) or the system
///   is singular: `X = X' Q` with a known quarter turn `Q` is solved instead
///   (`A X' = X' (Q B Q^T)`) and rotated back.
pub fn tsai_lenz(motions: &[Motion], min_rotation_rad: f64) -> Result<Pose> {
    let informative: Vec<Motion> = motions
        .iter()
        .filter(|m| informative(&m.base.rotation) && informative(&m.cam.rotation))
        .copied()
        .collect();
    let min_length = 2.0 * (0.5 * min_rotation_rad).sin();
    let rotational = || -> Vec<Motion> {
        motions
            .iter()
            .filter(|m| modified_rodrigues(&m.base.rotation).norm() >= min_length)
            .copied()
            .collect()
    };
    match solve(&informative) {
        Err(_) if informative.len() < motions.len() => solve(&rotational()),
        result => result,
    }
}

/// Tsai-Lenz on `motions`, with the quarter-turn substitution where `R_X` is a half turn.
fn solve(motions: &[Motion]) -> Result<Pose> {
    let turns = [
        None,
        Some(UnitQuaternion::from_axis_angle(
            &Vector3::x_axis(),
            std::f64::consts::FRAC_PI_2,
        )),
        Some(UnitQuaternion::from_axis_angle(
            &Vector3::y_axis(),
            std::f64::consts::FRAC_PI_2,
        )),
    ];
    let mut first_error = None;
    for q in turns {
        match gibbs_vector(motions, q.as_ref()) {
            Ok(g) if g.norm() < 100.0 || first_error.is_some() => {
                let rotation = rotation_from_gibbs(&g);
                let rotation = match q {
                    Some(q) => rotation * q.to_rotation_matrix(),
                    None => rotation,
                };
                let t = axxb_translation(motions, &rotation)?;
                return Ok(Pose::from_parts(
                    t.into(),
                    UnitQuaternion::from_rotation_matrix(&rotation),
                ));
            }
            Ok(_) => {
                first_error.get_or_insert(HandEyeError::Degenerate {
                    reason: "Tsai-Lenz: the rotation is a half turn".into(),
                });
            }
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    Err(first_error.unwrap_or(HandEyeError::Degenerate {
        reason: "Tsai-Lenz failed".into(),
    }))
}

/// Least-squares `g` of `R_X` (of `R_X Q^T` when `q` is given, with `B -> Q B Q^T`), through
/// the normal equations of OpenCV's stacked system.
fn gibbs_vector(motions: &[Motion], q: Option<&UnitQuaternion<f64>>) -> Result<Vector3<f64>> {
    if motions.len() < 2 {
        return Err(HandEyeError::TooFewStations {
            what: "rotational motions",
            got: motions.len(),
            need: 2,
        });
    }
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for m in motions {
        let pa = modified_rodrigues(&m.base.rotation);
        let cam = match q {
            Some(q) => q * m.cam.rotation * q.inverse(),
            None => m.cam.rotation,
        };
        let pb = modified_rodrigues(&cam);
        // With s = pa + pb: [s]x^T [s]x = |s|^2 I - s s^T and [s]x^T (pb - pa) = (pb - pa) x s.
        let sum = pa + pb;
        normal += Matrix3::from_diagonal_element(sum.norm_squared()) - sum * sum.transpose();
        rhs += (pb - pa).cross(&sum);
    }
    solve_spd3(&normal, &rhs, motions.len(), "Tsai-Lenz rotation system")
}

/// OpenCV's `quatMinimal2rot`: with `q = g / sqrt(1 + |g|^2)` (half of `P_X`) and
/// `w = sqrt(1 - |q|^2)`, `R = (1 - 2|q|^2) I + 2 q q^T + 2 w [q]x`, a rotation by construction.
fn rotation_from_gibbs(g: &Vector3<f64>) -> Rotation3<f64> {
    let q = g / (1.0 + g.norm_squared()).sqrt();
    let q2 = q.norm_squared();
    let w = (1.0 - q2).max(0.0).sqrt();
    let r = Matrix3::identity() * (1.0 - 2.0 * q2) + q * q.transpose() * 2.0 + skew(&q) * (2.0 * w);
    Rotation3::from_matrix_unchecked(r)
}
