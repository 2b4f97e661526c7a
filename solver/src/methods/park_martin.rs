//! Park & Martin (1994), "Robot sensor calibration: solving AX = XB on the Euclidean group",
//! IEEE T-RA 10(5): rotation from the log maps, `R_X = (M^T M)^(-1/2) M^T` with
//! `M = sum beta alpha^T`.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::geometry::nearest_rotation;

use crate::motion::{Motion, axxb_translation};
use crate::{HandEyeError, Pose, Result};

/// Solves `A X = X B` for `X = cam_from_base` by Park-Martin. `alpha = log R_A` and
/// `beta = log R_B` are the rotation vectors of each motion; the translation follows by linear
/// least squares. Fails when `M` has rank below 2.
pub fn park_martin(motions: &[Motion]) -> Result<Pose> {
    let mut m = Matrix3::zeros();
    for mo in motions {
        let alpha: Vector3<f64> = mo.cam.rotation.scaled_axis();
        let beta: Vector3<f64> = mo.base.rotation.scaled_axis();
        m += beta * alpha.transpose();
    }
    // Park's closed form (M^T M)^(-1/2) M^T is the orthogonal polar factor of M^T. It is
    // computed by SVD with the determinant fix, which equals the closed form when M has full
    // rank and stays exact when the rotation axes span only a plane (two axes suffice).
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
