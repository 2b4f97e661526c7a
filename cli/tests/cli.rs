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
        assert_exit(&output, 0);
        let dir = out.join("ci-analytic-exact-robot");
        for name in ["report.md", "errors.svg", "timing.json"] {
            assert!(dir.join(name).exists(), "{name} missing");
        }
        let timing: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("timing.json")).unwrap())
                .unwrap();
        assert!(timing["adapter"].is_null(), "analytic runs render nothing");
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

fn json_of(output: &Output) -> serde_json::Value {
    assert_exit(output, 0);
    serde_json::from_slice(&output.stdout).unwrap()
}

fn fixture(name: &str) -> String {
    repo(&format!("fixtures/opencv/{name}"))
        .to_str()
        .unwrap()
        .to_string()
}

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

/// `doctor` calls good data consistent (exit 0) and names camera translations written in
/// millimetres (exit 1).
#[test]
fn doctor_names_millimetres() {
    let good = handeye(&["doctor", "--poses", &fixture("e2h_n20_s1002.csv")]);
    let stdout = String::from_utf8_lossy(&good.stdout);
    assert_eq!(good.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("consistent"), "{stdout}");
    let text = std::fs::read_to_string(fixture("e2h_n20_s1002.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let scale: Vec<bool> = header
        .iter()
        .map(|h| {
            [
                "cam_target_meas_px",
                "cam_target_meas_py",
                "cam_target_meas_pz",
            ]
            .contains(h)
        })
        .collect();
    let mut out = vec![header.join(",")];
    for line in lines {
        let cells: Vec<String> = line
            .split(',')
            .zip(&scale)
            .map(|(c, s)| {
                if *s {
                    (c.parse::<f64>().unwrap() * 1000.0).to_string()
                } else {
                    c.to_string()
                }
            })
            .collect();
        out.push(cells.join(","));
    }
    let bad = scratch("camera-mm.csv");
    std::fs::write(&bad, out.join("\n")).unwrap();
    let result = handeye(&["doctor", "--poses", bad.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert_eq!(result.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("camera translations are in millimetres"),
        "{stdout}"
    );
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
    let result = json_of(&handeye(&[
        "calibrate",
        "--images",
        dir.to_str().unwrap(),
        "--robot",
        dir.join("robot.csv").to_str().unwrap(),
        "--rig",
        dir.join("rig.json").to_str().unwrap(),
        "--truth",
        dir.join("truth.json").to_str().unwrap(),
        "--output",
        "json",
    ]));
    assert_eq!(result["inputs"]["pairs"], 16);
    for r in result["results"].as_array().unwrap() {
        if r["method"] == "xie-peng" {
            continue; // rank deficient by design: a typed error, reported as such
        }
        assert_eq!(r["status"], "ok", "{r}");
        if r["method"] == "ml-refine" {
            let e = &r["errors"];
            assert!(e["base_cam_rot_deg"].as_f64().unwrap() < 0.01, "{r}");
            assert!(e["base_cam_trans_mm"].as_f64().unwrap() < 0.05, "{r}");
        }
    }
}

/// A sweep killed (SIGKILL) after its first finished cell and finished with `--resume` writes
/// the same `cells.csv` as an uninterrupted run; two shards merged with `report` equal it too.
#[test]
fn sweeps_resume_after_kill_and_shards_merge_to_the_same_cells() {
    let sweep = repo("scenarios/studies/pixel-noise.toml");
    let sweep = sweep.to_str().unwrap();
    let whole = scratch("sweep-whole");
    let r = handeye(&["sweep", sweep, "--out", whole.to_str().unwrap()]);
    assert_exit(&r, 0);
    let expected = std::fs::read(whole.join("pixel-noise/cells.csv")).unwrap();
    assert!(expected.len() > 1000);
    // The report and the plot in both formats come with it.
    let report = std::fs::read_to_string(whole.join("pixel-noise/report.md")).unwrap();
    assert!(
        report.contains("| ml-refine |") && report.contains("Cramer-Rao"),
        "{report}"
    );
    let png = std::fs::read(whole.join("pixel-noise/errors.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);

    let killed = scratch("sweep-killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_handeye"))
        .args(["sweep", sweep, "--out", killed.to_str().unwrap()])
        .spawn()
        .unwrap();
    let journal = killed.join("pixel-noise/cells.jsonl");
    while std::fs::read_to_string(&journal).map_or(true, |t| t.lines().count() < 1) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().ok();
    child.wait().unwrap();
    // A torn line, as a kill in the middle of a write would leave.
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&journal)
        .unwrap();
    std::io::Write::write_all(&mut f, b"{\"cell\": 4, \"val").unwrap();
    drop(f);
    let again = handeye(&["sweep", sweep, "--out", killed.to_str().unwrap()]);
    assert_eq!(
        again.status.code(),
        Some(2),
        "a second run without --resume must refuse"
    );
    let r = handeye(&[
        "sweep",
        sweep,
        "--out",
        killed.to_str().unwrap(),
        "--resume",
    ]);
    assert_exit(&r, 0);
    assert!(std::fs::read(killed.join("pixel-noise/cells.csv")).unwrap() == expected);

    let shards = scratch("sweep-shards");
    for shard in ["0/2", "1/2"] {
        let r = handeye(&[
            "sweep",
            sweep,
            "--out",
            shards.to_str().unwrap(),
            "--shard",
            shard,
        ]);
        assert_exit(&r, 0);
    }
    let merged = scratch("sweep-merged");
    let r = handeye(&[
        "report",
        shards.join("pixel-noise/shard-0-of-2").to_str().unwrap(),
        shards.join("pixel-noise/shard-1-of-2").to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    assert!(std::fs::read(merged.join("cells.csv")).unwrap() == expected);
}

/// A journal written in another layout (here: schema version 0) is refused on resume with exit
/// 2 naming the file, the line and the versions, and the journal is left as it was.
#[test]
fn a_journal_of_another_version_is_refused_and_kept() {
    let sweep = small_sweep("old-journal");
    let out = scratch("old-journal-out");
    let args = |resume: bool| {
        let mut a = vec![
            "sweep".to_string(),
            sweep.to_str().unwrap().to_string(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
        ];
        if resume {
            a.push("--resume".into());
        }
        a
    };
    let run = |resume: bool| {
        let a = args(resume);
        handeye(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    assert_eq!(run(false).status.code(), Some(0));
    let journal = out.join("old-journal/cells.jsonl");
    let text = std::fs::read_to_string(&journal).unwrap();
    let old = text.replacen("\"schema_version\":1", "\"schema_version\":0", 1);
    std::fs::write(&journal, &old).unwrap();
    let r = run(true);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("cells.jsonl:1") && stderr.contains("schema version 0"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&journal).unwrap(), old);
}

/// A small sweep (two analytic cells, 3 trials each) written next to the shipped studies' base,
/// for tests that need a sweep but not its numbers.
fn small_sweep(name: &str) -> PathBuf {
    let path = scratch(&format!("{name}.toml"));
    let base = repo("scenarios/studies/reference-analytic.toml");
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
            vec!["render", "--stations", "2", "--out", out],
            "--stations 2: this set-up has 26 stations and a calibration needs at least 3",
        ),
        (
            vec!["render", "--stations", "27", "--out", out],
            "--stations 27: this set-up has 26 stations",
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

/// `handeye sweep FILE --out OUT --shard SHARD` with the scheduler's variables `env` set.
fn sweep_shard(file: &str, out: &str, shard: &str, env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_handeye"));
    command.args(["sweep", file, "--out", out, "--shard", shard]);
    for name in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "JOB_COMPLETION_INDEX",
    ] {
        command.env_remove(name);
    }
    command.envs(env.iter().copied()).output().unwrap()
}

/// A resume refuses a changed definition and names what changed; `report` refuses different
/// sweeps, and incomplete shard sets (listing the missing cells) unless `--partial`, which the
/// report then says; `--shard auto` under a Slurm job array's variables and `--shard auto/2`
/// under a Kubernetes Indexed Job's give shards, run as separate processes, whose merge equals
/// the single-machine sweep.
#[test]
fn sweep_definitions_are_checked_on_resume_and_merge_and_shards_follow_the_scheduler() {
    let sweep = small_sweep("guarded");
    let file = sweep.to_str().unwrap();
    let text = std::fs::read_to_string(&sweep).unwrap();
    let whole = scratch("guarded-whole");
    let whole = whole.to_str().unwrap();
    let r = handeye(&["sweep", file, "--out", whole]);
    assert_exit(&r, 0);
    let expected = std::fs::read(format!("{whole}/guarded/cells.csv")).unwrap();
    let variant = |name: &str, from: &str, to: &str| {
        let path = scratch(&format!("{name}.toml"));
        assert!(text.contains(from));
        std::fs::write(&path, text.replace(from, to)).unwrap();
        path.to_str().unwrap().to_string()
    };
    let other_values = variant("guarded-values", "[0.1, 0.2]", "[0.1, 0.3]");
    let other_trials = variant("guarded-trials", "trials = 3", "trials = 4");
    for (changed, needle) in [
        (&other_values, "analytic.pixel_sigma_px"),
        (&other_trials, "trials (3 / 4)"),
    ] {
        let r = handeye(&["sweep", changed, "--out", whole, "--resume"]);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(needle), "{stderr}");
    }

    let slurm_task =
        |i: &'static str| vec![("SLURM_ARRAY_TASK_ID", i), ("SLURM_ARRAY_TASK_COUNT", "2")];
    let k8s_task = |i: &'static str| vec![("JOB_COMPLETION_INDEX", i)];
    let schedulers = [
        ("slurm", "auto", [slurm_task("0"), slurm_task("1")]),
        ("kubernetes", "auto/2", [k8s_task("0"), k8s_task("1")]),
    ];
    for (name, shard, tasks) in schedulers {
        let out = scratch(&format!("guarded-{name}"));
        let out = out.to_str().unwrap();
        for env in tasks {
            let r = sweep_shard(file, out, shard, &env);
            assert_eq!(
                r.status.code(),
                Some(0),
                "{name}: {}",
                String::from_utf8_lossy(&r.stderr)
            );
        }
        let merged = format!("{out}/merged");
        let r = handeye(&[
            "report",
            &format!("{out}/guarded/shard-0-of-2"),
            &format!("{out}/guarded/shard-1-of-2"),
            "--out",
            &merged,
        ]);
        assert_exit(&r, 0);
        assert!(
            std::fs::read(format!("{merged}/cells.csv")).unwrap() == expected,
            "{name}: the merged shards differ from the single-machine sweep"
        );
    }
    let r = sweep_shard(file, "unused", "auto", &[]);
    assert_eq!(r.status.code(), Some(2), "--shard auto outside a job array");

    let slurm = scratch("guarded-slurm");
    let shard0 = format!("{}/guarded/shard-0-of-2", slurm.to_str().unwrap());
    let partial = scratch("guarded-partial");
    let partial = partial.to_str().unwrap();
    let r = handeye(&["report", &shard0, "--out", partial]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("missing: 1"), "{stderr}");
    let r = handeye(&["report", &shard0, "--out", partial, "--partial"]);
    assert_exit(&r, 0);
    let report = std::fs::read_to_string(format!("{partial}/report.md")).unwrap();
    assert!(
        report
            .starts_with("# Sweep `guarded`\n\n**Partial merge: 1 of 2 cells; missing cells 1.**"),
        "{report}"
    );

    let other = scratch("guarded-other");
    let other = other.to_str().unwrap();
    let r = handeye(&["sweep", &other_trials, "--out", other, "--shard", "1/2"]);
    assert_eq!(r.status.code(), Some(0));
    let r = handeye(&[
        "report",
        &shard0,
        &format!("{other}/guarded/shard-1-of-2"),
        "--out",
        partial,
    ]);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("different sweeps"), "{stderr}");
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
    let cases: [(&str, Plant, usize, &str); 4] = [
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
            "robot poses are inverted",
        ),
        ("planted-shift", &|_, _| {}, 1, "pairing is shifted"),
    ];
    for (name, plant, shift, needle) in cases {
        let file = planted(name, plant, shift);
        let output = handeye(&["calibrate", "--poses", &file, "--output", "json"]);
        assert_eq!(output.status.code(), Some(0), "{name}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains(&format!("warning: the data looks wrong: the {needle}")),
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
    }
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
             rotation_axis_spread_deg,translation_condition"
        ),
        "{header}"
    );
    let row = csv.lines().nth(1).unwrap();
    assert!(
        row.contains("seed station 0: no marker") && row.contains("spread station"),
        "{row}"
    );
}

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
    let left = Command::new("pgrep")
        .args(["-f", &format!("{clients} hang")])
        .output()
        .unwrap();
    assert!(
        left.stdout.is_empty(),
        "processes left: {}",
        String::from_utf8_lossy(&left.stdout)
    );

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
    let metrics = |method: &str| -> Vec<Vec<f64>> {
        csv.lines()
            .filter(|l| l.split(',').nth(1) == Some(method))
            .map(|l| {
                l.split(',')
                    .skip(6)
                    .take(8)
                    .map(|v| v.parse().unwrap())
                    .collect()
            })
            .collect()
    };
    let (ours, theirs) = (metrics("park-martin"), metrics("minimal"));
    assert_eq!(ours.len(), 8);
    for (a, b) in ours.iter().zip(&theirs) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-6, "park-martin {a:?} vs minimal {b:?}");
        }
    }
}

