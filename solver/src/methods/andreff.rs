//! Andreff, Horaud & Espiau (2001), "Robot hand-eye calibration using structure-from-motion",
//! IJRR 20(3): one linear system in `vec(R_X)` and `t_X` built with Kronecker products.
//!
//! Because the translation rows `R_X t_B - (R_A - I) t_X = t_A` involve `R_X` linearly, the
//! rotation is observable from pure translations alone (three non-coplanar ones), where every
//! other AX=XB method fails; this module then returns the rotation with a
//! [`HandEyeError::TranslationUnobservable`].

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, UnitQuaternion};

use super::{rotation_from_vec9, sorted_eigen};
use crate::motion::{Motion, axxb_translation};
use crate::{HandEyeError, Pose, Result};

/// Solves `A X = X B` for `X = cam_from_base` by Andreff's linear formulation. Unknowns are
/// `z = (vec R_X (column-major), t_X)`; per motion
/// `(I (x) R_A - R_B^T (x) I) vec R_X = 0` and `(R_A - I) t_X - (t_B^T (x) I) vec R_X = -t_A`.
/// The rotation is orthonormalised after the linear solve and the translation re-solved with it.
pub fn andreff(motions: &[Motion]) -> Result<Pose> {
    if motions.is_empty() {
        return Err(HandEyeError::TooFewStations {
            what: "motions (station pairs)",
            got: 0,
            need: 2,
        });
    }
    let mut gram = SMatrix::<f64, 12, 12>::zeros();
    let mut rhs = SMatrix::<f64, 12, 1>::zeros();
    let mut kron_sum = SMatrix::<f64, 9, 9>::zeros();
    for m in motions {
        let ra = m.cam.rotation.to_rotation_matrix().into_inner();
        let rb = m.base.rotation.to_rotation_matrix().into_inner();
        // Gram of the rotation rows: 2 I - K - K^T with K = R_B (x) R_A.
        kron_sum += rb.kronecker(&ra);
        let tb = m.base.translation.vector;
        let ta = m.cam.translation.vector;
        let mut d = SMatrix::<f64, 3, 12>::zeros();
        for k in 0..3 {
            d.fixed_view_mut::<3, 3>(0, 3 * k)
                .copy_from(&(Matrix3::identity() * -tb[k]));
        }
        d.fixed_view_mut::<3, 3>(0, 9)
            .copy_from(&(ra - Matrix3::identity()));
        gram += d.transpose() * d;
        rhs += d.transpose() * (-ta);
    }
    let rot_gram = SMatrix::<f64, 9, 9>::identity() * (2.0 * motions.len() as f64)
        - kron_sum
        - kron_sum.transpose();
    let mut top = gram.fixed_view_mut::<9, 9>(0, 0);
    top += rot_gram;

    let (values, vectors) = sorted_eigen(DMatrix::from_column_slice(12, 12, gram.as_slice()));
    let max = values[11];
    if !(max > 0.0) {
        return Err(HandEyeError::Degenerate {
            reason: "Andreff: the motions carry no information".into(),
        });
    }
    let tol = 1e-10 * max;
    let rhs = DVector::from_column_slice(rhs.as_slice());
    let mut z = DVector::zeros(12);
    let mut rotation_free = false;
    let mut translation_free = false;
    for k in 0..12 {
        let v = vectors.column(k);
        if values[k] > tol {
            z += v * (v.dot(&rhs) / values[k]);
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
    let rotation = rotation_from_vec9(&z.as_slice()[0..9], "Andreff rotation")?;
    if translation_free {
        return Err(HandEyeError::TranslationUnobservable {
            base_from_cam_rotation: rotation.inverse(),
            reason: "Andreff: the translation needs rotations about two non-parallel axes".into(),
        });
    }
    // As in OpenCV, the translation is solved again with the orthonormalised rotation: the
    // joint linear estimate absorbs the rotation's non-orthogonality and is far noisier.
    let t = axxb_translation(motions, &rotation)?;
    Ok(Pose::from_parts(
        t.into(),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}
