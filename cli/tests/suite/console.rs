//! Console output of every command: a closed stdout is a quiet, clean exit.

use std::process::Command;
use std::process::Output;

use crate::{fixture, handeye, repo, scratch, small_sweep};

/// `handeye ARGS` with its stdout closed before it writes a byte (`handeye ... | head -0`).
fn handeye_into_closed_pipe(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_handeye"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

/// Every subcommand run into a closed pipe exits as it does with a reader (no panic, no 101),
/// quietly, after writing all its files.
#[test]
fn a_closed_stdout_is_a_quiet_clean_exit_in_every_subcommand() {
    let dir = scratch("closed-pipe");
    let d = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let scenario = repo("scenarios/ci/analytic-exact-robot.toml");
    let scenario = scenario.to_str().unwrap().to_string();
    let sweep = small_sweep("closed-pipe-sweep");
    let poses = fixture("e2h_n20_s1002.csv");
    let cases: Vec<(Vec<String>, Vec<String>)> = vec![
        (
            [
                "run",
                &scenario,
                "--trials",
                "3",
                "--out",
                &d("run"),
                "--junit",
                &d("junit.xml"),
            ]
            .map(String::from)
            .to_vec(),
            vec![
                d("run/ci-analytic-exact-robot/summary.json"),
                d("junit.xml"),
            ],
        ),
        (
            ["render", "--station", "2", "--out", &d("render")]
                .map(String::from)
                .to_vec(),
            vec![d("render/truth.json"), d("render/stereo.png")],
        ),
        (
            [
                "detect",
                &d("render/left.png"),
                &d("render/right.png"),
                "--out",
                &d("detection.json"),
            ]
            .map(String::from)
            .to_vec(),
            vec![d("detection.json")],
        ),
        (
            ["calibrate", "--poses", &poses, "--output", "json"]
                .map(String::from)
                .to_vec(),
            vec![],
        ),
        (
            ["doctor", "--poses", &poses].map(String::from).to_vec(),
            vec![],
        ),
        (
            ["sweep", sweep.to_str().unwrap(), "--out", &d("sweep")]
                .map(String::from)
                .to_vec(),
            vec![d("sweep/closed-pipe-sweep/cells.csv")],
        ),
        (
            [
                "report",
                &d("sweep/closed-pipe-sweep"),
                "--out",
                &d("report"),
            ]
            .map(String::from)
            .to_vec(),
            vec![d("report/cells.csv")],
        ),
    ];
    for (args, files) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        // The exit code with a reader, on a fresh output (sweep refuses a finished folder).
        let reference = handeye(&args);
        for f in &files {
            std::fs::remove_file(f).ok();
        }
        if args[0] == "sweep" {
            std::fs::remove_dir_all(d("sweep")).unwrap();
        }
        let closed = handeye_into_closed_pipe(&args);
        let stderr = String::from_utf8_lossy(&closed.stderr);
        assert_eq!(
            closed.status.code(),
            reference.status.code(),
            "{args:?} into a closed pipe: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        for f in &files {
            assert!(
                std::path::Path::new(f).exists(),
                "{args:?} did not write {f}"
            );
        }
    }
}
