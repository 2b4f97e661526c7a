//! `handeye calibrate`: the fixtures, OpenCV's answers, robust rejection, planted mistakes, images.

use std::path::PathBuf;

use crate::{Plant, assert_exit, fixture, handeye, json_of, planted, scratch};

/// The fixtures through `calibrate`: the noise-free set gives the truth within 1e-9 for every
/// pose method; on the noisy sets every OpenCV method's `T_base_cam` equals OpenCV 5.1's on the
/// same data to 1e-9 (entries, metres); the merged CSV and TUM files give the same results as
/// the KinHEC pair.
#[test]
fn calibrate_reproduces_the_fixtures_and_opencv_magnitudes() {
    let opencv_name = [
        ("tsai-lenz", "cv_TSAI"),
        ("park-martin", "cv_PARK"),
        ("horaud-dornaika", "cv_HORAUD"),
        ("andreff", "cv_ANDREFF"),
        ("daniilidis", "cv_DANIILIDIS"),
        ("shah", "cv_RW_SHAH"),
        ("li", "cv_RW_LI"),
    ];
    for stem in ["e2h_n20_s1001", "e2h_n20_s1002", "e2h_n20_s1003"] {
        let (robot, camera) = (
            fixture(&format!("{stem}_robot.csv")),
            fixture(&format!("{stem}_camera.csv")),
        );
        let truth = fixture(&format!("{stem}_groundtruth.json"));
        let ours = json_of(&handeye(&[
            "calibrate",
            "--robot",
            &robot,
            "--camera",
            &camera,
            "--truth",
            &truth,
            "--output",
            "json",
        ]));
        assert_eq!(ours["inputs"]["pairs"], 20);
        let results = ours["results"].as_array().unwrap();
        assert_eq!(results.len(), 10);
        let opencv: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(fixture(&format!("{stem}_opencv.json"))).unwrap(),
        )
        .unwrap();
        for r in results {
            assert_eq!(r["status"], "ok", "{r}");
            let e = &r["errors"];
            let (rot, trans) = (
                e["base_cam_rot_deg"].as_f64().unwrap(),
                e["base_cam_trans_mm"].as_f64().unwrap(),
            );
            if stem.ends_with("1001") {
                assert!(
                    rot < 1e-7 && trans < 1e-6,
                    "{stem} {}: {rot} deg {trans} mm",
                    r["method"]
                );
                assert!(e["flange_target_rot_deg"].as_f64().unwrap() < 1e-7);
            } else if let Some((_, cv)) = opencv_name.iter().find(|(m, _)| r["method"] == *m) {
                let theirs = &opencv["methods"][cv]["T_base_cam"];
                let diff = (0..4)
                    .flat_map(|i| (0..4).map(move |j| (i, j)))
                    .map(|(i, j)| {
                        (r["base_from_cam"][i][j].as_f64().unwrap()
                            - theirs[i][j].as_f64().unwrap())
                        .abs()
                    })
                    .fold(0.0, f64::max);
                assert!(
                    diff < 1e-9,
                    "{stem} {}: T_base_cam differs from OpenCV's by {diff:e} ({rot} deg, {trans} mm)",
                    r["method"]
                );
            }
        }
        // The merged file gives the same transforms.
        let merged = json_of(&handeye(&[
            "calibrate",
            "--poses",
            &fixture(&format!("{stem}.csv")),
            "--output",
            "json",
        ]));
        for (a, b) in results.iter().zip(merged["results"].as_array().unwrap()) {
            assert_eq!(a["base_from_cam"], b["base_from_cam"]);
        }
    }
    // TUM: the noise-free set rewritten as two trajectories (w last).
    let text = std::fs::read_to_string(fixture("e2h_n20_s1001.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (mut robot, mut camera) = (String::new(), String::new());
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let get = |name: &str| cells[header.iter().position(|h| *h == name).unwrap()];
        for (out, p) in [
            (&mut robot, "base_ee_meas"),
            (&mut camera, "cam_target_meas"),
        ] {
            let f = |s: &str| get(&format!("{p}_{s}"));
            out.push_str(&format!(
                "{} {} {} {} {} {} {} {}\n",
                get("t"),
                f("px"),
                f("py"),
                f("pz"),
                f("qx"),
                f("qy"),
                f("qz"),
                f("qw")
            ));
        }
    }
    let (r, c) = (scratch("robot.tum"), scratch("camera.tum"));
    std::fs::write(&r, robot).unwrap();
    std::fs::write(&c, camera).unwrap();
    let tum = json_of(&handeye(&[
        "calibrate",
        "--robot-tum",
        r.to_str().unwrap(),
        "--camera-tum",
        c.to_str().unwrap(),
        "--truth",
        &fixture("e2h_n20_s1001_groundtruth.json"),
        "--output",
        "json",
        "--method",
        "park-martin",
    ]));
    assert!(
        tum["results"][0]["errors"]["base_cam_trans_mm"]
            .as_f64()
            .unwrap()
            < 1e-6,
        "{tum}"
    );
    let yaml = handeye(&[
        "calibrate",
        "--poses",
        &fixture("e2h_n20_s1001.csv"),
        "--output",
        "yaml-opencv",
        "--method",
        "shah",
    ]);
    let yaml = String::from_utf8_lossy(&yaml.stdout);
    assert!(
        yaml.starts_with("%YAML:1.0") && yaml.contains("shah_T_base_cam: !!opencv-matrix"),
        "{yaml}"
    );
}

