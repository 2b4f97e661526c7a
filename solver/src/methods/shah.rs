//! Shah (2013), "Solving the robot-world/hand-eye calibration problem using the Kronecker
//! product", J. Mechanisms Robotics 5(3): AX=YB on absolute poses. This is OpenCV 5.1's
//! `CALIB_ROBOT_WORLD_HAND_EYE_SHAH`, answer for answer.

use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, UnitQuaternion, Vector3, Vector6};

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
    let mut t = Matrix9::zeros();
    for p in pairs {
        let ra = p
            .base_from_flange
            .rotation
            .to_rotation_matrix()
            .into_inner();
        let rb = p.cam_from_target.rotation.to_rotation_matrix().into_inner();
        // t += ra (x) rb, block (i, j) being ra[(i, j)] rb.
        for j in 0..3 {
            for i in 0..3 {
                let mut block = t.fixed_view_mut::<3, 3>(3 * i, 3 * j);
                block += rb * ra[(i, j)];
            }
        }
    }
    let (u, v) = match leading_pair_by_inverse_iteration(&t, pairs.len()) {
        Some(pair) => pair,
        None => leading_pair_by_svd(&t)?,
    };
    let r_c = normalize_rotation(&Matrix3::from_column_slice(u.as_slice()), "Shah R_cam_base")?;
    let r_w = normalize_rotation(
        &Matrix3::from_column_slice(v.as_slice()),
        "Shah R_target_flange",
    )?;
    let (t_w, t_c) = translations_given(pairs, &r_c, "Shah translation system")?;
    Ok(from_world_and_camera(&r_w, &t_w, &r_c, &t_c))
}

/// Kronecker sums of 9x9 and their singular vectors.
type Matrix9 = SMatrix<f64, 9, 9>;
type Vector9 = SVector<f64, 9>;

/// The leading singular values of the Kronecker sum count as repeated when the second is within
/// this fraction of the first.
const REPEATED: f64 = 1e-10;

/// The leading singular pair `(u, v)` of the Kronecker sum `t` of `n` stations (`t v = s u`,
/// unit vectors), by inverse iteration on `t^T t` shifted just above `n^2`, which bounds its
/// largest eigenvalue (every term is orthogonal) and lies within the noise of it; the shift
/// makes each step gain about `(n^2 - s_2^2) / (n^2 - s_1^2)`, thousands on calibration data.
/// `None` where that does not converge within a few steps or where the leading value may be
/// repeated (the SVD then decides): the repetition test is Sylvester's, `t^T t - v v^T s_1^2`
/// shifted by the threshold `(1 - REPEATED)^2 s_1^2` factoring as definite.
fn leading_pair_by_inverse_iteration(t: &Matrix9, n: usize) -> Option<(Vector9, Vector9)> {
    // t^T t from its upper triangle (45 column products, not 81).
    let mut gram = Matrix9::zeros();
    for j in 0..9 {
        for i in 0..=j {
            let product = t.column(i).dot(&t.column(j));
            gram[(i, j)] = product;
            gram[(j, i)] = product;
        }
    }
    let bound = (n * n) as f64 * (1.0 + 1e-9);
    let shifted = nalgebra::Cholesky::new(Matrix9::from_diagonal_element(bound) - gram)?;
    let (start, _) = gram.diagonal().argmax();
    let mut v: Vector9 = gram.column(start).normalize();
    let mut converged = false;
    let mut previous_step = f64::INFINITY;
    for _ in 0..8 {
        // The shifted matrix is positive definite: no step flips the sign.
        let next = shifted.solve(&v).normalize();
        let step = (next - v).amax();
        v = next;
        // Convergence is linear at the rate step / previous_step (known from the second step
        // on), so about step * rate is left.
        let rate = step / previous_step;
        if step < 1e-14 || (previous_step.is_finite() && rate < 0.5 && step * rate < 1e-15) {
            converged = true;
            break;
        }
        previous_step = step;
    }
    let leading = v.dot(&(gram * v));
    if !converged || !(leading > 0.0) {
        return None;
    }
    let threshold = (1.0 - REPEATED).powi(2) * leading;
    let rest = Matrix9::from_diagonal_element(threshold) - gram + v * v.transpose() * leading;
    nalgebra::Cholesky::new(rest)?;
    let u = t * v;
    Some((u.normalize(), v))
}

