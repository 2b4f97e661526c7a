//! Levenberg-Marquardt on a board pose's reprojection error: six parameters (a rotation vector
//! applied on the left of the rotation, and the translation), each point's two residuals
//! whitened by its covariance where it has one.

use nalgebra::{
    Matrix2, Matrix3, Matrix6, Point2, Point3, SMatrix, UnitQuaternion, Vector2, Vector3, Vector6,
};

use crate::camera::Camera;
use crate::geometry::skew;
use crate::{HandEyeError, Pose, Result};

/// What the refinement fits: the camera, the board's points and their pixels, and each point's
/// whitening (`W` with `W^T W` the inverse covariance), where given.
pub(super) struct Observations<'a> {
    pub camera: &'a Camera,
    pub board: &'a [Point3<f64>],
    pub image: &'a [Point2<f64>],
    pub whitening: Option<&'a [Matrix2<f64>]>,
}

/// The whitening of each covariance: the inverse of its Cholesky factor.
pub(super) fn whitening(covariances: &[Matrix2<f64>]) -> Result<Vec<Matrix2<f64>>> {
    covariances
        .iter()
        .enumerate()
        .map(|(i, c)| {
            c.cholesky()
                .and_then(|l| l.l().try_inverse())
                .filter(|w| w.iter().all(|v| v.is_finite()))
                .ok_or_else(|| HandEyeError::Degenerate {
                    reason: format!(
                        "the covariance of image point {i} is not positive definite: {c:?}"
                    ),
                })
        })
        .collect()
}

impl Observations<'_> {
    /// The whitened residuals (predicted minus measured) and, with `jacobian`, their
    /// derivatives; `None` where a point is at or behind the camera.
    fn residuals(
        &self,
        pose: &Pose,
        mut jacobian: Option<&mut Vec<SMatrix<f64, 2, 6>>>,
    ) -> Option<Vec<Vector2<f64>>> {
        let mut out = Vec::with_capacity(self.board.len());
        if let Some(j) = jacobian.as_deref_mut() {
            j.clear();
        }
        for (i, (x, u)) in self.board.iter().zip(self.image).enumerate() {
            let turned = pose.rotation * x.coords;
            let p = Point3::from(turned + pose.translation.vector);
            let w = self.whitening.map_or(Matrix2::identity(), |w| w[i]);
            let Some(j) = jacobian.as_deref_mut() else {
                out.push(w * (self.camera.project(&p).ok()? - u));
                continue;
            };
            let (predicted, projection) = self.camera.project_with_point_jacobian(&p).ok()?;
            out.push(w * (predicted - u));
            {
                let mut d = SMatrix::<f64, 3, 6>::zeros();
                d.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-skew(&turned)));
                d.fixed_view_mut::<3, 3>(0, 3)
                    .copy_from(&Matrix3::identity());
                j.push(w * projection * d);
            }
        }
        Some(out)
    }
}

/// The sum of squares of `r`.
fn cost(r: &[Vector2<f64>]) -> f64 {
    r.iter().map(Vector2::norm_squared).sum()
}

/// `pose` moved by `step` (rotation vector on the left, then translation).
fn moved(pose: &Pose, step: &Vector6<f64>) -> Pose {
    let turn = UnitQuaternion::from_scaled_axis(Vector3::new(step[0], step[1], step[2]));
    Pose::from_parts(
        (pose.translation.vector + Vector3::new(step[3], step[4], step[5])).into(),
        turn * pose.rotation,
    )
}

/// Refines `start` to the least-squares pose and returns it with its RMS residual (over the
/// points and both coordinates).
///
/// # Errors
/// `start` puts a point behind the camera, or `max_iterations` pass without convergence.
pub(super) fn refine(
    observations: &Observations<'_>,
    start: &Pose,
    max_iterations: usize,
) -> Result<(Pose, f64)> {
    let count = 2.0 * observations.board.len() as f64;
    let mut jacobian = Vec::with_capacity(observations.board.len());
    let mut pose = *start;
    let mut residuals = observations
        .residuals(&pose, Some(&mut jacobian))
        .ok_or_else(|| HandEyeError::Geometry {
            reason: "the board pose puts a board point behind the camera".into(),
        })?;
    let mut lambda = 1e-3;
    for _ in 0..max_iterations {
        let mut normal = Matrix6::zeros();
        let mut gradient = Vector6::zeros();
        for (j, r) in jacobian.iter().zip(&residuals) {
            normal += j.transpose() * j;
            gradient += j.transpose() * r;
        }
        let current = cost(&residuals);
        loop {
            let mut damped = normal;
            for k in 0..6 {
                damped[(k, k)] += lambda * normal[(k, k)].max(1e-12);
            }
            let Some(step) = damped.cholesky().map(|c| -c.solve(&gradient)) else {
                lambda *= 10.0;
                if lambda > 1e12 {
                    break;
                }
                continue;
            };
            let candidate = moved(&pose, &step);
            let better = observations
                .residuals(&candidate, None)
                .filter(|r| cost(r) <= current);
            if let Some(r) = better {
                let new_cost = cost(&r);
                pose = candidate;
                residuals = observations
                    .residuals(&pose, Some(&mut jacobian))
                    .unwrap_or(r);
                lambda = (lambda / 10.0).max(1e-12);
                let size = step.norm() / (1.0 + pose.translation.vector.norm());
                if size < 1e-15 || current - new_cost <= 1e-15 * current {
                    return Ok((pose, (new_cost / count).sqrt()));
                }
                break;
            }
            lambda *= 10.0;
            if lambda > 1e12 {
                // No step lowers the cost: the pose is at its minimum to machine precision.
                return Ok((pose, (current / count).sqrt()));
            }
        }
    }
    Err(HandEyeError::NoConvergence {
        iterations: max_iterations,
        rms_px: (cost(&residuals) / count).sqrt(),
    })
}
