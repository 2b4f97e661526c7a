//! `[rig]`: the cameras and where they stand, with its keys' ranges and meanings. The shorthand
//! keys (`focal_px`, `baseline_mm`, ...) describe the seed's rectified pair; `left` and `right`
//! give cameras of their own (a camera file or inline keys) at a pose of their own
//! (`right_from_left_mm`, `right_from_left_rpy_deg`). [`RigSection::told_rig`] is the rig the
//! methods are told. The rig's per-trial variation is `crate::sources::setup_variation`'s, its
//! calibration error `crate::sources::rig_error`'s.

use std::path::Path;

use handeye_solver::{Pose, Rig};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::camera_spec::{CameraSpec, RigProblem, problem};
use crate::keys::{KeyDoc, Unit};

/// The cameras and where they stand: the rectified stereo rig of the shorthand keys
/// (`focal_px` to `height_px`, `baseline_mm`), or cameras of their own (`left`, `right`) at a
/// pose of their own (`right_from_left_mm`, `right_from_left_rpy_deg`); see
/// [`RigSection::told_rig`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RigSection {
    /// Focal length of both cameras, pixels.
    pub focal_px: f64,
    /// Principal column of the left camera, pixels.
    pub left_cx_px: f64,
    /// Principal column of the right camera, pixels.
    pub right_cx_px: f64,
    /// Principal row of both, pixels.
    pub cy_px: f64,
    /// Baseline, millimetres.
    pub baseline_mm: f64,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Cameras that see the board: 2 (the stereo rig) or 1 (its left camera alone, the board's
    /// pose from each view by PnP). Default: 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cameras: Option<u32>,
    /// The left (or only) camera: a camera file or its keys inline (see
    /// [`CameraSpec`]); in place of the shorthand keys above. Default: the shorthand keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left: Option<CameraSpec>,
    /// The right camera of a pair given by `left`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right: Option<CameraSpec>,
    /// The right camera's pose `right_from_left` (`p_right = R p_left + t`), its translation
    /// `t`: the left camera's centre in the right camera's frame, millimetres. Default:
    /// `[-baseline_mm, 0, 0]`, the rectified pair.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right_from_left_mm: Option<[f64; 3]>,
    /// The same pose's rotation `R` as roll, pitch, yaw (about x, then y, then z), degrees.
    /// Default: 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub right_from_left_rpy_deg: Option<[f64; 3]>,
    /// Eye-to-hand: left camera centre in the robot base frame, millimetres. Default:
    /// [`RIG_POSITION_MM`].
    pub position_mm: Option<[f64; 3]>,
    /// Eye-to-hand: a base-frame point on the left camera's optical axis, millimetres (image
    /// rows point as nearly as they can along the base's -z). Default: [`RIG_LOOKS_AT_MM`].
    pub looks_at_mm: Option<[f64; 3]>,
    /// Eye-in-hand: `T_ee_cam` translation (the left camera centre in the flange frame),
    /// millimetres. Default: [`RIG_MOUNT_MM`].
    pub mount_mm: Option<[f64; 3]>,
    /// Eye-in-hand: `T_ee_cam` rotation as roll, pitch, yaw (about x, then y, then z of the
    /// flange), degrees. Default: 0 (the camera looks along the tool z axis).
    pub mount_rpy_deg: Option<[f64; 3]>,
    /// Eye-to-hand: per-trial variation of the rig's placement (`T_base_cam`), translation
    /// per axis, 1 sigma, millimetres; each trial's truth differs, the robot program does not.
    /// Default: 0.
    pub placement_sigma_mm: Option<f64>,
    /// Eye-to-hand: the same, rotation per axis (camera frame), 1 sigma, degrees. Default: 0.
    pub placement_sigma_deg: Option<f64>,
    /// Eye-in-hand: per-trial variation of the rig's mount (`T_ee_cam`), translation per axis,
    /// 1 sigma, millimetres. Default: 0.
    pub mount_sigma_mm: Option<f64>,
    /// Eye-in-hand: the same, rotation per axis (camera frame), 1 sigma, degrees. Default: 0.
    pub mount_sigma_deg: Option<f64>,
}

/// Default `[rig]` `position_mm`: 1.4 m out along base x.
pub const RIG_POSITION_MM: [f64; 3] = [1400.0, 50.0, 750.0];
/// Default `[rig]` `looks_at_mm`: back and down towards the arm.
pub const RIG_LOOKS_AT_MM: [f64; 3] = [400.0, 50.0, 400.0];
/// Default `[rig]` `mount_mm` (eye-in-hand): the left camera half a baseline beside the tool
/// axis, 100 mm out along it, so that the rig's middle is on the axis.
pub const RIG_MOUNT_MM: [f64; 3] = [-75.0, 0.0, 100.0];