/// OpenCV 5.1 through the protocol (`scenarios/external/opencv.toml`, the environment made by
/// `examples/external/make-opencv-venv`, which `scripts/test` runs): each of OpenCV's seven
/// methods gives its handeye twin's errors (all eight metrics) in every trial, to the precision
/// of trials.csv.
#[test]
fn opencv_through_the_protocol_equals_the_handeye_baselines_in_every_trial() {
    let python = repo("target/external-venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run examples/external/make-opencv-venv (scripts/test does)",
        python.display()
    );
    let out = scratch("opencv");
    let r = handeye(&[
        "run",
        repo("scenarios/external/opencv.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let csv = std::fs::read_to_string(out.join("external-opencv/trials.csv")).unwrap();
    let metrics = |method: &str| -> Vec<Vec<f64>> {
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
    };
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
        let (a, b) = (metrics(ours), metrics(theirs));
        assert_eq!((a.len(), b.len()), (20, 20), "{ours} / {theirs}");
        let largest = a
            .iter()
            .flatten()
            .zip(b.iter().flatten())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        println!("{ours} vs OpenCV's {theirs}: largest metric difference {largest:.1e}");
        assert!(largest < 1e-6, "{ours} vs {theirs}: {largest}");
    }
}

/// The validator of `docs/schemas/<file>`.
fn schema(file: &str) -> jsonschema::Validator {
    let path = repo("docs/schemas").join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    jsonschema::validator_for(&serde_json::from_str(&text).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Fails with every violation when `value` (from `what`) does not match `validator`'s schema.
fn assert_matches(validator: &jsonschema::Validator, value: &serde_json::Value, what: &str) {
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
    let names: Vec<&str> = summary["methods"][0]["metrics"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let expected = handeye_scenarios::metric::Metric::ALL.map(|m| m.name());
    assert_eq!(names, expected);
    assert!(!summary["thresholds"].as_array().unwrap().is_empty());
    assert!(!summary["table1"].as_array().unwrap().is_empty());
    let mut extra = summary.clone();
    extra["trial_results"] = serde_json::json!([]);
    assert!(!run.is_valid(&extra), "a key the schema does not know");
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
        &schema("detection.v1.schema.json"),
        &detection,
        "detection.json",
    );
    assert!(detection["dots"].as_array().unwrap().len() > 40);
}

/// The protocol's JSON Schemas (`docs/schemas/external-{request,response}.v1.schema.json`)
/// accept the requests handeye really sends (written by `export`: spread and seed stations, the
/// analytic and the rendered observer, whose points carry the detector's covariances) and the
/// answers of a real client (minimal.py on them), and refuse a wrong protocol version, a
/// missing key, a 3x4 matrix and a string for a matrix.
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
    let identity = json!([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]);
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
}

/// Export, an offline client, score: the requests of `scenarios/external/minimal.toml` written
/// by `handeye export`, solved by minimal.py outside handeye, and scored by `handeye score` give
/// the live run's summary.json and trials.csv byte for byte; the exported pose streams are what
/// `calibrate` reads. A built-in method's name in the estimates is refused.
#[test]
fn export_offline_and_score_equal_the_live_run() {
    let scenario = repo("scenarios/external/minimal.toml");
    let scenario = scenario.to_str().unwrap();
    let out = scratch("offline");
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
            &d("export/external-minimal/requests.jsonl"),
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
        let a = std::fs::read(out.join("live/external-minimal").join(file)).unwrap();
        let b = std::fs::read(out.join("score/external-minimal").join(file)).unwrap();
        assert!(
            a == b,
            "{file} differs between the live run and export + score"
        );
    }
    let trial = d("export/external-minimal/trial-0000");
    let calibrated = handeye(&[
        "calibrate",
        "--robot",
        &format!("{trial}/robot.csv"),
        "--camera",
        &format!("{trial}/camera.csv"),
        "--truth",
        &format!("{trial}/truth.json"),
        "--method",
        "park-martin",
        "--output",
        "json",
    ]);
    let json = json_of(&calibrated);
    assert!(
        json["results"][0]["errors"]["base_cam_rot_deg"]
            .as_f64()
            .unwrap()
            < 0.5,
        "{json}"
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
}
