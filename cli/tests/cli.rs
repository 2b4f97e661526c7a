//! The `handeye` binary's one integration-test binary: the shared helpers here, the tests in
//! `suite/`, a module per command.
#![allow(clippy::unwrap_used)] // a panic is how a test fails

use std::path::PathBuf;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

mod suite;

fn handeye(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_handeye"))
        .args(args)
        .output()
        .unwrap()
}

/// Fails, showing its stderr, unless `output` exited with `code`.
fn assert_exit(output: &Output, code: i32) {
    assert_eq!(
        output.status.code(),
        Some(code),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("handeye-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path)
}

fn json_of(output: &Output) -> serde_json::Value {
    assert_exit(output, 0);
    serde_json::from_slice(&output.stdout).unwrap()
}

/// The entry of `method` in the run summary at `path`.
fn summary_method(path: &std::path::Path, method: &str) -> serde_json::Value {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    summary["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["method"] == method)
        .unwrap_or_else(|| panic!("no {method} in {}", path.display()))
        .clone()
}

fn fixture(name: &str) -> String {
    repo(&format!("fixtures/opencv/{name}"))
        .to_str()
        .unwrap()
        .to_string()
}

/// A small sweep (two analytic cells, 3 trials each) written next to the shipped studies' base,
/// for tests that need a sweep but not its numbers.
fn small_sweep(name: &str) -> PathBuf {
    small_sweep_of(name, "scenarios/studies/reference-analytic.toml")
}

/// A two-cell pixel-noise sweep of the scenario at `base` (relative to the repository), 3
/// trials per cell, written to the scratch folder.
fn small_sweep_of(name: &str, base: &str) -> PathBuf {
    let path = scratch(&format!("{name}.toml"));
    let base = repo(base);
    std::fs::write(
        &path,
        format!(
            "name = \"{name}\"\nscenario = {:?}\ntrials = 3\n\n[[axis]]\nkey = \
             \"analytic.pixel_sigma_px\"\nvalues = [0.1, 0.2]\n",
            base.to_str().unwrap()
        ),
    )
    .unwrap();
    path
}

/// A change planted in one row's measured robot and camera poses (`[px, py, pz, qw, qx, qy,
/// qz]` each).
type Plant<'a> = &'a dyn Fn(&mut [f64; 7], &mut [f64; 7]);

/// The merged fixture `e2h_n20_s1002.csv` with `plant` applied to every row and the camera rows
/// shifted by `shift`.
fn planted(name: &str, plant: Plant, shift: usize) -> String {
    let text = std::fs::read_to_string(fixture("e2h_n20_s1002.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let keys = ["px", "py", "pz", "qw", "qx", "qy", "qz"];
    let robot_cols = keys.map(|k| col(&format!("base_ee_meas_{k}")));
    let camera_cols = keys.map(|k| col(&format!("cam_target_meas_{k}")));
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let mut out = vec![header.join(",")];
    for i in 0..rows.len() - shift {
        let mut row = rows[i].clone();
        let read = |r: &Vec<String>, cols: &[usize; 7]| cols.map(|c| r[c].parse::<f64>().unwrap());
        let mut robot = read(&rows[i], &robot_cols);
        let mut camera = read(&rows[i + shift], &camera_cols);
        plant(&mut robot, &mut camera);
        for (k, &c) in robot_cols.iter().enumerate() {
            row[c] = robot[k].to_string();
        }
        for (k, &c) in camera_cols.iter().enumerate() {
            row[c] = camera[k].to_string();
        }
        out.push(row.join(","));
    }
    let path = scratch(&format!("{name}.csv"));
    std::fs::write(&path, out.join("\n")).unwrap();
    path.to_str().unwrap().to_string()
}

/// Fails when `pgrep ARGS` still finds a process 2 s after the run (a killed process is gone
/// once the system has reaped it, a few milliseconds after its kill).
fn assert_gone(args: &[&str]) {
    let started = Instant::now();
    loop {
        let left = Command::new("pgrep").args(args).output().unwrap();
        if left.stdout.is_empty() {
            return;
        }
        assert!(
            started.elapsed() < Duration::from_secs(2),
            "processes left (pgrep {args:?}): {}",
            String::from_utf8_lossy(&left.stdout)
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The validator of `docs/schemas/<file>`.
/// The OpenCV environment's Python (`target/external-venv`), or a failure saying how to make it.
fn opencv_python() -> PathBuf {
    let python = repo("target/external-venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run examples/external/make-opencv-venv (scripts/test does)",
        python.display()
    );
    python
}

fn schema(file: &str) -> jsonschema::Validator {
    let path = repo("docs/schemas").join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    jsonschema::validator_for(&serde_json::from_str(&text).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