impl RigSection {
    /// `cameras`, or its default (2).
    pub fn cameras(&self) -> u32 {
        self.cameras.unwrap_or(2)
    }

    /// `position_mm`, or its default.
    pub fn position_mm(&self) -> [f64; 3] {
        self.position_mm.unwrap_or(RIG_POSITION_MM)
    }

    /// `looks_at_mm`, or its default.
    pub fn looks_at_mm(&self) -> [f64; 3] {
        self.looks_at_mm.unwrap_or(RIG_LOOKS_AT_MM)
    }

    /// `mount_mm`, or its default.
    pub fn mount_mm(&self) -> [f64; 3] {
        self.mount_mm.unwrap_or(RIG_MOUNT_MM)
    }

    /// `mount_rpy_deg`, or its default.
    pub fn mount_rpy_deg(&self) -> [f64; 3] {
        self.mount_rpy_deg.unwrap_or([0.0; 3])
    }

    /// The rectified pair of the shorthand keys, in metres.
    pub fn stereo_rig(&self) -> handeye_solver::StereoRig {
        handeye_solver::StereoRig {
            focal_px: self.focal_px,
            left_cx_px: self.left_cx_px,
            right_cx_px: self.right_cx_px,
            cy_px: self.cy_px,
            baseline_m: self.baseline_mm * 1e-3,
            width_px: self.width_px,
            height_px: self.height_px,
        }
    }
}

impl Default for RigSection {
    fn default() -> Self {
        let rig = handeye_solver::StereoRig::reference();
        Self {
            focal_px: rig.focal_px,
            left_cx_px: rig.left_cx_px,
            right_cx_px: rig.right_cx_px,
            cy_px: rig.cy_px,
            baseline_mm: rig.baseline_m * 1e3,
            width_px: rig.width_px,
            height_px: rig.height_px,
            cameras: None,
            left: None,
            right: None,
            right_from_left_mm: None,
            right_from_left_rpy_deg: None,
            position_mm: None,
            looks_at_mm: None,
            mount_mm: None,
            mount_rpy_deg: None,
            placement_sigma_mm: None,
            placement_sigma_deg: None,
            mount_sigma_mm: None,
            mount_sigma_deg: None,
        }
    }
}

impl RigSection {
    /// The rig the methods are told. Without `left`, the shorthand keys' pinholes (`focal_px`,
    /// `left_cx_px`, `right_cx_px`, `cy_px`, `width_px`, `height_px`); with it, `left` and
    /// (for two cameras) `right`, files relative to `dir` (the scenario file's folder). A
    /// pair's right camera sits at `right_from_left_mm` / `right_from_left_rpy_deg`, by
    /// default `baseline_mm` along the left camera's +x: the rectified pair.
    pub fn told_rig(&self, dir: &Path) -> Result<Rig, RigProblem> {
        let default = RigSection::default();
        let pair = self.cameras() == 2;
        let (left, right) = match (&self.left, &self.right) {
            (None, None) => {
                let stereo = self.stereo_rig();
                (stereo.left_camera(), Some(stereo.right_camera()))
            }
            (None, Some(_)) => {
                return Err(problem(
                    &["right"],
                    "`right` needs `left` too (or neither: the shorthand keys)".into(),
                ));
            }
            (Some(left), right) => {
                let shorthand: [(&'static str, bool); 6] = [
                    ("focal_px", self.focal_px != default.focal_px),
                    ("left_cx_px", self.left_cx_px != default.left_cx_px),
                    ("right_cx_px", self.right_cx_px != default.right_cx_px),
                    ("cy_px", self.cy_px != default.cy_px),
                    ("width_px", self.width_px != default.width_px),
                    ("height_px", self.height_px != default.height_px),
                ];
                if let Some((key, _)) = shorthand.iter().find(|(_, given)| *given) {
                    return Err(problem(
                        &[key],
                        format!(
                            "`left` gives the cameras' intrinsics and image size: remove \
                             `{key}` (or `left`, to use the shorthand keys)"
                        ),
                    ));
                }
                let right = match (right, pair) {
                    (Some(spec), true) => Some(spec.camera("right", dir)?),
                    (None, true) => {
                        return Err(problem(
                            &["left"],
                            "a pair (`cameras = 2`, the default) needs `right` beside `left` \
                             (or `cameras = 1` for the left camera alone)"
                                .into(),
                        ));
                    }
                    (Some(_), false) => {
                        return Err(problem(
                            &["right"],
                            "`cameras = 1` uses the left camera alone: remove `right`".into(),
                        ));
                    }
                    (None, false) => None,
                };
                (left.camera("left", dir)?, right)
            }
        };
        let pose_given =
            self.right_from_left_mm.is_some() || self.right_from_left_rpy_deg.is_some();
        if pose_given && !pair {
            return Err(problem(
                &[self.pose_key()],
                "`cameras = 1` has no right camera to place: remove the key".into(),
            ));
        }
        if self.right_from_left_mm.is_some() && self.baseline_mm != default.baseline_mm {
            return Err(problem(
                &["baseline_mm"],
                "`right_from_left_mm` places the right camera: remove `baseline_mm`".into(),
            ));
        }
        // The shorthand keys describe a pair even for one camera, whose right camera the
        // observers then leave unused.
        let rig = match right {
            Some(right) => Rig::pair(left, right, self.right_from_left()),
            None => Rig::one(left),
        };
        rig.validate().map_err(|e| {
            let key = match (&self.left, pose_given) {
                (_, true) => self.pose_key(),
                (Some(_), false) => "left",
                (None, false) => "focal_px",
            };
            problem(&[key], e.to_string())
        })?;
        Ok(rig)
    }

    /// The key that places the right camera, for problems: the first of the pose keys given.
    fn pose_key(&self) -> &'static str {
        if self.right_from_left_mm.is_some() {
            "right_from_left_mm"
        } else {
            "right_from_left_rpy_deg"
        }
    }

