//! The stereo rig as built: the rectified [`StereoRig`] the methods are told, with the
//! calibration error real rigs carry (focal length, principal points, baseline, a residual
//! rotation of the right camera that leaves vertical disparity, and residual radial distortion
//! of each lens). The renderer draws with it and the ground truth projects with it.

use handeye_solver::camera::{Camera as SolverCamera, Intrinsics, Lens, PlumbBob};
use handeye_solver::{Pose, Rig, StereoPixel, StereoRig};
use nalgebra::{Matrix2, Point2, Point3, UnitQuaternion, Vector2, Vector3};

/// Residual radial distortion of one true camera: a point at normalised (undistorted) image
/// coordinates `x` (`(u - c) / f`, unitless) appears at `x (1 + k1 r^2 + k2 r^4)`, `r = |x|`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RadialDistortion {
    /// Second-order coefficient, unitless.
    pub k1: f64,
    /// Fourth-order coefficient, unitless.
    pub k2: f64,
}

impl RadialDistortion {
    /// Whether the lens is an ideal pinhole (both coefficients zero).
    pub fn is_none(&self) -> bool {
        self.k1 == 0.0 && self.k2 == 0.0
    }

    /// The radial scale `1 + k1 r^2 + k2 r^4` at squared normalised radius `r2`.
    pub fn scale(&self, r2: f64) -> f64 {
        1.0 + self.k1 * r2 + self.k2 * r2 * r2
    }

    /// The distorted normalised coordinates of the undistorted `x`.
    pub fn distort(&self, x: Vector2<f64>) -> Vector2<f64> {
        x * self.scale(x.norm_squared())
    }

    /// The undistorted normalised coordinates that distort to `xd` (Newton's method from `xd`,
    /// to 1e-15; the distortion is one to one where [`RadialDistortion::is_monotonic_to`]).
    pub fn undistort(&self, xd: Vector2<f64>) -> Vector2<f64> {
        let mut x = xd;
        for _ in 0..20 {
            let residual = self.distort(x) - xd;
            let Some(step) = self.jacobian(x).lu().solve(&residual) else {
                break;
            };
            x -= step;
            if step.norm() <= 1e-15 {
                break;
            }
        }
        x
    }

    /// The Jacobian of [`RadialDistortion::distort`] at the undistorted `x`:
    /// `s I + 2 (k1 + 2 k2 r^2) x x^T`.
    pub fn jacobian(&self, x: Vector2<f64>) -> Matrix2<f64> {
        let r2 = x.norm_squared();
        Matrix2::identity() * self.scale(r2)
            + x * x.transpose() * (2.0 * (self.k1 + 2.0 * self.k2 * r2))
    }

    /// Whether the distorted radius `r s(r^2)` grows with `r` up to squared radius `r2_max`
    /// (`1 + 3 k1 r^2 + 5 k2 r^4 > 0` there), so that every image point has one ray.
    pub fn is_monotonic_to(&self, r2_max: f64) -> bool {
        let slope = |r2: f64| 1.0 + 3.0 * self.k1 * r2 + 5.0 * self.k2 * r2 * r2;
        // The slope is a quadratic in r^2: check both ends and its extremum.
        let vertex = if self.k2 != 0.0 {
            -3.0 * self.k1 / (10.0 * self.k2)
        } else {
            0.0
        };
        [0.0, r2_max, vertex.clamp(0.0, r2_max)]
            .into_iter()
            .all(|r2| slope(r2) > 0.0)
    }
}

/// How the rig as built differs from the one the methods are told (true minus told).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RigError {
    /// Focal length error of both cameras, pixels.
    pub focal_px: f64,
    /// Principal column error of the left camera, pixels.
    pub left_cx_px: f64,
    /// Principal column error of the right camera, pixels.
    pub right_cx_px: f64,
    /// Principal row error of both cameras, pixels.
    pub cy_px: f64,
    /// Baseline error, metres.
    pub baseline_m: f64,
    /// Rotation of the right camera from its rectified orientation, a rotation vector in the
    /// right camera's frame (x right, y down, z forward), radians; about x it gives a vertical
    /// disparity of about `f * angle` pixels.
    pub right_rotation_rad: Vector3<f64>,
    /// Radial distortion of the left lens.
    pub left_lens: RadialDistortion,
    /// Radial distortion of the right lens.
    pub right_lens: RadialDistortion,
}

