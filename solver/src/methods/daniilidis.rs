//! Daniilidis (1999), "Hand-eye calibration using dual quaternions", IJRR 18(3): rotation and
//! translation together from the two-dimensional null space of the stacked 6x8 screw
//! congruence system. This is OpenCV 5.1's `CALIB_HAND_EYE_DANIILIDIS`, answer for answer.

use nalgebra::{
    Matrix2, Matrix3, Matrix4, Quaternion, SMatrix, SVector, SymmetricEigen, UnitQuaternion,
    Vector3, Vector4,
};

use super::quat_wxyz;
use crate::motion::Motion;
use crate::{HandEyeError, Pose, Result};

/// Vector parts of the dual quaternion (real, dual) of a pose, the real part's w >= 0 (OpenCV
/// flips the whole dual quaternion when it is negative): with `real = (w, v)`, the dual part
/// `0.5 (0, t) real` has the vector part `0.5 (w t + t x v)`.
fn dual_quaternion_vectors(pose: &Pose) -> (Vector3<f64>, Vector3<f64>) {
    let real = quat_wxyz(&pose.rotation);
    let (w, v) = (real[0], Vector3::new(real[1], real[2], real[3]));
    let t = pose.translation.vector;
    (v, (t * w + t.cross(&v)) * 0.5)
}

/// A sum of `S_p^T S_q` over motions for two 3x4 blocks `S = [d, [s]x]` of the screw rows,
/// kept as the sums of its pieces: `S_p^T S_q = [[d_p.d_q, (d_p x s_q)^T],
/// [d_q x s_p, (s_p.s_q) I - s_q s_p^T]]`.
#[derive(Default)]
struct BlockGramSum {
    dd: f64,
    dp_x_sq: Vector3<f64>,
    dq_x_sp: Vector3<f64>,
    ss: f64,
    sq_sp: Matrix3<f64>,
}

impl BlockGramSum {
    /// Adds `S_p^T S_q` of the blocks `(d_p, s_p)` and `(d_q, s_q)`.
    fn add(
        &mut self,
        (dp, sp): (&Vector3<f64>, &Vector3<f64>),
        (dq, sq): (&Vector3<f64>, &Vector3<f64>),
    ) {
        self.dd += dp.dot(dq);
        self.dp_x_sq += dp.cross(sq);
        self.dq_x_sp += dq.cross(sp);
        self.ss += sp.dot(sq);
        self.sq_sp += sq * sp.transpose();
    }

    /// The summed 4x4 matrix.
    fn matrix(&self) -> Matrix4<f64> {
        let mut g = Matrix4::zeros();
        g[(0, 0)] = self.dd;
        g.fixed_view_mut::<1, 3>(0, 1)
            .copy_from(&self.dp_x_sq.transpose());
        g.fixed_view_mut::<3, 1>(1, 0).copy_from(&self.dq_x_sp);
        g.fixed_view_mut::<3, 3>(1, 1)
            .copy_from(&(Matrix3::from_diagonal_element(self.ss) - self.sq_sp));
        g
    }
}

