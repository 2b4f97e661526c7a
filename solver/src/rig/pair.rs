//! A pair of cameras with any lenses and any relative pose: projection of a point into both
//! images, its Jacobian, and two-view triangulation (no row alignment assumed). A rectified
//! parallel pair projects and triangulates as [`StereoRig`] does (eq. 1), bit for bit.

use nalgebra::{Matrix3, Matrix4, Matrix4x3, Point3, SMatrix, SVector, Vector3, Vector4};

use super::{RightCamera, StereoPixel, StereoRig};
use crate::camera::{Camera, Projection};
use crate::data::ObservedPoint;
use crate::{HandEyeError, Pose, Result};

/// Gauss-Newton iterations of the two-view triangulation at most.
const TRIANGULATION_ITERATIONS: usize = 20;

/// A step shorter than this fraction of the depth ends the triangulation's iterations.
const TRIANGULATION_STEP: f64 = 1e-14;

/// Two cameras, both seeing the board: the pair of a [`super::Rig`] ([`super::Rig::camera_pair`]).
/// Points are in the left camera's optical frame, metres; pixels in each camera's image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPair {
    left: Camera,
    right: Camera,
    right_from_left: Pose,
    rectified: Option<StereoRig>,
}

impl CameraPair {
    pub(super) fn new(left: Camera, right: RightCamera) -> Self {
        let rectified = super::Rig {
            left,
            right: Some(right),
        }
        .rectified();
        Self {
            left,
            right: right.camera,
            right_from_left: right.right_from_left,
            rectified,
        }
    }

    /// The rectified parallel pair this pair is, if it is one ([`super::Rig::rectified`]).
    pub fn rectified(&self) -> Option<&StereoRig> {
        self.rectified.as_ref()
    }

    /// The left camera.
    pub fn left(&self) -> &Camera {
        &self.left
    }

    /// The right camera.
    pub fn right(&self) -> &Camera {
        &self.right
    }

    /// How far a pair of image positions is from being one point's, pixels: a rectified
    /// pair's row disagreement `|y_l - y_r|`; any other pair's sum of both images' distances
    /// from the triangulated point's projections (which for a rectified pair is the row
    /// disagreement too). Fails where the point cannot be triangulated.
    pub fn disagreement(&self, px: &StereoPixel) -> Result<f64> {
        if self.rectified.is_some() {
            return Ok((px.left.y - px.right.y).abs());
        }
        let p = self.triangulate(px)?;
        let r = self.residual(&p, px)?;
        Ok(r.fixed_rows::<2>(0).norm() + r.fixed_rows::<2>(2).norm())
    }

    /// First-order covariance (m^2) of [`CameraPair::triangulate`]'s point when the pixel
    /// coordinates in the order `(x_l, x_r, y_l, y_r)` have covariance `pixel_covariance`
    /// (px^2): a rectified pair's eq. (1) ([`StereoRig::triangulation_covariance_of`]), any other
    /// pair's least-squares point `(J^T J)^-1 J^T` through it.
    pub fn triangulation_covariance_of(
        &self,
        px: &StereoPixel,
        pixel_covariance: &Matrix4<f64>,
    ) -> Result<Matrix3<f64>> {
        if let Some(rig) = &self.rectified {
            return rig.triangulation_covariance_of(px, pixel_covariance);
        }
        let j = self.projection_jacobian(&self.triangulate(px)?)?;
        let gain = (j.transpose() * j)
            .try_inverse()
            .ok_or_else(|| geometry("the two rays are parallel"))?
            * j.transpose();
        // From (x_l, x_r, y_l, y_r) to the Jacobian's (x_l, y_l, x_r, y_r).
        let order = Matrix4::new(
            1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        );
        let covariance = order * pixel_covariance * order.transpose();
        Ok(gain * covariance * gain.transpose())
    }

    /// Projects a left-camera-frame point into both images, through each lens. Fails for a
    /// point not in front of both cameras; does not check the image bounds
    /// ([`CameraPair::sees`]).
    pub fn project(&self, p_left: &Point3<f64>) -> Result<StereoPixel> {
        if let Some(rig) = &self.rectified {
            return rig.project(p_left);
        }
        Ok(StereoPixel {
            left: self.left.project(p_left)?,
            right: self.right.project(&(self.right_from_left * p_left))?,
        })
    }

    /// Whether a left-camera-frame point is in front of both cameras.
    pub fn in_front(&self, p_left: &Point3<f64>) -> bool {
        p_left.z > 0.0 && (self.right_from_left * p_left).z > 0.0
    }

    /// Whether both image positions fall inside their images.
    pub fn sees(&self, px: &StereoPixel) -> bool {
        self.left.intrinsics.contains(&px.left) && self.right.intrinsics.contains(&px.right)
    }

