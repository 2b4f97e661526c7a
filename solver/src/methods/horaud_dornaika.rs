//! Horaud & Dornaika (1995), "Hand-eye calibration", IJRR 14(3): the rotation as the unit
//! quaternion minimising `sum |q_A q_X - q_X q_B|^2` (an eigenvector problem), then the
//! translation by linear least squares. This is OpenCV 5.1's `CALIB_HAND_EYE_HORAUD`, answer for
//! answer.

use nalgebra::{Matrix4, Quaternion, SymmetricEigen, UnitQuaternion, Vector4};

use super::quat_wxyz;
use crate::motion::{Motion, axxb_translation};
use crate::{HandEyeError, Pose, Result};

/// Left-multiplication matrix: `q_left(a) x == a * x` for quaternions as (w, x, y, z).
pub(crate) fn q_left(a: &Vector4<f64>) -> Matrix4<f64> {
    Matrix4::new(
        a[0], -a[1], -a[2], -a[3], //
        a[1], a[0], -a[3], a[2], //
        a[2], a[3], a[0], -a[1], //
        a[3], -a[2], a[1], a[0],
    )
}

/// Right-multiplication matrix: `q_right(b) x == x * b` for quaternions as (w, x, y, z).
pub(crate) fn q_right(b: &Vector4<f64>) -> Matrix4<f64> {
    Matrix4::new(
        b[0], -b[1], -b[2], -b[3], //
        b[1], b[0], b[3], -b[2], //
        b[2], -b[3], b[0], b[1], //
        b[3], b[2], -b[1], b[0],
    )
}

/// Solves `A X = X B` for `X = base_from_cam` by Horaud-Dornaika as OpenCV 5.1 does: both
/// motions' quaternions with w >= 0 (OpenCV flips a negative real part), `q_X` the eigenvector
/// of the smallest eigenvalue of `sum (Q(q_A) - W(q_B))^T (Q(q_A) - W(q_B))`, then the
/// translation from `(R_A - I) t_X = R_X t_B - t_A` by linear least squares. Fails when the
/// smallest eigenvalue is repeated (rotations about fewer than two non-parallel axes).
pub fn horaud_dornaika(motions: &[Motion]) -> Result<Pose> {
    let mut gram = Matrix4::zeros();
    for m in motions {
        let d = q_left(&quat_wxyz(&m.base.rotation)) - q_right(&quat_wxyz(&m.cam.rotation));
        gram += d.transpose() * d;
    }
    let eig = SymmetricEigen::new(gram);
    let mut order = [0usize, 1, 2, 3];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let max = eig.eigenvalues.max();
    if !(max > 0.0) || eig.eigenvalues[order[1]] <= 1e-12 * max {
        return Err(HandEyeError::Degenerate {
            reason: "Horaud-Dornaika: the quaternion system has a multiple null space".into(),
        });
    }
    let v = eig.eigenvectors.column(order[0]);
    let q = UnitQuaternion::from_quaternion(Quaternion::new(v[0], v[1], v[2], v[3]));
    let t = axxb_translation(motions, &q.to_rotation_matrix())?;
    Ok(Pose::from_parts(t.into(), q))
}
