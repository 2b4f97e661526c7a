//! `handeye suite`: an external method's rows next to the built-ins', the leaderboard against
//! its schema, `--verify` on a fresh and on a hand-edited leaderboard, and bad input.

use serde_json::Value;

use super::schemas::assert_matches;
use crate::{assert_exit, handeye, opencv_python, repo, schema, scratch};

/// The suite version the tests run.
fn suite_dir() -> String {
    repo("scenarios/suite/v3").to_str().unwrap().to_string()
}

/// `handeye suite --verify BOARD` against the version the tests run, into scratch folder `name`.
fn verify(board: &std::path::Path, name: &str) -> std::process::Output {
    handeye(&[
        "suite",
        "--verify",
        board.to_str().unwrap(),
        "--suite-dir",
        &suite_dir(),
        "--out",
        scratch(name).to_str().unwrap(),
    ])
}

/// A method's entry in a track of a leaderboard.
fn method<'a>(track: &'a Value, name: &str) -> &'a Value {
    track["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["method"] == name)
        .unwrap_or_else(|| panic!("track {}: no {name}", track["name"]))
}

/// Every number of `a` and `b` (the same layout) within `tolerance` relative, timings aside;
/// returns the largest relative difference.
fn largest_difference(a: &Value, b: &Value, path: &str) -> f64 {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => x
            .iter()
            .filter(|(k, _)| !["method", "median_solve_ms"].contains(&k.as_str()))
            .map(|(k, v)| largest_difference(v, &y[k], &format!("{path}.{k}")))
            .fold(0.0, f64::max),
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            x.iter()
                .zip(y)
                .map(|(u, v)| largest_difference(u, v, path))
                .fold(0.0, f64::max)
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            (x - y).abs() / x.abs().max(y.abs()).max(1e-12)
        }
        _ => {
            assert_eq!(a, b, "{path}");
            0.0
        }
    }
}