/// Why a rig error cannot be built into a rig.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigErrorInvalid {
    /// The true pinhole parameters are not a rig (a non-positive focal length or baseline).
    #[error("the true rig is not a rig: {0}")]
    Pinhole(String),
    /// A lens folds over inside the image (its distorted radius stops growing).
    #[error(
        "the {camera} lens's distortion (k1 = {k1}, k2 = {k2}) folds over inside the image: \
         1 + 3 k1 r^2 + 5 k2 r^4 must stay positive up to the image corner (r^2 = {r2_max:.3})"
    )]
    FoldsOver {
        /// "left" or "right".
        camera: &'static str,
        /// The lens's k1.
        k1: f64,
        /// The lens's k2.
        k2: f64,
        /// Squared normalised radius of the farthest image corner, with a 20 % margin.
        r2_max: f64,
    },
}

/// Which camera of the rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Camera {
    /// The left camera (the rig's frame).
    Left,
    /// The right camera.
    Right,
}

/// The rig as built: true pinhole parameters (the told rig plus its error), the right camera's
/// rotation from the rectified orientation, and each lens's distortion. With no rotation and
/// no distortion it projects exactly as its [`StereoRig`] does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueRig {
    /// Focal length, principal points, baseline and image size as built.
    pub pinhole: StereoRig,
    /// Rotation of the right camera from the rectified orientation (`rectified_from_right`).
    pub right_rotation: UnitQuaternion<f64>,
    /// The left lens.
    pub left_lens: RadialDistortion,
    /// The right lens.
    pub right_lens: RadialDistortion,
}

impl From<StereoRig> for TrueRig {
    fn from(rig: StereoRig) -> Self {
        Self::exact(rig)
    }
}

impl TrueRig {
    /// A rig built exactly as `rig` says.
    pub fn exact(rig: StereoRig) -> Self {
        Self {
            pinhole: rig,
            right_rotation: UnitQuaternion::identity(),
            left_lens: RadialDistortion::default(),
            right_lens: RadialDistortion::default(),
        }
    }

    /// The rig that `told` describes, built with `error`.
    pub fn new(told: &StereoRig, error: &RigError) -> Result<Self, RigErrorInvalid> {
        let pinhole = StereoRig {
            focal_px: told.focal_px + error.focal_px,
            left_cx_px: told.left_cx_px + error.left_cx_px,
            right_cx_px: told.right_cx_px + error.right_cx_px,
            cy_px: told.cy_px + error.cy_px,
            baseline_m: told.baseline_m + error.baseline_m,
            ..*told
        };
        pinhole
            .validate()
            .map_err(|e| RigErrorInvalid::Pinhole(e.to_string()))?;
        let rig = Self {
            pinhole,
            right_rotation: if error.right_rotation_rad == Vector3::zeros() {
                UnitQuaternion::identity()
            } else {
                UnitQuaternion::from_scaled_axis(error.right_rotation_rad)
            },
            left_lens: error.left_lens,
            right_lens: error.right_lens,
        };
        for camera in [Camera::Left, Camera::Right] {
            let lens = rig.lens(camera);
            let r2_max = 1.44 * rig.corner_radius2(camera);
            if !lens.is_monotonic_to(r2_max) {
                return Err(RigErrorInvalid::FoldsOver {
                    camera: match camera {
                        Camera::Left => "left",
                        Camera::Right => "right",
                    },
                    k1: lens.k1,
                    k2: lens.k2,
                    r2_max,
                });
            }
        }
        Ok(rig)
    }

    /// Whether the rig is the rectified pinhole pair of [`TrueRig::pinhole`].
    pub fn is_rectified_pinhole(&self) -> bool {
        self.right_rotation == UnitQuaternion::identity()
            && self.left_lens.is_none()
            && self.right_lens.is_none()
    }

    /// The lens of `camera`.
    pub fn lens(&self, camera: Camera) -> RadialDistortion {
        match camera {
            Camera::Left => self.left_lens,
            Camera::Right => self.right_lens,
        }
    }

    /// Principal column of `camera`, pixels.
    pub fn cx_px(&self, camera: Camera) -> f64 {
        match camera {
            Camera::Left => self.pinhole.left_cx_px,
            Camera::Right => self.pinhole.right_cx_px,
        }
    }

    /// The largest squared normalised radius of an image corner of `camera`.
    pub fn corner_radius2(&self, camera: Camera) -> f64 {
        let r = &self.pinhole;
        let (cx, f) = (self.cx_px(camera), r.focal_px);
        let xs = [-0.5 - cx, r.width_px as f64 - 0.5 - cx];
        let ys = [-0.5 - r.cy_px, r.height_px as f64 - 0.5 - r.cy_px];
        xs.iter()
            .flat_map(|x| ys.iter().map(move |y| (x * x + y * y) / (f * f)))
            .fold(0.0, f64::max)
    }

