//! Tsai & Lenz (1989), "A new technique for fully autonomous and efficient 3D robotics hand/eye
//! calibration", IEEE T-RA 5(3): rotation from modified Rodrigues vectors, then translation by
//! linear least squares.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::geometry::skew;
use crate::motion::{Motion, axxb_translation, solve_spd3};
use crate::{Pose, Result};

/// The modified Rodrigues vector `2 sin(theta/2) k` of a rotation (angle in [0, pi]).
fn modified_rodrigues(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let v = q.imag() * 2.0;
    if q.w < 0.0 { -v } else { v }
}

/// Solves `A X = X B` for `X = cam_from_base` by Tsai-Lenz.
///
/// With `P_A = R_X P_B` for the modified Rodrigues vectors of each motion and `g` the Gibbs
/// vector `tan(theta_X/2) k_X`, each motion gives `[P_A + P_B]x g = P_B - P_A`; the stacked
/// system is solved by least squares, `P_X = 2 g / sqrt(1 + |g|^2)`, and the translation follows
/// from `(R_A - I) t_X = R_X t_B - t_A`.
pub fn tsai_lenz(motions: &[Motion]) -> Result<Pose> {
    // The Gibbs vector diverges as R_X nears a half turn. Substituting X = X' Q with a known
    // quarter turn Q gives A X' = X' (Q B Q^T); solve that when the direct system is singular or
    // its solution is within ~1 deg of a half turn, and rotate back.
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
                let rotation = rotation_from_gibbs(&g)?;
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
                first_error.get_or_insert(crate::HandEyeError::Degenerate {
                    reason: "Tsai-Lenz: the rotation is a half turn".into(),
                });
            }
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    Err(first_error.unwrap_or(crate::HandEyeError::Degenerate {
        reason: "Tsai-Lenz failed".into(),
    }))
}

/// Least-squares Gibbs vector of `R_X` (of `R_X Q^T` when `q` is given, with `B -> Q B Q^T`).
fn gibbs_vector(motions: &[Motion], q: Option<&UnitQuaternion<f64>>) -> Result<Vector3<f64>> {
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for m in motions {
        let pa = modified_rodrigues(&m.cam.rotation);
        let base = match q {
            Some(q) => q * m.base.rotation * q.inverse(),
            None => m.base.rotation,
        };
        let pb = modified_rodrigues(&base);
        let s = skew(&(pa + pb));
        normal += s.transpose() * s;
        rhs += s.transpose() * (pb - pa);
    }
    solve_spd3(&normal, &rhs, motions.len(), "Tsai-Lenz rotation system")
}

/// `R = (1 - |P|^2 / 2) I + (P P^T + sqrt(4 - |P|^2) [P]x) / 2` with `P = 2 g / sqrt(1 + |g|^2)`.
fn rotation_from_gibbs(g: &Vector3<f64>) -> Result<nalgebra::Rotation3<f64>> {
    let p = g * (2.0 / (1.0 + g.norm_squared()).sqrt());
    let p2 = p.norm_squared();
    let r = Matrix3::identity() * (1.0 - 0.5 * p2)
        + (p * p.transpose() + skew(&p) * (4.0 - p2).max(0.0).sqrt()) * 0.5;
    crate::geometry::nearest_rotation(&r, "Tsai-Lenz R_X")
}
