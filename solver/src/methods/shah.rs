//! Shah (2013), "Solving the robot-world/hand-eye calibration problem using the Kronecker
//! product", J. Mechanisms Robotics 5(3): AX=YB on absolute poses. This is OpenCV 5.1's
//! `CALIB_ROBOT_WORLD_HAND_EYE_SHAH`, answer for answer.

use nalgebra::{Matrix3, Matrix6, SMatrix, UnitQuaternion, Vector3, Vector6};

use super::normalize_rotation;
use crate::{HandEyeError, HandEyeTransforms, Pose, PosePair, Result};

/// Solves `B_i W = C A_i` with `A_i = base_from_flange_i`, `B_i = cam_from_target_i` for
/// `W = target_from_flange` and `C = cam_from_base`, the unknowns OpenCV's
/// `calibrateRobotWorldHandEye` solves for (`base2world` and `gripper2cam` when it is given the
/// board poses as `world2cam` and the robot poses as `base2gripper`), and returns their inverses.
///
/// Rotation: `vec R_C = (R_A (x) R_B) vec R_W` (column-major vecs) for every station, so
/// `T = sum R_A (x) R_B` reaches its largest possible singular value N on `vec R_W`, with
/// `vec R_C` as the left singular vector; both are scaled to det +1 and orthonormalised.
/// Translation: least squares on `-R_B t_W + t_C = t_B - R_C t_A`.
pub fn shah(pairs: &[PosePair]) -> Result<HandEyeTransforms> {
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
        t += ra.kronecker(&rb);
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
    // The largest singular value is N (every term maps vec R_W onto vec R_C); a second one as
    // large means the maximiser is not unique.
    if second >= (1.0 - 1e-10) * s[i1] {
        return Err(HandEyeError::Degenerate {
            reason: "Shah: the leading singular value of the Kronecker sum is repeated; \
                     rotations about fewer than two non-parallel axes"
                .into(),
        });
    }
    let r_c = normalize_rotation(
        &Matrix3::from_column_slice(u.column(i1).as_slice()),
        "Shah R_cam_base",
    )?;
    let r_w = normalize_rotation(
        &Matrix3::from_column_slice(v_t.row(i1).transpose().as_slice()),
        "Shah R_target_flange",
    )?;
    let (t_w, t_c) = translations_given(pairs, &r_c, "Shah translation system")?;
    Ok(from_world_and_camera(&r_w, &t_w, &r_c, &t_c))
}

/// The translation step of Shah's method given `R_C` (OpenCV's, used by `li-refit` too): least
/// squares on `-R_B t_W + t_C = t_B - R_C t_A` over the stations; returns `(t_W, t_C)`.
pub(crate) fn translations_given(
    pairs: &[PosePair],
    r_c: &nalgebra::Rotation3<f64>,
    what: &str,
) -> Result<(Vector3<f64>, Vector3<f64>)> {
    let mut normal = Matrix6::zeros();
    let mut rhs = Vector6::zeros();
    for p in pairs {
        let rb = p.cam_from_target.rotation.to_rotation_matrix().into_inner();
        let b = p.cam_from_target.translation.vector - r_c * p.base_from_flange.translation.vector;
        let mut row = SMatrix::<f64, 3, 6>::zeros();
        row.fixed_view_mut::<3, 3>(0, 0).copy_from(&-rb);
        row.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        normal += row.transpose() * row;
        rhs += row.transpose() * b;
    }
    let z = super::solve_spd_fast(normal, rhs, what)?;
    Ok((
        Vector3::new(z[0], z[1], z[2]),
        Vector3::new(z[3], z[4], z[5]),
    ))
}

/// The hand-eye transforms from `W = target_from_flange` and `C = cam_from_base`.
pub(crate) fn from_world_and_camera(
    r_w: &nalgebra::Rotation3<f64>,
    t_w: &Vector3<f64>,
    r_c: &nalgebra::Rotation3<f64>,
    t_c: &Vector3<f64>,
) -> HandEyeTransforms {
    let target_from_flange =
        Pose::from_parts((*t_w).into(), UnitQuaternion::from_rotation_matrix(r_w));
    let cam_from_base = Pose::from_parts((*t_c).into(), UnitQuaternion::from_rotation_matrix(r_c));
    HandEyeTransforms {
        base_from_cam: cam_from_base.inverse(),
        flange_from_target: target_from_flange.inverse(),
    }
}