/// Every file in `tests/malformed-poses/` exits 2 with a message naming it and the problem.
#[test]
fn malformed_pose_files_exit_2_naming_file_and_problem() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed-poses");
    let path = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let good_tum = path("tum-good.txt");
    let camera = fixture("e2h_n20_s1001_camera.csv");
    let merged = fixture("e2h_n20_s1001.csv");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_str().unwrap().to_string())
        .filter(|n| n != "tum-good.txt")
        .collect();
    names.sort();
    assert!(names.len() >= 15, "{} malformed files", names.len());
    for name in &names {
        let file = path(name);
        let args: Vec<&str> = if name.contains("-tum-") {
            vec!["--robot-tum", &file, "--camera-tum", &good_tum]
        } else if name.contains("-kinhec-") {
            vec!["--robot", &file, "--camera", &camera]
        } else if name.ends_with(".json") {
            vec!["--poses", &merged, "--truth", &file]
        } else {
            vec!["--poses", &file]
        };
        let mut all = vec!["calibrate"];
        all.extend(args);
        let output = handeye(&all);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{name}: {stderr}");
        assert!(
            stderr.contains(name.as_str()),
            "{name}: not named in {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        let text = std::fs::read_to_string(&file).unwrap();
        if let Some(expect) = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
        {
            assert!(
                stderr.contains(expect),
                "{name}: expected {expect:?} in {stderr}"
            );
        }
    }
}