    /// The right camera's pose, metres: `right_from_left_mm` and `right_from_left_rpy_deg`
    /// (roll, pitch, yaw about the right camera's x, y, z), by default the rectified pair's
    /// `(-baseline, 0, 0)` with no rotation.
    fn right_from_left(&self) -> Pose {
        let translation = match self.right_from_left_mm {
            Some(mm) => Translation3::from(Vector3::from(mm) * 1e-3),
            None => Translation3::new(-self.baseline_mm * 1e-3, 0.0, 0.0),
        };
        let rotation = match self.right_from_left_rpy_deg {
            Some(rpy) => {
                let [roll, pitch, yaw] = rpy.map(f64::to_radians);
                UnitQuaternion::from_euler_angles(roll, pitch, yaw)
            }
            None => UnitQuaternion::identity(),
        };
        Pose::from_parts(translation, rotation)
    }
}

/// The keys of `[rig]` with a range (the points `position_mm` and `looks_at_mm` are checked
/// apart; the placement sigmas are `crate::sources::setup_variation`'s).
pub const RIG_KEYS: &[KeyDoc<RigSection>] = &[
    positive("focal_px", Unit::Px, "focal length of both cameras", |s| {
        s.focal_px
    }),
    positive(
        "left_cx_px",
        Unit::Px,
        "principal column of the left camera (c1)",
        |s| s.left_cx_px,
    ),
    positive(
        "right_cx_px",
        Unit::Px,
        "principal column of the right camera (c2)",
        |s| s.right_cx_px,
    ),
    positive("cy_px", Unit::Px, "principal row of both", |s| s.cy_px),
    positive(
        "baseline_mm",
        Unit::Mm,
        "left-to-right camera distance",
        |s| s.baseline_mm,
    ),
    KeyDoc::closed(
        "width_px",
        Unit::Px,
        "an image size",
        (16.0, 8192.0),
        "image width",
        |s| f64::from(s.width_px),
    ),
    KeyDoc::closed(
        "height_px",
        Unit::Px,
        "an image size",
        (16.0, 8192.0),
        "image height",
        |s| f64::from(s.height_px),
    ),
    KeyDoc::closed(
        "cameras",
        Unit::Count,
        "a number of cameras",
        (1.0, 2.0),
        "cameras that see the board: 2, the stereo rig; 1, its left camera alone (each \
         station's board pose by PnP; built-in methods)",
        |s| f64::from(s.cameras()),
    ),
];

/// The key table's rows of `[rig]`'s cameras of their own and points.
pub const RIG_POINT_ROWS: &str = "\
| `left` | - | a camera file, or a table of its keys | the shorthand keys | the left (or only) camera in place of `focal_px` to `height_px`: a ROS `camera_info` YAML or an OpenCV FileStorage YAML/XML (relative to the scenario file), or inline `camera_matrix` (3 rows, px), `width`, `height`, `distortion_model` (`none`, `plumb_bob`, `rational_polynomial`, `equidistant`) and `distortion_coefficients` (OpenCV's order) |
| `right` | - | the same; with `left` and `cameras = 2` | none | the right camera of a pair given by `left` |
| `right_from_left_mm` | mm | finite, a baseline over 0; not with `baseline_mm` | `[-baseline_mm, 0, 0]` | the right camera's pose `p_right = R p_left + t`: `t`, the left camera's centre in the right camera's frame |
| `right_from_left_rpy_deg` | deg | finite | `[0, 0, 0]` | that pose's `R`: roll, pitch, yaw about x, y, z |
| `position_mm` | mm | finite; eye-to-hand only | `[1400, 50, 750]` | left camera centre in the robot base |
| `looks_at_mm` | mm | away from the camera, not straight above or below it; eye-to-hand only | `[400, 50, 400]` | a base point on the optical axis (image rows point as nearly as they can along base -z) |
| `mount_mm` | mm | finite; eye-in-hand only | `[-75, 0, 100]` | `T_ee_cam` translation: the left camera centre in the flange frame |
| `mount_rpy_deg` | deg | finite; eye-in-hand only | `[0, 0, 0]` | `T_ee_cam` rotation: roll, pitch, yaw about flange x, y, z (0: looking along the tool z axis) |
";