    /// `camera_from_left`: the left camera frame (the rig's) in `camera`'s frame.
    pub fn camera_from_left(&self, camera: Camera) -> Pose {
        match camera {
            Camera::Left => Pose::identity(),
            Camera::Right if self.right_rotation == UnitQuaternion::identity() => {
                Pose::translation(-self.pinhole.baseline_m, 0.0, 0.0)
            }
            Camera::Right => {
                let left_from_right = Pose::from_parts(
                    Vector3::new(self.pinhole.baseline_m, 0.0, 0.0).into(),
                    self.right_rotation,
                );
                left_from_right.inverse()
            }
        }
    }

    /// The optical centre of the right camera, left camera frame, metres.
    pub fn right_centre(&self) -> Vector3<f64> {
        self.pinhole.right_centre()
    }

    /// The pixel of `camera` that sees the point `p` of that camera's own frame (metres);
    /// `None` on or behind the camera plane.
    pub fn pixel(&self, camera: Camera, p: &Point3<f64>) -> Option<Point2<f64>> {
        if !(p.z > 0.0) {
            return None;
        }
        let x = self
            .lens(camera)
            .distort(Vector2::new(p.x / p.z, p.y / p.z));
        let f = self.pinhole.focal_px;
        Some(Point2::new(
            f * x.x + self.cx_px(camera),
            f * x.y + self.pinhole.cy_px,
        ))
    }

    /// The direction (camera frame, z = 1) of the ray that `camera`'s pixel `(u, v)` sees.
    pub fn ray(&self, camera: Camera, u: f64, v: f64) -> Vector3<f64> {
        let f = self.pinhole.focal_px;
        let xd = Vector2::new((u - self.cx_px(camera)) / f, (v - self.pinhole.cy_px) / f);
        let x = self.lens(camera).undistort(xd);
        Vector3::new(x.x, x.y, 1.0)
    }

    /// Projects a point of the left camera frame (metres) into both images; `None` when it is
    /// on or behind either camera's plane. The simulator's own projection, not the solver's:
    /// for a rectified pinhole rig it is written in the same arithmetic as
    /// [`StereoRig::project`], so the two agree bit for bit, which a test holds.
    pub fn project(&self, p_left: &Point3<f64>) -> Option<StereoPixel> {
        if self.is_rectified_pinhole() {
            if !(p_left.z > 0.0) {
                return None;
            }
            let rig = &self.pinhole;
            let inv_z = rig.focal_px / p_left.z;
            let v = p_left.y * inv_z + rig.cy_px;
            return Some(StereoPixel {
                left: Point2::new(p_left.x * inv_z + rig.left_cx_px, v),
                right: Point2::new((p_left.x - rig.baseline_m) * inv_z + rig.right_cx_px, v),
            });
        }
        let p_right = self.camera_from_left(Camera::Right) * p_left;
        Some(StereoPixel {
            left: self.pixel(Camera::Left, p_left)?,
            right: self.pixel(Camera::Right, &p_right)?,
        })
    }