/// Solves `A X = X B` for `X = base_from_cam` by Daniilidis' dual-quaternion SVD as OpenCV 5.1
/// does: per motion the rows `[a - b, [a + b]x, 0, 0; a' - b', [a' + b']x, a - b, [a + b]x]`
/// (vector parts of the real and dual quaternions of `A` and `B`), the two right singular
/// vectors `(u1, v1)`, `(u2, v2)` of the smallest singular values, `s` from
/// `(u1.v1) s^2 + (u1.v2 + u2.v1) s + u2.v2 = 0` with the root whose `|s u1 + u2|` is larger,
/// and the dual quaternion `(s (u1, v1) + (u2, v2)) / |s u1 + u2|`.
///
/// The 8x8 normal matrix of the stacked system replaces OpenCV's SVD of the tall matrix (the
/// same right singular vectors, up to a sign that does not change the answer). Where OpenCV's
/// quadratic has no usable root (a leading coefficient of zero, a negative discriminant), the
/// two null vectors are combined under the same constraints by an eigen-decomposition of the
/// constraint forms instead.
pub fn daniilidis(motions: &[Motion]) -> Result<Pose> {
    // Per motion the 6x8 rows are [[S1, 0], [S2, S1]] with S1 = [a - b, [a + b]x] and
    // S2 = [a' - b', [a' + b']x], so their Gram matrix is
    // [[S1^T S1 + S2^T S2, S2^T S1], [S1^T S2, S1^T S1]]: three 4x4 sums.
    let (mut g11, mut g22, mut g21) = (
        BlockGramSum::default(),
        BlockGramSum::default(),
        BlockGramSum::default(),
    );
    for m in motions {
        let (va, vad) = dual_quaternion_vectors(&m.base);
        let (vb, vbd) = dual_quaternion_vectors(&m.cam);
        let s1 = (va - vb, va + vb);
        let s2 = (vad - vbd, vad + vbd);
        g11.add((&s1.0, &s1.1), (&s1.0, &s1.1));
        g22.add((&s2.0, &s2.1), (&s2.0, &s2.1));
        g21.add((&s2.0, &s2.1), (&s1.0, &s1.1));
    }
    let (g11, g22, g21) = (g11.matrix(), g22.matrix(), g21.matrix());
    let mut gram = SMatrix::<f64, 8, 8>::zeros();
    gram.fixed_view_mut::<4, 4>(0, 0).copy_from(&(g11 + g22));
    gram.fixed_view_mut::<4, 4>(0, 4).copy_from(&g21);
    gram.fixed_view_mut::<4, 4>(4, 0)
        .copy_from(&g21.transpose());
    gram.fixed_view_mut::<4, 4>(4, 4).copy_from(&g11);
    let eig = SymmetricEigen::new(gram);
    let mut order: [usize; 8] = [0, 1, 2, 3, 4, 5, 6, 7];
    order.sort_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]));
    let max = eig.eigenvalues.max();
    if !(max > 0.0) || eig.eigenvalues[order[2]] <= 1e-12 * max {
        return Err(HandEyeError::Degenerate {
            reason: "Daniilidis: the null space of the screw system is more than 2-dimensional \
                     (rotations about fewer than two non-parallel axes)"
                .into(),
        });
    }
    // OpenCV's order: the second smallest singular value's vector first, then the smallest's.
    let v1: SVector<f64, 8> = eig.eigenvectors.column(order[1]).into_owned();
    let v2: SVector<f64, 8> = eig.eigenvectors.column(order[0]).into_owned();
    let (u1, w1) = (v1.fixed_rows::<4>(0), v1.fixed_rows::<4>(4));
    let (u2, w2) = (v2.fixed_rows::<4>(0), v2.fixed_rows::<4>(4));
    let x = opencv_combination(&v1, &v2).map_or_else(|| constrained_combination(&v1, &v2), Ok)?;
    let real = u1 * x[0] + u2 * x[1];
    let dual = w1 * x[0] + w2 * x[1];
    let q = UnitQuaternion::from_quaternion(Quaternion::new(real[0], real[1], real[2], real[3]));
    // t = 2 q' q*, taken with the normalised real part.
    let scale = 1.0 / real.norm();
    let conj = Vector4::new(real[0], -real[1], -real[2], -real[3]) * scale;
    let tq = super::horaud_dornaika::q_left(&(dual * (2.0 * scale))) * conj;
    let t = nalgebra::Vector3::new(tq[1], tq[2], tq[3]);
    Ok(Pose::from_parts(t.into(), q))
}

