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
    match polar_rotation_by_newton(m) {
        Some(r) => Ok(Rotation3::from_matrix_unchecked(r)),
        None => nearest_rotation_by_svd(m, what),
    }
}

/// [`nearest_rotation`] by the SVD, for every finite `m` (the Newton iteration covers the
/// well-conditioned ones with a positive determinant).
fn nearest_rotation_by_svd(m: &Matrix3<f64>, what: &str) -> Result<Rotation3<f64>> {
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

/// The eigenvalues of a symmetric 3x3 matrix, ascending: by the trigonometric closed form of
/// the characteristic cubic (Smith 1961) where they are well apart, else by nalgebra's QR
/// iteration. The closed form's error grows like `1 / sqrt(1 - r^2)` as two eigenvalues meet
/// (`r = det((m - q I) / p) / 2` reaching +-1); within `|r| < 1 - 1e-3` it stays within about
/// 30 rounding units of `p`, the eigenvalues' spread, as the QR iteration's does.
pub fn symmetric3_eigenvalues(m: &Matrix3<f64>) -> Vector3<f64> {
    let q = m.trace() / 3.0;
    let off = m[(0, 1)].powi(2) + m[(0, 2)].powi(2) + m[(1, 2)].powi(2);
    let centred = m - Matrix3::from_diagonal_element(q);
    let p = ((centred.diagonal().norm_squared() + 2.0 * off) / 6.0).sqrt();
    if p > 0.0 {
        let r = (centred / p).determinant() / 2.0;
        if r.abs() < 1.0 - 1e-3 {
            let phi = r.acos() / 3.0;
            let largest = q + 2.0 * p * phi.cos();
            let smallest = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
            return Vector3::new(smallest, 3.0 * q - largest - smallest, largest);
        }
    }
    let mut values = m.symmetric_eigenvalues();
    values.as_mut_slice().sort_by(f64::total_cmp);
    values
}

/// The orthogonal polar factor `U V^T` of `m` (its nearest rotation when `det m > 0`) by
/// Newton's iteration `X <- (g X + (g X)^-T) / 2`, which converges quadratically, with Higham's
/// scaling `g = (det X)^(-1/3)` while `det X` is more than 1 % from 1; `None` where `m` is not
/// well conditioned for it (`det m <= 1e-6 |m|_F^3`, so that its rank is certainly 3) or it has
/// not settled within 16 steps, leaving the SVD to decide.
fn polar_rotation_by_newton(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    if !(m.determinant() > 1e-6 * m.norm().powi(3)) {
        return None;
    }
    let mut x = *m;
    for _ in 0..16 {
        let (c0, c1, c2) = (x.column(0), x.column(1), x.column(2));
        // X^-T is the cofactor matrix over the determinant.
        let cofactors = Matrix3::from_columns(&[c1.cross(&c2), c2.cross(&c0), c0.cross(&c1)]);
        let det = c0.dot(&cofactors.column(0));
        if !(det > 0.0) {
            return None;
        }
        let g = if (det - 1.0).abs() > 1e-2 {
            det.cbrt().recip()
        } else {
            1.0
        };
        let next = (x * g + cofactors / (g * det)) * 0.5;
        // Quadratic convergence: the error of `next` is about half the square of this step.
        let step = (next - x).amax();
        x = next;
        if step < 1e-10 {
            return Some(x);
        }
    }
    None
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

/// Checks that a pose is finite and that its quaternion has unit norm (within 1e-9). `what`
/// names the pose in the error; it is formatted only when the check fails.
pub fn validate_pose(pose: &Pose, what: &dyn std::fmt::Display) -> Result<()> {
    let q = pose.rotation.quaternion();
    let t = &pose.translation.vector;
    if ![q.w, q.i, q.j, q.k, t.x, t.y, t.z]
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(HandEyeError::NonFinite {
            what: what.to_string(),
        });
    }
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

/// A 4x4 homogeneous matrix, row-major, metres: how every JSON output of handeye writes a pose.
pub type Matrix4RowMajor = [[f64; 4]; 4];

/// The rows of `pose`'s homogeneous 4x4 matrix (metres); [`pose_from_matrix`] reads them back.
pub fn pose_rows(pose: &Pose) -> Matrix4RowMajor {
    let m = pose.to_homogeneous();
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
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

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A random matrix with entries uniform in [-1, 1].
    fn random_matrix(rng: &mut ChaCha8Rng) -> Matrix3<f64> {
        Matrix3::from_fn(|_, _| rng.random_range(-1.0..1.0))
    }

    #[test]
    fn newton_polar_factor_equals_the_svd_answer() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut newton = 0;
        for k in 0..2000 {
            // Near-rotations (sums and noisy estimates) and general matrices of either sign.
            let m = if k % 2 == 0 {
                let axis = Vector3::new(rng.random(), rng.random(), rng.random());
                let r = Rotation3::new(axis * 3.0).into_inner();
                r * 20.0 + random_matrix(&mut rng) * 0.05
            } else {
                random_matrix(&mut rng)
            };
            let by_svd = nearest_rotation_by_svd(&m, "m").unwrap();
            if let Some(r) = polar_rotation_by_newton(&m) {
                newton += 1;
                assert!((r - by_svd.matrix()).amax() < 1e-13, "{m} {r} {by_svd}");
            }
            let r = nearest_rotation(&m, "m").unwrap();
            assert!((r.matrix() - by_svd.matrix()).amax() < 1e-13, "{m}");
        }
        // Every near-rotation and most positive-determinant general matrices take Newton's path.
        assert!(newton > 1300, "{newton}");
    }

    #[test]
    fn closed_form_eigenvalues_match_the_qr_iteration() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for k in 0..3000 {
            let a = random_matrix(&mut rng);
            let v = Vector3::new(rng.random(), rng.random(), rng.random());
            let m = match k % 4 {
                0 => a + a.transpose(),
                // Rank one and nearly repeated eigenvalues, where the closed form steps aside.
                1 => v * v.transpose(),
                2 => Matrix3::identity() + (a + a.transpose()) * 1e-9,
                _ => a * a.transpose() * 1e-3 + Matrix3::identity() * 1e3,
            };
            let mut expected = m.symmetric_eigenvalues();
            expected.as_mut_slice().sort_by(f64::total_cmp);
            let got = symmetric3_eigenvalues(&m);
            let scale = m.norm();
            assert!(
                (got - expected).amax() <= 1e-14 * scale,
                "{m}: {got} vs {expected}"
            );
            assert!(got[0] <= got[1] && got[1] <= got[2], "{got}");
        }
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
