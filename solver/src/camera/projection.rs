//! The hook between the camera models and everything that fits pixels (maximum-likelihood
//! refinement, the Cramer-Rao bound, the reprojection figures): a [`Projection`] predicts the
//! `K` pixel coordinates of one board point (a point type names its projection through
//! [`crate::View`]).

use nalgebra::{Point3, SMatrix, SVector};

use super::Camera;
use crate::Result;
use crate::data::BoardPoint;
use crate::monocular::MonoPoint;

/// A camera model as the refinement fits it: the `K` pixel coordinates one board point gives
/// (the stereo pair's four, `(x_l, y_l, x_r, y_r)`; one camera's two), their residuals and their
/// Jacobian. Points in the (left) camera's optical frame, metres; pixels.
pub trait Projection<const K: usize> {
    /// One observed board point.
    type Point: BoardPoint;

    /// Predicted minus observed pixels of `point`, the board point being at `p`. Fails for a
    /// point the model cannot project (behind the camera).
    fn residual(&self, p: &Point3<f64>, point: &Self::Point) -> Result<SVector<f64, K>>;

    /// The Jacobian of the predicted pixels at `p`, pixels per metre; `p` in front of the
    /// camera.
    fn jacobian(&self, p: &Point3<f64>) -> SMatrix<f64, K, 3>;
}

/// One camera: two pixel coordinates per point, through its lens.
impl Projection<2> for Camera {
    type Point = MonoPoint;

    fn residual(&self, p: &Point3<f64>, obs: &MonoPoint) -> Result<SVector<f64, 2>> {
        Ok(self.project(p)? - obs.pixel)
    }

    fn jacobian(&self, p: &Point3<f64>) -> SMatrix<f64, 2, 3> {
        self.project_with_point_jacobian(p)
            .map_or_else(|_| SMatrix::zeros(), |(_, jacobian)| jacobian)
    }
}
