//! ROS 2 bags through the commands: `export --bag` written, `calibrate --bag` and `doctor --bag`
//! read as the same poses in a file are, the ROS output formats, and bad bags exit 2. (Bags
//! written by the peer, rosbags, are read in the Python package's tests.)

use crate::{assert_exit, handeye, json_of, repo, scratch};

/// `calibrate --output json` without what differs between two reads of the same poses (the
/// timing, the input files' names).
fn answer(args: &[&str]) -> serde_json::Value {
    let mut all = args.to_vec();
    all.extend(["--output", "json"]);
    let mut out = json_of(&handeye(&all));
    for r in out["results"].as_array_mut().unwrap() {
        r.as_object_mut().unwrap().remove("runtime_us");
    }
    out.as_object_mut().unwrap().remove("inputs");
    out
}

/// The exported trial of `scenario` with its bag in `storage`.
fn exported(scenario: &str, storage: &str) -> std::path::PathBuf {
    let out = scratch(&format!("bags-{storage}-{}", scenario.replace('/', "-")));
    let _ = std::fs::remove_dir_all(&out);
    let export = handeye(&[
        "export",
        repo(scenario).to_str().unwrap(),
        "--method",
        "mine",
        "--trials",
        "1",
        "--out",
        out.to_str().unwrap(),
        "--bag",
        storage,
    ]);
    assert_exit(&export, 0);
    std::fs::read_dir(&out)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path()
        .join("trial-0000")
}

const FRAMES: [&str; 4] = ["--camera-frame", "camera", "--target-frame", "target"];

#[test]
fn an_exported_bag_calibrates_as_its_pose_file_does() {
    for (scenario, setup, storage) in [
        ("scenarios/ci/outliers-robust.toml", "eye-to-hand", "mcap"),
        ("scenarios/ci/eye-in-hand.toml", "eye-in-hand", "sqlite3"),
    ] {
        let trial = exported(scenario, storage);
        let bag = trial.join("bag");
        let poses = trial.join("poses.csv");
        let mut from_bag = vec![
            "calibrate",
            "--bag",
            bag.to_str().unwrap(),
            "--setup",
            setup,
        ];
        from_bag.extend(FRAMES);
        let from_file = [
            "calibrate",
            "--poses",
            poses.to_str().unwrap(),
            "--setup",
            setup,
        ];
        assert_eq!(answer(&from_bag), answer(&from_file), "{scenario}");
        // doctor reads the bag too.
        let mut doctor = vec!["doctor", "--bag", bag.to_str().unwrap(), "--setup", setup];
        doctor.extend(FRAMES);
        let output = handeye(&doctor);
        let text = String::from_utf8_lossy(&output.stdout);
        assert!(text.contains("pose pairs"), "{text}");
    }
}

#[test]
fn the_ros_formats_carry_the_one_methods_camera_pose() {
    let trial = exported("scenarios/ci/eye-in-hand.toml", "mcap");
    let bag = trial.join("bag");
    let base = [
        "calibrate",
        "--bag",
        bag.to_str().unwrap(),
        "--setup",
        "eye-in-hand",
        "--camera-frame",
        "camera",
        "--target-frame",
        "target",
        "--method",
        "park-martin",
        "--uncertainty-draws",
        "0",
    ];
    let json = answer(&base);
    let m = &json["results"][0]["flange_from_cam"];
    let x = m[0][3].as_f64().unwrap();
    let run = |format: &str| {
        let mut args = base.to_vec();
        args.extend(["--format", format]);
        let output = handeye(&args);
        assert_exit(&output, 0);
        String::from_utf8(output.stdout).unwrap()
    };
    let command = run("ros2-static-tf");
    assert!(
        command.starts_with(&format!(
            "ros2 run tf2_ros static_transform_publisher --x {x} "
        )) && command.contains("--frame-id tool0 --child-frame-id camera"),
        "{command}"
    );
    let joint = run("urdf-joint");
    assert!(
        joint.contains("<parent link=\"tool0\"/>") && joint.contains(&format!("xyz=\"{x} ")),
        "{joint}"
    );
    let calib = run("easy-handeye");
    assert!(
        calib.contains("eye_on_hand: true") && calib.contains(&format!("  x: {x}\n")),
        "{calib}"
    );
    // `--output yaml` is OpenCV's FileStorage.
    assert!(run("yaml").starts_with("%YAML:1.0"));
    // Several methods: which one's pose is the answer is the user's choice, not handeye's.
    let all = handeye(&[
        "calibrate",
        "--bag",
        bag.to_str().unwrap(),
        "--camera-frame",
        "camera",
        "--target-frame",
        "target",
        "--format",
        "urdf-joint",
    ]);
    assert_exit(&all, 2);
    assert!(String::from_utf8_lossy(&all.stderr).contains("name its method with --method"));
}

#[test]
fn a_bad_bag_is_exit_2_with_the_file_and_what_is_wrong() {
    let trial = exported("scenarios/ci/outliers-robust.toml", "sqlite3");
    let bag = trial.join("bag");
    let mut args = vec!["calibrate", "--bag", bag.to_str().unwrap()];
    args.extend(["--camera-frame", "camera", "--target-frame", "board"]);
    let missing = handeye(&args);
    assert_exit(&missing, 2);
    let text = String::from_utf8_lossy(&missing.stderr);
    assert!(
        text.contains("frame \"board\" is in no transform")
            && text.contains("base_link, camera, target, tool0"),
        "{text}"
    );
    let file = bag.join("bag_0.db3");
    let bytes = std::fs::read(&file).unwrap();
    std::fs::write(&file, &bytes[..bytes.len() / 2]).unwrap();
    let mut args = vec!["calibrate", "--bag", bag.to_str().unwrap()];
    args.extend(FRAMES);
    let cut = handeye(&args);
    assert_exit(&cut, 2);
    assert!(
        String::from_utf8_lossy(&cut.stderr).contains("bag_0.db3"),
        "{}",
        String::from_utf8_lossy(&cut.stderr)
    );
    assert!(cut.stdout.is_empty());
    // A bag needs the camera's and the target's frames.
    let no_frames = handeye(&["calibrate", "--bag", bag.to_str().unwrap()]);
    assert_exit(&no_frames, 2);
}
