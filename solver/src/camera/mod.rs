//! A camera: its intrinsics and a lens model, projecting camera-frame points to pixels with
//! the Jacobians (point, intrinsics, lens coefficients) and undistorting pixels, as OpenCV's
//! `projectPoints` and `undistortPoints` (and `cv2.fisheye`'s) do.
//!
//! Frames and units: points in the camera's optical frame (x right, y down, z forward,
//! metres); *normalised* coordinates are `(x / z, y / z)` of the undistorted ray, the lens
//! maps them to distorted normalised coordinates and the intrinsics to pixels, (0, 0) at the
//! centre of the top-left pixel. Lens models and their coefficients carry ROS's
//! `distortion_model` names and OpenCV's coefficient order.
//!
//! Adding a lens model is one module: a type implementing [`LensModel`] (the distortion of
//! normalised coordinates with its two Jacobians; undistortion by Newton's method comes with
//! the trait) and a [`Lens`] variant naming it (see docs/architecture.md).

#[cfg(feature = "files")]
mod camera_info;
mod equidistant;
#[cfg(feature = "files")]
pub mod files;
#[cfg(feature = "serde")]
mod opencv_form;
mod projection;
mod rational;

use nalgebra::{Matrix2, Matrix2x3, Matrix2x4, Matrix2xX, Matrix3, Point2, Point3, Vector2};

#[cfg(feature = "files")]
pub use camera_info::camera_info_yaml;
pub use equidistant::Equidistant;
#[cfg(feature = "serde")]
pub use opencv_form::OpenCvCamera;
pub use projection::Projection;
pub use rational::{PlumbBob, RationalPolynomial};

use crate::{HandEyeError, Result};

/// A camera's linear intrinsics (OpenCV's camera matrix without skew) and its image size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length along x, pixels.
    pub fx_px: f64,
    /// Focal length along y, pixels.
    pub fy_px: f64,
    /// Principal point column, pixels.
    pub cx_px: f64,
    /// Principal point row, pixels.
    pub cy_px: f64,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
}

impl Intrinsics {
    /// The camera matrix `K` (3x3, pixels): `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`.
    pub fn camera_matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.fx_px, 0.0, self.cx_px, 0.0, self.fy_px, self.cy_px, 0.0, 0.0, 1.0,
        )
    }

    /// The pixel of distorted normalised coordinates.
    pub fn pixel_of(&self, distorted: &Vector2<f64>) -> Point2<f64> {
        Point2::new(
            self.fx_px * distorted.x + self.cx_px,
            self.fy_px * distorted.y + self.cy_px,
        )
    }

    /// The distorted normalised coordinates of a pixel (the inverse of [`Intrinsics::pixel_of`]).
    pub fn distorted_of(&self, pixel: &Point2<f64>) -> Vector2<f64> {
        Vector2::new(
            (pixel.x - self.cx_px) / self.fx_px,
            (pixel.y - self.cy_px) / self.fy_px,
        )
    }

    /// Whether a pixel falls inside the image (pixel centres from 0 to size - 1, with half a
    /// pixel of border).
    pub fn contains(&self, pixel: &Point2<f64>) -> bool {
        pixel.x >= -0.5
            && pixel.y >= -0.5
            && pixel.x <= self.width_px as f64 - 0.5
            && pixel.y <= self.height_px as f64 - 0.5
    }

    fn validate(&self) -> Result<()> {
        let values = [self.fx_px, self.fy_px, self.cx_px, self.cy_px];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(invalid("an intrinsic is not finite".into()));
        }
        if self.fx_px <= 0.0 || self.fy_px <= 0.0 {
            return Err(invalid(format!(
                "focal lengths must be positive (fx {} px, fy {} px)",
                self.fx_px, self.fy_px
            )));
        }
        if self.width_px == 0 || self.height_px == 0 {
            return Err(invalid("image size must be positive".into()));
        }
        Ok(())
    }
}

/// A lens's distortion of normalised coordinates, with its Jacobians.
///
/// `distort` maps undistorted normalised coordinates `(x / z, y / z)` to distorted ones;
/// the intrinsics then make pixels of them. The default [`LensModel::undistort`] inverts it by
/// Newton's method.
pub trait LensModel {
    /// ROS's `distortion_model` name (`plumb_bob`, `rational_polynomial`, `equidistant`).
    fn name(&self) -> &'static str;

    /// The coefficients in OpenCV's order (`distCoeffs`, `D` of a ROS `camera_info`).
    fn coefficients(&self) -> Vec<f64>;

    /// The distorted normalised coordinates of undistorted ones, and the 2x2 Jacobian of
    /// the map.
    fn distort(&self, undistorted: &Vector2<f64>) -> (Vector2<f64>, Matrix2<f64>);

