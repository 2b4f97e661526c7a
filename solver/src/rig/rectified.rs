//! The rectified parallel stereo rig of the seed paper: projection, triangulation (eq. 1) and the
//! first-order covariance of a triangulated point. It is one case of [`super::Rig`], the
//! shorthand every scenario of the seed kind uses.

use nalgebra::{Matrix2, Matrix3, Matrix3x4, Matrix4, Point2, Point3, Vector3};

use crate::camera::{Camera, Intrinsics, Lens};
use crate::{HandEyeError, Result};

/// A rectified, parallel binocular rig. Both cameras share the focal length, the principal row
/// and the image size; the right camera sits `baseline_m` along the left camera's +x axis, with
/// its own principal column. All points are expressed in the left camera's optical frame
/// (x right, y down, z forward, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StereoRig {
    /// Focal length `f` of both cameras, pixels.
    pub focal_px: f64,
    /// Principal point column of the left camera, `c1`, pixels.
    pub left_cx_px: f64,
    /// Principal point column of the right camera, `c2`, pixels.
    pub right_cx_px: f64,
    /// Principal point row of both cameras, `c_y`, pixels.
    pub cy_px: f64,
    /// Distance from the left to the right optical centre along the left camera's x axis, metres
    /// (the seed's `T_x`).
    pub baseline_m: f64,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
}

/// A point seen in both images of a rectified pair, pixels ((0, 0) = centre of the top-left
/// pixel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StereoPixel {
    /// Position in the left image.
    pub left: Point2<f64>,
    /// Position in the right image.
    pub right: Point2<f64>,
}

/// First-order covariances of the two image positions of a [`StereoPixel`] (from the image
/// noise, as the detector measures it), px^2, rows and columns in the order (x, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StereoPixelCovariance {
    /// Covariance of the left image position.
    pub left: Matrix2<f64>,
    /// Covariance of the right image position.
    pub right: Matrix2<f64>,
}

impl StereoRig {
    /// The reference rig of the seed's hardware: 1280x960 px, f = 1200 px, c1 = 650, c2 = 630,
    /// c_y = 480, baseline 150 mm.
    pub fn reference() -> Self {
        Self {
            focal_px: 1200.0,
            left_cx_px: 650.0,
            right_cx_px: 630.0,
            cy_px: 480.0,
            baseline_m: 0.150,
            width_px: 1280,
            height_px: 960,
        }
    }

