//! Li, Wang & Wu (2010), "Simultaneous robot-world and hand-eye calibration using
//! dual-quaternions and Kronecker product", Int. J. Phys. Sci. 5(10): AX=YB on absolute poses
//! as one linear system in both rotations and both translations.

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, UnitQuaternion, Vector3};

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
    let mut gram = SMatrix::<f64, 24, 24>::zeros();
    let mut rhs = SMatrix::<f64, 24, 1>::zeros();
    let eye = Matrix3::identity();
    for p in pairs {
        let ra = p
            .base_from_flange
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let rb = p.cam_from_target.rotation.to_rotation_matrix().into_inner();
        let ta = p.base_from_flange.translation.vector;
        let tb = p.cam_from_target.translation.vector;
        let mut rows = SMatrix::<f64, 12, 24>::zeros();
        rows.fixed_view_mut::<9, 9>(0, 0)
            .copy_from(&eye.kronecker(&ra));
        rows.fixed_view_mut::<9, 9>(0, 9)
            .copy_from(&-(rb.transpose().kronecker(&eye)));
        for k in 0..3 {
            rows.fixed_view_mut::<3, 3>(9, 9 + 3 * k)
                .copy_from(&(eye * -tb[k]));
        }
        rows.fixed_view_mut::<3, 3>(9, 18).copy_from(&ra);
        rows.fixed_view_mut::<3, 3>(9, 21).copy_from(&-eye);
        gram += rows.transpose() * rows;
        let mut b = SMatrix::<f64, 12, 1>::zeros();
        b.fixed_rows_mut::<3>(9).copy_from(&-ta);
        rhs += rows.transpose() * b;
    }
    let z = super::solve_checked(
        DMatrix::from_column_slice(24, 24, gram.as_slice()),
        DVector::from_column_slice(rhs.as_slice()),
        "Li linear system",
    )?;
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