    /// The Jacobian (2 x coefficients, in [`LensModel::coefficients`]' order) of the distorted
    /// normalised coordinates with respect to the coefficients.
    fn coefficient_jacobian(&self, undistorted: &Vector2<f64>) -> Matrix2xX<f64>;

    /// The undistorted normalised coordinates of distorted ones: the root of `distort` on the
    /// lens's physical branch (where the map keeps orientation and direction: its Jacobian's
    /// eigenvalues have positive real parts, the ray points the way of the distorted
    /// coordinates), `None` where there is none (outside the image circle of the model, or
    /// past its fold).
    fn undistort(&self, distorted: &Vector2<f64>) -> Option<Vector2<f64>> {
        newton_undistort(self, distorted)
    }
}

/// The lens model of a camera: none (an ideal pinhole) or one of OpenCV's models, named as
/// ROS names them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lens {
    /// An ideal pinhole: no distortion.
    None,
    /// Brown-Conrady radial and tangential distortion: k1, k2, p1, p2, k3.
    PlumbBob(PlumbBob),
    /// OpenCV's rational model: k1, k2, p1, p2, k3, k4, k5, k6.
    RationalPolynomial(RationalPolynomial),
    /// The equidistant fisheye model of `cv2.fisheye`: k1, k2, k3, k4.
    Equidistant(Equidistant),
}

impl Lens {
    /// The lens of a ROS `distortion_model` name (or `none`) and its coefficients in OpenCV's
    /// order. A `plumb_bob` of OpenCV's four coefficients (k1, k2, p1, p2) has k3 = 0; any other
    /// count than the model's is an error, as are non-finite coefficients.
    pub fn from_coefficients(model: &str, coefficients: &[f64]) -> Result<Self> {
        if coefficients.iter().any(|v| !v.is_finite()) {
            return Err(invalid(format!("a {model} coefficient is not finite")));
        }
        let wrong_count = |expected: &str| {
            invalid(format!(
                "distortion model {model} takes {expected} coefficients, got {}",
                coefficients.len()
            ))
        };
        match model {
            "none" => match coefficients.iter().all(|&v| v == 0.0) {
                true => Ok(Self::None),
                false => Err(invalid(
                    "distortion model none takes no coefficients (or zeros)".into(),
                )),
            },
            "plumb_bob" => match *coefficients {
                [k1, k2, p1, p2] => Ok(Self::PlumbBob(PlumbBob::new([k1, k2, p1, p2, 0.0]))),
                [k1, k2, p1, p2, k3] => Ok(Self::PlumbBob(PlumbBob::new([k1, k2, p1, p2, k3]))),
                _ => Err(wrong_count("4 or 5")),
            },
            "rational_polynomial" => {
                let c: [f64; 8] = coefficients.try_into().map_err(|_| wrong_count("8"))?;
                Ok(Self::RationalPolynomial(RationalPolynomial::new(c)))
            }
            "equidistant" => {
                let c: [f64; 4] = coefficients.try_into().map_err(|_| wrong_count("4"))?;
                Ok(Self::Equidistant(Equidistant::new(c)))
            }
            other => Err(invalid(format!(
                "unknown distortion model {other:?} (expected none, plumb_bob, \
                 rational_polynomial or equidistant)"
            ))),
        }
    }

    /// The model behind the lens; `None` for an ideal pinhole.
    pub fn model(&self) -> Option<&dyn LensModel> {
        match self {
            Self::None => None,
            Self::PlumbBob(lens) => Some(lens),
            Self::RationalPolynomial(lens) => Some(lens),
            Self::Equidistant(lens) => Some(lens),
        }
    }

    /// ROS's `distortion_model` name, `none` for an ideal pinhole.
    pub fn name(&self) -> &'static str {
        self.model().map_or("none", |m| m.name())
    }

    /// The coefficients in OpenCV's order; empty for an ideal pinhole.
    pub fn coefficients(&self) -> Vec<f64> {
        self.model().map_or_else(Vec::new, |m| m.coefficients())
    }
}

/// A camera: intrinsics and a lens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The linear intrinsics and the image size.
    pub intrinsics: Intrinsics,
    /// The lens model.
    pub lens: Lens,
}

/// A projected point with its Jacobians.
#[derive(Debug, Clone, PartialEq)]
pub struct Projected {
    /// The pixel.
    pub pixel: Point2<f64>,
    /// Jacobian with respect to the camera-frame point (pixels per metre).
    pub d_point: Matrix2x3<f64>,
    /// Jacobian with respect to the intrinsics in the order (fx, fy, cx, cy).
    pub d_intrinsics: Matrix2x4<f64>,
    /// Jacobian with respect to the lens coefficients in OpenCV's order (no columns for an
    /// ideal pinhole).
    pub d_lens: Matrix2xX<f64>,
}

