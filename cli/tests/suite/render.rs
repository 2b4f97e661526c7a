//! `handeye render`: what it writes is read by OpenCV as handeye means it.

use crate::{assert_exit, handeye, opencv_python, repo, scratch};

/// A station rendered through a rig as built with residual distortion and a rotated right
/// camera: every visible point's `target_m`, projected by `cv2.projectPoints` through its
/// camera of `truth.json`'s `cameras`, lands on the truth's exact pixel, and OpenCV reads the
/// told cameras' ROS calibration files as the told rig (`peers/check_render_truth.py`).
#[test]
fn opencv_reprojects_the_truth_and_reads_the_camera_info() {
    let dir = scratch("render-opencv");
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("lens.toml");
    std::fs::write(
        &scenario,
        "name = \"lens\"\nobserver = \"rendered\"\nmethods = [\"tsai-lenz\"]\n\n\
         [rig_error]\nk1 = -0.05\nk2 = 0.01\nrectification_y_deg = 0.3\nrectification_z_deg = 0.1\n",
    )
    .unwrap();
    let out = dir.join("station");
    let rendered = handeye(&[
        "render",
        scenario.to_str().unwrap(),
        "--station",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&rendered, 0);
    let checked = std::process::Command::new(opencv_python())
        .arg(repo("peers/check_render_truth.py"))
        .arg(&out)
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&checked.stdout);
    assert!(
        checked.status.success(),
        "{report}{}",
        String::from_utf8_lossy(&checked.stderr)
    );
    assert!(
        report.contains("left: ") && report.contains("plumb_bob"),
        "{report}"
    );
    println!("{report}");
}
