//! The rig as built: the [`Rig`] the methods are told, with the calibration error real rigs
//! carry (focal length, principal points, baseline, a residual rotation of the right camera,
//! and residual distortion of each lens). The renderer draws with it and the ground
//! truth projects with it.

use handeye_solver::camera::Camera as SolverCamera;
use handeye_solver::{Pose, Rig, StereoRig};
use nalgebra::{Point2, Point3, UnitQuaternion, Vector3};

mod lens_error;

pub use lens_error::{LensError, radial_coefficients, radial_is_monotonic_to};

/// How the rig as built differs from the one the methods are told (true minus told).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RigError {
    /// Focal length error of both cameras (fx and fy alike), pixels.
    pub focal_px: f64,
    /// Error of both cameras' fy alone, on top of `focal_px` (a pixel aspect error), pixels.
    pub fy_px: f64,
    /// Principal column error of the left camera, pixels.
    pub left_cx_px: f64,
    /// Principal column error of the right camera, pixels.
    pub right_cx_px: f64,
    /// Principal row error of both cameras, pixels.
    pub cy_px: f64,
    /// Principal row error of the right camera alone, on top of `cy_px`, pixels.
    pub right_cy_px: f64,
    /// Baseline error (the distance between the optical centres), metres.
    pub baseline_m: f64,
    /// The right camera's centre moved after the baseline error, in the left camera's frame,
    /// metres.
    pub right_shift_m: Vector3<f64>,
    /// Rotation of the right camera from its told orientation, a rotation vector in the right
    /// camera's frame (x right, y down, z forward), radians; about x it gives a vertical
    /// disparity of about `f * angle` pixels.
    pub right_rotation_rad: Vector3<f64>,
    /// Residual distortion of the left lens.
    pub left_lens: LensError,
    /// Residual distortion of the right lens.
    pub right_lens: LensError,
}

/// Why a rig error cannot be built into a rig.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigErrorInvalid {
    /// The true cameras are not a rig (a non-positive focal length or baseline).
    #[error("the true rig is not a rig: {0}")]
    Pinhole(String),
    /// A lens error does not fit the lens (tangential terms on a fisheye lens).
    #[error("the {camera} lens: {message}")]
    Lens {
        /// "left" or "right".
        camera: &'static str,
        /// What does not fit.
        message: String,
    },
    /// A radial lens folds over inside the image (its distorted radius stops growing).
    #[error(
        "the {camera} lens's distortion (k1 = {k1}, k2 = {k2}{}) folds over inside the image: \
         1 + 3 k1 r^2 + 5 k2 r^4{} must stay positive up to the image corner (r^2 = {r2_max:.3})",
        if *k3 == 0.0 { String::new() } else { format!(", k3 = {k3}") },
        if *k3 == 0.0 { "" } else { " + 7 k3 r^6" }
    )]
    FoldsOver {
        /// "left" or "right".
        camera: &'static str,
        /// The lens's k1.
        k1: f64,
        /// The lens's k2.
        k2: f64,
        /// The lens's k3.
        k3: f64,
        /// Squared normalised radius of the farthest image corner, with a 20 % margin.
        r2_max: f64,
    },
}

/// Which camera of the rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Camera {
    /// The left camera (the rig's frame), or the only one.
    Left,
    /// The right camera of a pair.
    Right,
}

impl Camera {
    /// "left" or "right".
    pub fn name(self) -> &'static str {
        match self {
            Camera::Left => "left",
            Camera::Right => "right",
        }
    }
}

/// What the renderer needs of one camera: the camera as built, placed in the rig.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawnCamera {
    /// Its intrinsics and lens.
    pub camera: SolverCamera,
    /// The largest squared normalised radius of an image corner.
    pub corner_radius2: f64,
    /// The left camera frame (the rig's) in this camera's frame.
    pub camera_from_left: Pose,
}