    /// Jacobian (4x3) of `(x_l, y_l, x_r, y_r)` with respect to the left-camera-frame point,
    /// pixels per metre. Fails for a point not in front of both cameras.
    pub fn projection_jacobian(&self, p_left: &Point3<f64>) -> Result<Matrix4x3<f64>> {
        if let Some(rig) = &self.rectified {
            return Ok(rig.projection_jacobian(p_left));
        }
        let (_, left) = self.left.project_with_point_jacobian(p_left)?;
        let (_, right) = self
            .right
            .project_with_point_jacobian(&(self.right_from_left * p_left))?;
        let right = right * self.right_from_left.rotation.to_rotation_matrix().matrix();
        let mut j = Matrix4x3::zeros();
        j.fixed_rows_mut::<2>(0).copy_from(&left);
        j.fixed_rows_mut::<2>(2).copy_from(&right);
        Ok(j)
    }

    /// Triangulates a point seen in both images, in the left camera frame (metres). A
    /// rectified pair uses the seed's eq. (1) ([`StereoRig::triangulate`]); any other pair
    /// undistorts both pixels, takes the midpoint of the two rays' closest approach and
    /// refines it by Gauss-Newton on the four pixel residuals (the maximum-likelihood point
    /// for equal pixel noise). Fails for a non-finite observation, a pixel without a ray,
    /// (near) parallel rays or a point behind either camera.
    pub fn triangulate(&self, px: &StereoPixel) -> Result<Point3<f64>> {
        if let Some(rig) = &self.rectified {
            return rig.triangulate(px);
        }
        let mut p = self.midpoint(px)?;
        for _ in 0..TRIANGULATION_ITERATIONS {
            let residual = self.residual(&p, px)?;
            let j = self.projection_jacobian(&p)?;
            let normal = j.transpose() * j;
            let step = normal
                .try_inverse()
                .ok_or_else(|| geometry("the two rays are parallel"))?
                * (j.transpose() * residual);
            p -= step;
            if step.norm() <= TRIANGULATION_STEP * p.z.abs() {
                break;
            }
        }
        Ok(p)
    }

    /// The midpoint of the closest approach of the two pixels' rays, left camera frame.
    fn midpoint(&self, px: &StereoPixel) -> Result<Point3<f64>> {
        let left = self.left.undistort(&px.left)?;
        let right = self.right.undistort(&px.right)?;
        let left_from_right = self.right_from_left.inverse();
        let d1 = Vector3::new(left.x, left.y, 1.0);
        let d2 = left_from_right.rotation * Vector3::new(right.x, right.y, 1.0);
        let centre = left_from_right.translation.vector;
        // Minimise |s d1 - (centre + u d2)|^2 over the ray lengths s and u.
        let a = Matrix3::from_columns(&[d1, -d2, d1.cross(&d2)]);
        let lengths = a
            .try_inverse()
            .filter(|_| d1.cross(&d2).norm() > 1e-12 * d1.norm() * d2.norm())
            .ok_or_else(|| geometry("the two rays are parallel"))?
            * centre;
        let (s, u) = (lengths.x, lengths.y);
        if !(s > 0.0 && u > 0.0) {
            return Err(geometry("the two rays meet behind a camera"));
        }
        Ok(Point3::from(0.5 * (s * d1 + centre + u * d2)))
    }

    fn residual(&self, p: &Point3<f64>, px: &StereoPixel) -> Result<Vector4<f64>> {
        let predicted = self.project(p)?;
        Ok(Vector4::new(
            predicted.left.x - px.left.x,
            predicted.left.y - px.left.y,
            predicted.right.x - px.right.x,
            predicted.right.y - px.right.y,
        ))
    }
}

impl From<StereoRig> for CameraPair {
    /// The rectified pair as a pair of cameras, the right one `baseline_m` along +x.
    fn from(rig: StereoRig) -> Self {
        Self::new(rig.left_camera(), super::rectified_right(&rig))
    }
}

fn geometry(reason: &str) -> HandEyeError {
    HandEyeError::Geometry {
        reason: reason.into(),
    }
}

/// The pair: four pixel coordinates per point, `(x_l, y_l, x_r, y_r)`, through both lenses.
impl Projection<4> for CameraPair {
    type Point = ObservedPoint;

    fn residual(&self, p: &Point3<f64>, obs: &ObservedPoint) -> Result<SVector<f64, 4>> {
        CameraPair::residual(self, p, &obs.pixel)
    }

    fn jacobian(&self, p: &Point3<f64>) -> SMatrix<f64, 4, 3> {
        self.projection_jacobian(p)
            .unwrap_or_else(|_| SMatrix::zeros())
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion};

    use super::*;
    use crate::camera::Lens;
    use crate::rig::Rig;

