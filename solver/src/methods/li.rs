//! Li, Wang & Wu (2010), "Simultaneous robot-world and hand-eye calibration using
//! dual-quaternions and Kronecker product", Int. J. Phys. Sci. 5(10): AX=YB on absolute poses
//! as one linear system in both rotations and both translations.

use nalgebra::{Matrix3, SMatrix, UnitQuaternion, Vector3};

use super::rotation_from_vec9;
use crate::{HandEyeError, Pose, PosePair, Result};

/// Solves `A_i X = Y B_i` (`A_i = base_from_flange_i`, `B_i = cam_from_target_i`,
/// `X = flange_from_target`, `Y = base_from_cam`) by Li's Kronecker formulation; returns `(X, Y)`.
///
/// Unknowns `z = (vec R_X, vec R_Y, t_X, t_Y)` (column-major vecs); per station
/// `(I (x) R_A) vec R_X - (R_B^T (x) I) vec R_Y = 0` and
/// `R_A t_X - (t_B^T (x) I) vec R_Y - t_Y = -t_A`, solved by linear least squares; both
/// rotations are then scaled to det +1 and orthonormalised.
pub fn li(pairs: &[PosePair]) -> Result<(Pose, Pose)> {
    if pairs.len() < 3 {
        return Err(HandEyeError::TooFewStations {
            what: "stations",
            got: pairs.len(),
            need: 3,
        });
    }
    // The normal equations in closed form. With the rotation rows
    // r1 = [I (x) R_A, -(R_B^T (x) I), 0, 0] and the translation rows
    // r2 = [0, -(t_B^T (x) I), R_A, -I] (right-hand side -t_A) per station:
    // r1^T r1 = [[I, -(R_B^T (x) R_A^T)], [., I]] on (vec R_X, vec R_Y), and r2^T r2 adds
    // (t_B t_B^T) (x) I to the (R_Y, R_Y) block, -(t_B (x) R_A) and t_B (x) I to (R_Y, t_X) and
    // (R_Y, t_Y), I, -R_A^T, I to (t_X, t_X), (t_X, t_Y), (t_Y, t_Y).
    let eye = Matrix3::identity();
    let n = pairs.len() as f64;
    let mut xy = SMatrix::<f64, 9, 9>::zeros();
    let mut tbtb = Matrix3::zeros();
    let mut y_tx = SMatrix::<f64, 9, 3>::zeros();
    let mut sum_tb = Vector3::zeros();
    let mut sum_ra_t = Matrix3::zeros();
    let mut rhs_y = SMatrix::<f64, 9, 1>::zeros();
    let mut rhs_tx = Vector3::zeros();
    let mut sum_ta = Vector3::zeros();
    for p in pairs {
        let ra = p
            .base_from_flange
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let rb = p.cam_from_target.rotation.to_rotation_matrix().into_inner();
        let ta = p.base_from_flange.translation.vector;
        let tb = p.cam_from_target.translation.vector;
        xy -= rb.transpose().kronecker(&ra.transpose());
        tbtb += tb * tb.transpose();
        y_tx -= tb.kronecker(&ra);
        sum_tb += tb;
        sum_ra_t += ra.transpose();
        rhs_y += tb.kronecker(&ta);
        rhs_tx -= ra.tr_mul(&ta);
        sum_ta += ta;
    }
    let mut gram = SMatrix::<f64, 24, 24>::zeros();
    gram.fixed_view_mut::<9, 9>(0, 0)
        .copy_from(&(SMatrix::<f64, 9, 9>::identity() * n));
    gram.fixed_view_mut::<9, 9>(0, 9).copy_from(&xy);
    gram.fixed_view_mut::<9, 9>(9, 9)
        .copy_from(&(SMatrix::<f64, 9, 9>::identity() * n + tbtb.kronecker(&eye)));
    gram.fixed_view_mut::<9, 3>(9, 18).copy_from(&y_tx);
    gram.fixed_view_mut::<9, 3>(9, 21)
        .copy_from(&sum_tb.kronecker(&eye));
    gram.fixed_view_mut::<3, 3>(18, 18).copy_from(&(eye * n));
    gram.fixed_view_mut::<3, 3>(18, 21).copy_from(&-sum_ra_t);
    gram.fixed_view_mut::<3, 3>(21, 21).copy_from(&(eye * n));
    gram.fill_lower_triangle_with_upper_triangle();
    let mut rhs = SMatrix::<f64, 24, 1>::zeros();
    rhs.fixed_rows_mut::<9>(9).copy_from(&rhs_y);
    rhs.fixed_rows_mut::<3>(18).copy_from(&rhs_tx);
    rhs.fixed_rows_mut::<3>(21).copy_from(&sum_ta);
    let z = super::solve_spd_fast(gram, rhs, "Li linear system")?;
    let rx = rotation_from_vec9(&z.as_slice()[0..9], "Li R_X")?;
    let ry = rotation_from_vec9(&z.as_slice()[9..18], "Li R_Y")?;
    let flange_from_target = Pose::from_parts(
        Vector3::new(z[18], z[19], z[20]).into(),
        UnitQuaternion::from_rotation_matrix(&rx),
    );
    let base_from_cam = Pose::from_parts(
        Vector3::new(z[21], z[22], z[23]).into(),
        UnitQuaternion::from_rotation_matrix(&ry),
    );
    Ok((flange_from_target, base_from_cam))
}
