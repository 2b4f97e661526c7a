//! Tsai & Lenz (1989), "A new technique for fully autonomous and efficient 3D robotics hand/eye
//! calibration", IEEE T-RA 5(3): rotation from modified Rodrigues vectors, then translation by
//! linear least squares.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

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
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for m in motions {
        let pa = modified_rodrigues(&m.cam.rotation);
        let pb = modified_rodrigues(&m.base.rotation);
        let s = skew(&(pa + pb));
        normal += s.transpose() * s;
        rhs += s.transpose() * (pb - pa);
    }
    let g = solve_spd3(&normal, &rhs, motions.len(), "Tsai-Lenz rotation system")?;
    let p = g * (2.0 / (1.0 + g.norm_squared()).sqrt());
    let p2 = p.norm_squared();
    let r = Matrix3::identity() * (1.0 - 0.5 * p2)
        + (p * p.transpose() + skew(&p) * (4.0 - p2).max(0.0).sqrt()) * 0.5;
    let rotation = Rotation3::from_matrix_unchecked(r);
    let t = axxb_translation(motions, &rotation)?;
    Ok(Pose::from_parts(
        t.into(),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}