    /// The rig as built in the solver's camera model: each camera's true intrinsics with its
    /// radial distortion as a `plumb_bob` lens (k1, k2; no tangential terms, k3 = 0; `none`
    /// where it has none), the right camera at [`TrueRig::camera_from_left`]. It projects as
    /// this rig does, to rounding.
    pub fn cameras(&self) -> Rig {
        let camera = |camera: Camera| {
            let r = &self.pinhole;
            let lens = self.lens(camera);
            SolverCamera {
                intrinsics: Intrinsics {
                    fx_px: r.focal_px,
                    fy_px: r.focal_px,
                    cx_px: self.cx_px(camera),
                    cy_px: r.cy_px,
                    width_px: r.width_px,
                    height_px: r.height_px,
                },
                lens: if lens.is_none() {
                    Lens::None
                } else {
                    Lens::PlumbBob(PlumbBob::new([lens.k1, lens.k2, 0.0, 0.0, 0.0]))
                },
            }
        };
        Rig::pair(
            camera(Camera::Left),
            camera(Camera::Right),
            self.camera_from_left(Camera::Right),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distorted() -> TrueRig {
        TrueRig::new(
            &StereoRig::reference(),
            &RigError {
                focal_px: 3.0,
                left_cx_px: -1.5,
                right_cx_px: 2.0,
                cy_px: 0.5,
                baseline_m: 0.00075,
                right_rotation_rad: Vector3::new(1e-3, -5e-4, 2e-4),
                left_lens: RadialDistortion {
                    k1: -0.05,
                    k2: 0.01,
                },
                right_lens: RadialDistortion {
                    k1: 0.03,
                    k2: -0.004,
                },
            },
        )
        .unwrap()
    }

    /// The simulator's projection (its own code) against the solver's, on points over the
    /// view and behind it; and the general path (lenses, the right camera's pose) with no error
    /// against the rectified one, to rounding.
    #[test]
    fn an_exact_rig_projects_as_its_stereo_rig_bit_for_bit() {
        let told = StereoRig::reference();
        let rig = TrueRig::new(&told, &RigError::default()).unwrap();
        assert!(rig.is_rectified_pinhole());
        for i in 0..200 {
            let t = f64::from(i);
            let p = Point3::new(
                0.4 * (0.37 * t).sin(),
                0.3 * (0.53 * t).cos(),
                0.3 + 1.5 * (0.5 + 0.5 * (0.71 * t).sin()),
            );
            assert_eq!(rig.project(&p), told.project(&p).ok(), "{p}");
            let general = StereoPixel {
                left: rig.pixel(Camera::Left, &p).unwrap(),
                right: rig
                    .pixel(Camera::Right, &(rig.camera_from_left(Camera::Right) * p))
                    .unwrap(),
            };
            let exact = rig.project(&p).unwrap();
            assert!((general.left - exact.left).norm() < 1e-9, "{p}");
            assert!((general.right - exact.right).norm() < 1e-9, "{p}");
        }
        for behind in [Point3::new(0.1, 0.0, 0.0), Point3::new(0.1, 0.0, -0.5)] {
            assert_eq!(rig.project(&behind), None);
            assert!(told.project(&behind).is_err());
        }
    }

    /// The rig as built in the solver's camera model (what truth files list) projects as the
    /// simulator does, lenses and the right camera's rotation included.
    #[test]
    fn the_cameras_as_built_project_as_the_rig_does() {
        let rig = distorted();
        let pair = rig.cameras().camera_pair().unwrap();
        for k in 0..200 {
            let p = Point3::new(
                -0.3 + 0.6 * (k % 13) as f64 / 13.0,
                -0.2 + 0.4 * (k % 11) as f64 / 11.0,
                0.5 + (k % 7) as f64 / 7.0,
            );
            let ours = rig.project(&p).unwrap();
            let solver = pair.project(&p).unwrap();
            assert!((ours.left - solver.left).norm() < 1e-9, "{p}");
            assert!((ours.right - solver.right).norm() < 1e-9, "{p}");
        }
        assert_eq!(
            TrueRig::exact(StereoRig::reference()).cameras().rectified(),
            Some(StereoRig::reference())
        );
    }

    #[test]
    fn rays_and_pixels_invert_each_other_through_the_distortion() {
        let rig = distorted();
        for camera in [Camera::Left, Camera::Right] {
            for (u, v) in [(0.0, 0.0), (1279.0, 959.0), (640.0, 100.0), (17.0, 900.0)] {
                let ray = rig.ray(camera, u, v);
                let back = rig.pixel(camera, &Point3::from(ray * 0.9)).unwrap();
                assert!(
                    (back - Point2::new(u, v)).norm() < 1e-9,
                    "{camera:?} {back:?}"
                );
            }
        }
    }

    #[test]
    fn the_distortion_jacobian_is_its_derivative() {
        let lens = RadialDistortion {
            k1: -0.08,
            k2: 0.02,
        };
        let x = Vector2::new(0.31, -0.22);
        let j = lens.jacobian(x);
        let h = 1e-7;
        for k in 0..2 {
            let mut dx = Vector2::zeros();
            dx[k] = h;
            let numeric = (lens.distort(x + dx) - lens.distort(x - dx)) / (2.0 * h);
            assert!((numeric - j.column(k)).norm() < 1e-8);
        }
    }

    #[test]
    fn a_pitched_right_camera_gives_vertical_disparity_of_f_times_the_angle() {
        let told = StereoRig::reference();
        let angle = 1e-3;
        let rig = TrueRig::new(
            &told,
            &RigError {
                right_rotation_rad: Vector3::new(angle, 0.0, 0.0),
                ..RigError::default()
            },
        )
        .unwrap();
        let px = rig.project(&Point3::new(0.0, 0.0, 0.8)).unwrap();
        let dy = px.right.y - px.left.y;
        assert!((dy - told.focal_px * angle).abs() < 0.01, "{dy}");
    }

    #[test]
    fn a_lens_that_folds_over_inside_the_image_is_refused() {
        let error = RigError {
            left_lens: RadialDistortion { k1: -0.8, k2: 0.0 },
            ..RigError::default()
        };
        let refused = TrueRig::new(&StereoRig::reference(), &error);
        assert!(matches!(
            refused,
            Err(RigErrorInvalid::FoldsOver { camera: "left", .. })
        ));
        let error = RigError {
            baseline_m: -0.2,
            ..RigError::default()
        };
        assert!(matches!(
            TrueRig::new(&StereoRig::reference(), &error),
            Err(RigErrorInvalid::Pinhole(_))
        ));
    }
}