/// OpenCV's combination `(lambda1, lambda2)` of the null vectors `v1`, `v2` (the second smallest
/// singular value's first), or `None` where its quadratic has no finite, real, usable root (one
/// whose dual quaternion has a real part).
fn opencv_combination(v1: &SVector<f64, 8>, v2: &SVector<f64, 8>) -> Option<[f64; 2]> {
    let (u1, w1) = (v1.fixed_rows::<4>(0), v1.fixed_rows::<4>(4));
    let (u2, w2) = (v2.fixed_rows::<4>(0), v2.fixed_rows::<4>(4));
    let a = u1.dot(&w1);
    let b = u1.dot(&w2) + u2.dot(&w1);
    let c = u2.dot(&w2);
    let root = (b * b - 4.0 * a * c).sqrt();
    let s1 = (-b + root) / (2.0 * a);
    let s2 = (-b - root) / (2.0 * a);
    let norm = |s: f64| s * s * u1.dot(&u1) + 2.0 * s * u1.dot(&u2) + u2.dot(&u2);
    let (n1, n2) = (norm(s1), norm(s2));
    let (s, val) = if n1 > n2 { (s1, n1) } else { (s2, n2) };
    let lambda2 = (1.0 / val).sqrt();
    let x = [s * lambda2, lambda2];
    // The null space also holds `(0, q)`, a dual quaternion with no real part. Where rounding
    // takes the leading coefficient (noise-free data, a camera mounted without rotation), one
    // root runs off to it and, its real part scaled to one, gives a translation of ~1e14 m;
    // OpenCV takes the larger-norm root and answers that. A root is usable only with a real
    // part (a translation under 2000 km).
    let real = u1 * x[0] + u2 * x[1];
    let dual = w1 * x[0] + w2 * x[1];
    let has_real_part = dual.norm() <= 1e6 * real.norm();
    (x.iter().all(|v| v.is_finite()) && val > 0.0 && has_real_part).then_some(x)
}

/// The combination of the null vectors `v1`, `v2` under the dual-quaternion constraints (unit
/// real part, real part orthogonal to the dual part), found by an eigen-decomposition of the
/// orthogonality form; of its two solutions the one with the larger real part.
fn constrained_combination(v1: &SVector<f64, 8>, v2: &SVector<f64, 8>) -> Result<[f64; 2]> {
    let (u1, w1) = (v1.fixed_rows::<4>(0), v1.fixed_rows::<4>(4));
    let (u2, w2) = (v2.fixed_rows::<4>(0), v2.fixed_rows::<4>(4));
    // Orthogonality q . q' = 0 is the quadratic form x^T Q x = 0 in x = (l1, l2); unit norm of
    // q is x^T G x = 1.
    let q_form = Matrix2::new(
        u1.dot(&w1),
        0.5 * (u1.dot(&w2) + u2.dot(&w1)),
        0.5 * (u1.dot(&w2) + u2.dot(&w1)),
        u2.dot(&w2),
    );
    let g_form = Matrix2::new(u1.dot(&u1), u1.dot(&u2), u1.dot(&u2), u2.dot(&u2));
    let qe = SymmetricEigen::new(q_form);
    let (m0, m1) = (qe.eigenvalues[0], qe.eigenvalues[1]);
    let e0 = qe.eigenvectors.column(0).into_owned();
    let e1 = qe.eigenvectors.column(1).into_owned();
    let candidates = if m0 * m1 < 0.0 {
        let r = (-m0 / m1).sqrt();
        vec![e0 + e1 * r, e0 - e1 * r]
    } else if m0.abs() <= m1.abs() {
        vec![e0]
    } else {
        vec![e1]
    };
    let best = candidates
        .into_iter()
        .map(|x| {
            let norm = (x.transpose() * g_form * x)[0];
            (x, norm)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .filter(|(_, n)| *n > 0.0)
        .ok_or_else(|| HandEyeError::Degenerate {
            reason: "Daniilidis: no real dual-quaternion solution".into(),
        })?;
    let x = best.0 / best.1.sqrt();
    Ok([x[0], x[1]])
}
