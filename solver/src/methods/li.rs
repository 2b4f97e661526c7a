//! Li, Wang & Wu (2010), "Simultaneous robot-world and hand-eye calibration using
//! dual-quaternions and Kronecker product", Int. J. Phys. Sci. 5(10): AX=YB on absolute poses
//! as one linear system in both rotations and both translations.
//!
//! [`li`] is OpenCV 5.1's `CALIB_ROBOT_WORLD_HAND_EYE_LI`, answer for answer: both rotations are
//! orthonormalised after the linear solve and the translations are the linear solve's.
//! [`li_refit`] (`li-refit`) keeps those rotations and solves the translations again with them
//! (Shah's translation step), which removes the error the non-orthogonal linear rotations leave
//! in the joint translations.

use nalgebra::{Matrix3, Rotation3, SMatrix, Vector3};

use super::normalize_rotation;
use super::shah::{from_world_and_camera, translations_given};
use crate::{HandEyeError, HandEyeTransforms, PosePair, Result};

/// Solves `B_i W = C A_i` (`A_i = base_from_flange_i`, `B_i = cam_from_target_i`,
/// `W = target_from_flange`, `C = cam_from_base`, the unknowns of OpenCV's
/// `calibrateRobotWorldHandEye`) by Li's Kronecker formulation as OpenCV 5.1 does, and returns
/// the inverses.
///
/// Unknowns `z = (vec R_W, vec R_C, t_W, t_C)` (row-major vecs, as OpenCV reshapes them); per
/// station `(R_B (x) I) vec R_W - (I (x) R_A^T) vec R_C = 0` and
/// `(I (x) t_A^T) vec R_C - R_B t_W + t_C = t_B`, solved by linear least squares (its 24 x 24
/// normal equations); both rotations are then scaled to det +1 and orthonormalised.
pub fn li(pairs: &[PosePair]) -> Result<HandEyeTransforms> {
    let (r_w, r_c, z) = linear_solution(pairs)?;
    let t_w = Vector3::new(z[18], z[19], z[20]);
    let t_c = Vector3::new(z[21], z[22], z[23]);
    Ok(from_world_and_camera(&r_w, &t_w, &r_c, &t_c))
}

/// `li-refit`: the rotations of [`li`], then the translations solved again with `R_C` from
/// `-R_B t_W + t_C = t_B - R_C t_A`.
pub fn li_refit(pairs: &[PosePair]) -> Result<HandEyeTransforms> {
    let (r_w, r_c, _) = linear_solution(pairs)?;
    let (t_w, t_c) = translations_given(pairs, &r_c, "Li translation system")?;
    Ok(from_world_and_camera(&r_w, &t_w, &r_c, &t_c))
}

/// The joint linear solve: `R_W`, `R_C` orthonormalised, and the raw 24 unknowns.
fn linear_solution(
    pairs: &[PosePair],
) -> Result<(Rotation3<f64>, Rotation3<f64>, SMatrix<f64, 24, 1>)> {
    if pairs.len() < 3 {
        return Err(HandEyeError::TooFewStations {
            what: "stations",
            got: pairs.len(),
            need: 3,
        });
    }
    // The normal equations in closed form. With the rotation rows
    // r1 = [R_B (x) I, -(I (x) R_A^T), 0, 0] and the translation rows
    // r2 = [0, I (x) t_A^T, -R_B, I] (right-hand side t_B) per station:
    // r1^T r1 = [[I, -(R_B^T (x) R_A^T)], [., I]] on (vec R_W, vec R_C), and r2^T r2 adds
    // I (x) t_A t_A^T to the (R_C, R_C) block, -(R_B (x) t_A) and I (x) t_A to (R_C, t_W) and
    // (R_C, t_C), I, -R_B^T, I to (t_W, t_W), (t_W, t_C), (t_C, t_C); the right-hand side is
    // (0, t_B (x) t_A, -R_B^T t_B, t_B).
    let eye = Matrix3::identity();
    let n = pairs.len() as f64;
    let mut wc = SMatrix::<f64, 9, 9>::zeros();
    let mut tata = Matrix3::zeros();
    let mut c_tw = SMatrix::<f64, 9, 3>::zeros();
    let mut sum_ta = Vector3::zeros();
    let mut sum_rb_t = Matrix3::zeros();
    let mut rhs_c = SMatrix::<f64, 9, 1>::zeros();
    let mut rhs_tw = Vector3::zeros();
    let mut sum_tb = Vector3::zeros();
    for p in pairs {
        let ra = p
            .base_from_flange
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let rb = p.cam_from_target.rotation.to_rotation_matrix().into_inner();
        let ta = p.base_from_flange.translation.vector;
        let tb = p.cam_from_target.translation.vector;
        wc -= rb.transpose().kronecker(&ra.transpose());
        tata += ta * ta.transpose();
        c_tw -= rb.kronecker(&ta);
        sum_ta += ta;
        sum_rb_t += rb.transpose();
        rhs_c += tb.kronecker(&ta);
        rhs_tw -= rb.tr_mul(&tb);
        sum_tb += tb;
    }
    let mut gram = SMatrix::<f64, 24, 24>::zeros();
    gram.fixed_view_mut::<9, 9>(0, 0)
        .copy_from(&(SMatrix::<f64, 9, 9>::identity() * n));
    gram.fixed_view_mut::<9, 9>(0, 9).copy_from(&wc);
    gram.fixed_view_mut::<9, 9>(9, 9)
        .copy_from(&(SMatrix::<f64, 9, 9>::identity() * n + eye.kronecker(&tata)));
    gram.fixed_view_mut::<9, 3>(9, 18).copy_from(&c_tw);
    gram.fixed_view_mut::<9, 3>(9, 21)
        .copy_from(&eye.kronecker(&sum_ta));
    gram.fixed_view_mut::<3, 3>(18, 18).copy_from(&(eye * n));
    gram.fixed_view_mut::<3, 3>(18, 21).copy_from(&-sum_rb_t);
    gram.fixed_view_mut::<3, 3>(21, 21).copy_from(&(eye * n));
    gram.fill_lower_triangle_with_upper_triangle();
    let mut rhs = SMatrix::<f64, 24, 1>::zeros();
    rhs.fixed_rows_mut::<9>(9).copy_from(&rhs_c);
    rhs.fixed_rows_mut::<3>(18).copy_from(&rhs_tw);
    rhs.fixed_rows_mut::<3>(21).copy_from(&sum_tb);
    let z = super::solve_spd_fast(gram, rhs, "Li linear system")?;
    let r_w = normalize_rotation(
        &Matrix3::from_row_slice(&z.as_slice()[0..9]),
        "Li R_target_flange",
    )?;
    let r_c = normalize_rotation(
        &Matrix3::from_row_slice(&z.as_slice()[9..18]),
        "Li R_cam_base",
    )?;
    Ok((r_w, r_c, z))
}
