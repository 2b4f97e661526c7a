//! `handeye export` and `handeye score`: offline solving scored as a live run.

use std::process::Command;

use crate::{assert_exit, handeye, json_of, repo, scratch};

/// Export, an offline client, score: the requests of `scenario` (named `name`, its external
/// method `minimal`) written by `handeye export` into `out`, solved by minimal.py outside
/// handeye, and scored by `handeye score` give the live run's summary.json and trials.csv byte
/// for byte. Returns the offline answers (one line per trial).
fn export_solve_and_score(scenario: &str, name: &str, out: &std::path::Path) -> Vec<u8> {
    let d = |p: &str| out.join(p).to_str().unwrap().to_string();
    let live = handeye(&["run", scenario, "--out", &d("live")]);
    assert_exit(&live, 0);
    let export = handeye(&[
        "export",
        scenario,
        "--method",
        "minimal",
        "--out",
        &d("export"),
    ]);
    assert_exit(&export, 0);
    let offline = "import json, sys\n\
                   sys.path.insert(0, sys.argv[1])\n\
                   import minimal\n\
                   for line in open(sys.argv[2]):\n    \
                       req = json.loads(line)\n    \
                       resp = minimal.calibrate(req)\n    \
                       resp.update(trial=req['trial'], method=req['method'])\n    \
                       print(json.dumps(resp))\n";
    let solved = Command::new("python3")
        .args([
            "-c",
            offline,
            repo("examples/external").to_str().unwrap(),
            &d(&format!("export/{name}/requests.jsonl")),
        ])
        .output()
        .unwrap();
    assert!(
        solved.status.success(),
        "{}",
        String::from_utf8_lossy(&solved.stderr)
    );
    std::fs::write(out.join("estimates.jsonl"), &solved.stdout).unwrap();
    let score = handeye(&[
        "score",
        scenario,
        "--estimates",
        &d("estimates.jsonl"),
        "--out",
        &d("score"),
    ]);
    assert_exit(&score, 0);
    for file in ["summary.json", "trials.csv"] {
        let a = std::fs::read(out.join("live").join(name).join(file)).unwrap();
        let b = std::fs::read(out.join("score").join(name).join(file)).unwrap();
        assert!(
            a == b,
            "{name}: {file} differs between the live run and export + score"
        );
    }
    solved.stdout
}

/// [`export_solve_and_score`] on `scenarios/external/minimal.toml`; the exported pose streams
/// are what `calibrate` reads. A built-in method's name in the estimates is refused, and so is a
/// file short of trials unless `--partial`.
#[test]
fn export_offline_and_score_equal_the_live_run() {
    let scenario = repo("scenarios/external/minimal.toml");
    let scenario = scenario.to_str().unwrap();
    let out = scratch("offline");
    let d = |p: &str| out.join(p).to_str().unwrap().to_string();
    let solved = export_solve_and_score(scenario, "external-minimal", &out);
    let trial = d("export/external-minimal/trial-0000");
    // `calibrate` of the trial's exported streams against its truth, with `extra`.
    let calibrate = |extra: &[&str]| {
        let (robot, camera, truth) = (
            format!("{trial}/robot.csv"),
            format!("{trial}/camera.csv"),
            format!("{trial}/truth.json"),
        );
        let mut args = vec![
            "calibrate",
            "--robot",
            &robot,
            "--camera",
            &camera,
            "--truth",
            &truth,
        ];
        args.extend_from_slice(extra);
        handeye(&args)
    };
    let calibrated = calibrate(&["--method", "park-martin", "--output", "json"]);
    let json = json_of(&calibrated);
    assert!(
        json["results"][0]["errors"]["base_cam_rot_deg"]
            .as_f64()
            .unwrap()
            < 0.5,
        "{json}"
    );
    // The truth names its set-up, so scoring it as eye-in-hand is refused, naming both.
    let truth = std::fs::read_to_string(format!("{trial}/truth.json")).unwrap();
    assert!(
        truth.contains("\"configuration\": \"eye_to_hand\""),
        "{truth}"
    );
    let wrong = calibrate(&["--setup", "eye-in-hand"]);
    assert_exit(&wrong, 2);
    let stderr = String::from_utf8_lossy(&wrong.stderr);
    assert!(
        stderr.contains("the truth is eye-to-hand") && stderr.contains("--setup eye-to-hand"),
        "{stderr}"
    );
    let built_in = out.join("built-in.jsonl");
    std::fs::write(
        &built_in,
        "{\"trial\": 0, \"method\": \"tsai-lenz\", \"error\": \"x\"}\n",
    )
    .unwrap();
    let r = handeye(&[
        "score",
        scenario,
        "--estimates",
        built_in.to_str().unwrap(),
        "--out",
        &d("x"),
    ]);
    assert_eq!(r.status.code(), Some(2));
    // Estimates that state a covariance (1 mm and 1 mrad per axis) are scored as a live
    // method's: its coverage in summary.json, "stated".
    let identity_1e6: Vec<Vec<f64>> = (0..12)
        .map(|i| (0..12).map(|j| if i == j { 1e-6 } else { 0.0 }).collect())
        .collect();
    let stated: Vec<String> = String::from_utf8_lossy(&solved)
        .lines()
        .map(|line| {
            let mut v: serde_json::Value = serde_json::from_str(line).unwrap();
            v["covariance"] = serde_json::json!(identity_1e6);
            v.to_string()
        })
        .collect();
    let with_covariance = out.join("with-covariance.jsonl");
    std::fs::write(&with_covariance, stated.join("\n")).unwrap();
    let r = handeye(&[
        "score",
        scenario,
        "--estimates",
        with_covariance.to_str().unwrap(),
        "--out",
        &d("covariance"),
    ]);
    assert_exit(&r, 0);
    let minimal = crate::summary_method(
        &out.join("covariance/external-minimal/summary.json"),
        "minimal",
    );
    assert_eq!(minimal["uncertainty"]["covariance"], "stated", "{minimal}");
    let sigma = &minimal["uncertainty"]["blocks"]["base_cam_trans_mm"]["median_sigma"];
    assert!(
        (sigma.as_f64().unwrap() - 3f64.sqrt()).abs() < 1e-9,
        "{sigma}"
    );
    // A file short of trials is refused, naming them, unless --partial.
    let short = out.join("short.jsonl");
    let first_three: Vec<&[u8]> = solved.split(|b| *b == b'\n').take(3).collect();
    std::fs::write(&short, first_three.join(&b'\n')).unwrap();
    let score_short = |extra: &[&str]| {
        let mut args = vec![
            "score",
            scenario,
            "--estimates",
            short.to_str().unwrap(),
            "--out",
        ];
        let dir = d("short");
        args.push(&dir);
        args.extend_from_slice(extra);
        handeye(&args)
    };
    let r = score_short(&[]);
    assert_exit(&r, 2);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("no estimate for 5 of the run's 8 trials (trial 3, trial 4, trial 5")
            && stderr.contains("--partial"),
        "{stderr}"
    );
    let r = score_short(&["--partial"]);
    assert_ne!(
        r.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let csv = std::fs::read_to_string(out.join("short/external-minimal/trials.csv")).unwrap();
    assert!(csv.contains("no estimate for trial 7"), "{csv}");
}

