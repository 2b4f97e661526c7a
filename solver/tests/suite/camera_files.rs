//! Camera files as their tools write them: OpenCV 5.1's FileStorage YAML and XML
//! (`fixtures/opencv-camera/files`, written by `peers/make_camera_fixtures.py`), ROS's calibration
//! YAML and a `ros2 topic echo` CameraInfo message (`fixtures/ros-camera-info`), and a corpus of
//! broken files, each refused with its file, line and key.

use std::path::{Path, PathBuf};

use handeye_solver::camera::Camera;
use handeye_solver::camera::files::read_camera;
use serde_json::Value;

use super::camera::fixture_camera;
use super::common::fixture_dir;

fn fixtures() -> PathBuf {
    fixture_dir().join("..")
}

fn fixture_cameras() -> Vec<(String, Camera)> {
    let path = fixtures().join("opencv-camera/camera.json");
    let json: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    json["cameras"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["name"].as_str().unwrap().to_string(), fixture_camera(c)))
        .collect()
}

/// A scratch folder of this test's own under the target directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every camera of the OpenCV fixture, as FileStorage wrote it in YAML and in XML, reads back
/// as that camera exactly (intrinsics, image size, lens model and coefficients); the YAML also
/// with OpenCV 4's `%YAML:1.0` header in place of 5's `%YAML 1.2`.
#[test]
fn opencv_camera_files_read_as_written() {
    let old_header = scratch("opencv-4-header");
    for (name, camera) in fixture_cameras() {
        for ext in ["yaml", "xml"] {
            let path = fixtures().join(format!("opencv-camera/files/{name}.{ext}"));
            let read = read_camera(&path).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(read, camera, "{path:?}");
        }
        let yaml =
            std::fs::read_to_string(fixtures().join(format!("opencv-camera/files/{name}.yaml")))
                .unwrap();
        assert!(yaml.starts_with("%YAML 1.2\n"), "{name}: {yaml}");
        let path = old_header.join(format!("{name}.yaml"));
        std::fs::write(&path, yaml.replacen("%YAML 1.2", "%YAML:1.0", 1)).unwrap();
        assert_eq!(read_camera(&path).unwrap(), camera, "{path:?}");
    }
}

/// ROS's two forms: a calibration file (`camera_calibration_parsers`' layout, a wrapped flow
/// list) and a CameraInfo message as `ros2 topic echo` prints it (block lists, header, `---`).
#[test]
fn ros_camera_info_files_read_as_written() {
    let cameras = fixture_cameras();
    let camera = |name: &str| cameras.iter().find(|(n, _)| n == name).unwrap().1;
    let ros = fixtures().join("ros-camera-info");
    assert_eq!(
        read_camera(&ros.join("rational.yaml")).unwrap(),
        camera("rational")
    );
    assert_eq!(
        read_camera(&ros.join("fisheye-message.yaml")).unwrap(),
        camera("fisheye")
    );
}

/// Broken camera files: each refused with the file, the line and the key to blame, and what
/// was expected.
#[test]
fn bad_camera_files_name_line_and_key() {
    let base = std::fs::read_to_string(fixtures().join("ros-camera-info/rational.yaml")).unwrap();
    let xml = std::fs::read_to_string(fixtures().join("opencv-camera/files/plumb-bob-barrel.xml"))
        .unwrap();
    let dir = scratch("bad-camera-files");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "skew.yaml",
            base.replace("data: [1005, 0, 960.5", "data: [1005, 2, 960.5"),
            ":4: camera_matrix: [1005.0, 2.0",
        ),
        (
            "short-matrix.yaml",
            base.replace(
                "data: [1005, 0, 960.5, 0, 1000, 600.5, 0, 0, 1]",
                "data: [1005, 0, 960.5]",
            ),
            ":4: camera_matrix: 3 numbers as 3 x 3; expected a 3 x 3 matrix",
        ),
        (
            "model.yaml",
            base.replace("rational_polynomial", "fisheye"),
            ":8: distortion_model: invalid camera: unknown distortion model \"fisheye\"",
        ),
        (
            "count.yaml",
            base.replace(
                "distortion_model: rational_polynomial",
                "distortion_model: plumb_bob",
            ),
            ":9: distortion_coefficients: invalid camera: distortion model plumb_bob takes 4 or 5 coefficients, got 8",
        ),
        (
            "declared.yaml",
            base.replace("cols: 8", "cols: 5"),
            ":9: distortion_coefficients: 8 numbers, but the entry declares 5",
        ),
        (
            "width.yaml",
            base.replace("image_width: 1920\n", ""),
            ": image_width: missing: the image size in pixels",
        ),
        (
            "height.yaml",
            base.replace("image_height: 1200", "image_height: 0"),
            ":2: image_height: 0; expected a positive number of pixels",
        ),
        (
            "focal.yaml",
            base.replace("data: [1005, 0, 960.5", "data: [-1005, 0, 960.5"),
            ":4: camera_matrix: invalid camera: focal lengths must be positive",
        ),
        ("type.yaml", base.replace("rows: 1", "rows: one"), ":10:"),
        (
            "no-matrix.yaml",
            "image_width: 640\nimage_height: 480\n".to_string(),
            ": camera_matrix: missing: the camera matrix",
        ),
        (
            "twelve.yaml",
            base.replace("distortion_model: rational_polynomial\n", "")
                .replace("cols: 8", "cols: 12")
                .replace("1.9, 0.26]", "1.9, 0.26, 0, 0, 0, 0]"),
            ":8: distortion_coefficients: 12 coefficients and no distortion_model",
        ),
        (
            "number.xml",
            xml.replace("1210. 0. 641.5", "1210. zero 641.5"),
            ": camera_matrix: \"zero\" is not a number",
        ),
        (
            "root.xml",
            xml.replace("opencv_storage", "storage"),
            ":2: root element <storage>; expected <opencv_storage>",
        ),
        ("broken.xml", xml.replace("</rows>", "</cols>"), ".xml:"),
    ];
    for (name, text, expected) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let err = read_camera(&path).unwrap_err().to_string();
        let shown = format!("{}{expected}", path.display());
        assert!(
            err.contains(expected) && err.starts_with(&path.display().to_string()),
            "{name}: {err}\n  expected it to contain {shown}"
        );
    }
    let missing = read_camera(&dir.join("absent.yaml"))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("absent.yaml: cannot read"), "{missing}");
}
