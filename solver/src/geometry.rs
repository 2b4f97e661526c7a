//! Small geometric building blocks shared by the methods: SO(3) projection, Kabsch fits,
//! rotation averaging and input validation.

use nalgebra::{Matrix3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::{HandEyeError, Pose, Result};

/// The cross-product matrix `[v]x`, so that `skew(v) * w == v.cross(&w)`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The rotation nearest to `m` in the Frobenius norm (SVD with the determinant fix, so the result
/// is never a reflection). Fails when `m` is not finite or has rank below 2.
pub fn nearest_rotation(m: &Matrix3<f64>, what: &str) -> Result<Rotation3<f64>> {
    ensure_finite_matrix(m.as_slice(), what)?;
    let svd = m.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(HandEyeError::Degenerate {
            reason: format!("SVD of {what} failed"),
        });
    };
    let s = svd.singular_values;
    let largest = s.max();
    let mut sorted = [s[0], s[1], s[2]];
    sorted.sort_by(|a, b| b.total_cmp(a));
    if !(largest > 0.0) || sorted[1] <= 1e-12 * largest {
        return Err(HandEyeError::Degenerate {
            reason: format!("{what} has rank below 2 (singular values {sorted:?})"),
        });
    }
    let d = (u * v_t).determinant().signum();
    let r = u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * v_t;
    Ok(Rotation3::from_matrix_unchecked(r))
}

/// Rotation `R` minimising `sum |dst_i - R src_i|^2` over paired direction vectors (the Kabsch
/// problem without centring), with the determinant fix. Needs two non-parallel pairs.
pub fn kabsch_rotation(
    pairs: impl IntoIterator<Item = (Vector3<f64>, Vector3<f64>)>,
    what: &str,
) -> Result<Rotation3<f64>> {
    let mut h = Matrix3::zeros();
    for (src, dst) in pairs {
        h += dst * src.transpose();
    }
    nearest_rotation(&h, what)
}

/// Rigid transform `T` minimising `sum |dst_i - T src_i|^2` (Kabsch with centring and the
/// determinant fix). Needs three non-collinear points.
pub fn kabsch_pose(src: &[Point3<f64>], dst: &[Point3<f64>], what: &str) -> Result<Pose> {
    if src.len() != dst.len() {
        return Err(HandEyeError::Degenerate {
            reason: format!(
                "{what}: {} model points but {} measured",
                src.len(),
                dst.len()
            ),
        });
    }
    if src.len() < 3 {
        return Err(HandEyeError::TooFewStations {
            what: "points for a pose fit",
            got: src.len(),
            need: 3,
        });
    }
    let n = src.len() as f64;
    let cs = src.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let cd = dst.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let r = kabsch_rotation(
        src.iter()
            .zip(dst)
            .map(|(s, d)| (s.coords - cs, d.coords - cd)),
        what,
    )?;
    let t = cd - r * cs;
    Ok(Pose::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&r),
    ))
}

/// Chordal L2 mean of rotations: the rotation nearest to their arithmetic mean matrix.
pub fn chordal_mean(rotations: impl IntoIterator<Item = Rotation3<f64>>) -> Result<Rotation3<f64>> {
    let mut sum = Matrix3::zeros();
    let mut count = 0usize;
    for r in rotations {
        sum += r.matrix();
        count += 1;
    }
    if count == 0 {
        return Err(HandEyeError::TooFewStations {
            what: "rotations to average",
            got: 0,
            need: 1,
        });
    }
    nearest_rotation(&sum, "sum of rotations")
}

/// Mean of poses: chordal mean of the rotations, arithmetic mean of the translations.
pub fn mean_pose(poses: &[Pose]) -> Result<Pose> {
    let r = chordal_mean(poses.iter().map(|p| p.rotation.to_rotation_matrix()))?;
    let t = poses
        .iter()
        .fold(Vector3::zeros(), |a, p| a + p.translation.vector)
        / poses.len() as f64;
    Ok(Pose::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&r),
    ))
}

/// Fails with [`HandEyeError::NonFinite`] unless every value is finite.
pub fn ensure_finite_matrix(values: &[f64], what: &str) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(HandEyeError::NonFinite {
            what: what.to_owned(),
        })
    }
}

/// Checks that a pose is finite and that its quaternion has unit norm (within 1e-9).
pub fn validate_pose(pose: &Pose, what: &str) -> Result<()> {
    let q = pose.rotation.quaternion();
    ensure_finite_matrix(&[q.w, q.i, q.j, q.k], what)?;
    ensure_finite_matrix(pose.translation.vector.as_slice(), what)?;
    let norm = q.norm();
    if (norm - 1.0).abs() > 1e-9 {
        return Err(HandEyeError::NotARotation {
            what: format!("{what} (quaternion norm {norm})"),
            deviation: (norm - 1.0).abs(),
            det: norm.powi(6),
        });
    }
    Ok(())
}

/// Builds a pose from a homogeneous 4x4 matrix (rotation block and translation column, metres),
/// rejecting non-finite entries, a bottom row other than (0 0 0 1), and a rotation block that is
/// not orthonormal within `tolerance` or is a reflection.
pub fn pose_from_matrix(m: &Matrix4<f64>, tolerance: f64, what: &str) -> Result<Pose> {
    ensure_finite_matrix(m.as_slice(), what)?;
    let bottom = m.fixed_view::<1, 4>(3, 0);
    if (bottom - nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0)).amax() > tolerance {
        return Err(HandEyeError::NotARotation {
            what: format!("{what} (bottom row is not 0 0 0 1)"),
            deviation: (bottom - nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0)).amax(),
            det: f64::NAN,
        });
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let rotation = checked_rotation(&r, tolerance, what)?;
    let t = Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    Ok(Pose::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ))
}

/// Accepts `r` as a rotation when `R^T R = I` within `tolerance` and `det R > 0`; the result is
/// re-orthonormalised so that later products stay exact.
pub fn checked_rotation(r: &Matrix3<f64>, tolerance: f64, what: &str) -> Result<Rotation3<f64>> {
    ensure_finite_matrix(r.as_slice(), what)?;
    let deviation = (r.transpose() * r - Matrix3::identity()).amax();
    let det = r.determinant();
    if deviation > tolerance || det <= 0.0 {
        return Err(HandEyeError::NotARotation {
            what: what.to_owned(),
            deviation,
            det,
        });
    }
    nearest_rotation(r, what)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rotation_never_returns_a_reflection() {
        let reflection = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let r = nearest_rotation(&reflection, "m").unwrap();
        assert!(r.matrix().determinant() > 0.0);
    }

    #[test]
    fn rank_one_matrix_is_degenerate() {
        let v = Vector3::new(1.0, 2.0, 3.0);
        let m = v * v.transpose();
        assert!(matches!(
            nearest_rotation(&m, "m"),
            Err(HandEyeError::Degenerate { .. })
        ));
    }

    #[test]
    fn reflection_matrix_is_rejected_as_input() {
        let mut m = Matrix4::identity();
        m[(2, 2)] = -1.0;
        assert!(matches!(
            pose_from_matrix(&m, 1e-6, "T"),
            Err(HandEyeError::NotARotation { .. })
        ));
    }
}
