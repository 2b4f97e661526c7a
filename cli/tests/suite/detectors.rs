//! Detectors under test (`[[external_detector]]`, `detector`): OpenCV's through
//! `examples/external/opencv_detector.py` in place of handeye's, and faulty ones.

use std::path::PathBuf;

use crate::{assert_exit, assert_gone, handeye, opencv_python, repo, scratch};

/// A one-camera rendered scenario of a ChArUco board (`trials` trials, park-martin and
/// ml-refine on `spread` spread stations, 2 groups of test stations) whose detector is
/// `detector`, with the external detector `name` running `command` (a time-out of 1 s).
fn detector_scenario(
    file: &str,
    (trials, spread): (usize, usize),
    detector: &str,
    name: &str,
    command: &[&str],
) -> PathBuf {
    let command: Vec<String> = command.iter().map(|c| format!("{c:?}")).collect();
    let text = format!(
        "name = \"{file}\"\nseed = 3\ntrials = {trials}\nobserver = \"rendered\"\n\
         methods = [\"park-martin\", \"ml-refine\"]\ndetector = \"{detector}\"\n\n\
         [rig]\ncameras = 1\n\n[board]\nkind = \"charuco\"\nsquares_x = 10\nsquares_y = 7\n\
         square_mm = 30.0\nmarker_mm = 22.0\n\n[image_noise]\nread_noise_dn = 2.0\n\
         blur_sigma_px = 0.8\n\n[protocol]\nspread_stations = {spread}\n\n\
         [evaluation]\ngroups = 2\n\n\
         [[external_detector]]\nname = \"{name}\"\ncommand = [{}]\ntimeout_s = 1\n",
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
/// its corners in every trial, summary.json names the detector and the report says so, and its
/// corners lie further from the truth than handeye's on the same images (0.04 px against 0.015
/// px in the target study) while the same methods solve.
#[test]
fn opencvs_detector_calibrates_every_method_in_place_of_handeyes() {
    let python = opencv_python();
    let client = repo("examples/external/opencv_detector.py");
    let (python, client) = (python.to_str().unwrap(), client.to_str().unwrap());
    let mut errors = Vec::new();
    for detector in ["opencv", "built-in"] {
        let file = format!("detector-{detector}");
        let scenario = detector_scenario(&file, (2, 8), detector, "opencv", &[python, client]);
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
            assert_eq!(method["solved"], 2, "{detector}: {method}");
        }
        errors.push(summary["measured_pixel_error_px"].as_f64().unwrap());
    }
    println!(
        "corner error per coordinate: OpenCV {:.4} px, handeye {:.4} px",
        errors[0], errors[1]
    );
    assert!(errors[0] > 1.5 * errors[1], "{errors:?}");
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
            (1, 4),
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
        (1, 4),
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
    let unnamed = detector_scenario("unnamed-detector", (1, 4), "opencv", "other", &["python3"]);
    let (r, _) = run(&unnamed, "unnamed-detector-out");
    assert_exit(&r, 2);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains(":6:") && stderr.contains("detector"),
        "{stderr}"
    );
}
