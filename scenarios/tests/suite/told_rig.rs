//! `[rig]`'s cameras of their own: camera files as OpenCV's FileStorage writes them, ROS
//! `camera_info`, inline keys, a general pair's pose, and the errors of each.

use std::path::{Path, PathBuf};

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{Experiment, RunResult};
use handeye_scenarios::scenario::{Observer, Scenario};

use crate::median;

checks!(
    "told_rig":
    opencv_camera_files_and_a_general_pair_calibrate_exactly,
    inline_cameras_equal_to_the_shorthand_keys_change_nothing,
    a_lens_error_on_a_told_lens_biases_the_methods,
    camera_keys_are_checked_and_located,
    rendered_lenses_and_verged_pairs_detect_as_well_as_pinholes,
    every_rig_error_key_reaches_the_rig_as_built,
);

/// The workspace's `fixtures/` folder.
fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

/// The analytic reference scenario with `rig` as its `[rig]` section and `extra` after it,
/// parsed as if it were `fixtures/<folder>/scenario.toml` (camera files relative to it).
fn scenario(folder: &str, rig: &str, extra: &str) -> Result<Scenario, String> {
    let text = format!(
        "name = \"told-rig\"\nseed = 7\ntrials = 4\nobserver = \"analytic\"\n\
         methods = [\"xie-peng-ls\", \"tsai-lenz\", \"park-martin\", \"ml-refine\"]\n\
         {extra}\n[rig]\n{rig}\n"
    );
    Scenario::parse(&text, &fixtures().join(folder).join("scenario.toml"))
        .map_err(|e| e.to_string())
}

fn run(scenario: Scenario) -> RunResult {
    Experiment::new(scenario, None, None).unwrap().run(&|| {})
}

const NOISE_FREE: &str = "[analytic]\npixel_sigma_px = 1e-9\n";

/// Two cameras read from the files `cv2.FileStorage` wrote (a barrel `plumb_bob` lens and an
/// ideal pinhole of another focal length), verged by 4 deg and offset in height, told to the
/// methods as they are: noise-free, every method recovers `T_base_cam` to 1e-6 deg and 1e-6
/// mm; one camera read from a ROS `camera_info` (a `rational_polynomial` lens) likewise.
fn opencv_camera_files_and_a_general_pair_calibrate_exactly() {
    let pair = scenario(
        "opencv-camera",
        "left = \"files/plumb-bob-barrel.yaml\"\nright = \"files/pinhole.xml\"\n\
         right_from_left_mm = [-150.0, 4.0, -3.0]\nright_from_left_rpy_deg = [0.5, -4.0, 0.3]",
        NOISE_FREE,
    )
    .unwrap();
    let left = &pair.rig.left;
    assert_eq!(left.intrinsics.fy_px, 1195.0);
    assert_eq!(left.lens.name(), "plumb_bob");
    assert_eq!(pair.rig.rectified(), None);
    let one = scenario(
        "ros-camera-info",
        "cameras = 1\nleft = \"rational.yaml\"",
        NOISE_FREE,
    )
    .unwrap();
    assert_eq!(one.rig.left.lens.name(), "rational_polynomial");
    assert_eq!(one.rig.camera_count(), 1);
    for scenario in [pair, one] {
        let result = run(scenario);
        for s in &result.summaries {
            assert_eq!(s.failed, 0, "{}: {:?}", s.method, s.first_failure);
            let rot = median(&result, &s.method, Metric::BaseCamRot);
            let trans = median(&result, &s.method, Metric::BaseCamTrans);
            println!(
                "{} cameras, {}: {rot:.1e} deg, {trans:.1e} mm",
                result.cameras, s.method
            );
            assert!(
                rot < 1e-6 && trans < 1e-6,
                "{}: {rot} deg {trans} mm",
                s.method
            );
        }
    }
}

/// The reference rig's two cameras written inline (and its pose as the default) are the
/// shorthand keys' rectified pair: every summary bit for bit the same.
fn inline_cameras_equal_to_the_shorthand_keys_change_nothing() {
    let noisy = "[analytic]\npixel_sigma_px = 0.3\n";
    let shorthand = run(scenario("opencv-camera", "", noisy).unwrap());
    let camera = |cx: f64| {
        format!(
            "{{ camera_matrix = [[1200.0, 0.0, {cx:?}], [0.0, 1200.0, 480.0], [0.0, 0.0, 1.0]], \
             width = 1280, height = 960 }}"
        )
    };
    let stereo = handeye_solver::StereoRig::reference();
    let inline = scenario(
        "opencv-camera",
        &format!(
            "left = {}\nright = {}\nright_from_left_mm = [{:?}, 0.0, 0.0]",
            camera(stereo.left_cx_px),
            camera(stereo.right_cx_px),
            -stereo.baseline_m * 1e3
        ),
        noisy,
    )
    .unwrap();
    assert_eq!(inline.rig.rectified(), Some(stereo));
    let inline = run(inline);
    assert_eq!(inline.summaries, shorthand.summaries);
}

