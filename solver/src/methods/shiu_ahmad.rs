//! Shiu & Ahmad (1989), "Calibration of wrist-mounted robotic sensors by solving homogeneous
//! transform equations of the form AX=XB", IEEE T-RA 5(1).
//!
//! Each motion fixes `R_X` up to a rotation `beta_m` about the axis `k_A` of its camera-side
//! motion: `R_X = Rot(k_A, beta_m) R_0,m` with `R_0,m k_B = k_A`, which is affine in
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

use nalgebra::{Matrix3, SMatrix, SVector, SymmetricEigen, UnitQuaternion, Vector3};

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

/// Solves `A X = X B` for `X = cam_from_base` by Shiu-Ahmad; motions rotating by less than
/// `min_rotation_rad` carry no axis and are skipped in the rotation step.
pub fn shiu_ahmad(motions: &[Motion], min_rotation_rad: f64) -> Result<Pose> {
    let mut normal = SMatrix::<f64, 9, 9>::zeros();
    let mut rhs = SVector::<f64, 9>::zeros();
    let mut used = 0usize;
    for m in motions {
        let (Some(ka), Some(kb)) = (m.cam.rotation.axis(), m.base.rotation.axis()) else {
            continue;
        };
        if m.base.rotation.angle() < min_rotation_rad {
            continue;
        }
        // nalgebra's axes belong to angles in [0, pi], so k_A = R_X k_B for paired motions.
        let (ka, kb) = (ka.into_inner(), kb.into_inner());
        let r0 = rotation_between(&kb, &ka);
        let kk = ka * ka.transpose();
        let fixed = kk * r0;
        let p = (Matrix3::identity() - kk) * r0;
        let q = skew(&ka) * r0;
        let p = SVector::<f64, 9>::from_column_slice(p.as_slice());
        let q = SVector::<f64, 9>::from_column_slice(q.as_slice());
        let fixed = SVector::<f64, 9>::from_column_slice(fixed.as_slice());
        // (I - P_m) with P_m the projector onto span(p, q).
        let residual_projector =
            SMatrix::<f64, 9, 9>::identity() - (p * p.transpose() + q * q.transpose()) * 0.5;
        normal += residual_projector;
        rhs += residual_projector * fixed;
        used += 1;
    }
    if used < 2 {
        return Err(HandEyeError::TooFewStations {
            what: "rotational motions",
            got: used,
            need: 2,
        });
    }
    let eig = SymmetricEigen::new(normal);
    let max = eig.eigenvalues.max();
    if eig.eigenvalues.min() <= 1e-10 * max {
        return Err(HandEyeError::Degenerate {
            reason: "Shiu-Ahmad: the (cos, sin) system is rank deficient (rotation axes are \
                     parallel)"
                .into(),
        });
    }
    let mut x = SVector::<f64, 9>::zeros();
    for k in 0..9 {
        let v = eig.eigenvectors.column(k);
        x += v * (v.dot(&rhs) / eig.eigenvalues[k]);
    }
    let rotation = nearest_rotation(&Matrix3::from_column_slice(x.as_slice()), "Shiu-Ahmad R_X")?;
    let t = axxb_translation(motions, &rotation)?;
    Ok(Pose::from_parts(
        t.into(),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}
