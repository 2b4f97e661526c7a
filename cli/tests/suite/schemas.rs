//! Every JSON output and the protocol against their JSON Schemas.

use std::path::PathBuf;
use std::process::Command;
use std::process::Output;

use crate::{
    assert_exit, fixture, handeye, json_of, repo, schema, scratch, small_sweep, small_sweep_of,
};

/// Fails with every violation when `value` (from `what`) does not match `validator`'s schema.
pub(super) fn assert_matches(
    validator: &jsonschema::Validator,
    value: &serde_json::Value,
    what: &str,
) {
    let errors: Vec<String> = validator
        .iter_errors(value)
        .map(|e| format!("{} at {}", e, e.instance_path))
        .collect();
    assert!(errors.is_empty(), "{what}: {errors:#?}");
}

/// Every JSON output matches its schema in `docs/schemas/` and carries `schema_version` 1: a
/// run's summary.json (its metrics by name, in trials.csv's order; with `-robust` methods, their
/// station rejection's counts), a sweep's summary.json and
/// every cells.jsonl line, `calibrate --output json` (with errors against the truth), render's
/// truth.json and detect's detection.json. A key the schema does not
/// know is refused.
#[test]
fn json_outputs_match_their_schemas() {
    use serde_json::Value;
    let read = |path: PathBuf| -> Value {
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    };
    let ok = |r: Output| {
        assert_exit(&r, 0);
        r
    };
    let dir = scratch("schemas");
    let d = |p: &str| dir.join(p).to_str().unwrap().to_string();

    let scenario = repo("scenarios/paper/xie-peng-2018.toml");
    ok(handeye(&[
        "run",
        scenario.to_str().unwrap(),
        "--trials",
        "2",
        "--out",
        &d("run"),
    ]));
    let summary = read(dir.join("run/xie-peng-2018/summary.json"));
    let run = schema("run-summary.v1.schema.json");
    assert_matches(&run, &summary, "run summary.json");
    assert_eq!(summary["schema_version"], 1);
    let metric_names = |summary: &Value| -> Vec<String> {
        summary["methods"][0]["metrics"]
            .as_object()
            .unwrap()
            .keys()
            .cloned()
            .collect()
    };
    let names = metric_names(&summary);
    use handeye_solver::SetUp;
    let expected = handeye_scenarios::metric::Metric::ALL.map(|m| m.name(SetUp::EyeToHand));
    assert_eq!(names, expected);
    assert!(
        summary.get("setup").is_none(),
        "eye-to-hand files stay as they were"
    );
    assert!(!summary["thresholds"].as_array().unwrap().is_empty());
    assert!(!summary["table1"].as_array().unwrap().is_empty());
    let mut extra = summary.clone();
    extra["trial_results"] = serde_json::json!([]);
    assert!(!run.is_valid(&extra), "a key the schema does not know");
    assert!(
        summary.get("cameras").is_none(),
        "stereo files stay as they were"
    );
    // A run with one camera says so, and matches the schema.
    let one_camera = repo("scenarios/ci/one-camera.toml");
    let r = ok(handeye(&[
        "run",
        one_camera.to_str().unwrap(),
        "--trials",
        "2",
        "--out",
        &d("run"),
    ]));
    // The console says what ran: the unknown, the set-up, the cameras and the stations.
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        stdout.contains("T_base_cam, eye-to-hand, 1 camera; stations: seed protocol ")
            && stdout.contains(" drawn in each trial"),
        "{stdout}"
    );
    let summary = read(dir.join("run/ci-one-camera/summary.json"));
    assert_matches(&run, &summary, "one-camera run summary.json");
    assert_eq!(summary["cameras"], 1);
    // An eye-in-hand run: the set-up said, its metrics and bound named for its unknowns, in
    // summary.json and trials.csv alike; the eye-to-hand names there are refused.
    let eye_in_hand = repo("scenarios/ci/eye-in-hand.toml");
    ok(handeye(&[
        "run",
        eye_in_hand.to_str().unwrap(),
        "--trials",
        "2",
        "--out",
        &d("run"),
    ]));
    let summary = read(dir.join("run/ci-eye-in-hand/summary.json"));
    assert_matches(&run, &summary, "eye-in-hand run summary.json");
    assert_eq!(summary["setup"], "eye-in-hand");
    let names = metric_names(&summary);
    let expected = handeye_scenarios::metric::Metric::ALL.map(|m| m.name(SetUp::EyeInHand));
    assert_eq!(names, expected);
    assert!(names[..2] == ["flange_cam_rot_deg", "flange_cam_trans_mm"]);
    assert!(
        summary["cramer_rao"]["base_target_trans_mm"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    let csv = std::fs::read_to_string(dir.join("run/ci-eye-in-hand/trials.csv")).unwrap();
    assert!(csv.starts_with(&format!(
        "trial,method,status,rank_deficient,stations_lost,pixel_error_px,{},",
        expected.join(",")
    )));
    let mut misnamed = summary.clone();
    misnamed["cramer_rao"] = serde_json::json!({
        "base_cam_rot_deg": 0.1, "base_cam_trans_mm": 0.1,
        "flange_target_rot_deg": 0.1, "flange_target_trans_mm": 0.1
    });
    assert!(
        !run.is_valid(&misnamed),
        "an eye-in-hand bound in eye-to-hand names"
    );
    // A run with `-robust` methods: their station rejection's counts.
    let robust = repo("scenarios/ci/outliers-robust.toml");
    ok(handeye(&[
        "run",
        robust.to_str().unwrap(),
        "--trials",
        "2",
        "--out",
        &d("run"),
    ]));
    let summary = read(dir.join("run/ci-outliers-robust/summary.json"));
    assert_matches(&run, &summary, "run summary.json with -robust methods");
    let rejection = summary["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["method"] == "tsai-lenz-robust")
        .map(|m| m["rejection"].clone())
        .unwrap();
    assert_eq!(
        rejection["planted"], 6,
        "3 of 20 stations in each of 2 trials"
    );
    assert_eq!(rejection["recall"], 1.0, "{rejection}");

    let sweep = small_sweep("schema-sweep");
    ok(handeye(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        &d("sweep"),
    ]));
    let summary = read(dir.join("sweep/schema-sweep/summary.json"));
    assert_matches(
        &schema("sweep-summary.v1.schema.json"),
        &summary,
        "sweep summary.json",
    );
    assert_eq!(summary["cells"].as_array().unwrap().len(), 2);
    let cell = schema("sweep-cell.v1.schema.json");
    let journal = std::fs::read_to_string(dir.join("sweep/schema-sweep/cells.jsonl")).unwrap();
    for line in journal.lines() {
        assert_matches(&cell, &serde_json::from_str(line).unwrap(), "cells.jsonl");
    }
    // An eye-in-hand sweep: the set-up said, the metrics and the bound named for its unknowns.
    let sweep = small_sweep_of("schema-sweep-eih", "scenarios/ci/eye-in-hand.toml");
    ok(handeye(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        &d("sweep"),
    ]));
    let journal = std::fs::read_to_string(dir.join("sweep/schema-sweep-eih/cells.jsonl")).unwrap();
    for line in journal.lines() {
        let record: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_matches(&cell, &record, "eye-in-hand cells.jsonl");
        assert_eq!(record["setup"], "eye-in-hand");
        assert!(
            record["cramer_rao"]["flange_cam_trans_mm"]
                .as_f64()
                .unwrap()
                > 0.0
        );
        assert!(record["methods"][0]["metrics"]["base_target_trans_mm"].is_object());
        let mut misnamed = record.clone();
        misnamed["cramer_rao"] =
            serde_json::json!({"base_cam_rot_deg": 0.1, "base_cam_trans_mm": 0.1});
        assert!(
            !cell.is_valid(&misnamed),
            "an eye-in-hand cell's bound in eye-to-hand names"
        );
    }
    let csv = std::fs::read_to_string(dir.join("sweep/schema-sweep-eih/cells.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains(",flange_cam_rot_deg_median,")
            && header.contains(",crb_median_flange_cam_trans_mm,")
            && header.contains(",flange_cam_trans_mm_coverage_95,"),
        "{header}"
    );
    let report = std::fs::read_to_string(dir.join("sweep/schema-sweep-eih/report.md")).unwrap();
    assert!(
        report.contains("camera on the flange T_flange_cam: rotation error"),
        "{report}"
    );
    // A one-camera sweep: each cell's board-pose counts, in the journal and cells.csv.
    let sweep = small_sweep_of(
        "schema-sweep-mono",
        "scenarios/studies/reference-one-camera.toml",
    );
    ok(handeye(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        &d("sweep"),
    ]));
    let journal = std::fs::read_to_string(dir.join("sweep/schema-sweep-mono/cells.jsonl")).unwrap();
    for line in journal.lines() {
        let record: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_matches(&cell, &record, "one-camera cells.jsonl");
        assert!(record["board_poses"]["stations"].as_u64().unwrap() > 0);
    }
    let csv = std::fs::read_to_string(dir.join("sweep/schema-sweep-mono/cells.csv")).unwrap();
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .contains(",ambiguous_board_poses")
    );

    let calibrated = ok(handeye(&[
        "calibrate",
        "--robot",
        &fixture("e2h_n20_s1002_robot.csv"),
        "--camera",
        &fixture("e2h_n20_s1002_camera.csv"),
        "--truth",
        &fixture("e2h_n20_s1002_groundtruth.json"),
        "--output",
        "json",
    ]));
    let json = json_of(&calibrated);
    assert_matches(&schema("calibrate.v1.schema.json"), &json, "calibrate json");
    let results = json["results"].as_array().unwrap();
    assert!(results.iter().all(|r| r["errors"].is_object()), "{json}");

    ok(handeye(&[
        "render",
        "--station",
        "7",
        "--read-noise-dn",
        "1",
        "--out",
        &d("render"),
    ]));
    assert_matches(
        &schema("render-truth.v1.schema.json"),
        &read(dir.join("render/truth.json")),
        "truth.json",
    );
    ok(handeye(&[
        "detect",
        &d("render/left.png"),
        &d("render/right.png"),
        "--out",
        &d("render/detection.json"),
    ]));
    let detection = read(dir.join("render/detection.json"));
    assert_matches(
        &schema("detection.v2.schema.json"),
        &detection,
        "detection.json",
    );
    assert!(detection["points"].as_array().unwrap().len() > 40);
    // The left image alone, through the reference rig's left camera: PnP's pose.
    ok(handeye(&[
        "detect",
        &d("render/left.png"),
        "--out",
        &d("render/detection-left.json"),
    ]));
    let left = read(dir.join("render/detection-left.json"));
    assert_matches(
        &schema("detection.v2.schema.json"),
        &left,
        "detection.json of one image",
    );
    assert_eq!(left["cameras"], 1);
    assert_eq!(
        left["points"].as_array().unwrap().len(),
        detection["points"].as_array().unwrap().len()
    );
    let depth = |d: &serde_json::Value| d["cam_from_target"][2][3].as_f64().unwrap();
    assert!(
        (depth(&left) - depth(&detection)).abs() < 0.005,
        "{} vs {}",
        depth(&left),
        depth(&detection)
    );
}

