//! The classic closed-form hand-eye methods.
//!
//! AX=XB methods ([`tsai_lenz`], [`shiu_ahmad`], [`park_martin`], [`horaud_dornaika`],
//! [`daniilidis`], [`andreff`]) solve eye-to-hand motions (see [`crate::motion`]) for
//! `X = base_from_cam`; AX=YB methods ([`shah`], [`li`]) solve the absolute pose pairs for both
//! unknowns. [`solve_from_poses`] runs any of them and returns both unknowns as
//! [`HandEyeTransforms`].
//!
//! Every method that OpenCV 5.1 implements (`calibrateHandEye`: Tsai, Park, Horaud, Andreff,
//! Daniilidis; `calibrateRobotWorldHandEye`: Shah, Li) is OpenCV's algorithm under its usual
//! name: the same motion pairs in the same order and direction, the same equations, the same
//! least squares, the same orthonormalisation, so that on any input where OpenCV's answer is
//! sound ours equals it (`fixtures/opencv-noisy`, to 1e-9). Each method's docs say where
//! OpenCV's answer is not sound and what handeye does there instead. Variants that differ from
//! OpenCV on ordinary data have names of their own (`andreff-refit`, `li-refit`).

pub(crate) mod andreff;
mod daniilidis;
mod horaud_dornaika;
mod li;
mod park_martin;
mod shah;
mod shiu_ahmad;
mod tsai_lenz;

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, SymmetricEigen, UnitQuaternion, Vector4};

use crate::geometry::nearest_rotation;
use crate::motion::{Motion, flange_from_target_given};
use crate::{HandEyeError, HandEyeTransforms, Method, PosePair, Result};

/// Solves `pairs` with the pose-only `method` (not a seed method, not `ml-refine`): the AX=YB
/// methods on the pairs themselves, the AX=XB methods on `motions` (formed from `pairs`), their
/// board mounting then fitted to `X` by [`flange_from_target_given`]. `min_rotation_rad` is the
/// rotation below which Tsai-Lenz and Shiu-Ahmad treat a motion as a translation.
pub(crate) fn solve_from_poses(
    method: Method,
    pairs: &[PosePair],
    motions: &[Motion],
    min_rotation_rad: f64,
) -> Result<HandEyeTransforms> {
    let base_from_cam = match method {
        Method::Shah => return shah::shah(pairs),
        Method::Li => return li::li(pairs),
        Method::LiRefit => return li::li_refit(pairs),
        Method::TsaiLenz => tsai_lenz::tsai_lenz(motions, min_rotation_rad)?,
        Method::ShiuAhmad => shiu_ahmad::shiu_ahmad(motions, min_rotation_rad)?,
        Method::ParkMartin => park_martin::park_martin(motions)?,
        Method::HoraudDornaika => horaud_dornaika::horaud_dornaika(motions)?,
        Method::Daniilidis => daniilidis::daniilidis(motions)?,
        Method::Andreff => andreff::andreff(motions)?,
        Method::AndreffRefit => andreff::andreff_refit(motions)?,
        Method::XiePeng | Method::XiePengLs | Method::MlRefine => {
            return Err(HandEyeError::MissingInput {
                method: method.name(),
                needs: "the triangulated board points of every station (use calibrate)",
            });
        }
    };
    Ok(HandEyeTransforms {
        base_from_cam,
        flange_from_target: flange_from_target_given(pairs, &base_from_cam)?,
    })
}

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
) -> Result<nalgebra::SVector<f64, N>> {
    if let Some(chol) = nalgebra::Cholesky::new(a) {
        let diag = chol.l_dirty().diagonal();
        if diag.min().powi(2) > 1e-12 * diag.max().powi(2) {
            return Ok(chol.solve(&b));
        }
    }
    let x = solve_checked(
        DMatrix::from_column_slice(N, N, a.as_slice()),
        DVector::from_column_slice(b.as_slice()),
        what,
    )?;
    Ok(nalgebra::SVector::from_column_slice(x.as_slice()))
}