/// The rig as built: its cameras (the told rig plus its error). A rectified pinhole pair
/// projects in the arithmetic of [`StereoRig::project`], bit for bit; any other rig through
/// each camera's own model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueRig {
    /// The cameras as built.
    cameras: Rig,
    /// The rectified pair they are, if they are one.
    rectified: Option<StereoRig>,
}

impl TrueRig {
    /// A rig built exactly as `rig` says (a [`Rig`], or a [`StereoRig`] as one).
    pub fn exact(rig: impl Into<Rig>) -> Self {
        let rig = rig.into();
        Self {
            cameras: rig,
            rectified: rig.rectified(),
        }
    }

    /// The rig that `told` describes, built with `error` (the right camera's errors unused
    /// for one camera).
    pub fn new(told: &Rig, error: &RigError) -> Result<Self, RigErrorInvalid> {
        let camera = |which: Camera, camera: &SolverCamera| {
            let (cx_px, cy_px, lens) = match which {
                Camera::Left => (error.left_cx_px, error.cy_px, &error.left_lens),
                Camera::Right => (
                    error.right_cx_px,
                    error.cy_px + error.right_cy_px,
                    &error.right_lens,
                ),
            };
            let mut built = *camera;
            let i = &mut built.intrinsics;
            i.fx_px += error.focal_px;
            i.fy_px += error.focal_px + error.fy_px;
            i.cx_px += cx_px;
            i.cy_px += cy_px;
            built.lens = lens
                .added_to(&camera.lens)
                .map_err(|message| RigErrorInvalid::Lens {
                    camera: which.name(),
                    message,
                })?;
            Ok(built)
        };
        let left = camera(Camera::Left, &told.left)?;
        let unmoved = error.baseline_m == 0.0
            && error.right_shift_m == Vector3::zeros()
            && error.right_rotation_rad == Vector3::zeros();
        let cameras = match &told.right {
            None => Rig::one(left),
            Some(right) if unmoved => Rig::pair(
                left,
                camera(Camera::Right, &right.camera)?,
                right.right_from_left,
            ),
            Some(right) => {
                let left_from_right = right.right_from_left.inverse();
                let centre = left_from_right.translation.vector;
                let distance = centre.norm();
                if !(distance + error.baseline_m > 0.0) {
                    return Err(RigErrorInvalid::Pinhole(format!(
                        "the baseline as built, {:.3} mm, must be positive",
                        (distance + error.baseline_m) * 1e3
                    )));
                }
                // The centre moves along the baseline (for a rectified pair `b / b` is 1
                // exactly, so the baseline is `b + error`).
                let centre = centre + centre / distance * error.baseline_m + error.right_shift_m;
                let rotation = if error.right_rotation_rad == Vector3::zeros() {
                    left_from_right.rotation
                } else {
                    left_from_right.rotation
                        * UnitQuaternion::from_scaled_axis(error.right_rotation_rad)
                };
                let right_from_left = if rotation == UnitQuaternion::identity() {
                    Pose::translation(-centre.x, -centre.y, -centre.z)
                } else {
                    Pose::from_parts(centre.into(), rotation).inverse()
                };
                Rig::pair(left, camera(Camera::Right, &right.camera)?, right_from_left)
            }
        };
        cameras
            .validate()
            .map_err(|e| RigErrorInvalid::Pinhole(e.to_string()))?;
        let rig = Self::exact(cameras);
        for which in [Camera::Left, Camera::Right] {
            let Some(camera) = rig.camera(which) else {
                continue;
            };
            let Some(radial) = radial_coefficients(&camera.lens) else {
                continue;
            };
            let r2_max = 1.44 * corner_radius2(camera);
            if !radial_is_monotonic_to(radial, r2_max) {
                let [k1, k2, k3] = radial;
                return Err(RigErrorInvalid::FoldsOver {
                    camera: which.name(),
                    k1,
                    k2,
                    k3,
                    r2_max,
                });
            }
        }
        Ok(rig)
    }

    /// The cameras as built, in the solver's camera model (what truth files list).
    pub fn cameras(&self) -> Rig {
        self.cameras
    }

