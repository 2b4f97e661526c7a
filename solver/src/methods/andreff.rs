//! Andreff, Horaud & Espiau (2001), "Robot hand-eye calibration using structure-from-motion",
//! IJRR 20(3): one linear system in `vec(R_X)` and `t_X` built with Kronecker products.
//!
//! Because the translation rows `R_X t_B - (R_A - I) t_X = t_A` involve `R_X` linearly, the
//! rotation is observable from pure translations alone (three non-coplanar ones), where every
//! other AX=XB method fails; this module then returns the rotation with a
//! [`HandEyeError::TranslationUnobservable`].

use nalgebra::{Cholesky, DMatrix, DVector, Matrix3, Rotation3, SMatrix, UnitQuaternion, Vector3};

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
    // Blocks of the normal equations, accumulated in closed form: with
    // D = [-(t_B^T (x) I), R_A - I] the translation rows contribute
    // D^T D = [[(t_B t_B^T) (x) I, -t_B (x) (R_A - I)], [., (R_A - I)^T (R_A - I)]] and
    // D^T (-t_A) = [t_B (x) t_A, -(R_A - I)^T t_A]; the rotation rows contribute
    // 2 I - K - K^T with K = R_B (x) R_A.
    let mut kron_sum = SMatrix::<f64, 9, 9>::zeros();
    let mut tbtb = Matrix3::zeros();
    let mut cross = SMatrix::<f64, 9, 3>::zeros();
    let mut ctc = Matrix3::zeros();
    let mut rhs_r = SMatrix::<f64, 9, 1>::zeros();
    let mut rhs_t = Vector3::zeros();
    for m in motions {
        let ra = m.cam.rotation.to_rotation_matrix().into_inner();
        let rb = m.base.rotation.to_rotation_matrix().into_inner();
        let c = ra - Matrix3::identity();
        let tb = m.base.translation.vector;
        let ta = m.cam.translation.vector;
        kron_sum += rb.kronecker(&ra);
        tbtb += tb * tb.transpose();
        cross -= tb.kronecker(&c);
        ctc += c.transpose() * c;
        rhs_r += tb.kronecker(&ta);
        rhs_t -= c.transpose() * ta;
    }
    let mut gram = SMatrix::<f64, 12, 12>::zeros();
    gram.fixed_view_mut::<9, 9>(0, 0).copy_from(
        &(SMatrix::<f64, 9, 9>::identity() * (2.0 * motions.len() as f64)
            - kron_sum
            - kron_sum.transpose()
            + tbtb.kronecker(&Matrix3::identity())),
    );
    gram.fixed_view_mut::<9, 3>(0, 9).copy_from(&cross);
    gram.fixed_view_mut::<3, 9>(9, 0)
        .copy_from(&cross.transpose());
    gram.fixed_view_mut::<3, 3>(9, 9).copy_from(&ctc);
    let mut rhs = SMatrix::<f64, 12, 1>::zeros();
    rhs.fixed_rows_mut::<9>(0).copy_from(&rhs_r);
    rhs.fixed_rows_mut::<3>(9).copy_from(&rhs_t);

    // Fast path: a well-conditioned system is solved by Cholesky.
    if let Some(chol) = Cholesky::new(gram) {
        let diag = chol.l_dirty().diagonal();
        if diag.min().powi(2) > 1e-9 * diag.max().powi(2) {
            let z = chol.solve(&rhs);
            let rotation = rotation_from_vec9(&z.as_slice()[0..9], "Andreff rotation")?;
            return finish(motions, rotation);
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
    finish(motions, rotation)
}

/// As in OpenCV, the translation is solved again with the orthonormalised rotation: the joint
/// linear estimate absorbs the rotation's non-orthogonality and is far noisier.
fn finish(motions: &[Motion], rotation: Rotation3<f64>) -> Result<Pose> {
    let t = axxb_translation(motions, &rotation)?;
    Ok(Pose::from_parts(
        t.into(),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}