impl Camera {
    /// Checks the intrinsics (finite, positive focal lengths and image size) and the lens
    /// (finite coefficients).
    pub fn validate(&self) -> Result<()> {
        self.intrinsics.validate()?;
        if self.lens.coefficients().iter().any(|v| !v.is_finite()) {
            return Err(invalid("a lens coefficient is not finite".into()));
        }
        Ok(())
    }

    /// The pixel of a camera-frame point (metres). Fails for a point on or behind the camera
    /// plane or a non-finite result; does not check the image bounds
    /// ([`Intrinsics::contains`]).
    pub fn project(&self, p_cam: &Point3<f64>) -> Result<Point2<f64>> {
        let undistorted = normalised(p_cam)?;
        let Some(lens) = self.lens.model() else {
            return finite_pixel(self.pinhole_pixel(p_cam));
        };
        finite_pixel(self.intrinsics.pixel_of(&lens.distort(&undistorted).0))
    }

    /// [`Camera::project`] with its Jacobian with respect to the point (pixels per metre).
    pub fn project_with_point_jacobian(
        &self,
        p_cam: &Point3<f64>,
    ) -> Result<(Point2<f64>, Matrix2x3<f64>)> {
        let undistorted = normalised(p_cam)?;
        let i = &self.intrinsics;
        let Some(lens) = self.lens.model() else {
            let iz = 1.0 / p_cam.z;
            let iz2 = iz * iz;
            let jacobian = Matrix2x3::new(
                i.fx_px * iz,
                0.0,
                -i.fx_px * p_cam.x * iz2,
                0.0,
                i.fy_px * iz,
                -i.fy_px * p_cam.y * iz2,
            );
            return Ok((finite_pixel(self.pinhole_pixel(p_cam))?, jacobian));
        };
        let (distorted, d_lens) = lens.distort(&undistorted);
        let iz = 1.0 / p_cam.z;
        let d_normalised =
            Matrix2x3::new(iz, 0.0, -undistorted.x * iz, 0.0, iz, -undistorted.y * iz);
        let focal = Matrix2::new(i.fx_px, 0.0, 0.0, i.fy_px);
        Ok((
            finite_pixel(i.pixel_of(&distorted))?,
            focal * d_lens * d_normalised,
        ))
    }

    /// [`Camera::project`] with the Jacobians with respect to the point, the intrinsics and
    /// the lens coefficients.
    pub fn project_with_jacobians(&self, p_cam: &Point3<f64>) -> Result<Projected> {
        let (pixel, d_point) = self.project_with_point_jacobian(p_cam)?;
        let undistorted = normalised(p_cam)?;
        let i = &self.intrinsics;
        let (distorted, d_lens) = match self.lens.model() {
            None => (undistorted, Matrix2xX::zeros(0)),
            Some(lens) => (
                lens.distort(&undistorted).0,
                Matrix2::new(i.fx_px, 0.0, 0.0, i.fy_px) * lens.coefficient_jacobian(&undistorted),
            ),
        };
        Ok(Projected {
            pixel,
            d_point,
            d_intrinsics: Matrix2x4::new(distorted.x, 0.0, 1.0, 0.0, 0.0, distorted.y, 0.0, 1.0),
            d_lens,
        })
    }

    /// An ideal pinhole's pixel, `x (f / z) + c`: the rectified pair's arithmetic
    /// ([`crate::StereoRig::project`]), so that a camera of the rig projects as the rig does,
    /// bit for bit.
    fn pinhole_pixel(&self, p_cam: &Point3<f64>) -> Point2<f64> {
        let i = &self.intrinsics;
        Point2::new(
            p_cam.x * (i.fx_px / p_cam.z) + i.cx_px,
            p_cam.y * (i.fy_px / p_cam.z) + i.cy_px,
        )
    }

    /// The undistorted normalised coordinates `(x / z, y / z)` of a pixel's ray. Fails for a
    /// non-finite pixel or one the lens cannot have made (outside its image circle or past
    /// the fold of its distortion).
    pub fn undistort(&self, pixel: &Point2<f64>) -> Result<Point2<f64>> {
        if !(pixel.x.is_finite() && pixel.y.is_finite()) {
            return Err(HandEyeError::NonFinite {
                what: "pixel".into(),
            });
        }
        let distorted = self.intrinsics.distorted_of(pixel);
        let undistorted = match self.lens.model() {
            None => Some(distorted),
            Some(lens) => lens.undistort(&distorted),
        };
        undistorted
            .map(Point2::from)
            .ok_or_else(|| HandEyeError::Geometry {
                reason: format!(
                    "pixel ({:.3}, {:.3}) has no ray through the {} lens",
                    pixel.x,
                    pixel.y,
                    self.lens.name()
                ),
            })
    }
}

