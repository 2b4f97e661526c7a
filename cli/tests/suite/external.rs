//! External methods through `run` and `sweep`: faulty clients, logs, the built-in twin, OpenCV.

use std::path::PathBuf;

use crate::{assert_exit, assert_gone, handeye, opencv_python, repo, scratch};

/// A scenario with the external methods `(name, command)` (the command's first word is
/// `python3`, the rest its arguments) on the analytic reference set-up.
fn external_scenario(file: &str, trials: usize, externals: &[(&str, &[&str], f64)]) -> PathBuf {
    let mut text = format!(
        "name = \"{file}\"\nseed = 5\ntrials = {trials}\nobserver = \"analytic\"\nmethods = [{}]\n",
        externals
            .iter()
            .map(|(n, _, _)| format!("\"{n}\""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (name, command, timeout_s) in externals {
        let command: Vec<String> = command.iter().map(|c| format!("{c:?}")).collect();
        text.push_str(&format!(
            "\n[[external]]\nname = \"{name}\"\ncommand = [{}]\ntimeout_s = {timeout_s}\n",
            command.join(", ")
        ));
    }
    let path = scratch(&format!("{file}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Faulty external methods never stop or hang a run: a crash, a hang (killed at its time-out),
/// a line that is not JSON, a NaN, a scaled rotation and a missing key each fail their trials
/// with the reason in trials.csv; a slow start and 200 kB of stderr per request still solve
/// (the log is capped at 1 MiB); the run ends in bounded time with no process left; a command
/// that does not exist is exit 2 before any trial.
#[test]
fn faulty_external_methods_fail_their_trials_and_never_hang_the_run() {
    let clients = repo("cli/tests/external/clients.py");
    let clients = clients.to_str().unwrap();
    let kinds = [
        ("crash", 5.0, "exited without a response"),
        ("hang", 1.0, "no response within 1 s"),
        ("garbage", 5.0, "not JSON"),
        ("nan", 5.0, "not JSON"),
        ("scaled", 5.0, "base_from_cam"),
        ("missing-key", 5.0, "no 4x4 `flange_from_target`"),
        ("slow-start", 5.0, ""),
        ("stderr", 5.0, ""),
    ];
    let commands: Vec<[&str; 3]> = kinds
        .iter()
        .map(|(k, _, _)| ["python3", clients, k])
        .collect();
    let externals: Vec<(&str, &[&str], f64)> = kinds
        .iter()
        .zip(&commands)
        .map(|((k, t, _), c)| (*k, &c[..], *t))
        .collect();
    let scenario = external_scenario("faulty", 4, &externals);
    let out = scratch("faulty-out");
    let started = std::time::Instant::now();
    let r = handeye(&[
        "run",
        scenario.to_str().unwrap(),
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(0), "{stderr}");
    // Two hangs per thread at 1 s each, plus start-up: far below the 4 x 3600 s they ask for.
    assert!(started.elapsed().as_secs() < 30, "{:?}", started.elapsed());
    let csv = std::fs::read_to_string(out.join("faulty/trials.csv")).unwrap();
    for (kind, _, reason) in kinds {
        let rows: Vec<&str> = csv
            .lines()
            .filter(|l| l.split(',').nth(1) == Some(kind))
            .collect();
        assert_eq!(rows.len(), 4, "{kind}: {csv}");
        for row in rows {
            if reason.is_empty() {
                assert!(row.contains(",ok,"), "{kind} should solve: {row}");
            } else {
                assert!(
                    row.contains(",error,") && row.contains(reason),
                    "{kind}: {row}"
                );
            }
        }
    }
    let log = std::fs::metadata(out.join("faulty/external/stderr.log"))
        .unwrap()
        .len();
    assert!(
        (400_000..=1 << 20).contains(&log),
        "stderr log of {log} bytes"
    );
    assert_gone(&["-f", &format!("{clients} hang")]);

    let missing = external_scenario("missing", 2, &[("nowhere", &["no-such-program-x"], 5.0)]);
    let r = handeye(&[
        "run",
        missing.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("cannot start") && stderr.contains("no-such-program-x"),
        "{stderr}"
    );
}

/// An external method in a sweep: every cell runs it (its rows in cells.csv), and each cell
/// keeps the method's stderr in `cell-K/external/<method>.log`.
#[test]
fn external_methods_run_in_every_sweep_cell_with_their_own_logs() {
    let clients = repo("cli/tests/external/clients.py");
    let scenario = external_scenario(
        "sweep-external",
        2,
        &[(
            "noisy",
            &["python3", clients.to_str().unwrap(), "stderr"],
            5.0,
        )],
    );
    let sweep = scratch("sweep-external-study.toml");
    std::fs::write(
        &sweep,
        format!(
            "name = \"sweep-external\"\nscenario = {:?}\n\n[[axis]]\nkey = \
             \"analytic.pixel_sigma_px\"\nvalues = [0.1, 0.2]\n",
            scenario.to_str().unwrap()
        ),
    )
    .unwrap();
    let out = scratch("sweep-external-out");
    let r = handeye(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let dir = out.join("sweep-external");
    let csv = std::fs::read_to_string(dir.join("cells.csv")).unwrap();
    assert_eq!(
        csv.lines().filter(|l| l.contains(",noisy,")).count(),
        2,
        "{csv}"
    );
    for cell in 0..2 {
        let log = dir.join(format!("cell-{cell}/external/noisy.log"));
        // Two requests, 200 kB of stderr each.
        let len = std::fs::metadata(&log).unwrap().len();
        assert!(len >= 400_000, "{}: {len} bytes", log.display());
    }
}

/// An external method through `handeye run`: examples/external/minimal.py (Park-Martin in plain
/// Python) gives park-martin's errors in every trial, and summary.json and trials.csv are
/// byte-identical on 1 and 2 threads.
#[test]
fn an_external_method_matches_its_built_in_twin_on_any_thread_count() {
    let scenario = repo("scenarios/external/minimal.toml");
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = scratch(&format!("external-{threads}"));
        let r = handeye(&[
            "run",
            scenario.to_str().unwrap(),
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_exit(&r, 0);
        let dir = out.join("external-minimal");
        outputs.push(["summary.json", "trials.csv"].map(|n| std::fs::read(dir.join(n)).unwrap()));
    }
    assert!(
        outputs[0] == outputs[1],
        "results differ between 1 and 2 threads"
    );
    let csv = String::from_utf8(outputs[0][1].clone()).unwrap();
    let (ours, theirs) = (
        trial_metrics(&csv, "park-martin"),
        trial_metrics(&csv, "minimal"),
    );
    assert_eq!(ours.len(), 8);
    for (a, b) in ours.iter().zip(&theirs) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-6, "park-martin {a:?} vs minimal {b:?}");
        }
    }
}

/// The eight metrics of every trial of `method` in a run's `trials.csv` (each trial solved).
fn trial_metrics(csv: &str, method: &str) -> Vec<Vec<f64>> {
    csv.lines()
        .filter(|l| l.split(',').nth(1) == Some(method))
        .map(|l| {
            assert!(l.contains(",ok,"), "{l}");
            l.split(',')
                .skip(6)
                .take(8)
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect()
}

/// OpenCV 5.1 through the protocol (`scenarios/external/opencv.toml`, eye-to-hand,
/// `opencv-eye-in-hand.toml`, whose requests say `"setup": "eye-in-hand"` and whose answers are
/// `{"flange_from_cam", "base_from_target"}`, and `opencv-one-camera.toml`, whose requests say
/// `"cameras": 1` with each station's PnP board pose; the environment made by
/// `examples/external/make-opencv-venv`, which `scripts/test` runs): each of OpenCV's seven
/// methods gives its handeye twin's errors (all eight metrics) in every trial, to the precision
/// of trials.csv.
#[test]
fn opencv_through_the_protocol_equals_the_handeye_baselines_in_every_trial() {
    opencv_python();
    for (file, name) in [
        ("opencv.toml", "external-opencv"),
        ("opencv-eye-in-hand.toml", "external-opencv-eye-in-hand"),
        ("opencv-one-camera.toml", "external-opencv-one-camera"),
    ] {
        let out = scratch(name);
        let r = handeye(&[
            "run",
            repo(&format!("scenarios/external/{file}"))
                .to_str()
                .unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_exit(&r, 0);
        let csv = std::fs::read_to_string(out.join(name).join("trials.csv")).unwrap();

        let pairs = [
            ("tsai-lenz", "cv-tsai"),
            ("park-martin", "cv-park"),
            ("horaud-dornaika", "cv-horaud"),
            ("andreff", "cv-andreff"),
            ("daniilidis", "cv-daniilidis"),
            ("shah", "cv-shah"),
            ("li", "cv-li"),
        ];
        for (ours, theirs) in pairs {
            let (a, b) = (trial_metrics(&csv, ours), trial_metrics(&csv, theirs));
            assert_eq!((a.len(), b.len()), (20, 20), "{file}: {ours} / {theirs}");
            let largest = a
                .iter()
                .flatten()
                .zip(b.iter().flatten())
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            println!(
                "{file}: {ours} vs OpenCV's {theirs}: largest metric difference {largest:.1e}"
            );
            assert!(largest < 1e-6, "{file}: {ours} vs {theirs}: {largest}");
        }
    }
}

/// An external method may state a covariance with its answer (`"covariance"`, 12 x 12): it is
/// tested against the truth as `ml-refine`'s own is (`sigma_*` and `nees_*` in trials.csv, the
/// coverage in summary.json, "stated"); an asymmetric one is a protocol fault that fails the
/// trial with the reason.
#[test]
fn an_external_method_states_its_own_covariance() {
    let clients = repo("cli/tests/external/clients.py");
    let clients = clients.to_str().unwrap();
    let stated = ["python3", clients, "stated-covariance"];
    let bad = ["python3", clients, "bad-covariance"];
    let scenario = external_scenario(
        "stated-covariance",
        6,
        &[
            ("stated-covariance", &stated[..], 10.0),
            ("bad-covariance", &bad[..], 10.0),
        ],
    );
    let out = scratch("stated-covariance-out");
    let r = handeye(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let csv = std::fs::read_to_string(out.join("stated-covariance/trials.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no {name} in {header:?}"))
    };
    let (error, sigma, nees) = (
        column("base_cam_trans_mm"),
        column("sigma_base_cam_trans_mm"),
        column("nees_base_cam_trans"),
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let stated_rows: Vec<&Vec<&str>> = rows
        .iter()
        .filter(|r| r[1] == "stated-covariance")
        .collect();
    assert_eq!(stated_rows.len(), 6);
    for row in stated_rows {
        let number = |k: usize| row[k].parse::<f64>().unwrap();
        // 1 mm per axis: the RMS error it states is sqrt(3) mm, and the NEES of the camera's
        // position error e (mm) is e^2 / (1 mm)^2.
        assert!((number(sigma) - 3f64.sqrt()).abs() < 1e-6, "{row:?}");
        let e = number(error);
        // trials.csv prints the NEES to 6 decimals.
        assert!(
            (number(nees) - e * e).abs() <= 1e-6 + 1e-4 * e * e,
            "{row:?}"
        );
    }
    for row in rows.iter().filter(|r| r[1] == "bad-covariance") {
        assert!(
            row.join(",").contains("`covariance` is not symmetric"),
            "{row:?}"
        );
    }
    let method = crate::summary_method(
        &out.join("stated-covariance/summary.json"),
        "stated-covariance",
    );
    assert_eq!(method["uncertainty"]["covariance"], "stated", "{method}");
    assert_eq!(
        method["uncertainty"]["blocks"]["base_cam_trans_mm"]["trials"],
        6
    );
}
