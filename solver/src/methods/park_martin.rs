//! Park & Martin (1994), "Robot sensor calibration: solving AX = XB on the Euclidean group",
//! IEEE T-RA 10(5): rotation from the log maps, `R_X = (M^T M)^(-1/2) M^T` with
//! `M = sum beta alpha^T`.

use nalgebra::{Matrix3, SymmetricEigen, UnitQuaternion, Vector3};

use crate::motion::{Motion, axxb_translation};
use crate::{HandEyeError, Pose, Result};

/// Solves `A X = X B` for `X = cam_from_base` by Park-Martin. `alpha = log R_A` and
/// `beta = log R_B` are the rotation vectors of each motion; the translation follows by linear
/// least squares. Fails when `M^T M` is singular or the result would be a reflection.
pub fn park_martin(motions: &[Motion]) -> Result<Pose> {
    let mut m = Matrix3::zeros();
    for mo in motions {
        let alpha: Vector3<f64> = mo.cam.rotation.scaled_axis();
        let beta: Vector3<f64> = mo.base.rotation.scaled_axis();
        m += beta * alpha.transpose();
    }
    let eig = SymmetricEigen::new(m.transpose() * m);
    let max = eig.eigenvalues.max();
    if !(max > 0.0) || eig.eigenvalues.min() <= 1e-12 * max {
        return Err(HandEyeError::Degenerate {
            reason: "Park-Martin: M^T M is singular (rotation axes do not span 3-D)".into(),
        });
    }
    let inv_sqrt = eig.eigenvectors
        * Matrix3::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l.sqrt()))
        * eig.eigenvectors.transpose();
    let r = inv_sqrt * m.transpose();
    if r.determinant() <= 0.0 {
        return Err(HandEyeError::Degenerate {
            reason: "Park-Martin: the polar factor is a reflection (data too noisy or \
                     inconsistent)"
                .into(),
        });
    }
    let rotation = nalgebra::Rotation3::from_matrix_unchecked(r);
    let t = axxb_translation(motions, &rotation)?;
    Ok(Pose::from_parts(
        t.into(),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}