    /// Checks that every parameter is finite and positive where it must be.
    pub fn validate(&self) -> Result<()> {
        let values = [
            self.focal_px,
            self.left_cx_px,
            self.right_cx_px,
            self.cy_px,
            self.baseline_m,
        ];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(HandEyeError::InvalidRig {
                reason: "a parameter is not finite".into(),
            });
        }
        if self.focal_px <= 0.0 || self.baseline_m <= 0.0 {
            return Err(HandEyeError::InvalidRig {
                reason: format!(
                    "focal length ({} px) and baseline ({} m) must be positive",
                    self.focal_px, self.baseline_m
                ),
            });
        }
        if self.width_px == 0 || self.height_px == 0 {
            return Err(HandEyeError::InvalidRig {
                reason: "image size must be positive".into(),
            });
        }
        Ok(())
    }

    /// Projects a point given in the left camera frame (metres) into both images. Fails for a
    /// point on or behind the camera plane; does not check the image bounds (see
    /// [`StereoRig::sees`]).
    pub fn project(&self, p_cam: &Point3<f64>) -> Result<StereoPixel> {
        if !(p_cam.z > 0.0) {
            return Err(HandEyeError::Geometry {
                reason: format!("point {:?} is not in front of the camera", p_cam.coords),
            });
        }
        let inv_z = self.focal_px / p_cam.z;
        let y = p_cam.y * inv_z + self.cy_px;
        Ok(StereoPixel {
            left: Point2::new(p_cam.x * inv_z + self.left_cx_px, y),
            right: Point2::new((p_cam.x - self.baseline_m) * inv_z + self.right_cx_px, y),
        })
    }

    /// Whether both image positions fall inside the images (pixel centres from 0 to size - 1,
    /// with half a pixel of border).
    pub fn sees(&self, px: &StereoPixel) -> bool {
        let image = self.left_camera().intrinsics;
        image.contains(&px.left) && image.contains(&px.right)
    }

    /// The corrected disparity `d - c1 + c2 = (x_l - c1) - (x_r - c2)`, pixels; positive for
    /// every point in front of the rig.
    pub fn corrected_disparity(&self, px: &StereoPixel) -> f64 {
        (px.left.x - self.left_cx_px) - (px.right.x - self.right_cx_px)
    }

    /// Triangulates a stereo observation with the seed's eq. (1):
    /// `Z = T_x f / (d - c1 + c2)`, `X = (x_l - c1) Z / f`, `Y = (y - c_y) Z / f`, where `y` is
    /// the mean of the two rows (they agree on a rectified pair up to noise). Fails for a
    /// non-finite observation or a non-positive corrected disparity.
    pub fn triangulate(&self, px: &StereoPixel) -> Result<Point3<f64>> {
        let d = self.checked_disparity(px)?;
        let y = 0.5 * (px.left.y + px.right.y);
        let z = self.baseline_m * self.focal_px / d;
        Ok(Point3::new(
            (px.left.x - self.left_cx_px) * z / self.focal_px,
            (y - self.cy_px) * z / self.focal_px,
            z,
        ))
    }

    /// First-order covariance (m^2) of [`StereoRig::triangulate`]'s point when each of the four
    /// pixel coordinates carries independent noise of `sigma_px` pixels (1 sigma).
    pub fn triangulation_covariance(
        &self,
        px: &StereoPixel,
        sigma_px: f64,
    ) -> Result<Matrix3<f64>> {
        self.triangulation_covariance_of(px, &(Matrix4::identity() * (sigma_px * sigma_px)))
    }

    /// First-order covariance (m^2) of [`StereoRig::triangulate`]'s point when the pixel
    /// coordinates in the order `(x_l, x_r, y_l, y_r)` have covariance `pixel_covariance` (px^2).
    pub fn triangulation_covariance_of(
        &self,
        px: &StereoPixel,
        pixel_covariance: &Matrix4<f64>,
    ) -> Result<Matrix3<f64>> {
        let d = self.checked_disparity(px)?;
        let t = self.baseline_m;
        let f = self.focal_px;
        let xl = px.left.x - self.left_cx_px;
        let y = 0.5 * (px.left.y + px.right.y) - self.cy_px;
        let d2 = d * d;
        // Jacobian of (X, Y, Z) with respect to (x_l, x_r, y_l, y_r).
        let j = Matrix3x4::new(
            t / d - xl * t / d2,
            xl * t / d2,
            0.0,
            0.0,
            -y * t / d2,
            y * t / d2,
            0.5 * t / d,
            0.5 * t / d,
            -f * t / d2,
            f * t / d2,
            0.0,
            0.0,
        );
        Ok(j * pixel_covariance * j.transpose())
    }

    fn checked_disparity(&self, px: &StereoPixel) -> Result<f64> {
        let coords = [px.left.x, px.left.y, px.right.x, px.right.y];
        if coords.iter().any(|v| !v.is_finite()) {
            return Err(HandEyeError::NonFinite {
                what: "stereo observation".into(),
            });
        }
        let d = self.corrected_disparity(px);
        if !(d > 0.0) {
            return Err(HandEyeError::Geometry {
                reason: format!("corrected disparity {d} px is not positive"),
            });
        }
        Ok(d)
    }

    /// Jacobian (4x3) of the stereo projection `(x_l, y_l, x_r, y_r)` with respect to the point
    /// in the left camera frame; `p_cam.z` must be positive.
    pub(crate) fn projection_jacobian(&self, p_cam: &Point3<f64>) -> nalgebra::Matrix4x3<f64> {
        let f = self.focal_px;
        let iz = 1.0 / p_cam.z;
        let iz2 = iz * iz;
        nalgebra::Matrix4x3::new(
            f * iz,
            0.0,
            -f * p_cam.x * iz2,
            0.0,
            f * iz,
            -f * p_cam.y * iz2,
            f * iz,
            0.0,
            -f * (p_cam.x - self.baseline_m) * iz2,
            0.0,
            f * iz,
            -f * p_cam.y * iz2,
        )
    }

    /// The left camera: the rig's focal length, its left principal point and image size, no
    /// lens distortion (the pair is rectified).
    pub fn left_camera(&self) -> Camera {
        self.camera(self.left_cx_px)
    }

    /// The right camera (in its own frame, `baseline_m` along the left camera's +x axis):
    /// the rig's focal length, its right principal point and image size, no lens distortion.
    pub fn right_camera(&self) -> Camera {
        self.camera(self.right_cx_px)
    }

    fn camera(&self, cx_px: f64) -> Camera {
        Camera {
            intrinsics: Intrinsics {
                fx_px: self.focal_px,
                fy_px: self.focal_px,
                cx_px,
                cy_px: self.cy_px,
                width_px: self.width_px,
                height_px: self.height_px,
            },
            lens: Lens::None,
        }
    }

    /// The right camera's optical centre in the left camera frame, metres.
    pub fn right_centre(&self) -> Vector3<f64> {
        Vector3::new(self.baseline_m, 0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangulation_inverts_projection_with_distinct_principal_points() {
        let rig = StereoRig::reference();
        let p = Point3::new(0.12, -0.07, 0.83);
        let px = rig.project(&p).unwrap();
        let q = rig.triangulate(&px).unwrap();
        assert!((p - q).norm() < 1e-12, "{p} vs {q}");
    }

    #[test]
    fn depth_noise_is_about_seven_times_lateral_at_800_mm() {
        let rig = StereoRig::reference();
        let px = rig.project(&Point3::new(0.0, 0.0, 0.8)).unwrap();
        let c = rig.triangulation_covariance(&px, 1.0).unwrap();
        let ratio = (c[(2, 2)] / c[(0, 0)]).sqrt();
        assert!(ratio > 5.0 && ratio < 10.0, "ratio {ratio}");
    }

    #[test]
    fn non_positive_disparity_is_an_error() {
        let rig = StereoRig::reference();
        let px = StereoPixel {
            left: Point2::new(600.0, 400.0),
            right: Point2::new(700.0, 400.0),
        };
        assert!(matches!(
            rig.triangulate(&px),
            Err(HandEyeError::Geometry { .. })
        ));
    }
}
