//! A camera written as ROS's calibration file (`camera_calibration_parsers`' YAML layout, what
//! `camera_info_manager` loads and [`super::files::read_camera`] reads back).

use std::fmt::Write;

use super::{Camera, Lens};

/// `camera` named `name` as a ROS calibration YAML. ROS has no model for an ideal pinhole, so
/// one is written as `plumb_bob` with five zero coefficients, as ROS's own tools write it. The
/// rectification is the identity (the images are not rectified again) and the projection
/// matrix `[K | (tx_px, 0, 0)]`, `tx_px = -fx * baseline` for the right camera of a rectified
/// pair and 0 otherwise (ROS's convention).
pub fn camera_info_yaml(name: &str, camera: &Camera, tx_px: f64) -> String {
    let i = &camera.intrinsics;
    let (model, coefficients) = match camera.lens {
        Lens::None => ("plumb_bob", vec![0.0; 5]),
        lens => (lens.name(), lens.coefficients()),
    };
    let list = |values: &[f64]| {
        values
            .iter()
            .map(|v| format!("{v:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let matrix = |out: &mut String, key: &str, rows: usize, values: &[f64]| {
        let cols = values.len() / rows;
        let _ = writeln!(
            out,
            "{key}:\n  rows: {rows}\n  cols: {cols}\n  data: [{}]",
            list(values)
        );
    };
    let mut out = format!(
        "image_width: {}\nimage_height: {}\ncamera_name: {name}\n",
        i.width_px, i.height_px
    );
    let k = [i.fx_px, 0.0, i.cx_px, 0.0, i.fy_px, i.cy_px, 0.0, 0.0, 1.0];
    matrix(&mut out, "camera_matrix", 3, &k);
    let _ = writeln!(out, "distortion_model: {model}");
    matrix(&mut out, "distortion_coefficients", 1, &coefficients);
    matrix(
        &mut out,
        "rectification_matrix",
        3,
        &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    );
    let p = [
        i.fx_px, 0.0, i.cx_px, tx_px, 0.0, i.fy_px, i.cy_px, 0.0, 0.0, 0.0, 1.0, 0.0,
    ];
    matrix(&mut out, "projection_matrix", 3, &p);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::StereoRig;
    use crate::camera::files::read_camera;

    #[test]
    fn a_written_camera_info_reads_back_as_its_camera() {
        let dir = std::env::temp_dir().join(format!("handeye-camera-info-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut camera = StereoRig::reference().left_camera();
        for lens in [
            Lens::from_coefficients(
                "rational_polynomial",
                &[-0.3, 0.1, 1e-4, -2e-4, 0.01, 0.2, 0.0, 0.003],
            ),
            Lens::from_coefficients("equidistant", &[0.1, -0.01, 0.002, 0.0]),
            Lens::from_coefficients("plumb_bob", &[-0.2, 0.05, 0.0, 1e-3, 0.0]),
        ] {
            camera.lens = lens.unwrap();
            let path = dir.join("camera.yaml");
            std::fs::write(&path, camera_info_yaml("left", &camera, 0.0)).unwrap();
            assert_eq!(read_camera(&path).unwrap(), camera);
        }
        camera.lens = Lens::None;
        let path = dir.join("pinhole.yaml");
        std::fs::write(&path, camera_info_yaml("left", &camera, 0.0)).unwrap();
        // Written as ROS writes a pinhole, plumb_bob with zeros; read back as the pinhole.
        assert!(
            std::fs::read_to_string(&path)
                .unwrap()
                .contains("plumb_bob")
        );
        assert_eq!(read_camera(&path).unwrap(), camera);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
