//! Plane-to-image maps: least-squares affine and normalised-DLT homography fits, their
//! Jacobian, and the centre of a circle's image.

use nalgebra::{Matrix2, Matrix3, Point2, SMatrix, SymmetricEigen, Vector2, Vector3};

/// Maps a board point (metres) through `h` to pixels; `None` behind the camera's horizon.
pub(super) fn apply(h: &Matrix3<f64>, p: &Point2<f64>) -> Option<Point2<f64>> {
    let q = h * Vector3::new(p.x, p.y, 1.0);
    (q.z.abs() > 1e-12).then(|| Point2::new(q.x / q.z, q.y / q.z))
}

/// The Jacobian of [`apply`] at `p`: pixels per metre of board offset.
pub(super) fn jacobian(h: &Matrix3<f64>, p: &Point2<f64>) -> Option<Matrix2<f64>> {
    let q = h * Vector3::new(p.x, p.y, 1.0);
    if q.z.abs() < 1e-12 {
        return None;
    }
    let (u, v, w) = (q.x, q.y, q.z);
    Some(Matrix2::new(
        (h[(0, 0)] - u / w * h[(2, 0)]) / w,
        (h[(0, 1)] - u / w * h[(2, 1)]) / w,
        (h[(1, 0)] - v / w * h[(2, 0)]) / w,
        (h[(1, 1)] - v / w * h[(2, 1)]) / w,
    ))
}

/// Similarity that moves the points' centroid to the origin and their mean distance to sqrt 2.
fn normaliser(points: &[Point2<f64>]) -> Matrix3<f64> {
    let n = points.len() as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / n;
    let d = points.iter().map(|p| (p.coords - c).norm()).sum::<f64>() / n;
    let s = if d > 0.0 {
        std::f64::consts::SQRT_2 / d
    } else {
        1.0
    };
    Matrix3::new(s, 0.0, -s * c.x, 0.0, s, -s * c.y, 0.0, 0.0, 1.0)
}

/// Least-squares affine map `board -> image` (as a homography with last row `0 0 1`).
pub(super) fn fit_affine(board: &[Point2<f64>], image: &[Point2<f64>]) -> Option<Matrix3<f64>> {
    let mut normal = Matrix3::zeros();
    let mut rhs_u = Vector3::zeros();
    let mut rhs_v = Vector3::zeros();
    for (b, p) in board.iter().zip(image) {
        let a = Vector3::new(b.x, b.y, 1.0);
        normal += a * a.transpose();
        rhs_u += a * p.x;
        rhs_v += a * p.y;
    }
    let chol = normal.cholesky()?;
    let (u, v) = (chol.solve(&rhs_u), chol.solve(&rhs_v));
    Some(Matrix3::new(u.x, u.y, u.z, v.x, v.y, v.z, 0.0, 0.0, 1.0))
}

