//! `handeye run`: scenario files, thresholds and exit codes, set-up faults, warnings, trials.csv.

use std::path::PathBuf;
use std::process::Command;

use crate::{assert_exit, fixture, handeye, repo, scratch, small_sweep};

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

/// `--threads 1` and `--threads 2` write byte-identical summary.json, trials.csv, report.md
/// and figures (SVG, PNG, PDF); the run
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
        assert_exit(&output, 0);
        let dir = out.join("ci-analytic-exact-robot");
        for name in ["report.md", "errors.svg", "timing.json"] {
            assert!(dir.join(name).exists(), "{name} missing");
        }
        let timing: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("timing.json")).unwrap())
                .unwrap();
        assert!(timing["adapter"].is_null(), "analytic runs render nothing");
        outputs.push(
            [
                "summary.json",
                "trials.csv",
                "report.md",
                "errors.svg",
                "errors.png",
                "errors.pdf",
            ]
            .map(|n| std::fs::read(dir.join(n)).unwrap()),
        );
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

/// Faults of the set-up exit 2 with the cause, before any trial: no graphics adapter
/// (`WGPU_BACKEND=dx12` on Linux), `--trials` outside the file key's range, an unwritable
/// `--junit` path, two scenarios with one name, a point method asked of pose files; a log
/// (stderr not a terminal) gets a heartbeat, and rendering without `XDG_RUNTIME_DIR` is quiet.
#[test]
fn set_up_faults_exit_2_before_any_trial() {
    let demo = repo("scenarios/demo.toml");
    let demo = demo.to_str().unwrap();
    let analytic = repo("scenarios/ci/analytic-exact-robot.toml");
    let analytic = analytic.to_str().unwrap();
    let out = scratch("set-up-faults");
    let out = out.to_str().unwrap();
    let poses = fixture("e2h_n20_s1002.csv");
    let started = std::time::Instant::now();
    let no_adapter = Command::new(env!("CARGO_BIN_EXE_handeye"))
        .args(["run", demo, "--out", out])
        .env("WGPU_BACKEND", "dx12")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&no_adapter.stderr);
    assert_eq!(no_adapter.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("graphics adapter"), "{stderr}");
    assert!(
        started.elapsed().as_secs() < 20,
        "the adapter check must come before the trials"
    );
    let sweep = repo("scenarios/studies/pixel-noise-rendered.toml");
    let no_adapter = Command::new(env!("CARGO_BIN_EXE_handeye"))
        .args(["sweep", sweep.to_str().unwrap(), "--out", out])
        .env("WGPU_BACKEND", "dx12")
        .output()
        .unwrap();
    assert_eq!(no_adapter.status.code(), Some(2));
    for (args, needle) in [
        (
            vec!["run", analytic, "--trials", "0", "--out", out],
            "--trials",
        ),
        (
            vec!["run", analytic, "--trials", "1000000", "--out", out],
            "--trials",
        ),
        (
            vec![
                "run",
                analytic,
                "--junit",
                "/proc/no-such/junit.xml",
                "--out",
                out,
            ],
            "--junit",
        ),
        (
            vec!["run", analytic, analytic, "--out", out],
            "two scenarios",
        ),
        (
            vec!["calibrate", "--poses", &poses, "--method", "ml-refine"],
            "--images DIR",
        ),
        (
            vec!["render", "--read-noise-dn=-5", "--out", out],
            "command line: --read-noise-dn: expected a value from 0 to 10000",
        ),
        (
            vec!["render", "--stations", "3", "--out", out],
            "--stations 3: a calibration set has 4 to 1000 stations",
        ),
    ] {
        let output = handeye(&args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    let logged = handeye(&["run", analytic, "--trials", "3", "--out", out]);
    let stderr = String::from_utf8_lossy(&logged.stderr);
    assert!(
        stderr.contains("ci-analytic-exact-robot (analytic): 3/3 trials"),
        "no heartbeat in the log: {stderr}"
    );
    // Rendering on a headless machine without a runtime directory says nothing about it (the
    // GL backend, whose EGL probe complains, is only asked where Vulkan has no adapter).
    let render = Command::new(env!("CARGO_BIN_EXE_handeye"))
        .args([
            "render",
            "--station",
            "1",
            "--out",
            &format!("{out}/render"),
        ])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&render.stderr);
    assert_eq!(render.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("XDG_RUNTIME_DIR"), "{stderr}");
}

