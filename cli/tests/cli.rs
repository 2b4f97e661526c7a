//! The `handeye` binary's one integration-test binary: exit codes and messages on bad input.
#![allow(clippy::unwrap_used)] // a panic is how a test fails

use std::path::PathBuf;
use std::process::{Command, Output};

fn handeye(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_handeye"))
        .args(args)
        .output()
        .unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("handeye-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A truncated PNG, a missing file and a bad rig file each exit 2 naming the file.
#[test]
fn detect_rejects_unreadable_input_with_exit_code_2() {
    let png = scratch("ok.png");
    image::GrayImage::from_fn(64, 48, |x, _| image::Luma([(x * 4) as u8]))
        .save(&png)
        .unwrap();
    let bytes = std::fs::read(&png).unwrap();
    let cut = scratch("cut.png");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let rig = scratch("rig.json");
    std::fs::write(&rig, "{\"focal_px\": \"twelve hundred\"}").unwrap();
    let out = scratch("detection.json");
    let out = out.to_str().unwrap();
    let cases: [(Vec<&str>, &str); 4] = [
        (
            vec![cut.to_str().unwrap(), png.to_str().unwrap()],
            "cut.png",
        ),
        (
            vec!["no-such-left.png", png.to_str().unwrap()],
            "no-such-left.png",
        ),
        (
            vec![
                png.to_str().unwrap(),
                png.to_str().unwrap(),
                "--rig",
                rig.to_str().unwrap(),
            ],
            "rig.json",
        ),
        // A readable image of the wrong size for the reference rig.
        (
            vec![png.to_str().unwrap(), png.to_str().unwrap()],
            "does not match",
        ),
    ];
    for (args, needle) in cases {
        let mut all = vec!["detect"];
        all.extend(args);
        all.extend(["--out", out]);
        let output = handeye(&all);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{all:?}: {stderr}");
        assert!(stderr.contains(needle), "{all:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path)
}

/// Every file in `tests/malformed/` exits 2, names the file and says what its first line
/// (`# expect: ...`) expects; none panics.
#[test]
fn malformed_scenarios_exit_2_naming_file_and_problem() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 20, "{} malformed files", files.len());
    let out = scratch("malformed-out");
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let expect = text
            .lines()
            .next()
            .unwrap()
            .trim_start_matches("# expect: ");
        let output = handeye(&[
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        let name = file.file_name().unwrap().to_str().unwrap();
        assert_eq!(output.status.code(), Some(2), "{name}: {stderr}");
        assert!(
            stderr.contains(name),
            "{name}: the message does not name the file: {stderr}"
        );
        assert!(
            stderr.contains(expect),
            "{name}: expected {expect:?} in {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    }
}

/// `--threads 1` and `--threads 2` write byte-identical summary.json and trials.csv; the run
/// exits 0 with its thresholds held, and 1 (naming the failure) when a threshold is tightened.
#[test]
fn runs_are_identical_on_any_thread_count_and_thresholds_set_the_exit_code() {
    let scenario = repo("scenarios/ci/analytic-exact-robot.toml");
    let scenario = scenario.to_str().unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = scratch(&format!("threads-{threads}"));
        let output = handeye(&[
            "run",
            scenario,
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
        ]);
        assert_eq!(
            output.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let dir = out.join("ci-analytic-exact-robot");
        for name in ["report.md", "errors.svg", "timing.json"] {
            assert!(dir.join(name).exists(), "{name} missing");
        }
        outputs.push(["summary.json", "trials.csv"].map(|n| std::fs::read(dir.join(n)).unwrap()));
    }
    assert!(
        outputs[0] == outputs[1],
        "results differ between 1 and 2 threads"
    );
    let tight = scratch("tight.toml");
    let text = std::fs::read_to_string(repo("scenarios/ci/analytic-exact-robot.toml")).unwrap();
    std::fs::write(&tight, text.replace("median = 0.03", "median = 0.0001")).unwrap();
    let junit = scratch("junit.xml");
    let output = handeye(&[
        "run",
        tight.to_str().unwrap(),
        "--out",
        scratch("tight-out").to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(output.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("FAIL ml-refine base_cam_rot_deg median"),
        "{stdout}"
    );
    let xml = std::fs::read_to_string(junit).unwrap();
    assert!(
        xml.contains("<failure") && xml.contains("ml-refine base_cam_rot_deg median"),
        "{xml}"
    );
}
