//! Detectors under test (`[[external_detector]]`, `detector`): OpenCV's through
//! `examples/external/opencv_detector.py` in place of handeye's, and faulty ones.

use std::path::PathBuf;

use crate::{assert_exit, assert_gone, handeye, opencv_python, repo, scratch};

/// How a detector test's scenario runs: trials, spread stations, cameras, the detector's
/// time-out in seconds.
type Runs = (usize, usize, u32, f64);

/// A rendered scenario of a ChArUco board (`runs`: its trials, park-martin and ml-refine on its
/// spread stations, 2 groups of test stations, its cameras) whose detector is `detector`, with
/// the external detector `name` running `command` (the time-out of `runs`).
fn detector_scenario(
    file: &str,
    (trials, spread, cameras, timeout_s): Runs,
    detector: &str,
    name: &str,
    command: &[&str],
) -> PathBuf {
    let command: Vec<String> = command.iter().map(|c| format!("{c:?}")).collect();
    let text = format!(
        "name = \"{file}\"\nseed = 3\ntrials = {trials}\nobserver = \"rendered\"\n\
         methods = [\"park-martin\", \"ml-refine\"]\ndetector = \"{detector}\"\n\n\
         [rig]\ncameras = {cameras}\n\n[board]\nkind = \"charuco\"\nsquares_x = 10\nsquares_y = 7\n\
         square_mm = 30.0\nmarker_mm = 22.0\n\n[image_noise]\nread_noise_dn = 2.0\n\
         blur_sigma_px = 0.8\n\n[protocol]\nspread_stations = {spread}\n\n\
         [evaluation]\ngroups = 2\n\n\
         [[external_detector]]\nname = \"{name}\"\ncommand = [{}]\ntimeout_s = {timeout_s}\n",
        command.join(", ")
    );
    let path = scratch(&format!("{file}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn run(scenario: &std::path::Path, out: &str) -> (std::process::Output, PathBuf) {
    let out = scratch(out);
    let r = handeye(&[
        "run",
        scenario.to_str().unwrap(),
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    (r, out)
}

/// OpenCV's CharucoDetector as the rendered observer's detector: every method calibrates from
/// its corners in every trial, one camera or a pair (each image detected, the two joined and
/// triangulated), summary.json names the detector and the report says so, and its corners lie
/// further from the truth than handeye's on the same images (0.04 px against 0.015 px in the
/// target study) while the same methods solve.
#[test]
fn opencvs_detector_calibrates_every_method_in_place_of_handeyes() {
    let python = opencv_python();
    let client = repo("examples/external/opencv_detector.py");
    let (python, client) = (python.to_str().unwrap(), client.to_str().unwrap());
    let mut errors = Vec::new();
    for (detector, cameras) in [("opencv", 1), ("built-in", 1), ("opencv", 2)] {
        let file = format!("detector-{detector}-{cameras}");
        let runs = (2, 8, cameras, 30.0);
        let scenario = detector_scenario(&file, runs, detector, "opencv", &[python, client]);
        let (r, out) = run(&scenario, &format!("{file}-out"));
        assert_exit(&r, 0);
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("{file}/summary.json"))).unwrap(),
        )
        .unwrap();
        let report = std::fs::read_to_string(out.join(format!("{file}/report.md"))).unwrap();
        if detector == "opencv" {
            assert_eq!(summary["detector"], "opencv", "{summary}");
            assert!(
                report.contains("the external detector `opencv`"),
                "{report}"
            );
        } else {
            assert!(summary.get("detector").is_none(), "{summary}");
        }
        for method in summary["methods"].as_array().unwrap() {
            assert_eq!(
                method["solved"], 2,
                "{detector}, {cameras} camera(s): {method}"
            );
        }
        errors.push(summary["measured_pixel_error_px"].as_f64().unwrap());
    }
    println!(
        "corner error per coordinate: OpenCV {:.4} px, handeye {:.4} px (one camera); OpenCV \
         {:.4} px (a pair)",
        errors[0], errors[1], errors[2]
    );
    assert!(errors[0] > 1.5 * errors[1], "{errors:?}");
}

/// The detector protocol's JSON Schemas (`docs/schemas/detector-{request,response}.v1.schema.json`)
/// accept the requests handeye really sends (recorded by a client, with the images they name)
/// and the answers of OpenCV's client on them, and refuse an answer without points or error, a
/// pixel of three numbers and a negative sigma.
#[test]
fn detector_requests_and_responses_match_their_json_schemas() {
    use serde_json::{Value, json};
    let request = crate::schema("detector-request.v1.schema.json");
    let response = crate::schema("detector-response.v1.schema.json");
    let clients = repo("cli/tests/external/detectors.py");
    let recorded = scratch("detector-recorded");
    let _ = std::fs::remove_dir_all(&recorded);
    let command = [
        "python3",
        clients.to_str().unwrap(),
        "record",
        recorded.to_str().unwrap(),
    ];
    let scenario = detector_scenario("record", (1, 4, 1, 30.0), "record", "record", &command);
    let (r, _) = run(&scenario, "record-out");
    assert_exit(&r, 0);
    let text = std::fs::read_to_string(recorded.join("requests.jsonl")).unwrap();
    let requests: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(requests.len() >= 4, "{text}");
    for r in &requests {
        super::schemas::assert_matches(&request, r, "a detector request");
        assert_eq!(r["board"]["kind"], "charuco");
    }
    // OpenCV's answer to the first, its image the recorded copy.
    let mut first = requests[0].clone();
    first["image"] = json!(recorded.join("0.png").to_str().unwrap());
    let mut child = std::process::Command::new(opencv_python())
        .arg(repo("examples/external/opencv_detector.py"))
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().unwrap();
        writeln!(stdin, "{first}").unwrap();
    }
    let output = child.wait_with_output().unwrap();
    let answer: Value = serde_json::from_slice(&output.stdout).unwrap();
    super::schemas::assert_matches(&response, &answer, "OpenCV's answer");
    assert!(!answer["points"].as_array().unwrap().is_empty(), "{answer}");
    let point = json!({"id": 0, "pixel": [1.0, 2.0]});
    assert!(response.is_valid(&json!({"points": [point], "trial": 0})));
    assert!(response.is_valid(&json!({"error": "no board"})));
    // An answer with an error is an error whatever else it holds.
    assert!(response.is_valid(&json!({"points": [point], "error": "no board"})));
    for bad in [
        json!({"trial": 0}),
        json!({"points": [{"id": 0, "pixel": [1.0, 2.0, 3.0]}]}),
        json!({"points": [{"id": 0, "pixel": [1.0, 2.0], "sigma_px": -0.1}]}),
    ] {
        assert!(!response.is_valid(&bad), "{bad}");
    }
}