/// Values valid in range but implausible in their unit are warned about at their line (a
/// 0.15 mm baseline); a rig position in metres gets that warning and an error that names the
/// rig placement, not only the home key; a sweep cell's error points at the sweep file's line
/// of the axis or of `trials`, not at lines of the generated cell.
#[test]
fn implausible_units_warn_and_sweep_errors_point_at_the_sweep_file() {
    let base = std::fs::read_to_string(repo("scenarios/ci/analytic-exact-robot.toml")).unwrap();
    let with_rig = |name: &str, rig: &str| {
        let path = scratch(&format!("{name}.toml"));
        std::fs::write(&path, format!("{base}\n[rig]\n{rig}\n")).unwrap();
        path
    };
    let rig_line = base.lines().count() + 3;
    let short = with_rig("short-baseline", "baseline_mm = 0.15");
    let out = scratch("implausible");
    let r = handeye(&[
        "run",
        short.to_str().unwrap(),
        "--trials",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains(&format!(
            "warning: {}:{rig_line}:15: rig.baseline_mm: a 0.15 mm baseline",
            short.display()
        )),
        "{stderr}"
    );
    let metres = with_rig("rig-in-metres", "position_mm = [1.2, 0.15, 0.6]");
    let r = handeye(&[
        "run",
        metres.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("warning:") && stderr.contains("rig.position_mm"),
        "{stderr}"
    );

    let sweep = small_sweep("misplaced");
    let text = std::fs::read_to_string(&sweep).unwrap();
    for (name, from, to, key) in [
        (
            "misplaced-axis",
            "[0.1, 0.2]",
            "[0.1, -2.0]",
            "analytic.pixel_sigma_px",
        ),
        ("misplaced-trials", "trials = 3", "trials = 0", "trials"),
    ] {
        let path = scratch(&format!("{name}.toml"));
        let changed = text.replace(from, to);
        std::fs::write(&path, &changed).unwrap();
        let line = changed
            .lines()
            .position(|l| l.contains(if key == "trials" { "trials =" } else { key }))
            .unwrap()
            + 1;
        let r = handeye(&[
            "sweep",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(&format!("{}:{line}:1: {key}:", path.display())),
            "{name}: {stderr}"
        );
    }
}

/// A trial's lost stations say why in `trials.csv`: the demo rendered with 120 DN of read noise
/// loses every station to the detector, and each row names the stations and the detector's
/// reason.
#[test]
fn lost_stations_say_why_in_trials_csv() {
    let text = std::fs::read_to_string(repo("scenarios/demo.toml")).unwrap();
    assert!(text.contains("read_noise_dn = 6.0"));
    let noisy = scratch("drowned.toml");
    std::fs::write(
        &noisy,
        text.replace("read_noise_dn = 6.0", "read_noise_dn = 120.0"),
    )
    .unwrap();
    let out = scratch("drowned");
    let r = handeye(&[
        "run",
        noisy.to_str().unwrap(),
        "--trials",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&r, 1);
    let timing = std::fs::read_to_string(out.join("demo/timing.json")).unwrap();
    let timing: serde_json::Value = serde_json::from_str(&timing).unwrap();
    assert!(
        timing["adapter"].as_str().is_some_and(|a| !a.is_empty()),
        "a rendered run names its adapter: {timing}"
    );
    let csv = std::fs::read_to_string(out.join("demo/trials.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.ends_with(
            ",message,stations_lost_why,planted_stations,rejected_stations,\
             rotation_axis_spread_deg,translation_condition,warning"
        ),
        "{header}"
    );
    let row = csv.lines().nth(1).unwrap();
    assert!(
        row.contains("seed station 0: no marker") && row.contains("spread station"),
        "{row}"
    );
    // The console, report.md and summary.json say it per station set, with the first reason.
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        stdout.contains("xie-peng, xie-peng-ls: ")
            && stdout.contains(" calibration stations lost: seed station 0: no marker"),
        "{stdout}"
    );
    assert!(
        stdout.contains("calibration stations lost: spread station"),
        "{stdout}"
    );
    let report = std::fs::read_to_string(out.join("demo/report.md")).unwrap();
    assert!(
        report.contains("- `xie-peng` lost ") && report.contains("calibration stations"),
        "{report}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("demo/summary.json")).unwrap())
            .unwrap();
    let xie_peng = &summary["methods"][0];
    assert_eq!(xie_peng["method"], "xie-peng");
    let (stations, lost) = (
        xie_peng["calibration_stations"].as_u64().unwrap(),
        xie_peng["calibration_stations_lost"].as_u64().unwrap(),
    );
    assert!(stations == 13 && lost > 0 && lost <= stations, "{xie_peng}");
    assert!(
        xie_peng["first_station_lost"]
            .as_str()
            .is_some_and(|f| f.starts_with("seed station 0: no marker")),
        "{xie_peng}"
    );
}

/// The attribute `name` of an SVG element's text.
fn attribute<'a>(element: &'a str, name: &str) -> Option<&'a str> {
    let start = element.find(&format!(" {name}=\""))? + name.len() + 3;
    element[start..].split('"').next()
}

/// The look (shape, fill, stroke) of an SVG marker element: a circle, rect or polygon, or a
/// polyline that is not horizontal or vertical (a cross's stroke); `None` for anything else,
/// and for black or white (axes, grid, bars, the bound, the background).
fn marker_look(element: &str) -> Option<String> {
    let kind = element.split([' ', '/', '>']).next()?;
    if !matches!(kind, "circle" | "rect" | "polygon" | "polyline") {
        return None;
    }
    if kind == "polyline" {
        let points: Vec<(f64, f64)> = attribute(element, "points")?
            .split_whitespace()
            .filter_map(|p| {
                let (x, y) = p.split_once(',')?;
                Some((x.parse().ok()?, y.parse().ok()?))
            })
            .collect();
        let straight = points
            .windows(2)
            .all(|w| (w[0].0 - w[1].0).abs() < 0.5 || (w[0].1 - w[1].1).abs() < 0.5);
        if straight {
            return None;
        }
    }
    let (fill, stroke) = (attribute(element, "fill"), attribute(element, "stroke"));
    let plain = |c: Option<&str>| matches!(c, None | Some("none" | "#000000" | "#FFFFFF"));
    if plain(fill) && plain(stroke) {
        return None;
    }
    Some(format!("{kind} fill={fill:?} stroke={stroke:?}"))
}

/// A run with two external methods next to every built-in one: in `errors.svg` the markers of
/// the trials, read from the SVG, show one look per method (shape, fill and stroke) and no
/// two methods share one.
#[test]
fn no_two_methods_of_a_run_share_a_style() {
    let client = repo("examples/external/minimal.py");
    let client = client.to_str().unwrap();
    let built_in: Vec<String> = handeye_solver::Method::ALL
        .iter()
        .map(|m| format!("\"{}\"", m.name()))
        .collect();
    let mut text = format!(
        "name = \"styles\"\nseed = 3\ntrials = 2\nobserver = \"analytic\"\nmethods = [{}, \
         \"mine-a\", \"mine-b\"]\n",
        built_in.join(", ")
    );
    for name in ["mine-a", "mine-b"] {
        text.push_str(&format!(
            "\n[[external]]\nname = \"{name}\"\ncommand = [\"python3\", {client:?}]\n"
        ));
    }
    let scenario = scratch("styles.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = scratch("styles-out");
    assert_exit(
        &handeye(&[
            "run",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]),
        0,
    );
    let svg = std::fs::read_to_string(out.join("styles/errors.svg")).unwrap();
    let mut looks: Vec<String> = svg.split('<').skip(1).filter_map(marker_look).collect();
    looks.sort();
    looks.dedup();
    let methods = built_in.len() + 2;
    assert_eq!(
        looks.len(),
        methods,
        "{} looks for {methods} methods: {looks:#?}",
        looks.len()
    );
}

/// A rendered one-camera eye-in-hand scenario on the default seed protocol (as `init --setup
/// eye-in-hand --cameras 1` with the rendered observer): the protocol's stations 7 and 9 put a
/// marker dot past the image's edge. The load warns of them, naming the keys; the run loses
/// them in every trial and says so with the detector's reason.
#[test]
fn stations_the_detector_will_lose_are_warned_of_and_said() {
    let scenario = scratch("eye-in-hand-mono-rendered.toml");
    std::fs::write(
        &scenario,
        "name = \"eih-mono\"\nseed = 1\ntrials = 1\nobserver = \"rendered\"\n\
         setup = \"eye-in-hand\"\nmethods = [\"xie-peng-ls\", \"park-martin\"]\n\n\
         [rig]\ncameras = 1\n",
    )
    .unwrap();
    let out = scratch("eye-in-hand-mono-rendered");
    let r = handeye(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("seed protocol stations 7, 9 put a marker dot of the board")
            && stderr.contains("seed_rotation_deg (20)"),
        "{stderr}"
    );
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        stdout.contains(
            "xie-peng-ls: 2 of 13 calibration stations lost: seed station 7: no marker L found"
        ),
        "{stdout}"
    );
    // The analytic observer sees every point in view: no warning.
    let r = handeye(&[
        "run",
        scenario.to_str().unwrap(),
        "--observer",
        "analytic",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    assert!(!String::from_utf8_lossy(&r.stderr).contains("marker dot"));
}
