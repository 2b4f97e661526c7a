//! Park & Martin (1994), "Robot sensor calibration: solving AX = XB on the Euclidean group",
//! IEEE T-RA 10(5): rotation from the log maps, `R_X = (M^T M)^(-1/2) M^T` with
//! `M = sum beta alpha^T`. This is OpenCV 5.1's `CALIB_HAND_EYE_PARK`, answer for answer.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::geometry::nearest_rotation;

use crate::motion::{Motion, axxb_translation};
use crate::{HandEyeError, Pose, Result};

/// The rotation vector `theta k` (theta in [0, pi]) of a unit quaternion `(w, v)`:
/// `2 atan2(|v|, w) v / |v|` with w >= 0, or `2 v / w` (its limit, exact to rounding) where
/// `|v| <= 1e-8`. Half the cost of nalgebra's `scaled_axis`, which normalises the axis and takes
/// `acos`.
fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    let scale = if s > 1e-8 {
        2.0 * s.atan2(w) / s
    } else {
        2.0 / w
    };
    v * scale
}

/// Solves `A X = X B` for `X = base_from_cam` by Park-Martin as OpenCV 5.1 does. `alpha =
/// log R_A` and `beta = log R_B` are the rotation vectors of each motion, `M = sum beta alpha^T`;
/// the translation follows from `(R_A - I) t_X = R_X t_B - t_A` by linear least squares. Fails
/// when `M` has rank below 2.
pub fn park_martin(motions: &[Motion]) -> Result<Pose> {
    let mut m = Matrix3::zeros();
    for mo in motions {
        let alpha = rotation_vector(&mo.base.rotation);
        let beta = rotation_vector(&mo.cam.rotation);
        m += beta * alpha.transpose();
    }
    // Park's closed form (M^T M)^(-1/2) M^T (OpenCV's formula) is the orthogonal polar factor of
    // M^T. It is computed by SVD with the determinant fix, which equals the closed form when M
    // has full rank and a positive determinant, and is handeye's remedy where OpenCV's is not
    // sound: it stays exact when the rotation axes span only a plane (two axes suffice; OpenCV
    // divides by a zero eigenvalue) and never returns a reflection (OpenCV does not check
    // det R).
    let rotation = nearest_rotation(&m.transpose(), "Park-Martin M^T").map_err(|_| {
        HandEyeError::Degenerate {
            reason:
                "Park-Martin: M has rank below 2 (rotations about fewer than two non-parallel axes)"
                    .into(),
        }
    })?;
    let t = axxb_translation(motions, &rotation)?;
    Ok(Pose::from_parts(
        t.into(),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}