    /// The rectified pinhole pair the rig as built is, if it is one.
    pub fn rectified(&self) -> Option<StereoRig> {
        self.rectified
    }

    /// `camera` as built; `None` for the right camera of a one-camera rig.
    pub fn camera(&self, camera: Camera) -> Option<&SolverCamera> {
        match camera {
            Camera::Left => Some(&self.cameras.left),
            Camera::Right => self.cameras.right.as_ref().map(|r| &r.camera),
        }
    }

    /// `camera_from_left`: the left camera frame (the rig's) in `camera`'s frame.
    pub fn camera_from_left(&self, camera: Camera) -> Option<Pose> {
        match camera {
            Camera::Left => Some(Pose::identity()),
            Camera::Right => self.cameras.right.as_ref().map(|r| r.right_from_left),
        }
    }

    /// The left camera's image size (width, height), pixels.
    pub fn image_size(&self) -> (u32, u32) {
        let i = &self.cameras.left.intrinsics;
        (i.width_px, i.height_px)
    }

    /// The optical centre of the right camera, left camera frame, metres; `None` for one
    /// camera.
    pub fn right_centre(&self) -> Option<Vector3<f64>> {
        if let Some(rectified) = &self.rectified {
            return Some(rectified.right_centre());
        }
        let right = self.cameras.right.as_ref()?;
        Some(right.right_from_left.inverse().translation.vector)
    }

    /// The pixel of `camera` that sees the point `p` of that camera's own frame (metres);
    /// `None` on or behind the camera plane, or for a camera the rig has not.
    pub fn pixel(&self, camera: Camera, p: &Point3<f64>) -> Option<Point2<f64>> {
        self.camera(camera)?.project(p).ok()
    }

    /// The direction (camera frame, z = 1) of the ray that `camera`'s pixel `(u, v)` sees;
    /// `None` where the lens made no such pixel or the rig has no such camera.
    pub fn ray(&self, camera: Camera, u: f64, v: f64) -> Option<Vector3<f64>> {
        let x = self.camera(camera)?.undistort(&Point2::new(u, v)).ok()?;
        Some(Vector3::new(x.x, x.y, 1.0))
    }

    /// Projects a point of the left camera frame (metres) into each image: the left pixel and
    /// the right one (`None` on or behind that camera's plane, or where the rig has no right
    /// camera). The simulator's own projection, not the solver's: for a rectified pinhole
    /// pair it is written in the same arithmetic as [`StereoRig::project`], so the two agree
    /// bit for bit, which a test holds.
    pub fn project(&self, p_left: &Point3<f64>) -> [Option<Point2<f64>>; 2] {
        if let Some(rig) = &self.rectified {
            if !(p_left.z > 0.0) {
                return [None, None];
            }
            let inv_z = rig.focal_px / p_left.z;
            let v = p_left.y * inv_z + rig.cy_px;
            return [
                Some(Point2::new(p_left.x * inv_z + rig.left_cx_px, v)),
                Some(Point2::new(
                    (p_left.x - rig.baseline_m) * inv_z + rig.right_cx_px,
                    v,
                )),
            ];
        }
        let right = self
            .camera_from_left(Camera::Right)
            .and_then(|right_from_left| self.pixel(Camera::Right, &(right_from_left * p_left)));
        [self.pixel(Camera::Left, p_left), right]
    }

    /// `camera` as the renderer draws it. Fails for a camera the rig has not, or an image of
    /// another size than the left one's (the renderer draws both at one size).
    pub fn drawn(&self, camera: Camera) -> Result<DrawnCamera, String> {
        let (Some(c), Some(camera_from_left)) =
            (self.camera(camera), self.camera_from_left(camera))
        else {
            return Err(format!("the rig has no {} camera", camera.name()));
        };
        let i = &c.intrinsics;
        if (i.width_px, i.height_px) != self.image_size() {
            return Err(format!(
                "the renderer draws both images at one size; the right camera's is {} x {} px, \
                 the left one's {} x {} px",
                i.width_px,
                i.height_px,
                self.image_size().0,
                self.image_size().1
            ));
        }
        Ok(DrawnCamera {
            camera: *c,
            corner_radius2: corner_radius2(c),
            camera_from_left,
        })
    }
}

