//! The classic closed-form hand-eye methods.
//!
//! AX=XB methods ([`tsai_lenz`], [`shiu_ahmad`], [`park_martin`], [`horaud_dornaika`],
//! [`daniilidis`], [`andreff`]) take eye-to-hand motions (see [`crate::motion`]) and return
//! `X = base_from_cam`. AX=YB methods ([`shah`], [`li`]) take the absolute pose pairs and return
//! both unknowns as [`HandEyeTransforms`](crate::HandEyeTransforms).
//!
//! Every method that OpenCV 5.1 implements (`calibrateHandEye`: Tsai, Park, Horaud, Andreff,
//! Daniilidis; `calibrateRobotWorldHandEye`: Shah, Li) is OpenCV's algorithm under its usual
//! name: the same motion pairs in the same order and direction, the same equations, the same
//! least squares, the same orthonormalisation, so that on any input where OpenCV's answer is
//! sound ours equals it (`fixtures/opencv-noisy`, to 1e-9). Each method's docs say where
//! OpenCV's answer is not sound and what handeye does there instead. Variants that differ from
//! OpenCV on ordinary data have names of their own (`andreff-refit`, `li-refit`).

pub mod andreff;
pub mod daniilidis;
pub mod horaud_dornaika;
pub mod li;
pub mod park_martin;
pub mod shah;
pub mod shiu_ahmad;
pub mod tsai_lenz;

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, SymmetricEigen, UnitQuaternion, Vector4};

use crate::geometry::nearest_rotation;
use crate::{HandEyeError, Result};

/// A unit quaternion as (w, x, y, z) with w >= 0, so that paired rotations of equal angle get
/// equal scalar parts.
pub(crate) fn quat_wxyz(q: &UnitQuaternion<f64>) -> Vector4<f64> {
    let q = q.quaternion();
    let v = Vector4::new(q.w, q.i, q.j, q.k);
    if q.w < 0.0 { -v } else { v }
}

/// OpenCV's `normalizeRotation` of the Kronecker methods: `m` scaled to det +1 and projected
/// onto SO(3); an error where its determinant is below single-precision epsilon, as in OpenCV.
pub(crate) fn normalize_rotation(m: &Matrix3<f64>, what: &str) -> Result<Rotation3<f64>> {
    let det = m.determinant();
    if !det.is_finite() || det.abs() < f64::from(f32::EPSILON) {
        return Err(HandEyeError::Degenerate {
            reason: format!("{what}: the linear solution is singular (det {det:.3e})"),
        });
    }
    let scale = det.signum() / det.abs().cbrt();
    nearest_rotation(&(m * scale), what)
}

/// Eigen-decomposition of a symmetric matrix with eigenvalues sorted ascending.
pub(crate) fn sorted_eigen(m: DMatrix<f64>) -> (DVector<f64>, DMatrix<f64>) {
    let eig = SymmetricEigen::new(m);
    let n = eig.eigenvalues.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let values = DVector::from_iterator(n, order.iter().map(|&k| eig.eigenvalues[k]));
    let vectors = DMatrix::from_columns(
        &order
            .iter()
            .map(|&k| eig.eigenvectors.column(k).into_owned())
            .collect::<Vec<_>>(),
    );
    (values, vectors)
}

/// Solves the symmetric positive semi-definite system `a x = b`, failing with
/// [`HandEyeError::Degenerate`] when `a` is rank deficient (relative eigenvalue below 1e-12).
pub(crate) fn solve_checked(a: DMatrix<f64>, b: DVector<f64>, what: &str) -> Result<DVector<f64>> {
    let (values, vectors) = sorted_eigen(a);
    let max = values[values.len() - 1];
    if !(max > 0.0) || values[0] <= 1e-12 * max {
        return Err(HandEyeError::Degenerate {
            reason: format!(
                "{what} is rank deficient (eigenvalue ratio {:.1e}); rotate about at least two \
                 non-parallel axes",
                if max > 0.0 { values[0] / max } else { 0.0 }
            ),
        });
    }
    let mut x = DVector::zeros(b.len());
    for k in 0..values.len() {
        let v = vectors.column(k);
        x += v * (v.dot(&b) / values[k]);
    }
    Ok(x)
}

/// Solves a symmetric positive semi-definite system by Cholesky when it is well conditioned
/// (squared Cholesky diagonal ratio above 1e-12), falling back to the eigen-decomposition of
/// [`solve_checked`] to diagnose a rank deficiency.
pub(crate) fn solve_spd_fast<const N: usize>(
    a: nalgebra::SMatrix<f64, N, N>,
    b: nalgebra::SVector<f64, N>,
    what: &str,
) -> Result<DVector<f64>> {
    if let Some(chol) = nalgebra::Cholesky::new(a) {
        let diag = chol.l_dirty().diagonal();
        if diag.min().powi(2) > 1e-12 * diag.max().powi(2) {
            return Ok(DVector::from_column_slice(chol.solve(&b).as_slice()));
        }
    }
    solve_checked(
        DMatrix::from_column_slice(N, N, a.as_slice()),
        DVector::from_column_slice(b.as_slice()),
        what,
    )
}