/// `--robust` names the station whose camera pose belongs to another frame (a mis-paired
/// frame), and the result stays near the clean one.
#[test]
fn calibrate_robust_lists_the_mispaired_station() {
    let text = std::fs::read_to_string(fixture("e2h_n20_s1002.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let camera_columns: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].starts_with("cam_target_meas_"))
        .collect();
    let (row5, row12): (Vec<&str>, Vec<&str>) = (
        lines[5].split(',').collect(),
        lines[12].split(',').collect(),
    );
    let mut bad = row5.clone();
    for &c in &camera_columns {
        bad[c] = row12[c];
    }
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    out[5] = bad.join(",");
    let dirty = scratch("dirty.csv");
    std::fs::write(&dirty, out.join("\n")).unwrap();
    let truth = fixture("e2h_n20_s1002_groundtruth.json");
    let result = json_of(&handeye(&[
        "calibrate",
        "--poses",
        dirty.to_str().unwrap(),
        "--truth",
        &truth,
        "--robust",
        "--output",
        "json",
        "--method",
        "park-martin",
    ]));
    let r = &result["results"][0];
    assert_eq!(r["rejected_stations"], serde_json::json!([4]), "{r}");
    assert!(
        r["errors"]["base_cam_trans_mm"].as_f64().unwrap() < 2.0,
        "{r}"
    );
}

/// `calibrate --images DIR --robot DIR/robot.csv --rig DIR/RIG --output json` with `extra`
/// arguments.
fn calibrate_images(dir: &std::path::Path, rig: &str, extra: &[&str]) -> std::process::Output {
    let (robot, rig) = (dir.join("robot.csv"), dir.join(rig));
    let mut args = vec![
        "calibrate",
        "--images",
        dir.to_str().unwrap(),
        "--robot",
        robot.to_str().unwrap(),
        "--rig",
        rig.to_str().unwrap(),
        "--output",
        "json",
    ];
    args.extend_from_slice(extra);
    handeye(&args)
}

/// `render SCENARIO --stations 12 --read-noise-dn 2` into the scratch folder `name`: the folder
/// and what the command printed.
fn render_twelve_stations(scenario: &std::path::Path, name: &str) -> (std::path::PathBuf, String) {
    let dir = scratch(name);
    let r = handeye(&[
        "render",
        scenario.to_str().unwrap(),
        "--stations",
        "12",
        "--read-noise-dn",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let stdout = String::from_utf8_lossy(&r.stdout).into_owned();
    (dir, stdout)
}

/// `detect` of station 0's left image of a `render --stations` folder with its `board.toml`
/// and `rig.toml`: the detection.json it writes.
fn detect_first_view(dir: &std::path::Path) -> serde_json::Value {
    let detection = dir.join("0_detection.json");
    assert_exit(
        &handeye(&[
            "detect",
            dir.join("0_left.png").to_str().unwrap(),
            "--board",
            dir.join("board.toml").to_str().unwrap(),
            "--rig",
            dir.join("rig.toml").to_str().unwrap(),
            "--out",
            detection.to_str().unwrap(),
        ]),
        0,
    );
    serde_json::from_str(&std::fs::read_to_string(&detection).unwrap()).unwrap()
}

/// Every method's answer `key` (`base_from_cam`, `flange_from_cam`) in `calibrate --output
/// json`'s results, in order.
fn answers(result: &serde_json::Value, key: &str) -> Vec<serde_json::Value> {
    result["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r[key].clone())
        .collect()
}

/// The full pipeline on images: 16 stations of the reference set-up rendered by `handeye
/// render --stations 16` (2 DN read noise) into a folder with a robot pose file, the rig and
/// the truth, then `calibrate --images`: every method that applies solves it, `ml-refine`
/// within 0.01 deg / 0.05 mm.
#[test]
fn calibrate_from_a_folder_of_rendered_stereo_pairs() {
    let dir = scratch("images");
    let r = handeye(&[
        "render",
        "--stations",
        "16",
        "--read-noise-dn",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    for k in [0, 15] {
        for file in ["left.png", "right.png", "truth.json"] {
            assert!(dir.join(format!("{k}_{file}")).is_file(), "{k}_{file}");
        }
    }
    let truth = dir.join("truth.json");
    let result = json_of(&calibrate_images(
        &dir,
        "rig.json",
        &["--truth", truth.to_str().unwrap()],
    ));
    assert_eq!(result["inputs"]["pairs"], 16);
    for r in result["results"].as_array().unwrap() {
        if r["method"] == "xie-peng" || r["method"] == "xie-peng-ls" {
            // The seed methods need the seed protocol's translation stations, which a spread
            // set has not: a typed error, reported as such.
            assert_eq!(r["status"], "error", "{r}");
            continue;
        }
        assert_eq!(r["status"], "ok", "{r}");
        if r["method"] == "ml-refine" {
            let e = &r["errors"];
            assert!(e["base_cam_rot_deg"].as_f64().unwrap() < 0.01, "{r}");
            assert!(e["base_cam_trans_mm"].as_f64().unwrap() < 0.05, "{r}");
        }
    }
    // The same pair as rig.toml (the [rig] keys naming the ROS camera files beside it, whose
    // zero plumb_bob lenses are ideal pinholes) is the same rectified rig: the same answers.
    let rig_toml = json_of(&calibrate_images(&dir, "rig.toml", &[]));
    assert_eq!(
        answers(&rig_toml, "base_from_cam"),
        answers(&result, "base_from_cam")
    );
}

/// One camera, eye-in-hand (the issue a new user hit: a set of pure translations that every
/// method called degenerate, and left images that `calibrate --images` could not pair):
/// `render --stations 12` of `init --setup eye-in-hand --cameras 1`'s scenario writes left
/// images alone, spread over the arm's reach, with `rig.toml` naming the one camera; every
/// method but the seed ones (which need the seed protocol) solves it, ml-refine within 0.002
/// deg / 0.02 mm of T_ee_cam, the others within 0.01 deg / 0.5 mm; the camera file itself
/// is the same rig; a missing image is named; a bad rig file names its line and key.
#[test]
fn calibrate_from_a_folder_of_one_camera_eye_in_hand_images() {
    let project = scratch("images-mono-project");
    assert_exit(
        &handeye(&[
            "init",
            project.to_str().unwrap(),
            "--setup",
            "eye-in-hand",
            "--cameras",
            "1",
            "--force",
        ]),
        0,
    );
    let scenario = project.join("scenario.toml");
    // One station: the left image alone, and its thumbnail.
    let one = scratch("render-mono");
    let r = handeye(&[
        "render",
        scenario.to_str().unwrap(),
        "--out",
        one.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        stdout.contains("visible in the image") && stdout.contains("dots in the image"),
        "{stdout}"
    );
    for (file, written) in [
        ("left.png", true),
        ("stereo.png", true),
        ("right.png", false),
        ("right_camera_info.yaml", false),
    ] {
        assert_eq!(one.join(file).exists(), written, "{file}");
    }
    let (dir, stdout) = render_twelve_stations(&scenario, "images-mono");
    assert!(stdout.contains("--setup eye-in-hand"), "{stdout}");
    for k in 0..12 {
        assert!(dir.join(format!("{k}_left.png")).is_file(), "{k}_left.png");
        assert!(
            !dir.join(format!("{k}_right.png")).exists(),
            "{k}_right.png"
        );
    }
    assert!(!dir.join("rig.json").exists() && !dir.join("right_camera_info.yaml").exists());
    let truth = dir.join("truth.json");
    let calibrate = |rig: &str| {
        calibrate_images(
            &dir,
            rig,
            &["--truth", truth.to_str().unwrap(), "--setup", "eye-in-hand"],
        )
    };
    let result = json_of(&calibrate("rig.toml"));
    assert_eq!(result["inputs"]["pairs"], 12, "{result}");
    for r in result["results"].as_array().unwrap() {
        let method = r["method"].as_str().unwrap();
        if method.starts_with("xie-peng") {
            assert_eq!(r["status"], "error", "{r}");
            continue;
        }
        assert_eq!(r["status"], "ok", "{r}");
        let (rot, trans) = match method {
            "ml-refine" => (0.002, 0.02),
            _ => (0.01, 0.5),
        };
        let e = &r["errors"];
        assert!(e["flange_cam_rot_deg"].as_f64().unwrap() < rot, "{r}");
        assert!(e["flange_cam_trans_mm"].as_f64().unwrap() < trans, "{r}");
    }
    let camera_file = json_of(&calibrate("left_camera_info.yaml"));
    assert_eq!(
        answers(&camera_file, "flange_from_cam"),
        answers(&result, "flange_from_cam")
    );
    // A missing image is named, and its frame is unpaired.
    std::fs::remove_file(dir.join("3_left.png")).unwrap();
    let lost = calibrate("rig.toml");
    let stderr = String::from_utf8_lossy(&lost.stderr);
    assert!(
        stderr.contains("frame 3: no ") && stderr.contains("3_left.png"),
        "{stderr}"
    );
    let lost = json_of(&lost);
    assert_eq!(lost["inputs"]["pairs"], 11, "{lost}");
    assert_eq!(lost["inputs"]["unpaired_rows"], 1, "{lost}");
    // A bad rig file: its line and key.
    std::fs::write(
        dir.join("bad.toml"),
        "# a rig\n[rig]\ncameras = 3\nleft = \"left_camera_info.yaml\"\n",
    )
    .unwrap();
    let bad = calibrate("bad.toml");
    assert_exit(&bad, 2);
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.contains("bad.toml:3") && stderr.contains("rig.cameras"),
        "{stderr}"
    );
}

/// A chessboard (`[board] kind = "chessboard"`), one camera: `render --stations 12` writes
/// `board.toml` beside the images; `detect` finds all 54 corners of a view with it, and
/// `calibrate --images --board board.toml` calibrates every pose method and ml-refine (within
/// 0.005 deg / 0.05 mm); without --board the dot detector finds no board in any frame (exit 2).
#[test]
fn calibrate_from_a_folder_of_chessboard_images() {
    let scenario = scratch("chessboard.toml");
    std::fs::write(
        &scenario,
        "name = \"chessboard\"\nobserver = \"rendered\"\n\n[rig]\ncameras = 1\n\n[board]\n\
         kind = \"chessboard\"\ncols = 9\nrows = 6\nsquare_mm = 30.0\n",
    )
    .unwrap();
    let (dir, stdout) = render_twelve_stations(&scenario, "images-chessboard");
    assert!(stdout.contains("--board"), "{stdout}");
    let board = dir.join("board.toml");
    let found = detect_first_view(&dir);
    assert_eq!(found["board"], "chessboard");
    assert_eq!(found["points"].as_array().unwrap().len(), 54, "{found}");
    let truth = dir.join("truth.json");
    let result = json_of(&calibrate_images(
        &dir,
        "rig.toml",
        &[
            "--board",
            board.to_str().unwrap(),
            "--truth",
            truth.to_str().unwrap(),
        ],
    ));
    assert_eq!(result["inputs"]["pairs"], 12, "{result}");
    for r in result["results"].as_array().unwrap() {
        if r["method"].as_str().unwrap().starts_with("xie-peng") {
            continue;
        }
        assert_eq!(r["status"], "ok", "{r}");
        if r["method"] == "ml-refine" {
            let e = &r["errors"];
            assert!(e["base_cam_rot_deg"].as_f64().unwrap() < 0.005, "{r}");
            assert!(e["base_cam_trans_mm"].as_f64().unwrap() < 0.05, "{r}");
        }
    }
    let dots = calibrate_images(&dir, "rig.toml", &[]);
    assert_exit(&dots, 2);
}

/// A ChArUco board larger than the view (`[board] kind = "charuco"`, 19 x 14 squares of 30 mm
/// before a 2300 px lens at 0.8 m), one camera: in the 12 rendered stations a third of the
/// corners lie out of view on average, the markers identify the rest, `detect` reports the
/// kind and OpenCV's corner ids, and `calibrate --images` answers ml-refine within 1.2x of its
/// stated 95 % bound.
#[test]
fn calibrate_from_charuco_images_with_a_third_of_the_board_out_of_view() {
    let scenario = scratch("charuco.toml");
    std::fs::write(
        &scenario,
        "name = \"charuco\"\nobserver = \"rendered\"\n\n[rig]\ncameras = 1\nfocal_px = 2300\n\n\
         [board]\nkind = \"charuco\"\nsquares_x = 19\nsquares_y = 14\nsquare_mm = 30.0\n\
         marker_mm = 22.0\ndictionary = \"DICT_5X5_250\"\n",
    )
    .unwrap();
    let (dir, _) = render_twelve_stations(&scenario, "images-charuco");
    let mut out_of_view = Vec::new();
    for k in 0..12 {
        let truth: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(format!("{k}_truth.json"))).unwrap(),
        )
        .unwrap();
        let points = truth["points"].as_array().unwrap();
        let seen = points.iter().filter(|p| p["visible_left"] == true).count();
        out_of_view.push(1.0 - seen as f64 / points.len() as f64);
    }
    let mean = out_of_view.iter().sum::<f64>() / 12.0;
    println!("out of view: {out_of_view:.2?}, mean {mean:.3}");
    assert!(mean > 0.3, "a third of the board out of view: {mean}");
    let board = dir.join("board.toml");
    let found = detect_first_view(&dir);
    assert_eq!(found["board"], "charuco");
    let ids: Vec<u64> = found["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["id"].as_u64().unwrap())
        .collect();
    assert!(
        ids.len() > 100 && ids.iter().all(|&id| id < 18 * 13),
        "{ids:?}"
    );
    let truth = dir.join("truth.json");
    let result = json_of(&calibrate_images(
        &dir,
        "rig.toml",
        &[
            "--board",
            board.to_str().unwrap(),
            "--truth",
            truth.to_str().unwrap(),
        ],
    ));
    assert_eq!(result["inputs"]["pairs"], 12, "{result}");
    let ml = result["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["method"] == "ml-refine")
        .unwrap();
    assert_eq!(ml["status"], "ok", "{ml}");
    for key in ["base_cam_rot_deg", "base_cam_trans_mm"] {
        let error = ml["errors"][key].as_f64().unwrap();
        let bound = ml["uncertainty"]["bound_95"][key].as_f64().unwrap();
        println!("ml-refine {key}: {error:.5} against a 95 % bound of {bound:.5}");
        assert!(error <= 1.2 * bound, "{key}: {error} over 1.2 x {bound}");
    }
}

/// `calibrate` runs doctor's consistency tests: on clean data no warning; on data in
/// millimetres, with (x, y, z, w) quaternions, inverted robot poses or a shifted pairing a
/// warning naming the mistake (on stderr, and in the JSON's `warnings`), each method's
/// consistency residual in the output, and still exit 0.
#[test]
fn calibrate_warns_about_planted_mistakes_and_still_exits_0() {
    use nalgebra::{Quaternion, UnitQuaternion, Vector3};
    let clean = json_of(&handeye(&[
        "calibrate",
        "--poses",
        &fixture("e2h_n20_s1002.csv"),
        "--output",
        "json",
    ]));
    assert_eq!(clean["warnings"], serde_json::json!([]), "{clean}");
    let clean_residual = clean["results"][0]["consistency_residual_mm"]
        .as_f64()
        .unwrap();
    assert!(clean_residual < 10.0, "{clean_residual}");
    let invert = |r: &mut [f64; 7]| {
        let q = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[4], r[5], r[6]));
        let t = q.inverse() * -Vector3::new(r[0], r[1], r[2]);
        let qi = q.inverse().into_inner();
        *r = [t.x, t.y, t.z, qi.w, qi.i, qi.j, qi.k];
    };
    let cases: [(&str, Plant, usize, &str); 6] = [
        (
            "planted-mm",
            &|_, c| c[..3].iter_mut().for_each(|v| *v *= 1000.0),
            0,
            "camera translations are in millimetres",
        ),
        (
            "planted-xyzw",
            &|r, _| *r = [r[0], r[1], r[2], r[4], r[5], r[6], r[3]],
            0,
            "robot quaternions are in (x, y, z, w) order",
        ),
        (
            "planted-inverted",
            &|r, _| invert(r),
            0,
            "robot poses (T_ee_base given for T_base_ee) are inverted",
        ),
        ("planted-shift", &|_, _| {}, 1, "pairing is shifted"),
        (
            "planted-mm-both",
            &|r, c| {
                r[..3].iter_mut().for_each(|v| *v *= 1000.0);
                c[..3].iter_mut().for_each(|v| *v *= 1000.0);
            },
            0,
            "robot and camera translations are in millimetres",
        ),
        (
            "planted-xyzw-both",
            &|r, c| {
                *r = [r[0], r[1], r[2], r[4], r[5], r[6], r[3]];
                *c = [c[0], c[1], c[2], c[4], c[5], c[6], c[3]];
            },
            0,
            "robot and camera quaternions are in (x, y, z, w) order",
        ),
    ];
    for (name, plant, shift, needle) in cases {
        let file = planted(name, plant, shift);
        let output = handeye(&["calibrate", "--poses", &file, "--output", "json"]);
        assert_eq!(output.status.code(), Some(0), "{name}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains("warning: the data looks wrong: ") && stderr.contains(needle),
            "{name}: {stderr}"
        );
        let json = json_of(&output);
        let warnings = json["warnings"].as_array().unwrap();
        assert!(
            warnings
                .iter()
                .any(|w| w.as_str().unwrap().contains(needle)),
            "{name}: {warnings:?}"
        );
        let residual = json["results"][0]["consistency_residual_mm"]
            .as_f64()
            .unwrap();
        assert!(
            residual > 5.0 * clean_residual,
            "{name}: residual {residual} mm"
        );
        if name.ends_with("-both") {
            // The same mistake in both streams: doctor names it too (exit 1).
            let doctor = handeye(&["doctor", "--poses", &file]);
            let stdout = String::from_utf8_lossy(&doctor.stdout);
            assert_eq!(doctor.status.code(), Some(1), "{name}: {stdout}");
            assert!(
                stdout.contains(&format!("MISTAKE: the {needle}")),
                "{name}: {stdout}"
            );
        }
    }
}

/// `--setup eye-in-hand` on eye-in-hand poses (`fixtures/opencv-eye-in-hand`): the output names
/// the set-up and its unknowns (`flange_from_cam`, `base_from_target`, `flange_cam_rot_deg`,
/// ...) and matches the schema, every OpenCV method's `T_ee_cam` equals OpenCV's eye-in-hand
/// call to 1e-9, the errors against the truth are those of the noise; without `--setup` the
/// same data is named eye-in-hand data, and the seed methods, which need the board points, are
/// exit 2 on pose data.
#[test]
fn calibrate_eye_in_hand_names_its_unknowns_and_equals_opencv() {
    let dir = crate::repo("fixtures/opencv-eye-in-hand");
    let file = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let (poses, truth) = (
        file("eih_n20_r0.1_t0.5_s1.csv"),
        file("eih_n20_r0.1_t0.5_s1_groundtruth.json"),
    );
    let reference: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(file("eih_n20_r0.1_t0.5_s1.json")).unwrap())
            .unwrap();
    let json = json_of(&handeye(&[
        "calibrate",
        "--poses",
        &poses,
        "--truth",
        &truth,
        "--setup",
        "eye-in-hand",
        "--output",
        "json",
    ]));
    let errors: Vec<String> = crate::schema("calibrate.v1.schema.json")
        .iter_errors(&json)
        .map(|e| format!("{e} at {}", e.instance_path))
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
    assert_eq!(json["setup"], "eye-in-hand");
    let results = json["results"].as_array().unwrap();
    assert_eq!(results.len(), 10, "every pose method: {json}");
    for r in results {
        let method = r["method"].as_str().unwrap();
        assert!(r.get("base_from_cam").is_none(), "{method}: {r}");
        // The uncertainty is named for the set-up's unknowns too.
        let u = &r["uncertainty"];
        assert_eq!(u["source"], "scatter", "{method}: {u}");
        assert!(
            u["sigma"]["flange_cam_trans_mm"].as_f64().unwrap() > 0.0,
            "{method}: {u}"
        );
        let e = &r["errors"];
        assert!(
            e["flange_cam_rot_deg"].as_f64().unwrap() < 0.5
                && e["base_target_trans_mm"].as_f64().unwrap() < 10.0,
            "{method}: {e}"
        );
        let name = match method {
            "tsai-lenz" => "cv_TSAI",
            "park-martin" => "cv_PARK",
            "horaud-dornaika" => "cv_HORAUD",
            "andreff" => "cv_ANDREFF",
            "daniilidis" => "cv_DANIILIDIS",
            "shah" => "cv_RW_SHAH",
            "li" => "cv_RW_LI",
            _ => continue,
        };
        let theirs = &reference["methods"][name]["T_ee_cam"];
        let ours = &r["flange_from_cam"];
        let gap = (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| (ours[i][j].as_f64().unwrap() - theirs[i][j].as_f64().unwrap()).abs())
            .fold(0.0, f64::max);
        assert!(
            gap < 1e-9,
            "{method}: T_ee_cam differs from {name} by {gap:e}"
        );
    }
    // Read as eye-to-hand, the data is named for what it is.
    let as_eye_to_hand = handeye(&["calibrate", "--poses", &poses, "--method", "tsai-lenz"]);
    assert_exit(&as_eye_to_hand, 0);
    let stderr = String::from_utf8_lossy(&as_eye_to_hand.stderr);
    assert!(
        stderr.contains("these poses look like eye-in-hand data")
            && stderr.contains("--setup eye-in-hand"),
        "{stderr}"
    );
    let seed = handeye(&[
        "calibrate",
        "--poses",
        &poses,
        "--setup",
        "eye-in-hand",
        "--method",
        "xie-peng-ls",
    ]);
    assert_exit(&seed, 2);
    let stderr = String::from_utf8_lossy(&seed.stderr);
    assert!(
        stderr.contains("--method xie-peng-ls needs the board points"),
        "{stderr}"
    );
}

/// `calibrate` states an uncertainty from the data's own scatter: the noise the residuals show
/// (0.1 deg per axis on both streams gives a mismatch of about 0.14 deg), and per pose method
/// its 1-sigma and 95 % bound of `T_base_cam` in the table and the JSON; `--uncertainty-draws
/// 0` turns the bootstrap off. (How honest it is: `cargo test -p handeye-solver --test tests
/// scatter`, the spread over ten fixtures.)
#[test]
fn calibrate_states_an_uncertainty_from_the_data() {
    let poses = fixture("e2h_n20_s1002.csv");
    let table = handeye(&["calibrate", "--poses", &poses]);
    assert_exit(&table, 0);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(
        text.contains("noise from the residuals under the best fit")
            && text.contains("1-sigma deg / mm")
            && text.contains("95 % bound deg / mm"),
        "{text}"
    );
    let json = json_of(&handeye(&[
        "calibrate",
        "--poses",
        &poses,
        "--output",
        "json",
    ]));
    let rot = json["noise"]["rotation_deg"].as_f64().unwrap();
    assert!((0.1..0.2).contains(&rot), "{rot}");
    for r in json["results"].as_array().unwrap() {
        let u = &r["uncertainty"];
        assert_eq!(u["source"], "scatter", "{r}");
        let (sigma, bound) = (
            u["sigma"]["base_cam_trans_mm"].as_f64().unwrap(),
            u["bound_95"]["base_cam_trans_mm"].as_f64().unwrap(),
        );
        assert!(sigma > 0.5 && sigma < 5.0 && bound > sigma, "{r}");
    }
    let off = json_of(&handeye(&[
        "calibrate",
        "--poses",
        &poses,
        "--output",
        "json",
        "--uncertainty-draws",
        "0",
    ]));
    assert!(off["results"][0]["uncertainty"].is_null(), "{off}");
    assert!(off["noise"].is_object(), "{off}");
}
