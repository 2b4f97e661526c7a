//! Shah (2013), "Solving the robot-world/hand-eye calibration problem using the Kronecker
//! product", J. Mechanisms Robotics 5(3): AX=YB on absolute poses.

use nalgebra::{Matrix6, SMatrix, UnitQuaternion, Vector6};

use super::rotation_from_vec9;
use crate::{HandEyeError, Pose, PosePair, Result};

/// Solves `A_i X = Y B_i` with `A_i = base_from_flange_i`, `B_i = cam_from_target_i`,
/// `X = flange_from_target`, `Y = base_from_cam`; returns `(X, Y)`.
///
/// Rotation: `vec R_Y = (R_B (x) R_A) vec R_X` for every station, so `T = sum R_B (x) R_A`
/// reaches its largest possible singular value N on `vec R_X`, with `vec R_Y` as the left
/// singular vector; both are scaled to det +1 and orthonormalised. Translation: least squares on `R_A t_X - t_Y = R_Y t_B - t_A`.
pub fn shah(pairs: &[PosePair]) -> Result<(Pose, Pose)> {
    if pairs.len() < 3 {
        return Err(HandEyeError::TooFewStations {
            what: "stations",
            got: pairs.len(),
            need: 3,
        });
    }
    let mut t = SMatrix::<f64, 9, 9>::zeros();
    for p in pairs {
        let ra = p
            .base_from_flange
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let rb = p.cam_from_target.rotation.to_rotation_matrix().into_inner();
        t += rb.kronecker(&ra);
    }
    let svd = t.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(HandEyeError::Degenerate {
            reason: "Shah: SVD failed".into(),
        });
    };
    let s = &svd.singular_values;
    let (i1, _) = s.argmax();
    let second = s
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != i1)
        .map(|(_, v)| *v)
        .fold(0.0, f64::max);
    // The largest singular value is N (every term maps vec R_X onto vec R_Y); a second one as
    // large means the maximiser is not unique.
    if second >= (1.0 - 1e-10) * s[i1] {
        return Err(HandEyeError::Degenerate {
            reason: "Shah: the leading singular value of the Kronecker sum is repeated; \
                     rotations about fewer than two non-parallel axes"
                .into(),
        });
    }
    let ry = rotation_from_vec9(u.column(i1).as_slice(), "Shah R_Y")?;
    let rx = rotation_from_vec9(v_t.row(i1).transpose().as_slice(), "Shah R_X")?;

    let mut normal = Matrix6::zeros();
    let mut rhs = Vector6::zeros();
    for p in pairs {
        let ra = p
            .base_from_flange
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let b = ry * p.cam_from_target.translation.vector - p.base_from_flange.translation.vector;
        let mut row = SMatrix::<f64, 3, 6>::zeros();
        row.fixed_view_mut::<3, 3>(0, 0).copy_from(&ra);
        row.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&-nalgebra::Matrix3::identity());
        normal += row.transpose() * row;
        rhs += row.transpose() * b;
    }
    let z = super::solve_spd_fast(normal, rhs, "Shah translation system")?;
    let flange_from_target = Pose::from_parts(
        nalgebra::Vector3::new(z[0], z[1], z[2]).into(),
        UnitQuaternion::from_rotation_matrix(&rx),
    );
    let base_from_cam = Pose::from_parts(
        nalgebra::Vector3::new(z[3], z[4], z[5]).into(),
        UnitQuaternion::from_rotation_matrix(&ry),
    );
    Ok((flange_from_target, base_from_cam))
}