fn invalid(reason: String) -> HandEyeError {
    HandEyeError::InvalidCamera { reason }
}

fn normalised(p_cam: &Point3<f64>) -> Result<Vector2<f64>> {
    if !(p_cam.z > 0.0) {
        return Err(HandEyeError::Geometry {
            reason: format!("point {:?} is not in front of the camera", p_cam.coords),
        });
    }
    Ok(Vector2::new(p_cam.x / p_cam.z, p_cam.y / p_cam.z))
}

fn finite_pixel(pixel: Point2<f64>) -> Result<Point2<f64>> {
    match pixel.x.is_finite() && pixel.y.is_finite() {
        true => Ok(pixel),
        false => Err(HandEyeError::Geometry {
            reason: "the lens maps the point to a non-finite pixel".into(),
        }),
    }
}

/// Newton's iteration count limit of [`newton_undistort`]; it takes 3-6 on real lenses.
const NEWTON_ITERATIONS: usize = 100;

/// The root of `lens.distort(p) = distorted` by Newton's method from `p = distorted`, each
/// step halved until the residual falls; `None` where it does not converge or converges off
/// the physical branch ([`LensModel::undistort`]).
fn newton_undistort<L: LensModel + ?Sized>(
    lens: &L,
    distorted: &Vector2<f64>,
) -> Option<Vector2<f64>> {
    let tolerance = 4.0 * f64::EPSILON * (1.0 + distorted.norm());
    let mut p = *distorted;
    let (mut image, mut jacobian) = lens.distort(&p);
    let mut residual = (image - distorted).norm();
    for _ in 0..NEWTON_ITERATIONS {
        if residual <= tolerance {
            break;
        }
        let step = jacobian.try_inverse()? * (image - distorted);
        let mut scale = 1.0;
        loop {
            let candidate = p - step * scale;
            let (candidate_image, candidate_jacobian) = lens.distort(&candidate);
            let candidate_residual = (candidate_image - distorted).norm();
            if candidate_residual < residual {
                (p, image, jacobian, residual) = (
                    candidate,
                    candidate_image,
                    candidate_jacobian,
                    candidate_residual,
                );
                break;
            }
            scale *= 0.5;
            if scale < 1e-6 {
                // No step lowers the residual: at the floating-point floor, or stuck.
                return physical(p, distorted, residual <= 1e3 * tolerance, &jacobian);
            }
        }
    }
    physical(p, distorted, residual <= 1e3 * tolerance, &jacobian)
}

/// `root` where it converged on the physical branch: the Jacobian's eigenvalues with positive
/// real parts (a positive trace and determinant) and the ray on the side of the distorted
/// coordinates.
fn physical(
    root: Vector2<f64>,
    distorted: &Vector2<f64>,
    converged: bool,
    jacobian: &Matrix2<f64>,
) -> Option<Vector2<f64>> {
    let orientation = jacobian.trace() > 0.0 && jacobian.determinant() > 0.0;
    let direction = root.dot(distorted) >= 0.0;
    (converged && orientation && direction).then_some(root)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_four_coefficient_plumb_bob_has_no_k3() {
        let lens = Lens::from_coefficients("plumb_bob", &[-0.2, 0.05, 0.001, 0.002]).unwrap();
        assert_eq!(lens.coefficients(), vec![-0.2, 0.05, 0.001, 0.002, 0.0]);
        assert_eq!(lens.name(), "plumb_bob");
    }

    #[test]
    fn a_wrong_coefficient_count_or_model_is_an_error() {
        for (model, n) in [
            ("plumb_bob", 8),
            ("rational_polynomial", 5),
            ("equidistant", 5),
        ] {
            let err = Lens::from_coefficients(model, &vec![0.0; n]).unwrap_err();
            assert!(err.to_string().contains(&format!("got {n}")), "{err}");
        }
        let err = Lens::from_coefficients("fisheye", &[0.0; 4]).unwrap_err();
        assert!(
            err.to_string().contains("unknown distortion model"),
            "{err}"
        );
        assert!(Lens::from_coefficients("none", &[0.1]).is_err());
        assert!(Lens::from_coefficients("plumb_bob", &[f64::NAN, 0.0, 0.0, 0.0, 0.0]).is_err());
    }
}