    fn verged() -> CameraPair {
        let stereo = StereoRig::reference();
        let mut left = stereo.left_camera();
        left.lens = Lens::from_coefficients("plumb_bob", &[-0.2, 0.05, 1e-3, -5e-4, 0.0]).unwrap();
        let right_from_left = Pose::from_parts(
            Translation3::new(-0.15, 0.01, 0.02),
            UnitQuaternion::from_euler_angles(0.01, -10f64.to_radians(), 0.02),
        );
        Rig::pair(left, stereo.right_camera(), right_from_left)
            .camera_pair()
            .unwrap()
    }

    #[test]
    fn a_verged_distorted_pair_triangulates_its_own_projection() {
        let pair = verged();
        assert!(pair.rectified().is_none());
        for p in [
            Point3::new(0.12, -0.07, 0.83),
            Point3::new(-0.2, 0.1, 1.2),
            Point3::new(0.0, 0.0, 0.5),
        ] {
            let q = pair.triangulate(&pair.project(&p).unwrap()).unwrap();
            assert!((p - q).norm() < 1e-12, "{p} vs {q}");
        }
    }

    /// The general pair's triangulation covariance is the first-order propagation of the
    /// pixel covariance through the triangulation itself (finite differences of `triangulate`),
    /// and its disagreement is zero for a point's own images and grows with a mismatch.
    #[test]
    fn a_verged_pair_propagates_pixel_noise_and_measures_disagreement() {
        let pair = verged();
        let px = pair.project(&Point3::new(0.08, -0.04, 0.95)).unwrap();
        assert!(pair.disagreement(&px).unwrap() < 1e-9);
        let mut moved = px;
        moved.right.y += 1.0;
        let d = pair.disagreement(&moved).unwrap();
        assert!(d > 0.5 && d < 1.5, "{d}");
        // Pixel covariance in the order (x_l, x_r, y_l, y_r), correlated.
        let sigma = Matrix4::new(
            0.04, 0.0, 0.01, 0.0, 0.0, 0.09, 0.0, -0.02, 0.01, 0.0, 0.05, 0.0, 0.0, -0.02, 0.0,
            0.06,
        );
        let covariance = pair.triangulation_covariance_of(&px, &sigma).unwrap();
        let h = 1e-6;
        let mut numeric = SMatrix::<f64, 3, 4>::zeros();
        for k in 0..4 {
            let shifted = |step: f64| {
                let mut q = px;
                match k {
                    0 => q.left.x += step,
                    1 => q.right.x += step,
                    2 => q.left.y += step,
                    _ => q.right.y += step,
                }
                pair.triangulate(&q).unwrap().coords
            };
            numeric.set_column(k, &((shifted(h) - shifted(-h)) / (2.0 * h)));
        }
        let expected = numeric * sigma * numeric.transpose();
        assert!(
            (covariance - expected).norm() < 1e-6 * expected.norm(),
            "{covariance} vs {expected}"
        );
    }

    #[test]
    fn the_pair_jacobian_matches_finite_differences() {
        let pair = verged();
        let p = Point3::new(0.05, 0.03, 0.9);
        let j = pair.projection_jacobian(&p).unwrap();
        let h = 1e-7;
        for axis in 0..3 {
            let mut e = Vector3::zeros();
            e[axis] = h;
            let plus = pair.project(&(p + e)).unwrap();
            let minus = pair.project(&(p - e)).unwrap();
            let fd = Vector4::new(
                plus.left.x - minus.left.x,
                plus.left.y - minus.left.y,
                plus.right.x - minus.right.x,
                plus.right.y - minus.right.y,
            ) / (2.0 * h);
            assert!(
                (fd - j.column(axis)).norm() < 1e-5 * fd.norm().max(1.0),
                "{fd} vs {j}"
            );
        }
    }

    #[test]
    fn a_rectified_pair_triangulates_with_eq_1() {
        let stereo = StereoRig::reference();
        let pair = Rig::from(stereo).camera_pair().unwrap();
        let px = StereoPixel {
            left: nalgebra::Point2::new(700.3, 400.2),
            right: nalgebra::Point2::new(520.1, 401.0),
        };
        assert_eq!(
            pair.triangulate(&px).unwrap(),
            stereo.triangulate(&px).unwrap()
        );
    }

    #[test]
    fn parallel_rays_are_an_error() {
        let pair = verged();
        // One direction seen by both cameras: a point at infinity.
        let direction = Point3::new(0.1, -0.05, 1.0);
        let rotated = Point3::from(pair.right_from_left.rotation * direction.coords);
        let at_infinity = StereoPixel {
            left: pair.left.project(&direction).unwrap(),
            right: pair.right.project(&rotated).unwrap(),
        };
        assert!(matches!(
            pair.triangulate(&at_infinity),
            Err(HandEyeError::Geometry { .. })
        ));
    }
}
