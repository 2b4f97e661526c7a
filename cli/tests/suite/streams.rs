//! `calibrate` on two streams on their own clocks (KinHEC's files with time stamps): paired by
//! instant at an estimated or a given offset, calibrated from their keyframes.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use super::schemas::assert_matches;
use crate::{assert_exit, handeye, json_of, schema, scratch};

/// `T_base_ee` at true time `t`: three angles and three coordinates, each a sum of two sines.
fn flange(t: f64) -> Isometry3<f64> {
    let w = |a: f64, f: f64, p: f64| a * (std::f64::consts::TAU * f * t + p).sin();
    Isometry3::from_parts(
        Translation3::new(
            0.5 + w(0.06, 0.11, 0.3) + w(0.03, 0.29, 1.0),
            0.1 + w(0.05, 0.17, 2.0) + w(0.02, 0.41, 0.5),
            0.4 + w(0.05, 0.07, 1.3) + w(0.02, 0.33, 2.2),
        ),
        UnitQuaternion::from_euler_angles(
            2.8 + w(0.30, 0.13, 0.0) + w(0.12, 0.37, 1.1),
            0.1 + w(0.25, 0.19, 0.7) + w(0.10, 0.43, 2.9),
            0.4 + w(0.35, 0.09, 1.9) + w(0.10, 0.31, 0.4),
        ),
    )
}

/// One CSV row of a pose: `t`, then px py pz qw qx qy qz.
fn row(t: f64, pose: &Isometry3<f64>) -> String {
    let (p, q) = (pose.translation.vector, pose.rotation.quaternion());
    format!(
        "{t:.6},{},{},{},{},{},{},{}",
        p.x, p.y, p.z, q.w, q.i, q.j, q.k
    )
}