/// A key of `[rig]` that must be positive and finite.
const fn positive(
    name: &'static str,
    unit: Unit,
    meaning: &'static str,
    value: fn(&RigSection) -> f64,
) -> KeyDoc<RigSection> {
    KeyDoc::closed(
        name,
        unit,
        "a positive number",
        (0.0, f64::INFINITY),
        meaning,
        value,
    )
    .open_low()
    .open_high()
}

#[cfg(test)]
mod tests {
    use super::super::camera_spec::InlineCamera;
    use super::*;

    fn inline(model: &str, coefficients: &[f64]) -> CameraSpec {
        CameraSpec::Inline(InlineCamera {
            camera_matrix: [[900.0, 0.0, 640.0], [0.0, 905.0, 480.0], [0.0, 0.0, 1.0]],
            distortion_model: model.into(),
            distortion_coefficients: coefficients.to_vec(),
            width: 1280,
            height: 960,
        })
    }

    #[test]
    fn the_shorthand_keys_are_the_rectified_pair() {
        let section = RigSection::default();
        let rig = section.told_rig(Path::new(".")).unwrap();
        assert_eq!(rig.rectified(), Some(section.stereo_rig()));
    }

    #[test]
    fn inline_cameras_with_a_pose_are_a_general_pair() {
        let section = RigSection {
            left: Some(inline("plumb_bob", &[-0.2, 0.05, 0.0, 0.0, 0.0])),
            right: Some(inline("none", &[])),
            right_from_left_mm: Some([-120.0, 1.0, 2.0]),
            right_from_left_rpy_deg: Some([0.0, 8.0, 0.0]),
            ..RigSection::default()
        };
        let rig = section.told_rig(Path::new(".")).unwrap();
        assert_eq!(rig.rectified(), None);
        assert_eq!(rig.left.intrinsics.fy_px, 905.0);
        assert_eq!(rig.left.lens.name(), "plumb_bob");
        let pose = rig.right.unwrap().right_from_left;
        assert!((pose.translation.vector - Vector3::new(-0.12, 0.001, 0.002)).norm() < 1e-15);
        assert!((pose.rotation.angle() - 8f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn each_misuse_names_its_key() {
        let dir = Path::new(".");
        let key = |section: RigSection| section.told_rig(dir).unwrap_err().key;
        let left = || Some(inline("none", &[]));
        assert_eq!(
            key(RigSection {
                left: left(),
                ..RigSection::default()
            }),
            ["left"]
        );
        assert_eq!(
            key(RigSection {
                right: left(),
                ..RigSection::default()
            }),
            ["right"]
        );
        assert_eq!(
            key(RigSection {
                left: left(),
                right: left(),
                focal_px: 800.0,
                ..RigSection::default()
            }),
            ["focal_px"]
        );
        assert_eq!(
            key(RigSection {
                right_from_left_mm: Some([-100.0, 0.0, 0.0]),
                baseline_mm: 120.0,
                ..RigSection::default()
            }),
            ["baseline_mm"]
        );
        assert_eq!(
            key(RigSection {
                cameras: Some(1),
                left: left(),
                right_from_left_rpy_deg: Some([0.0, 5.0, 0.0]),
                ..RigSection::default()
            }),
            ["right_from_left_rpy_deg"]
        );
        assert_eq!(
            key(RigSection {
                left: Some(inline("plumb_bob", &[0.1, 0.2])),
                cameras: Some(1),
                ..RigSection::default()
            }),
            ["left", "distortion_coefficients"]
        );
        let mut skewed = inline("none", &[]);
        if let CameraSpec::Inline(k) = &mut skewed {
            k.camera_matrix[0][1] = 0.5;
        }
        assert_eq!(
            key(RigSection {
                left: Some(skewed),
                cameras: Some(1),
                ..RigSection::default()
            }),
            ["left", "camera_matrix"]
        );
        let missing = key(RigSection {
            left: Some(CameraSpec::File("no-such-camera.yaml".into())),
            cameras: Some(1),
            ..RigSection::default()
        });
        assert_eq!(missing, ["left"]);
    }
}