/// [`export_solve_and_score`] with one camera (`[rig] cameras = 1`, minimal.py declared with
/// `cameras = [1, 2]`): the requests say `"cameras": 1`, and the pose streams carry each
/// station's PnP board pose.
#[test]
fn one_camera_export_offline_and_score_equal_the_live_run() {
    let text = std::fs::read_to_string(repo("scenarios/external/minimal.toml")).unwrap();
    let client = repo("examples/external/minimal.py");
    let scenario = scratch("minimal-one-camera.toml");
    std::fs::write(
        &scenario,
        text.replace(
            "../../examples/external/minimal.py",
            client.to_str().unwrap(),
        )
        .replace("[analytic]", "[rig]\ncameras = 1\n\n[analytic]")
        .replace("timeout_s = 20", "timeout_s = 20\ncameras = [1, 2]"),
    )
    .unwrap();
    let out = scratch("offline-one-camera");
    export_solve_and_score(scenario.to_str().unwrap(), "external-minimal", &out);
    let requests =
        std::fs::read_to_string(out.join("export/external-minimal/requests.jsonl")).unwrap();
    assert!(
        requests.lines().all(|l| l.contains("\"cameras\":1")),
        "{requests}"
    );
    let camera =
        std::fs::read_to_string(out.join("export/external-minimal/trial-0000/camera.csv")).unwrap();
    assert!(
        camera.lines().skip(1).all(|l| !l.ends_with(",,,,,,")),
        "{camera}"
    );
}

/// A set-up that varies from trial to trial (`[rig] placement_sigma_mm`, `[board]
/// mount_sigma_deg`): each exported trial's truth is that trial's, so `calibrate --truth` of
/// any trial's streams finds the nearly noise-free data's answer (1e-6 px) within 0.001 mm
/// (every trial's truth was the nominal set-up's before).
#[test]
fn exported_truths_are_each_trials_own() {
    let dir = scratch("export-varied");
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("varied.toml");
    std::fs::write(
        &scenario,
        "name = \"varied\"\nobserver = \"analytic\"\nmethods = [\"park-martin\"]\n\n\
         [analytic]\npixel_sigma_px = 1e-6\n\n[rig]\nplacement_sigma_mm = 5.0\n\
         placement_sigma_deg = 0.5\n\n[board]\nmount_sigma_deg = 0.5\n",
    )
    .unwrap();
    let out = dir.join("export");
    let r = handeye(&[
        "export",
        scenario.to_str().unwrap(),
        "--method",
        "sets",
        "--trials",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let trial = |t: usize| out.join(format!("varied/trial-{t:04}"));
    let truths = [0, 1].map(|t| std::fs::read_to_string(trial(t).join("truth.json")).unwrap());
    assert_ne!(truths[0], truths[1], "each trial has its own set-up");
    for t in [0, 1] {
        let d = trial(t);
        let json = json_of(&handeye(&[
            "calibrate",
            "--robot",
            d.join("robot.csv").to_str().unwrap(),
            "--camera",
            d.join("camera.csv").to_str().unwrap(),
            "--truth",
            d.join("truth.json").to_str().unwrap(),
            "--method",
            "park-martin",
            "--output",
            "json",
        ]));
        let e = &json["results"][0]["errors"];
        assert!(
            e["base_cam_trans_mm"].as_f64().unwrap() < 1e-3,
            "trial {t}: {json}"
        );
        assert!(
            e["base_cam_rot_deg"].as_f64().unwrap() < 1e-4,
            "trial {t}: {json}"
        );
    }
}