/// Homography `board -> image` by the normalised DLT (Hartley): the null vector of the stacked
/// constraints, from the eigen-decomposition of their 9 x 9 normal matrix. Needs four points in
/// general position.
pub fn fit_homography(board: &[Point2<f64>], image: &[Point2<f64>]) -> Option<Matrix3<f64>> {
    if board.len() < 4 || board.len() != image.len() {
        return None;
    }
    let (tb, ti) = (normaliser(board), normaliser(image));
    let mut normal = SMatrix::<f64, 9, 9>::zeros();
    for (b, p) in board.iter().zip(image) {
        let b = tb * Vector3::new(b.x, b.y, 1.0);
        let p = ti * Vector3::new(p.x, p.y, 1.0);
        let (x, y, u, v) = (b.x, b.y, p.x, p.y);
        let r1 = SMatrix::<f64, 9, 1>::from_column_slice(&[
            -x,
            -y,
            -1.0,
            0.0,
            0.0,
            0.0,
            u * x,
            u * y,
            u,
        ]);
        let r2 = SMatrix::<f64, 9, 1>::from_column_slice(&[
            0.0,
            0.0,
            0.0,
            -x,
            -y,
            -1.0,
            v * x,
            v * y,
            v,
        ]);
        normal += r1 * r1.transpose() + r2 * r2.transpose();
    }
    let eig = SymmetricEigen::new(normal);
    let (k, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let h = eig.eigenvectors.column(k);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let full = ti.try_inverse()? * hn * tb;
    let scale = full[(2, 2)];
    (scale.abs() > 1e-300 && full.iter().all(|v| v.is_finite())).then(|| full / scale)
}

/// The centre of the image of the circle of radius `r` (metres) about board point `c` (board
/// coordinates, metres) under the board-to-image homography `h`: the centre of the conic
/// `h^-T C h^-1`, pixels. It is not `h(c)`, the image of the circle's centre: the difference is
/// the dot board's perspective bias, which the detector corrects. `None` for a singular `h`.
pub fn circle_image_centre(h: &Matrix3<f64>, c: &Point2<f64>, r: f64) -> Option<Point2<f64>> {
    let circle = Matrix3::new(
        1.0,
        0.0,
        -c.x,
        0.0,
        1.0,
        -c.y,
        -c.x,
        -c.y,
        c.x * c.x + c.y * c.y - r * r,
    );
    let h_inv = h.try_inverse()?;
    let conic = h_inv.transpose() * circle * h_inv;
    let quadratic = Matrix2::new(conic[(0, 0)], conic[(0, 1)], conic[(1, 0)], conic[(1, 1)]);
    let centre = -quadratic.try_inverse()? * Vector2::new(conic[(0, 2)], conic[(1, 2)]);
    centre
        .iter()
        .all(|v| v.is_finite())
        .then(|| Point2::from(centre))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_homography() -> Matrix3<f64> {
        // A board tilted ~50 deg at ~0.8 m seen by a 1200 px camera.
        Matrix3::new(1150.0, 80.0, 640.0, -30.0, 760.0, 470.0, 0.4, 0.9, 1.0)
    }

    #[test]
    fn dlt_recovers_an_exact_homography() {
        let h = sample_homography();
        let board: Vec<Point2<f64>> = (0..20)
            .map(|i| Point2::new((i % 5) as f64 * 0.03 - 0.06, (i / 5) as f64 * 0.03 - 0.045))
            .collect();
        let image: Vec<Point2<f64>> = board.iter().map(|b| apply(&h, b).unwrap()).collect();
        let fit = fit_homography(&board, &image).unwrap();
        for (b, p) in board.iter().zip(&image) {
            assert!((apply(&fit, b).unwrap() - p).norm() < 1e-8);
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let h = sample_homography();
        let p = Point2::new(0.02, -0.03);
        let j = jacobian(&h, &p).unwrap();
        let e = 1e-7;
        let dx = (apply(&h, &Point2::new(p.x + e, p.y)).unwrap() - apply(&h, &p).unwrap()) / e;
        let dy = (apply(&h, &Point2::new(p.x, p.y + e)).unwrap() - apply(&h, &p).unwrap()) / e;
        assert!((j.column(0) - dx).norm() < 1e-3 * dx.norm());
        assert!((j.column(1) - dy).norm() < 1e-3 * dy.norm());
    }

    /// The conic's centre equals the centroid of the circle's image, sampled densely.
    #[test]
    fn circle_image_centre_is_the_area_centroid() {
        let h = sample_homography();
        let (c, r) = (Point2::new(0.05, 0.04), 0.0105);
        let n = 400;
        let mut sum = Vector2::zeros();
        let mut area = 0.0;
        for i in 0..n {
            for k in 0..n {
                // Polar sampling of the disk, weighted by the image area element.
                let rho = r * (i as f64 + 0.5) / n as f64;
                let phi = std::f64::consts::TAU * (k as f64 + 0.5) / n as f64;
                let q = Point2::new(c.x + rho * phi.cos(), c.y + rho * phi.sin());
                let w = rho * jacobian(&h, &q).unwrap().determinant().abs();
                sum += apply(&h, &q).unwrap().coords * w;
                area += w;
            }
        }
        let centroid = sum / area;
        let centre = circle_image_centre(&h, &c, r).unwrap();
        let projected = apply(&h, &c).unwrap();
        assert!(
            (centre.coords - centroid).norm() < 1e-4,
            "{centre} vs {centroid}"
        );
        assert!(
            (projected.coords - centroid).norm() > 1e-3,
            "the bias is real"
        );
    }
}
