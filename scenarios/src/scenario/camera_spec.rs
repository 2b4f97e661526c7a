//! One camera of `[rig]` (`left`, `right`): a camera file as ROS's and OpenCV's tools write it,
//! or its keys inline, and the [`Camera`] it is.

use std::path::Path;

use handeye_solver::camera::files::read_camera;
use handeye_solver::camera::{Camera, Intrinsics, Lens};
use serde::{Deserialize, Deserializer, Serialize};

/// One camera of `[rig]`: a camera file, or its keys inline.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum CameraSpec {
    /// A ROS `camera_info` YAML (a calibration file or a `CameraInfo` message) or an OpenCV
    /// FileStorage YAML/XML; a relative path is relative to the scenario file's folder.
    File(String),
    /// The camera's keys, as OpenCV's FileStorage names them.
    Inline(InlineCamera),
}

impl<'de> Deserialize<'de> for CameraSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = CameraSpec;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a camera file's path, or a table with camera_matrix, width, height and \
                     optionally distortion_model and distortion_coefficients",
                )
            }

            fn visit_str<E: serde::de::Error>(self, path: &str) -> Result<CameraSpec, E> {
                Ok(CameraSpec::File(path.to_string()))
            }

            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<CameraSpec, A::Error> {
                InlineCamera::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(CameraSpec::Inline)
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// A camera's keys inline (`[rig.left]`, `[rig.right]`), as OpenCV's FileStorage and the
/// truth files name them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InlineCamera {
    /// The camera matrix by rows, `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`, pixels.
    pub camera_matrix: [[f64; 3]; 3],
    /// ROS's name of the lens model: `none`, `plumb_bob`, `rational_polynomial` or
    /// `equidistant`. Default: `none`.
    #[serde(default = "no_lens")]
    pub distortion_model: String,
    /// The lens's coefficients in OpenCV's order (`plumb_bob`: k1, k2, p1, p2[, k3];
    /// `rational_polynomial`: k1, k2, p1, p2, k3, k4, k5, k6; `equidistant`: k1-k4). Default:
    /// none.
    #[serde(default)]
    pub distortion_coefficients: Vec<f64>,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

fn no_lens() -> String {
    "none".into()
}

/// A problem with `[rig]`'s cameras: the key below `[rig]` to blame and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct RigProblem {
    /// The key path below `[rig]` (`["left"]`, `["left", "camera_matrix"]`).
    pub key: Vec<&'static str>,
    /// What is wrong and what was expected.
    pub message: String,
}

pub(super) fn problem(key: &[&'static str], message: String) -> RigProblem {
    RigProblem {
        key: key.to_vec(),
        message,
    }
}

impl InlineCamera {
    /// The camera these keys describe; `side` ("left" or "right") names it in problems.
    fn camera(&self, side: &'static str) -> Result<Camera, RigProblem> {
        let k = &self.camera_matrix;
        if k[0][1] != 0.0 || k[1][0] != 0.0 || k[2] != [0.0, 0.0, 1.0] {
            return Err(problem(
                &[side, "camera_matrix"],
                format!(
                    "a camera matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew), got {k:?}"
                ),
            ));
        }
        let lens = Lens::from_coefficients(&self.distortion_model, &self.distortion_coefficients)
            .map_err(|e| problem(&[side, "distortion_coefficients"], e.to_string()))?;
        let camera = Camera {
            intrinsics: Intrinsics {
                fx_px: k[0][0],
                fy_px: k[1][1],
                cx_px: k[0][2],
                cy_px: k[1][2],
                width_px: self.width,
                height_px: self.height,
            },
            lens,
        };
        camera
            .validate()
            .map_err(|e| problem(&[side, "camera_matrix"], e.to_string()))?;
        Ok(camera)
    }
}

impl CameraSpec {
    /// The camera: read from its file (relative to `dir`) or built from its keys.
    pub(super) fn camera(&self, side: &'static str, dir: &Path) -> Result<Camera, RigProblem> {
        match self {
            CameraSpec::Inline(keys) => keys.camera(side),
            CameraSpec::File(path) => {
                let camera = read_camera(&dir.join(path))
                    .map_err(|e| problem(&[side], format!("cannot use the camera file: {e}")))?;
                camera
                    .validate()
                    .map_err(|e| problem(&[side], format!("{path}: {e}")))?;
                Ok(camera)
            }
        }
    }
}
