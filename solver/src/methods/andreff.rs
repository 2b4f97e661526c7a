//! Andreff, Horaud & Espiau (2001), "Robot hand-eye calibration using structure-from-motion",
//! IJRR 20(3): one linear system in `vec(R_X)` and `t_X` built with Kronecker products.
//!
//! [`andreff`] is OpenCV 5.1's `CALIB_HAND_EYE_ANDREFF` answer for answer: the rotation is
//! orthonormalised after the joint linear solve and the translation is the joint solve's.
//! [`andreff_refit`] (`andreff-refit`) keeps that rotation and solves the translation again with
//! it, which removes the error the non-orthogonal linear rotation leaves in the joint
//! translation.
//!
//! Because the translation rows `R_X t_B + (I - R_A) t_X = t_A` involve `R_X` linearly, the
//! rotation is observable from pure translations alone (three non-coplanar ones), where every
//! other AX=XB method fails; this module then returns the rotation with a
//! [`HandEyeError::TranslationUnobservable`].

use nalgebra::{
    Cholesky, DMatrix, DVector, Matrix3, Rotation3, SMatrix, SVector, UnitQuaternion, Vector3,
};

use super::{normalize_rotation, sorted_eigen};
use crate::motion::{Motion, axxb_translation};
use crate::{HandEyeError, Pose, Result};

/// Solves `A X = X B` for `X = base_from_cam` by Andreff's linear formulation as OpenCV 5.1
/// does. Unknowns are `z = (vec R_X (row-major), t_X)`; per motion
/// `(I - R_A (x) R_B) vec R_X = 0` and `(I (x) t_B^T) vec R_X + (I - R_A) t_X = t_A`, solved by
/// linear least squares; `R_X` is then scaled to det +1 and orthonormalised (OpenCV's
/// `normalizeRotation`) and `t_X` is taken from the same solve.
///
/// The least squares goes through the 12 x 12 normal equations, accumulated in closed form:
/// the same solution as OpenCV's SVD of the 12 N(N-1)/2 x 12 matrix (to 1e-12 m at N = 1000,
/// `peers/opencv_compare.py`) in O(N^2) time and O(1) memory.
pub fn andreff(motions: &[Motion]) -> Result<Pose> {
    let (rotation, t) = linear_solution(motions)?;
    Ok(Pose::from_parts(
        t.into(),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}

/// `andreff-refit`: the rotation of [`andreff`], then the translation solved again with it from
/// `(R_A - I) t_X = R_X t_B - t_A` (the translation step of Tsai, Park and Horaud).
pub fn andreff_refit(motions: &[Motion]) -> Result<Pose> {
    let (rotation, _) = linear_solution(motions)?;
    let t = axxb_translation(motions, &rotation)?;
    Ok(Pose::from_parts(
        t.into(),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}

/// The joint linear solve: the orthonormalised rotation and the joint translation.
fn linear_solution(motions: &[Motion]) -> Result<(Rotation3<f64>, Vector3<f64>)> {
    if motions.is_empty() {
        return Err(HandEyeError::TooFewStations {
            what: "motions (station pairs)",
            got: 0,
            need: 2,
        });
    }
    // Blocks of the normal equations. With K = R_A (x) R_B, C = I - R_A and
    // D = I (x) t_B^T: the rotation rows give (I - K)^T (I - K) = 2 I - K - K^T; the
    // translation rows give D^T D = I (x) t_B t_B^T, D^T C = C (x) t_B, C^T C, and on the right
    // D^T t_A = t_A (x) t_B and C^T t_A.
    let mut kron_sum = SMatrix::<f64, 9, 9>::zeros();
    let mut tbtb = Matrix3::zeros();
    let mut cross = SMatrix::<f64, 9, 3>::zeros();
    let mut ctc = Matrix3::zeros();
    let mut rhs_r = SVector::<f64, 9>::zeros();
    let mut rhs_t = Vector3::zeros();
    for m in motions {
        let ra = m.base.rotation.to_rotation_matrix().into_inner();
        let rb = m.cam.rotation.to_rotation_matrix().into_inner();
        let c = Matrix3::identity() - ra;
        let ta = m.base.translation.vector;
        let tb = m.cam.translation.vector;
        kron_sum += ra.kronecker(&rb);
        tbtb += tb * tb.transpose();
        cross += c.kronecker(&tb);
        ctc += c.transpose() * c;
        rhs_r += ta.kronecker(&tb);
        rhs_t += c.transpose() * ta;
    }
    let mut gram = SMatrix::<f64, 12, 12>::zeros();
    gram.fixed_view_mut::<9, 9>(0, 0).copy_from(
        &(SMatrix::<f64, 9, 9>::identity() * (2.0 * motions.len() as f64)
            - kron_sum
            - kron_sum.transpose()
            + Matrix3::identity().kronecker(&tbtb)),
    );
    gram.fixed_view_mut::<9, 3>(0, 9).copy_from(&cross);
    gram.fixed_view_mut::<3, 9>(9, 0)
        .copy_from(&cross.transpose());
    gram.fixed_view_mut::<3, 3>(9, 9).copy_from(&ctc);
    let mut rhs = SVector::<f64, 12>::zeros();
    rhs.fixed_rows_mut::<9>(0).copy_from(&rhs_r);
    rhs.fixed_rows_mut::<3>(9).copy_from(&rhs_t);

    // Fast path: a well-conditioned system is solved by Cholesky.
    if let Some(chol) = Cholesky::new(gram) {
        let diag = chol.l_dirty().diagonal();
        if diag.min().powi(2) > 1e-9 * diag.max().powi(2) {
            let z = chol.solve(&rhs);
            return Ok((rotation_of(&z)?, z.fixed_rows::<3>(9).into_owned()));
        }
    }
    // Otherwise find out what the null space leaves undetermined.
    let (values, vectors) = sorted_eigen(DMatrix::from_column_slice(12, 12, gram.as_slice()));
    let max = values[11];
    if !(max > 0.0) {
        return Err(HandEyeError::Degenerate {
            reason: "Andreff: the motions carry no information".into(),
        });
    }
    let tol = 1e-10 * max;
    let rhs = DVector::from_column_slice(rhs.as_slice());
    let mut z = SVector::<f64, 12>::zeros();
    let mut rotation_free = false;
    let mut translation_free = false;
    for k in 0..12 {
        let v = vectors.column(k);
        if values[k] > tol {
            z += SVector::<f64, 12>::from_iterator(v.iter().copied()) * (v.dot(&rhs) / values[k]);
        } else {
            rotation_free |= v.rows(0, 9).norm() > 1e-6;
            translation_free |= v.rows(9, 3).norm() > 1e-6;
        }
    }
    if rotation_free {
        return Err(HandEyeError::Degenerate {
            reason: "Andreff: the rotation is not determined (need rotations about two \
                     non-parallel axes or three non-coplanar translations)"
                .into(),
        });
    }
    let rotation = rotation_of(&z)?;
    if translation_free {
        return Err(HandEyeError::TranslationUnobservable {
            base_from_cam_rotation: rotation,
            reason: "Andreff: the translation needs rotations about two non-parallel axes".into(),
        });
    }
    Ok((rotation, z.fixed_rows::<3>(9).into_owned()))
}

/// `R_X` from the first nine unknowns (row-major, as OpenCV reshapes them), normalised.
fn rotation_of(z: &SVector<f64, 12>) -> Result<Rotation3<f64>> {
    normalize_rotation(
        &Matrix3::from_row_slice(&z.as_slice()[0..9]),
        "Andreff rotation",
    )
}