/// The protocol's JSON Schemas (`docs/schemas/external-{request,response}.v1.schema.json`)
/// accept the requests handeye really sends (written by `export`: spread and seed stations, the
/// analytic and the rendered observer, whose points carry the detector's covariances) and the
/// answers of a real client (minimal.py on them; OpenCV's on eye-in-hand requests, which say
/// `"setup"` and are answered with `flange_from_cam` and `base_from_target`), and refuse a wrong
/// protocol version, a missing key, a 3x4 matrix, a string for a matrix and a mix of the two
/// set-ups' unknowns.
#[test]
fn protocol_requests_and_responses_match_their_json_schemas() {
    use serde_json::{Value, json};
    let request = schema("external-request.v1.schema.json");
    let response = schema("external-response.v1.schema.json");
    // The minimal scenario with encoder noise: its requests carry each station's pose
    // covariance.
    let noisy = scratch("schema-encoder.toml");
    let text = std::fs::read_to_string(repo("scenarios/external/minimal.toml")).unwrap();
    let examples = repo("examples/external/minimal.py");
    std::fs::write(
        &noisy,
        text.replace(
            "../../examples/external/minimal.py",
            examples.to_str().unwrap(),
        )
        .replace(
            "[analytic]",
            "[robot]\nencoder_sigma_deg = 0.01\n\n[analytic]",
        ),
    )
    .unwrap();
    let exports = [
        ("scenarios/external/minimal.toml", "minimal", "spread", "2"),
        ("scenarios/external/minimal.toml", "seeded", "seed", "1"),
        ("scenarios/demo.toml", "rendered", "spread", "1"),
        (noisy.to_str().unwrap(), "encoder", "spread", "1"),
        ("scenarios/ci/one-camera.toml", "mono", "spread", "1"),
    ];
    for (scenario, method, stations, trials) in exports {
        let dir = scratch(&format!("schema-export-{method}"));
        let r = handeye(&[
            "export",
            repo(scenario).to_str().unwrap(),
            "--method",
            method,
            "--stations",
            stations,
            "--trials",
            trials,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_exit(&r, 0);
        let requests = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path().join("requests.jsonl"))
            .find(|p| p.exists())
            .unwrap();
        let text = std::fs::read_to_string(&requests).unwrap();
        assert_eq!(text.lines().count(), trials.parse::<usize>().unwrap());
        for line in text.lines() {
            let value: Value = serde_json::from_str(line).unwrap();
            assert_matches(&request, &value, &format!("{method} request"));
            assert_eq!(value.get("seed_roles").is_some(), stations == "seed");
            let point = &value["stations"][0]["points"][0];
            assert_eq!(point.get("left_cov_px").is_some(), method == "rendered");
            let pose_covariance = value["stations"][0].get("pose_covariance");
            assert_eq!(pose_covariance.is_some(), method == "encoder", "{method}");
            // One camera: the rig says so and the points have their left image alone.
            let one = method == "mono";
            assert_eq!(
                value["rig"].get("cameras"),
                one.then_some(&json!(1)),
                "{method}"
            );
            assert_eq!(point.get("right_px").is_none(), one, "{method}");
            assert!(
                value["stations"][0]["cam_from_target"].is_array(),
                "{method}"
            );
        }
        let solved = Command::new("python3")
            .arg(repo("examples/external/minimal.py"))
            .stdin(std::fs::File::open(&requests).unwrap())
            .output()
            .unwrap();
        let answers = String::from_utf8(solved.stdout).unwrap();
        assert_eq!(answers.lines().count(), text.lines().count(), "{method}");
        for line in answers.lines() {
            let value: Value = serde_json::from_str(line).unwrap();
            assert!(value.get("base_from_cam").is_some(), "{method}: {line}");
            assert_matches(&response, &value, &format!("{method} response"));
        }
    }
    // Eye-in-hand: the requests say so, OpenCV's client answers with the set-up's unknowns.
    let dir = scratch("schema-export-eye-in-hand");
    let r = handeye(&[
        "export",
        repo("scenarios/external/opencv-eye-in-hand.toml")
            .to_str()
            .unwrap(),
        "--method",
        "cv-tsai",
        "--trials",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let requests = dir.join("external-opencv-eye-in-hand/requests.jsonl");
    for line in std::fs::read_to_string(&requests).unwrap().lines() {
        let value: Value = serde_json::from_str(line).unwrap();
        assert_matches(&request, &value, "eye-in-hand request");
        assert_eq!(value["setup"], "eye-in-hand");
    }
    let solved = Command::new(crate::opencv_python())
        .args([
            repo("examples/external/opencv.py").to_str().unwrap(),
            "tsai",
        ])
        .stdin(std::fs::File::open(&requests).unwrap())
        .output()
        .unwrap();
    let answers = String::from_utf8(solved.stdout).unwrap();
    assert_eq!(answers.lines().count(), 2, "{answers}");
    for line in answers.lines() {
        let value: Value = serde_json::from_str(line).unwrap();
        assert!(value.get("flange_from_cam").is_some(), "{line}");
        assert_matches(&response, &value, "eye-in-hand response");
    }
    let identity = json!([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]);
    assert!(
        !response.is_valid(&json!({"flange_from_cam": identity, "flange_from_target": identity})),
        "a mix of the two set-ups' unknowns"
    );
    assert_matches(&response, &json!({"error": "too few stations"}), "error");
    for wrong in [
        json!({"base_from_cam": identity}),
        json!({"base_from_cam": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]], "flange_from_target": identity}),
        json!({"base_from_cam": identity, "flange_from_target": "identity"}),
    ] {
        assert!(!response.is_valid(&wrong), "accepted {wrong}");
    }
    let text = std::fs::read_to_string(scratch(
        "schema-export-minimal/external-minimal/requests.jsonl",
    ))
    .unwrap();
    let mut wrong: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    wrong["protocol"] = json!(2);
    assert!(!request.is_valid(&wrong), "accepted protocol 2");
    // A two-camera request needs right_px; a one-camera one has none.
    let stereo: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    let mut one_claimed = stereo.clone();
    one_claimed["rig"]["cameras"] = json!(1);
    assert!(
        !request.is_valid(&one_claimed),
        "accepted right_px with one camera"
    );
    let mut one_listed = stereo.clone();
    one_listed["cameras"].as_array_mut().unwrap().truncate(1);
    assert!(
        !request.is_valid(&one_listed),
        "accepted right_px with one camera listed"
    );
    let mut unlisted = stereo.clone();
    unlisted.as_object_mut().unwrap().remove("cameras");
    assert!(
        !request.is_valid(&unlisted),
        "accepted a request without cameras"
    );
    let mut no_right = stereo;
    if let Some(point) = no_right["stations"][0]["points"][0].as_object_mut() {
        point.remove("right_px");
    }
    assert!(
        !request.is_valid(&no_right),
        "accepted a stereo point without right_px"
    );
}
