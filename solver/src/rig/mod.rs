//! The cameras that observe the board: one camera, or a pair of cameras with the right one's
//! pose ([`Rig`]). The seed's rectified parallel pair ([`StereoRig`]) is one case of a pair,
//! recognised wherever it occurs so that it triangulates with the seed's eq. (1).

mod pair;
mod rectified;

pub use pair::CameraPair;
pub use rectified::{StereoPixel, StereoPixelCovariance, StereoRig};

use nalgebra::{Translation3, UnitQuaternion};

use crate::camera::{Camera, Lens};
use crate::geometry::validate_pose;
use crate::{HandEyeError, Pose, Result};

/// One camera or a pair. Every point the rig reports is in the left (or only) camera's
/// optical frame (x right, y down, z forward, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rig {
    /// The left camera of a pair, or the only camera.
    pub left: Camera,
    /// The right camera of a pair and its pose; `None` for one camera.
    pub right: Option<RightCamera>,
}

/// The right camera of a pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RightCamera {
    /// Its intrinsics and lens.
    pub camera: Camera,
    /// The pose of the left camera in the right camera's frame (`p_right = right_from_left *
    /// p_left`), metres; a rectified pair with baseline `b` has the translation `(-b, 0, 0)`.
    pub right_from_left: Pose,
}

impl Rig {
    /// One camera.
    pub fn one(camera: Camera) -> Self {
        Self {
            left: camera,
            right: None,
        }
    }

    /// A pair: `right` at `right_from_left`.
    pub fn pair(left: Camera, right: Camera, right_from_left: Pose) -> Self {
        Self {
            left,
            right: Some(RightCamera {
                camera: right,
                right_from_left,
            }),
        }
    }

    /// The number of cameras, 1 or 2.
    pub fn camera_count(&self) -> usize {
        1 + usize::from(self.right.is_some())
    }

    /// The pair, for what needs both cameras. Fails for one camera.
    pub fn camera_pair(&self) -> Result<CameraPair> {
        match self.right {
            Some(right) => Ok(CameraPair::new(self.left, right)),
            None => Err(HandEyeError::InvalidRig {
                reason: "observations by both cameras need a rig of two cameras; this rig has \
                         one"
                .into(),
            }),
        }
    }

    /// The rectified parallel pair this rig is, if it is one: two ideal pinholes with one
    /// focal length (fx = fy), one principal row and one image size, the right camera
    /// translated along the left one's +x axis and not rotated.
    pub fn rectified(&self) -> Option<StereoRig> {
        let right = self.right.as_ref()?;
        let (l, r) = (&self.left.intrinsics, &right.camera.intrinsics);
        let pose = &right.right_from_left;
        let q = pose.rotation.quaternion();
        let t = pose.translation.vector;
        let parallel = q.i == 0.0 && q.j == 0.0 && q.k == 0.0 && t.y == 0.0 && t.z == 0.0;
        let pinholes = self.left.lens == Lens::None && right.camera.lens == Lens::None;
        let shared = l.fx_px == l.fy_px
            && r.fx_px == l.fx_px
            && r.fy_px == l.fy_px
            && r.cy_px == l.cy_px
            && (r.width_px, r.height_px) == (l.width_px, l.height_px);
        (parallel && pinholes && shared).then_some(StereoRig {
            focal_px: l.fx_px,
            left_cx_px: l.cx_px,
            right_cx_px: r.cx_px,
            cy_px: l.cy_px,
            baseline_m: -t.x,
            width_px: l.width_px,
            height_px: l.height_px,
        })
    }

    /// Checks every camera, the right camera's pose (finite, a unit rotation) and a pair's
    /// baseline (positive; a rectified pair's along +x).
    pub fn validate(&self) -> Result<()> {
        if let Some(rectified) = self.rectified() {
            return rectified.validate();
        }
        self.left.validate()?;
        let Some(right) = &self.right else {
            return Ok(());
        };
        right.camera.validate()?;
        validate_pose(
            &right.right_from_left,
            &"the right camera's pose right_from_left",
        )?;
        if right.right_from_left.translation.vector.norm() <= 0.0 {
            return Err(HandEyeError::InvalidRig {
                reason: "the two cameras share their optical centre (a zero baseline)".into(),
            });
        }
        Ok(())
    }
}

impl From<StereoRig> for Rig {
    /// The rectified pair as a rig: its two cameras, the right one `baseline_m` along +x.
    fn from(rig: StereoRig) -> Self {
        Self {
            left: rig.left_camera(),
            right: Some(rectified_right(&rig)),
        }
    }
}

/// The right camera of a rectified pair, `baseline_m` along the left camera's +x.
fn rectified_right(rig: &StereoRig) -> RightCamera {
    RightCamera {
        camera: rig.right_camera(),
        right_from_left: Pose::from_parts(
            Translation3::new(-rig.baseline_m, 0.0, 0.0),
            UnitQuaternion::identity(),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rectified_pair_is_recognised_exactly() {
        let stereo = StereoRig::reference();
        assert_eq!(Rig::from(stereo).rectified(), Some(stereo));
    }

    #[test]
    fn a_verged_or_distorted_pair_is_not_rectified() {
        let stereo = StereoRig::reference();
        let mut verged = Rig::from(stereo);
        let right = verged.right.as_mut().unwrap();
        right.right_from_left.rotation = UnitQuaternion::from_euler_angles(0.0, 0.1, 0.0);
        assert_eq!(verged.rectified(), None);
        let mut distorted = Rig::from(stereo);
        distorted.left.lens =
            Lens::from_coefficients("plumb_bob", &[-0.1, 0.0, 0.0, 0.0, 0.0]).unwrap();
        assert_eq!(distorted.rectified(), None);
        assert!(Rig::one(stereo.left_camera()).camera_pair().is_err());
    }
}