/// The smoke tier with OpenCV's Park-Martin (scenarios/external/opencv.toml) limited to it,
/// park-martin and ml-refine: cv-park joins every track (both set-ups, one and two cameras),
/// its rows equal park-martin's in every track and cell, the leaderboard matches its schema,
/// `--verify` reproduces it (exit 0) and names the figure edited by hand (exit 1).
#[test]
fn an_external_method_ranks_next_to_the_built_ins_and_the_leaderboard_verifies() {
    opencv_python();
    let out = scratch("suite-smoke");
    let opencv = repo("scenarios/external/opencv.toml");
    let r = handeye(&[
        "suite",
        "--tier",
        "smoke",
        opencv.to_str().unwrap(),
        "--method",
        "park-martin",
        "--method",
        "cv-park",
        "--method",
        "ml-refine",
        "--suite-dir",
        &suite_dir(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let text = std::fs::read_to_string(out.join("leaderboard.json")).unwrap();
    let board: Value = serde_json::from_str(&text).unwrap();
    assert_matches(
        &schema("leaderboard.v1.schema.json"),
        &board,
        "leaderboard.json",
    );
    let tracks = board["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 14, "every track runs the three methods");
    for track in tracks {
        assert_eq!(track["methods"].as_array().unwrap().len(), 3);
        let (ours, theirs) = (method(track, "park-martin"), method(track, "cv-park"));
        let largest = largest_difference(ours, theirs, track["name"].as_str().unwrap());
        println!("{}: cv-park vs park-martin: {largest:.1e}", track["name"]);
        assert!(largest < 1e-6, "{}: {largest}", track["name"]);
    }
    let ranked: Vec<&str> = board["ranking"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["method"].as_str().unwrap())
        .collect();
    assert_eq!(ranked[0], "ml-refine");
    let markdown = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(markdown.contains("| cv-park |"), "{markdown}");
    // ml-refine states its covariance: its 95 % coverage per track (the closed forms state
    // none in the suite).
    for track in tracks {
        let coverage = &method(track, "ml-refine")["coverage_95"];
        let translation = coverage["translation"].as_f64();
        assert!(
            translation.is_some_and(|c| (0.0..=1.0).contains(&c)),
            "{}: {coverage}",
            track["name"]
        );
        assert!(method(track, "park-martin").get("coverage_95").is_none());
    }
    assert!(markdown.contains("## Stated uncertainty"), "{markdown}");
    // Every efficiency comes with its 95 % interval, per track and cell.
    assert!(markdown.contains("How far to trust them"), "{markdown}");
    for track in tracks.iter().filter(|t| t["shows"] == "efficiency") {
        let m = method(track, "ml-refine");
        for interval in std::iter::once(&m["efficiency_ci95"]).chain(
            m["cells"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| &c["efficiency_ci95"]),
        ) {
            for block in ["rotation", "translation"] {
                let (low, high) = (
                    interval[0][block].as_f64().unwrap(),
                    interval[1][block].as_f64().unwrap(),
                );
                assert!(0.0 < low && low <= high, "{}: {interval}", track["name"]);
            }
        }
    }
    for f in ["efficiency.svg", "efficiency.png", "efficiency.pdf"] {
        assert!(out.join(f).exists(), "{f}");
    }
    assert!(out.join("tracks/pixel-noise/report.md").exists());

    let r = verify(&out.join("leaderboard.json"), "suite-verify");
    assert_exit(&r, 0);
    let said = String::from_utf8_lossy(&r.stdout);
    assert!(said.contains("verified: every figure"), "{said}");

    let mut edited = board.clone();
    let k = tracks[0]["methods"]
        .as_array()
        .unwrap()
        .iter()
        .position(|m| m["method"] == "ml-refine")
        .unwrap();
    let cell = &mut edited["tracks"][0]["methods"][k]["cells"][0]["medians"]["base_cam_trans_mm"];
    *cell = Value::from(cell.as_f64().unwrap() * 1.01);
    let path = scratch("edited-leaderboard.json");
    std::fs::write(&path, serde_json::to_string_pretty(&edited).unwrap()).unwrap();
    let r = verify(&path, "suite-verify-edited");
    assert_exit(&r, 1);
    let said = String::from_utf8_lossy(&r.stdout);
    assert!(said.contains("NOT verified: 1 figure"), "{said}");
    assert!(
        said.contains(
            "tracks[pixel-noise].methods[ml-refine].cells[cell 1].medians.base_cam_trans_mm"
        ),
        "{said}"
    );
}

/// A leaderboard of suite version 1 verifies against version 1's folder beside the version it
/// is given (the default, version 3), and says so.
#[test]
fn an_older_versions_leaderboard_verifies_against_its_own_folder() {
    let out = scratch("suite-v1-smoke");
    let v1 = repo("scenarios/suite/v1");
    let r = handeye(&[
        "suite",
        "--tier",
        "smoke",
        "--method",
        "park-martin",
        "--suite-dir",
        v1.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let r = verify(&out.join("leaderboard.json"), "suite-v1-verify");
    assert_exit(&r, 0);
    let said = String::from_utf8_lossy(&r.stdout);
    assert!(said.contains("verified: every figure"), "{said}");
    assert!(
        said.contains("of suite version 1: verified against") && said.contains("v1"),
        "{said}"
    );
}

/// A method no track runs, a joining file without external methods and an output folder that
/// holds a suite run are bad input (exit 2), each named.
#[test]
fn suite_bad_input_is_exit_2_and_named() {
    let run = |args: &[&str]| {
        let mut all = vec!["suite", "--tier", "smoke", "--suite-dir"];
        let dir = suite_dir();
        all.push(&dir);
        all.extend_from_slice(args);
        handeye(&all)
    };
    let out = scratch("suite-bad");
    let r = run(&["--method", "no-such-method", "--out", out.to_str().unwrap()]);
    assert_exit(&r, 2);
    assert!(String::from_utf8_lossy(&r.stderr).contains("no-such-method"));
    let plain = repo("scenarios/ci/analytic-exact-robot.toml");
    let r = run(&[plain.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_exit(&r, 2);
    assert!(String::from_utf8_lossy(&r.stderr).contains("no [[external]] method"));
    std::fs::create_dir_all(out.join("tracks")).unwrap();
    let r = run(&["--method", "park-martin", "--out", out.to_str().unwrap()]);
    assert_exit(&r, 2);
    assert!(String::from_utf8_lossy(&r.stderr).contains("already holds a suite run"));
    let r = handeye(&["suite", "--verify", plain.to_str().unwrap()]);
    assert_exit(&r, 2);
}

/// The smoke tier (two methods) run as two shards into one folder writes no leaderboard; the
/// same command without `--shard` merges them, and `--verify` of the merge against an unsharded
/// rerun reproduces every figure.
#[test]
fn the_suite_in_shards_merges_to_the_unsharded_figures() {
    let out = scratch("suite-shards");
    let run = |extra: &[&str]| {
        let dir = suite_dir();
        let mut args = vec![
            "suite",
            "--tier",
            "smoke",
            "--method",
            "park-martin",
            "--method",
            "ml-refine",
            "--suite-dir",
            &dir,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        handeye(&args)
    };
    for shard in ["0/2", "1/2"] {
        assert_exit(&run(&["--shard", shard]), 0);
        assert!(!out.join("leaderboard.json").exists());
    }
    assert_exit(&run(&[]), 0);
    let r = verify(&out.join("leaderboard.json"), "suite-shards-verify");
    assert_exit(&r, 0);
    assert_exit(&run(&[]), 2);
}

/// From a folder outside any checkout, with no `--suite-dir`: the shipped definitions run (the
/// same definition hashes as the checkout's), and an external method that fails every trial
/// says why on the console, in leaderboard.md's failures and in leaderboard.json.
#[test]
fn the_shipped_suite_runs_anywhere_and_a_failing_method_says_why() {
    let clients = repo("cli/tests/external/clients.py");
    let elsewhere = scratch("suite-elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let joining = elsewhere.join("garbage.toml");
    std::fs::write(
        &joining,
        format!(
            "name = \"garbage-method\"\ntrials = 2\nobserver = \"analytic\"\n\
             methods = [\"garbage\"]\n\n[[external]]\nname = \"garbage\"\n\
             command = [\"python3\", {:?}, \"garbage\"]\ntimeout_s = 5.0\n",
            clients.to_str().unwrap()
        ),
    )
    .unwrap();
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_handeye"))
        .args([
            "suite",
            "--tier",
            "smoke",
            "garbage.toml",
            "--method",
            "park-martin",
            "--method",
            "garbage",
            "--out",
            "out",
        ])
        .current_dir(&elsewhere)
        .output()
        .unwrap();
    assert_exit(&r, 0);
    let out = elsewhere.join("out");
    let entries: Vec<String> = std::fs::read_dir(&elsewhere)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(entries.len(), 2, "only garbage.toml and out/: {entries:?}");
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        stdout.contains("warning: garbage failed 16 of 16 trials in pixel-noise: cell 1: "),
        "{stdout}"
    );
    let markdown = std::fs::read_to_string(out.join("leaderboard.md")).unwrap();
    assert!(markdown.contains("## Failures"), "{markdown}");
    assert!(
        markdown.contains("| garbage | pixel-noise | 16 of 16 | cell 1: "),
        "{markdown}"
    );
    let board: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("leaderboard.json")).unwrap())
            .unwrap();
    assert_matches(
        &schema("leaderboard.v1.schema.json"),
        &board,
        "leaderboard.json",
    );
    let track = &board["tracks"][0];
    let reason = method(track, "garbage")["first_failure"].as_str().unwrap();
    assert!(reason.starts_with("cell 1: "), "{reason}");
    assert!(method(track, "park-martin").get("first_failure").is_none());
}
