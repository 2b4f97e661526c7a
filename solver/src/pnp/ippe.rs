//! The two poses of a planar board the homography's Jacobian at the board's centre admits
//! (IPPE, Collins & Bartoli 2014, section 4): the rotations from the Jacobian, each translation
//! by linear least squares on every point.

use nalgebra::{Matrix2, Matrix3, Point2, Point3, Rotation3, SymmetricEigen, Vector3};

use crate::detect::homography::fit_homography;
use crate::geometry::nearest_rotation;
use crate::{HandEyeError, Pose, Result};

/// Both IPPE poses `cam_from_target` of `board` (target frame, z = 0) seen at `normalised`
/// image coordinates.
pub(super) fn solutions(board: &[Point3<f64>], normalised: &[Point2<f64>]) -> Result<Vec<Pose>> {
    let n = board.len() as f64;
    let centre = board.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let plane: Vec<Point2<f64>> = board
        .iter()
        .map(|p| Point2::new(p.x - centre.x, p.y - centre.y))
        .collect();
    check_spread(&plane)?;
    let h = fit_homography(&plane, normalised).ok_or_else(|| HandEyeError::Degenerate {
        reason: "no homography maps the board's points to their image points".into(),
    })?;
    // The image of the board's centre, and the homography's Jacobian there (h[(2, 2)] = 1).
    let (p, q) = (h[(0, 2)], h[(1, 2)]);
    let jacobian = Matrix2::new(
        h[(0, 0)] - h[(2, 0)] * p,
        h[(0, 1)] - h[(2, 1)] * p,
        h[(1, 0)] - h[(2, 0)] * q,
        h[(1, 1)] - h[(2, 1)] * q,
    );
    let mut poses = Vec::with_capacity(2);
    for rotation in rotations(&jacobian, p, q)? {
        let t = translation(&rotation, &plane, normalised)?;
        // Back from the centred board to the target frame: R (X - c) + t.
        let t = t - rotation * Vector3::new(centre.x, centre.y, 0.0);
        poses.push(Pose::from_parts(t.into(), rotation.into()));
    }
    Ok(poses)
}

/// Fails where the board's points lie on one line (or one point).
fn check_spread(plane: &[Point2<f64>]) -> Result<()> {
    let scatter = plane
        .iter()
        .fold(Matrix2::zeros(), |a, p| a + p.coords * p.coords.transpose());
    let eigen = SymmetricEigen::new(scatter).eigenvalues;
    let (small, large) = (eigen.min(), eigen.max());
    if large <= 0.0 || small <= 1e-10 * large {
        return Err(HandEyeError::Degenerate {
            reason: "the board points in view lie on one line: a board's pose needs points \
                     spanning its plane"
                .into(),
        });
    }
    Ok(())
}

/// The two rotations whose first two columns, seen through the projection at the ray `(p, q,
/// 1)`, give the Jacobian `jacobian` up to the depth (IPPE's eq. 13 to 16).
fn rotations(jacobian: &Matrix2<f64>, p: f64, q: f64) -> Result<[Rotation3<f64>; 2]> {
    // R_v turns the optical axis onto the ray to the board's centre.
    let ray = Vector3::new(p, q, 1.0);
    // (A ray with z = 1 is never opposite the axis, the one case without an answer.)
    let r_v = Rotation3::rotation_between(&Vector3::z(), &ray).unwrap_or_else(Rotation3::identity);
    // The projection's Jacobian at the ray, in R_v's frame: [B | 0].
    let projection = nalgebra::Matrix2x3::new(1.0, 0.0, -p, 0.0, 1.0, -q);
    let turned = projection * r_v.matrix();
    let b = Matrix2::new(
        turned[(0, 0)],
        turned[(0, 1)],
        turned[(1, 0)],
        turned[(1, 1)],
    );
    let a = b.try_inverse().ok_or_else(|| HandEyeError::Degenerate {
        reason: "the board's centre is imaged at the camera's horizon".into(),
    })? * jacobian;
    // The largest singular value of A is the inverse depth; A / gamma the top of two columns
    // of a rotation.
    let ata = a.transpose() * a;
    let gamma = (0.5
        * (ata[(0, 0)]
            + ata[(1, 1)]
            + ((ata[(0, 0)] - ata[(1, 1)]).powi(2) + 4.0 * ata[(0, 1)].powi(2)).sqrt()))
    .sqrt();
    if !(gamma.is_finite() && gamma > 0.0) {
        return Err(HandEyeError::Degenerate {
            reason: "the homography's Jacobian at the board's centre is singular".into(),
        });
    }
    let top = a / gamma;
    let b0 = (1.0 - top[(0, 0)].powi(2) - top[(1, 0)].powi(2))
        .max(0.0)
        .sqrt();
    let mut b1 = (1.0 - top[(0, 1)].powi(2) - top[(1, 1)].powi(2))
        .max(0.0)
        .sqrt();
    if top[(0, 0)] * top[(0, 1)] + top[(1, 0)] * top[(1, 1)] > 0.0 {
        b1 = -b1;
    }
    let rotation = |sign: f64| -> Result<Rotation3<f64>> {
        let c1 = Vector3::new(top[(0, 0)], top[(1, 0)], sign * b0);
        let c2 = Vector3::new(top[(0, 1)], top[(1, 1)], sign * b1);
        let m = Matrix3::from_columns(&[c1, c2, c1.cross(&c2)]);
        Ok(r_v * nearest_rotation(&m, "an IPPE rotation")?)
    };
    Ok([rotation(1.0)?, rotation(-1.0)?])
}

/// The translation that, with `rotation`, best maps the centred `plane` points onto their
/// normalised image points (the two linear equations of each point's collinearity with its ray).
fn translation(
    rotation: &Rotation3<f64>,
    plane: &[Point2<f64>],
    normalised: &[Point2<f64>],
) -> Result<Vector3<f64>> {
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for (x, m) in plane.iter().zip(normalised) {
        let turned = rotation * Vector3::new(x.x, x.y, 0.0);
        for (row, value) in [
            (Vector3::new(1.0, 0.0, -m.x), m.x * turned.z - turned.x),
            (Vector3::new(0.0, 1.0, -m.y), m.y * turned.z - turned.y),
        ] {
            normal += row * row.transpose();
            rhs += row * value;
        }
    }
    normal
        .cholesky()
        .map(|c| c.solve(&rhs))
        .ok_or_else(|| HandEyeError::Degenerate {
            reason: "the board's translation is not determined by its image points".into(),
        })
}