/// Faulty detectors lose their stations with the reason and never hang a run: a crash, a hang
/// (killed at its 1 s time-out), a line that is not JSON, an id the board does not have, an id
/// twice, a pixel off the image, an answer to another station and the protocol's own error;
/// each run ends in bounded time with exit 0 (no threshold), every method failing for want of
/// stations, and no process left. A detector that cannot start is exit 2 before any trial, and
/// `detector` naming no detector is exit 2 at its key.
#[test]
fn faulty_detectors_lose_their_stations_and_never_hang_the_run() {
    let clients = repo("cli/tests/external/detectors.py");
    let clients = clients.to_str().unwrap();
    let kinds = [
        ("crash", "exited"),
        ("hang", "no response within 1 s"),
        ("garbage", "not JSON"),
        ("bad-id", "from 0 to 53"),
        ("twice", "id 0 is given twice"),
        ("off-image", "on the 1280 x 960 image"),
        ("misaddressed", "addressed to station"),
        (
            "refuses",
            "external detector faulty: the detector failed: no board here",
        ),
    ];
    for (kind, reason) in kinds {
        let file = format!("faulty-detector-{kind}");
        let scenario = detector_scenario(
            &file,
            (1, 4, 1, 1.0),
            "faulty",
            "faulty",
            &["python3", clients, kind],
        );
        let started = std::time::Instant::now();
        let (r, out) = run(&scenario, &format!("{file}-out"));
        assert_exit(&r, 0);
        assert!(
            started.elapsed().as_secs() < 60,
            "{kind}: {:?}",
            started.elapsed()
        );
        let csv = std::fs::read_to_string(out.join(format!("{file}/trials.csv"))).unwrap();
        for row in csv.lines().skip(1) {
            assert!(
                row.contains(",error,") && row.contains(reason),
                "{kind}: {row}"
            );
        }
    }
    assert_gone(&["-f", &format!("{clients} hang")]);

    let missing = detector_scenario(
        "no-detector",
        (1, 4, 1, 1.0),
        "nowhere",
        "nowhere",
        &["no-such-program-x"],
    );
    let (r, _) = run(&missing, "no-detector-out");
    assert_exit(&r, 2);
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("cannot start"),
        "{r:?}"
    );
    let unnamed = detector_scenario(
        "unnamed-detector",
        (1, 4, 1, 1.0),
        "opencv",
        "other",
        &["python3"],
    );
    let (r, _) = run(&unnamed, "unnamed-detector-out");
    assert_exit(&r, 2);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains(":6:") && stderr.contains("detector"),
        "{stderr}"
    );
}