/// The leading singular pair `(u, v)` of `t` by its full SVD, failing where the leading
/// singular value is repeated (rotations about fewer than two non-parallel axes).
fn leading_pair_by_svd(t: &Matrix9) -> Result<(Vector9, Vector9)> {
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
    if second >= (1.0 - REPEATED) * s[i1] {
        return Err(HandEyeError::Degenerate {
            reason: "Shah: the leading singular value of the Kronecker sum is repeated; \
                     rotations about fewer than two non-parallel axes"
                .into(),
        });
    }
    Ok((u.column(i1).into_owned(), v_t.row(i1).transpose()))
}

/// The translation step of Shah's method given `R_C` (OpenCV's, used by `li-refit` too): least
/// squares on `-R_B t_W + t_C = t_B - R_C t_A` over the stations; returns `(t_W, t_C)`.
pub(crate) fn translations_given(
    pairs: &[PosePair],
    r_c: &nalgebra::Rotation3<f64>,
    what: &str,
) -> Result<(Vector3<f64>, Vector3<f64>)> {
    // Per station the rows [-R_B, I] give [[I, -R_B^T], [-R_B, I]] to the normal matrix and
    // (-R_B^T b, b) to the right-hand side, b = t_B - R_C t_A.
    let mut sum_rb = Matrix3::zeros();
    let mut rhs_w = Vector3::zeros();
    let mut rhs_c = Vector3::zeros();
    for p in pairs {
        let b = p.cam_from_target.translation.vector - r_c * p.base_from_flange.translation.vector;
        sum_rb += p.cam_from_target.rotation.to_rotation_matrix().into_inner();
        rhs_w -= p.cam_from_target.rotation.inverse_transform_vector(&b);
        rhs_c += b;
    }
    let n = pairs.len() as f64;
    let mut normal = Matrix6::from_diagonal_element(n);
    normal
        .fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&-sum_rb.transpose());
    normal.fixed_view_mut::<3, 3>(3, 0).copy_from(&-sum_rb);
    let mut rhs = Vector6::zeros();
    rhs.fixed_rows_mut::<3>(0).copy_from(&rhs_w);
    rhs.fixed_rows_mut::<3>(3).copy_from(&rhs_c);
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

#[cfg(test)]
mod tests {
    use nalgebra::Rotation3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// The Kronecker sum of `n` stations with `R_B = R_C R_A R_W^T`, each `R_B` then turned by
    /// up to `noise_rad` about a random axis; `axis` fixes every `R_A`'s axis when given.
    fn kronecker_sum(n: usize, noise_rad: f64, axis: Option<Vector3<f64>>, seed: u64) -> Matrix9 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut random_vector = |scale: f64| {
            Vector3::new(rng.random(), rng.random(), rng.random()).map(|x: f64| (x - 0.5) * scale)
        };
        let (r_w, r_c) = (
            Rotation3::new(random_vector(6.0)),
            Rotation3::new(random_vector(6.0)),
        );
        let mut t = Matrix9::zeros();
        for k in 0..n {
            let r_a = match axis {
                Some(axis) => Rotation3::new(axis * (0.3 * k as f64 + 0.1)),
                None => Rotation3::new(random_vector(2.0)),
            };
            let r_b = Rotation3::new(random_vector(2.0 * noise_rad)) * r_c * r_a * r_w.inverse();
            t += r_a.matrix().kronecker(r_b.matrix());
        }
        t
    }

    #[test]
    fn inverse_iteration_finds_the_svd_pair() {
        let mut fast = 0;
        for seed in 0..40 {
            for (n, noise) in [(3, 0.0), (5, 1e-3), (20, 2e-3), (20, 0.05), (100, 0.02)] {
                let t = kronecker_sum(n, noise, None, seed);
                let (u_svd, v_svd) = leading_pair_by_svd(&t).unwrap();
                let Some((u, v)) = leading_pair_by_inverse_iteration(&t, n) else {
                    continue;
                };
                fast += 1;
                let sign = v.dot(&v_svd).signum();
                assert!(
                    (v - v_svd * sign).amax() < 1e-12,
                    "n {n} noise {noise} seed {seed}"
                );
                assert!(
                    (u - u_svd * sign).amax() < 1e-12,
                    "n {n} noise {noise} seed {seed}"
                );
            }
        }
        assert!(fast >= 190, "the fast path ran {fast} of 200 times");
    }

    #[test]
    fn a_repeated_leading_value_is_left_to_the_svd() {
        for seed in 0..10 {
            let t = kronecker_sum(12, 0.0, Some(Vector3::z()), seed);
            assert!(leading_pair_by_inverse_iteration(&t, 12).is_none());
            assert!(matches!(
                leading_pair_by_svd(&t),
                Err(HandEyeError::Degenerate { .. })
            ));
        }
    }
}
