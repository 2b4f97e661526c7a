//! Shiu & Ahmad (1989), "Calibration of wrist-mounted robotic sensors by solving homogeneous
//! transform equations of the form AX=XB", IEEE T-RA 5(1).
//!
//! Each motion fixes `R_X` up to a rotation `beta_m` about the axis `k_A` of its flange-side
//! motion (`k_A = R_X k_B` with `k_B` the board motion's axis): `R_X = Rot(k_A, beta_m) R_0,m` with `R_0,m k_B = k_A`, which is affine in
//! `(cos beta_m, sin beta_m)`:
//!
//! ```text
//! R_X = k k^T R_0 + cos(beta) (I - k k^T) R_0 + sin(beta) [k]x R_0
//! ```
//!
//! Equating the candidates of all motions is one linear system in the `(cos, sin)` pairs. This
//! implementation carries the nine entries of `R_X` as explicit unknowns next to the pairs (the
//! same constraint set as equating the motions pairwise) and eliminates each pair in closed form:
//! the two basis matrices of a motion are orthogonal with squared norm 2, so its projector is
//! `(p p^T + q q^T) / 2`, and the reduced 9x9 system stays small for any number of motions.

use nalgebra::{Cholesky, Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

use crate::geometry::{nearest_rotation, skew};
use crate::motion::{Motion, axxb_translation};
use crate::{HandEyeError, Pose, Result};

/// A rotation taking the unit vector `from` onto the unit vector `to` (the particular solution
/// `R_0` of one motion).
fn rotation_between(from: &Vector3<f64>, to: &Vector3<f64>) -> Matrix3<f64> {
    let c = from.dot(to);
    let axis = from.cross(to);
    let s = axis.norm();
    if s < 1e-12 {
        if c > 0.0 {
            return Matrix3::identity();
        }
        // Opposite vectors: half a turn about any perpendicular axis.
        let helper = if from.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let k = from.cross(&helper).normalize();
        return Matrix3::identity() * -1.0 + k * k.transpose() * 2.0;
    }
    let k = axis / s;
    Matrix3::identity() * c + skew(&k) * s + k * k.transpose() * (1.0 - c)
}

/// Unit axis of a pose's rotation for its angle in [0, pi], and `|w| = cos(angle / 2)`; `None`
/// for the identity.
fn axis_w(pose: &Pose) -> Option<(Vector3<f64>, f64)> {
    let q = pose.rotation.quaternion();
    let v = if q.w < 0.0 { -q.imag() } else { q.imag() };
    let sin_half = v.norm();
    (sin_half > 0.0).then(|| (v / sin_half, q.w.abs()))
}

/// Solves `A X = X B` for `X = base_from_cam` by Shiu-Ahmad; motions rotating by less than
/// `min_rotation_rad` carry no axis and are skipped in the rotation step. OpenCV has no
/// Shiu-Ahmad; `peers/shiu_ahmad.py` is an independent implementation of the same estimator
/// (the unreduced system solved densely) that `fixtures/opencv-noisy` checks this one against.
pub fn shiu_ahmad(motions: &[Motion], min_rotation_rad: f64) -> Result<Pose> {
    // Sum of the projectors onto span(p_m, q_m); the reduced system is
    // (n I - projectors) vec R_X = sum f_m, since f_m is orthogonal to p_m and q_m.
    let mut projectors = SMatrix::<f64, 9, 9>::zeros();
    let mut rhs = SVector::<f64, 9>::zeros();
    let mut used = 0usize;
    let w_threshold = (0.5 * min_rotation_rad).cos();
    for m in motions {
        // Axes of the angles in [0, pi] (w >= 0), so that k_A = R_X k_B for paired motions.
        let (Some((ka, w)), Some((kb, _))) = (axis_w(&m.base), axis_w(&m.cam)) else {
            continue;
        };
        if w > w_threshold {
            continue;
        }
        let r0 = rotation_between(&kb, &ka);
        let kk = ka * ka.transpose();
        let fixed = kk * r0;
        let p = r0 - fixed;
        let q = skew(&ka) * r0;
        let mut basis = SMatrix::<f64, 9, 2>::zeros();
        basis.column_mut(0).copy_from_slice(p.as_slice());
        basis.column_mut(1).copy_from_slice(q.as_slice());
        projectors += basis * basis.transpose();
        rhs += SVector::<f64, 9>::from_column_slice(fixed.as_slice());
        used += 1;
    }
    if used < 2 {
        return Err(HandEyeError::TooFewStations {
            what: "rotational motions",
            got: used,
            need: 2,
        });
    }
    let normal = SMatrix::<f64, 9, 9>::identity() * used as f64 - projectors * 0.5;
    let degenerate = || HandEyeError::Degenerate {
        reason: "Shiu-Ahmad: the (cos, sin) system is rank deficient (rotation axes are \
                 parallel)"
            .into(),
    };
    let chol = Cholesky::new(normal).ok_or_else(degenerate)?;
    let diag = chol.l_dirty().diagonal();
    if diag.min().powi(2) <= 1e-10 * diag.max().powi(2) {
        return Err(degenerate());
    }
    let x = chol.solve(&rhs);
    let rotation = nearest_rotation(&Matrix3::from_column_slice(x.as_slice()), "Shiu-Ahmad R_X")?;
    let t = axxb_translation(motions, &rotation)?;
    Ok(Pose::from_parts(
        t.into(),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}