/// The largest squared normalised radius of an image corner of `camera` (pixel centres at
/// integers, the image from -0.5 to size - 0.5).
fn corner_radius2(camera: &SolverCamera) -> f64 {
    let i = &camera.intrinsics;
    let aspect2 = (i.fx_px / i.fy_px).powi(2);
    let xs = [-0.5 - i.cx_px, i.width_px as f64 - 0.5 - i.cx_px];
    let ys = [-0.5 - i.cy_px, i.height_px as f64 - 0.5 - i.cy_px];
    xs.iter()
        .flat_map(|x| {
            ys.iter()
                .map(move |y| (x * x + y * y * aspect2) / (i.fx_px * i.fx_px))
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use handeye_solver::camera::Lens;

    use super::*;

    fn told() -> Rig {
        StereoRig::reference().into()
    }

    fn error() -> RigError {
        RigError {
            focal_px: 3.0,
            left_cx_px: -1.5,
            right_cx_px: 2.0,
            cy_px: 0.5,
            baseline_m: 0.00075,
            right_rotation_rad: Vector3::new(1e-3, -5e-4, 2e-4),
            left_lens: LensError {
                k1: -0.05,
                k2: 0.01,
                ..LensError::default()
            },
            right_lens: LensError {
                k1: 0.03,
                k2: -0.004,
                ..LensError::default()
            },
            ..RigError::default()
        }
    }

    /// The simulator's projection (its own code) against the solver's, on points over the
    /// view and behind it; and each camera's own model against the rectified arithmetic, to
    /// rounding.
    #[test]
    fn an_exact_rig_projects_as_its_stereo_rig_bit_for_bit() {
        let stereo = StereoRig::reference();
        let rig = TrueRig::new(&told(), &RigError::default()).unwrap();
        assert_eq!(rig.rectified(), Some(stereo));
        for i in 0..200 {
            let t = f64::from(i);
            let p = Point3::new(
                0.4 * (0.37 * t).sin(),
                0.3 * (0.53 * t).cos(),
                0.3 + 1.5 * (0.5 + 0.5 * (0.71 * t).sin()),
            );
            let solver = stereo.project(&p).unwrap();
            assert_eq!(
                rig.project(&p),
                [Some(solver.left), Some(solver.right)],
                "{p}"
            );
            let right_from_left = rig.camera_from_left(Camera::Right).unwrap();
            let left = rig.pixel(Camera::Left, &p).unwrap();
            let right = rig.pixel(Camera::Right, &(right_from_left * p)).unwrap();
            assert!((left - solver.left).norm() < 1e-9, "{p}");
            assert!((right - solver.right).norm() < 1e-9, "{p}");
        }
        for behind in [Point3::new(0.1, 0.0, 0.0), Point3::new(0.1, 0.0, -0.5)] {
            assert_eq!(rig.project(&behind), [None, None]);
            assert!(stereo.project(&behind).is_err());
        }
    }

    /// Each error lands where it says: both focal lengths, each principal point, the lenses'
    /// first two coefficients, the baseline along itself and the right camera's rotation in
    /// its own frame.
    #[test]
    fn the_cameras_as_built_carry_each_error() {
        let (stereo, e) = (StereoRig::reference(), error());
        let rig = TrueRig::new(&told(), &e).unwrap();
        assert_eq!(rig.rectified(), None);
        let left = rig.camera(Camera::Left).unwrap();
        let right = rig.camera(Camera::Right).unwrap();
        assert_eq!(left.intrinsics.fx_px, stereo.focal_px + 3.0);
        assert_eq!(left.intrinsics.fy_px, stereo.focal_px + 3.0);
        assert_eq!(left.intrinsics.cx_px, stereo.left_cx_px - 1.5);
        assert_eq!(right.intrinsics.cx_px, stereo.right_cx_px + 2.0);
        assert_eq!(right.intrinsics.cy_px, stereo.cy_px + 0.5);
        assert_eq!(left.lens.name(), "plumb_bob");
        assert_eq!(left.lens.coefficients(), vec![-0.05, 0.01, 0.0, 0.0, 0.0]);
        assert_eq!(radial_coefficients(&right.lens), Some([0.03, -0.004, 0.0]));
        let centre = rig.right_centre().unwrap();
        assert!((centre - Vector3::new(stereo.baseline_m + 0.00075, 0.0, 0.0)).norm() < 1e-15);
        let left_from_right = rig.camera_from_left(Camera::Right).unwrap().inverse();
        let angle = left_from_right
            .rotation
            .angle_to(&UnitQuaternion::from_scaled_axis(e.right_rotation_rad));
        assert!(angle < 1e-15, "{angle}");
    }

    /// A general told pair (verged, a rational lens) keeps its pose exactly with no error, and
    /// moves its right camera along the baseline with a baseline error.
    #[test]
    fn a_general_pair_is_built_around_its_own_pose() {
        let mut general = told();
        general.left.lens = Lens::from_coefficients(
            "rational_polynomial",
            &[0.1, -0.02, 0.001, -0.0005, 0.0, 0.05, 0.0, 0.0],
        )
        .unwrap();
        let right = general.right.as_mut().unwrap();
        right.right_from_left = Pose::from_parts(
            Vector3::new(-0.12, 0.01, 0.02).into(),
            UnitQuaternion::from_euler_angles(0.01, 0.17, -0.02),
        );
        let exact = TrueRig::new(&general, &RigError::default()).unwrap();
        assert_eq!(exact.cameras(), general);
        let longer = TrueRig::new(
            &general,
            &RigError {
                baseline_m: 0.01,
                ..RigError::default()
            },
        )
        .unwrap();
        let (a, b) = (
            exact.right_centre().unwrap(),
            longer.right_centre().unwrap(),
        );
        assert!((b.norm() - a.norm() - 0.01).abs() < 1e-15);
        assert!(a.normalize().dot(&b.normalize()) > 1.0 - 1e-15);
        assert_eq!(
            exact.drawn(Camera::Left).unwrap().camera.lens,
            general.left.lens
        );
    }

    #[test]
    fn rays_and_pixels_invert_each_other_through_the_distortion() {
        let rig = TrueRig::new(&told(), &error()).unwrap();
        for camera in [Camera::Left, Camera::Right] {
            for (u, v) in [(0.0, 0.0), (1279.0, 959.0), (640.0, 100.0), (17.0, 900.0)] {
                let ray = rig.ray(camera, u, v).unwrap();
                let back = rig.pixel(camera, &Point3::from(ray * 0.9)).unwrap();
                assert!(
                    (back - Point2::new(u, v)).norm() < 1e-9,
                    "{camera:?} {back:?}"
                );
            }
        }
    }

    #[test]
    fn a_pitched_right_camera_gives_vertical_disparity_of_f_times_the_angle() {
        let stereo = StereoRig::reference();
        let angle = 1e-3;
        let rig = TrueRig::new(
            &told(),
            &RigError {
                right_rotation_rad: Vector3::new(angle, 0.0, 0.0),
                ..RigError::default()
            },
        )
        .unwrap();
        let [Some(left), Some(right)] = rig.project(&Point3::new(0.0, 0.0, 0.8)) else {
            panic!("not seen");
        };
        let dy = right.y - left.y;
        assert!((dy - stereo.focal_px * angle).abs() < 0.01, "{dy}");
    }

    #[test]
    fn a_one_camera_rig_has_no_right_image() {
        let rig = TrueRig::new(&Rig::one(StereoRig::reference().left_camera()), &error()).unwrap();
        let [left, right] = rig.project(&Point3::new(0.0, 0.0, 0.8));
        assert!(left.is_some() && right.is_none());
        assert_eq!(rig.right_centre(), None);
        assert!(rig.drawn(Camera::Right).is_err());
        let drawn = rig.drawn(Camera::Left).unwrap();
        assert_eq!(
            radial_coefficients(&drawn.camera.lens),
            Some([-0.05, 0.01, 0.0])
        );
    }

    /// The rest of the errors: fy alone, the right camera's principal row, its centre moved
    /// across the baseline, tangential terms and k3 (added to a rational lens's own), and the
    /// refusals of what does not fit.
    #[test]
    fn every_intrinsic_lens_coefficient_and_the_pose_carry_an_error() {
        let mut told = told();
        let rational = [0.1, -0.02, 0.001, -0.0005, 0.003, 0.05, 0.0, 0.0];
        told.right.as_mut().unwrap().camera.lens =
            Lens::from_coefficients("rational_polynomial", &rational).unwrap();
        let lens = LensError {
            k1: 0.01,
            p1: 2e-4,
            p2: -1e-4,
            k3: 0.002,
            ..LensError::default()
        };
        let e = RigError {
            fy_px: 1.5,
            right_cy_px: -0.7,
            right_shift_m: Vector3::new(0.0, 0.001, -0.002),
            left_lens: lens,
            right_lens: lens,
            ..RigError::default()
        };
        let rig = TrueRig::new(&told, &e).unwrap();
        let stereo = StereoRig::reference();
        let (left, right) = (
            rig.camera(Camera::Left).unwrap(),
            rig.camera(Camera::Right).unwrap(),
        );
        assert_eq!(left.intrinsics.fx_px, stereo.focal_px);
        assert_eq!(left.intrinsics.fy_px, stereo.focal_px + 1.5);
        assert_eq!(left.intrinsics.cy_px, stereo.cy_px);
        assert_eq!(right.intrinsics.cy_px, stereo.cy_px - 0.7);
        assert_eq!(
            left.lens.coefficients(),
            vec![0.01, 0.0, 2e-4, -1e-4, 0.002]
        );
        let expected: Vec<f64> = rational
            .iter()
            .zip([0.01, 0.0, 2e-4, -1e-4, 0.002, 0.0, 0.0, 0.0])
            .map(|(c, e)| c + e)
            .collect();
        assert_eq!(right.lens.coefficients(), expected);
        let centre = rig.right_centre().unwrap();
        let moved = Vector3::new(stereo.baseline_m, 0.001, -0.002);
        assert!((centre - moved).norm() < 1e-15, "{centre}");
        // Tangential terms on a fisheye lens, and a k3 that folds the lens, are refused.
        let mut fisheye = told;
        fisheye.left.lens = Lens::from_coefficients("equidistant", &[0.0; 4]).unwrap();
        assert!(matches!(
            TrueRig::new(&fisheye, &e),
            Err(RigErrorInvalid::Lens { camera: "left", .. })
        ));
        let folding = RigError {
            left_lens: LensError {
                k3: -2.0,
                ..LensError::default()
            },
            ..RigError::default()
        };
        let refused = TrueRig::new(&self::told(), &folding).unwrap_err();
        assert!(refused.to_string().contains("k3 = -2"), "{refused}");
    }

    #[test]
    fn a_lens_that_folds_over_inside_the_image_is_refused() {
        let error = RigError {
            left_lens: LensError {
                k1: -0.8,
                ..LensError::default()
            },
            ..RigError::default()
        };
        let refused = TrueRig::new(&told(), &error);
        assert!(matches!(
            refused,
            Err(RigErrorInvalid::FoldsOver { camera: "left", .. })
        ));
        let error = RigError {
            baseline_m: -0.2,
            ..RigError::default()
        };
        assert!(matches!(
            TrueRig::new(&told(), &error),
            Err(RigErrorInvalid::Pinhole(_))
        ));
    }
}