/// `[rig_error]`'s k1 adds to a told lens's own k1: the methods, told the file's lens, are
/// biased by the difference alone.
fn a_lens_error_on_a_told_lens_biases_the_methods() {
    let rig = "cameras = 1\nleft = \"files/plumb-bob-barrel.yaml\"";
    let exact = run(scenario("opencv-camera", rig, NOISE_FREE).unwrap());
    let biased = run(scenario(
        "opencv-camera",
        rig,
        &format!("{NOISE_FREE}[rig_error]\nk1 = 0.01\n"),
    )
    .unwrap());
    let rot = |r: &RunResult| median(r, "ml-refine", Metric::BaseCamRot);
    println!(
        "ml-refine: {:.1e} deg exact, {:.3} deg with k1 + 0.01",
        rot(&exact),
        rot(&biased)
    );
    assert!(
        rot(&exact) < 1e-6 && rot(&biased) > 1e-3,
        "{} {}",
        rot(&exact),
        rot(&biased)
    );
}

/// Each misuse is an error at its key, with the camera file's own line where it is to blame;
/// the rendered observer refuses what its renderer or detector cannot do.
fn camera_keys_are_checked_and_located() {
    let located = |folder: &str, rig: &str, key: &str, says: &str| {
        let error = scenario(folder, rig, "").unwrap_err();
        assert!(
            error.contains(&format!(": rig.{key}: ")) && error.contains(says),
            "{rig:?}: {error}"
        );
        println!("{error}");
    };
    located(
        "opencv-camera",
        "left = \"files/missing.yaml\"\nright = \"files/pinhole.yaml\"",
        "left",
        "missing.yaml: cannot read",
    );
    located(
        "opencv-camera",
        "left = \"files/pinhole.yaml\"",
        "left",
        "needs `right`",
    );
    located(
        "opencv-camera",
        "focal_px = 900.0\nleft = \"files/pinhole.yaml\"\nright = \"files/pinhole.yaml\"",
        "focal_px",
        "remove `focal_px`",
    );
    located(
        "opencv-camera",
        "baseline_mm = 120.0\nright_from_left_mm = [-100.0, 0.0, 0.0]",
        "baseline_mm",
        "remove `baseline_mm`",
    );
    located(
        "opencv-camera",
        "cameras = 1\n[rig.left]\ncamera_matrix = [[900.0, 0.0, 320.0], [0.0, 900.0, 240.0], \
         [0.0, 0.0, 1.0]]\nwidth = 640\nheight = 480\ndistortion_model = \"plumb_bob\"\n\
         distortion_coefficients = [0.1, 0.2]",
        "left.distortion_coefficients",
        "takes 4 or 5 coefficients",
    );
    located(
        "opencv-camera",
        "cameras = 1\nleft = { camera_matrix = [[900.0, 0.0, 320.0]], width = 640, height = 480 }",
        "left.camera_matrix",
        "expected an array of length 3",
    );
    // A camera file's own problem names that file's line.
    let dir = std::env::temp_dir().join(format!("handeye-told-rig-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("broken.yaml"),
        "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   \
         rows: 3\n   cols: 3\n   dt: d\n   data: [ 900., 0., 320. ]\n",
    )
    .unwrap();
    let text = "name = \"broken\"\n[rig]\ncameras = 1\nleft = \"broken.yaml\"\n";
    let error = Scenario::parse(text, &dir.join("scenario.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("scenario.toml:4:") && error.contains("broken.yaml:5"),
        "{error}"
    );
    println!("{error}");
    std::fs::remove_dir_all(&dir).unwrap();
    // What the renderer cannot draw (two image sizes) is refused before any trial.
    let rig = "left = \"files/pinhole.yaml\"\nright = \"files/plumb-bob-pincushion.yaml\"";
    let scenario = scenario("opencv-camera", rig, "").unwrap();
    let Err(error) = Experiment::new(scenario, Some(Observer::Rendered), Some(1)) else {
        panic!("{rig}: the rendered observer took it");
    };
    let error = error.to_string();
    assert!(
        error.contains("rig.left") && error.contains("one size") && error.contains("analytic"),
        "{error}"
    );
    println!("{error}");
}

/// Rendered through the detector: the reference pair, the same pair through `plumb_bob` lenses
/// with k1 = -0.3 (barrel; told to the methods), and that pair verged by 6 deg with its right
/// camera moved. The detector's error against the truth stays within 1.2 times the pinhole
/// pair's, and every method solves every trial.
fn rendered_lenses_and_verged_pairs_detect_as_well_as_pinholes() {
    let camera = |cx: f64| {
        format!(
            "{{ camera_matrix = [[1200.0, 0.0, {cx:?}], [0.0, 1200.0, 480.0], [0.0, 0.0, 1.0]], \
             width = 1280, height = 960, distortion_model = \"plumb_bob\", \
             distortion_coefficients = [-0.3, 0.0, 0.0, 0.0, 0.0] }}"
        )
    };
    let lenses = format!("left = {}\nright = {}", camera(650.0), camera(630.0));
    let verged = format!(
        "{lenses}\nright_from_left_mm = [-149.0, 5.0, 8.0]\n\
         right_from_left_rpy_deg = [0.3, -6.0, 0.2]"
    );
    let mut errors = Vec::new();
    for (what, rig) in [
        ("pinhole pair", String::new()),
        ("k1 = -0.3 pair", lenses),
        ("verged k1 = -0.3 pair", verged),
    ] {
        let text = format!(
            "name = \"rendered-lens\"\nseed = 11\ntrials = 2\nobserver = \"rendered\"\n\
             methods = [\"xie-peng-ls\", \"ml-refine\"]\n[image_noise]\nread_noise_dn = 2.0\n\
             [rig]\n{rig}\n"
        );
        let scenario = Scenario::parse(&text, &fixtures().join("scenario.toml")).unwrap();
        let result = run(scenario);
        let px = result.measured_pixel_error_px.unwrap();
        for s in &result.summaries {
            assert_eq!(s.failed, 0, "{what}, {}: {:?}", s.method, s.first_failure);
        }
        println!(
            "{what}: detector error {px:.4} px RMS per coordinate, ml-refine {:.4} deg",
            median(&result, "ml-refine", Metric::BaseCamRot)
        );
        errors.push(px);
    }
    for px in &errors[1..] {
        assert!(px / errors[0] <= 1.2, "{errors:?}");
    }
}

/// Each `[rig_error]` key of the intrinsics, the lenses and the pair's pose biases the methods
/// (told the file's rig, noise-free) where zero error leaves them exact; one that does not fit
/// the told rig is an error at its key.
fn every_rig_error_key_reaches_the_rig_as_built() {
    let rig = "left = \"files/plumb-bob-barrel.yaml\"\nright = \"files/pinhole.yaml\"";
    for key in [
        "fy_px = 2.0",
        "right_cy_px = 0.5",
        "right_y_mm = 1.0",
        "right_z_mm = 2.0",
        "p1 = 0.001",
        "p2 = -0.001",
        "k3 = 0.02",
        "p_sigma = 0.001",
        "k3_sigma = 0.01",
        "right_shift_sigma_mm = 1.0",
    ] {
        let extra = format!("{NOISE_FREE}[rig_error]\n{key}\n");
        let result = run(scenario("opencv-camera", rig, &extra).unwrap());
        let rot = median(&result, "ml-refine", Metric::BaseCamRot);
        let trans = median(&result, "ml-refine", Metric::BaseCamTrans);
        println!("{key}: ml-refine {rot:.2e} deg, {trans:.2e} mm");
        assert!(rot > 1e-5 || trans > 1e-4, "{key}: {rot} deg {trans} mm");
    }
    for (folder, rig, key, says) in [
        (
            "ros-camera-info",
            "cameras = 1\nleft = \"fisheye-message.yaml\"",
            "p1 = 0.001",
            "no tangential terms",
        ),
        (
            "opencv-camera",
            "cameras = 1\nleft = \"files/pinhole.yaml\"",
            "right_y_mm = 1.0",
            "an error of the stereo pair",
        ),
    ] {
        let error = scenario(folder, rig, &format!("[rig_error]\n{key}\n")).unwrap_err();
        let name = key.split(' ').next().unwrap();
        assert!(
            error.contains(&format!("rig_error.{name}")) && error.contains(says),
            "{error}"
        );
        println!("{error}");
    }
}