/// A 4 x 4 matrix as JSON rows.
fn rows(pose: &Isometry3<f64>) -> serde_json::Value {
    let m = pose.to_homogeneous();
    serde_json::json!(
        (0..4)
            .map(|r| (0..4).map(|c| m[(r, c)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    )
}

/// KinHEC's robot file at 250 Hz and camera file at 30 Hz over 30 s of motion, the camera's
/// stamps `offset_s` late on its clock, and the truth, in folder `name`.
fn streams(name: &str, offset_s: f64) -> [String; 3] {
    let dir = scratch(name);
    std::fs::create_dir_all(&dir).unwrap();
    let base_from_cam = Isometry3::from_parts(
        Translation3::new(1.4, 0.2, 0.6),
        UnitQuaternion::from_euler_angles(-1.6, 0.05, 1.5),
    );
    let flange_from_target = Isometry3::from_parts(
        Translation3::new(0.012, -0.008, 0.1),
        UnitQuaternion::from_euler_angles(0.1, -0.05, 1.57),
    );
    let fields = "px,py,pz,qw,qx,qy,qz";
    let header = |prefix: &str| {
        std::iter::once("t".to_string())
            .chain(fields.split(',').map(|f| format!("{prefix}_{f}")))
            .collect::<Vec<_>>()
            .join(",")
    };
    let robot: Vec<String> = std::iter::once(header("base_ee_meas"))
        .chain((0..=7500).map(|k| {
            let t = k as f64 / 250.0;
            row(t, &flange(t))
        }))
        .collect();
    let camera: Vec<String> = std::iter::once(header("cam_target_meas"))
        .chain((0..870).map(|k| {
            let t = 0.5 + k as f64 / 30.0;
            row(
                t + offset_s,
                &(base_from_cam.inverse() * flange(t) * flange_from_target),
            )
        }))
        .collect();
    let truth = serde_json::json!({
        "configuration": "eye_to_hand",
        "X_matrix": rows(&flange_from_target),
        "Y_matrix": rows(&base_from_cam),
    });
    let paths = ["robot.csv", "camera.csv", "truth.json"].map(|f| dir.join(f));
    std::fs::write(&paths[0], robot.join("\n")).unwrap();
    std::fs::write(&paths[1], camera.join("\n")).unwrap();
    std::fs::write(&paths[2], truth.to_string()).unwrap();
    paths.map(|p| p.to_str().unwrap().to_string())
}

/// A camera clock 33 ms late: by equal stamps no frame pairs (exit 2, saying so); with
/// `--time-offset estimate` the offset is found within a millisecond (its sigma stated), each
/// frame inside the robot's stream pairs with the robot's pose at its instant and
/// `--pairs keyframes` calibrates Tsai-Lenz and Park-Martin from the keyframes to the truth
/// within a hundredth of a degree and a tenth of a millimetre (the robot stream interpolated
/// between its 250 Hz samples); `--time-offset 33` pairs as the estimate does; the JSON matches
/// its schema.
#[test]
fn calibrate_pairs_two_clocks_by_instant_and_uses_keyframes() {
    let [robot, camera, truth] = streams("streams-33ms", 0.033);
    let base = [
        "calibrate",
        "--robot",
        &robot,
        "--camera",
        &camera,
        "--truth",
        &truth,
    ];
    let unpaired = handeye(&[&base[..], &["--output", "json"]].concat());
    assert_exit(&unpaired, 2);
    let said = String::from_utf8_lossy(&unpaired.stderr);
    assert!(said.contains("0 usable pose pairs"), "{said}");
    let args = |offset: &str| -> Vec<String> {
        [
            &base[..],
            &[
                "--time-offset",
                offset,
                "--pairs",
                "keyframes",
                "--output",
                "json",
                "--method",
                "tsai-lenz",
                "--method",
                "park-martin",
            ],
        ]
        .concat()
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let run = |offset: &str| {
        let a = args(offset);
        json_of(&handeye(&a.iter().map(String::as_str).collect::<Vec<_>>()))
    };
    let estimated = run("estimate");
    assert_matches(
        &schema("calibrate.v1.schema.json"),
        &estimated,
        "calibrate --time-offset",
    );
    let t = &estimated["time_offset"];
    let offset_ms = t["offset_ms"].as_f64().unwrap();
    let sigma_ms = t["sigma_ms"].as_f64().unwrap();
    println!(
        "estimated {offset_ms:.3} ms, sigma {sigma_ms:.3} ms; {}",
        estimated["keyframes"]
    );
    assert!((offset_ms - 33.0).abs() < 1.0, "{t}");
    assert!((0.0..2.0).contains(&sigma_ms), "{t}");
    assert_eq!(t["estimated"], true);
    let kept = estimated["keyframes"]["kept"].as_u64().unwrap();
    assert!((20..=200).contains(&kept), "{}", estimated["keyframes"]);
    for r in estimated["results"].as_array().unwrap() {
        let e = &r["errors"];
        println!("{}: {e}", r["method"]);
        assert!(e["base_cam_rot_deg"].as_f64().unwrap() < 0.01, "{r}");
        assert!(e["base_cam_trans_mm"].as_f64().unwrap() < 0.1, "{r}");
    }
    let given = run("33");
    assert_eq!(given["time_offset"]["estimated"], false);
    assert_eq!(given["keyframes"], estimated["keyframes"]);
    let bad = handeye(&[&base[..], &["--time-offset", "soon"]].concat());
    assert_exit(&bad, 2);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("expected `estimate` or milliseconds"));
    // A stream whose time goes back is refused at the row (line 12: data rows 10 and 11
    // swapped).
    let text = std::fs::read_to_string(&camera).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.swap(10, 11);
    let back = scratch("streams-33ms/back.csv");
    std::fs::write(&back, lines.join("\n")).unwrap();
    let back = back.to_str().unwrap();
    let r = handeye(&[
        "calibrate",
        "--robot",
        &robot,
        "--camera",
        back,
        "--time-offset",
        "estimate",
    ]);
    assert_exit(&r, 2);
    let said = String::from_utf8_lossy(&r.stderr);
    assert!(
        said.contains("back.csv") && said.contains("12") && said.contains("is not after line 11"),
        "{said}"
    );
}
