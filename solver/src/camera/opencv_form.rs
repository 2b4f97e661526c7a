//! A camera as outputs write it, in OpenCV's form: what `cv2.projectPoints` (or
//! `cv2.fisheye.projectPoints`) takes, with ROS's `distortion_model` name.

use serde::Serialize;

use super::Camera;

/// One camera in OpenCV's form (JSON outputs: the protocol's request, a rendered station's
/// truth). Pixels, (0, 0) at the centre of the top-left pixel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OpenCvCamera {
    /// Which camera: `left` or `right`.
    pub name: &'static str,
    /// `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`, pixels.
    pub camera_matrix: [[f64; 3]; 3],
    /// ROS's model name: `none`, `plumb_bob`, `rational_polynomial` or `equidistant`.
    pub distortion_model: &'static str,
    /// The coefficients in OpenCV's order (empty for `none`).
    pub distortion_coefficients: Vec<f64>,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

impl Camera {
    /// This camera in OpenCV's form, named `name`.
    pub fn opencv_form(&self, name: &'static str) -> OpenCvCamera {
        let i = &self.intrinsics;
        OpenCvCamera {
            name,
            camera_matrix: [
                [i.fx_px, 0.0, i.cx_px],
                [0.0, i.fy_px, i.cy_px],
                [0.0, 0.0, 1.0],
            ],
            distortion_model: self.lens.name(),
            distortion_coefficients: self.lens.coefficients(),
            width: i.width_px,
            height: i.height_px,
        }
    }
}
