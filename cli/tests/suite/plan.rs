//! `handeye plan`: a station plan from 2000 candidates with its files, a robot file `calibrate`
//! reads, the smallest plan for a target, an unreachable target (exit 1), eye-in-hand and a
//! custom arm, and bad requests (exit 2).

use std::path::Path;

use crate::{assert_exit, handeye, repo, schema, scratch};

/// Runs `plan` on `scenario` with `args` into a fresh folder named `name`; returns it.
fn plan(name: &str, scenario: &Path, args: &[&str], code: i32) -> std::path::PathBuf {
    let out = scratch(name);
    let _ = std::fs::remove_dir_all(&out);
    let mut all = vec![
        "plan",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let r = handeye(&all);
    assert_exit(&r, code);
    println!("{}", String::from_utf8_lossy(&r.stdout));
    out
}

/// The camera's predicted translation bound in each `stations.csv` row (`None` while the
/// stations do not determine it).
fn prefix_bounds(csv: &str) -> Vec<Option<f64>> {
    csv.lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse().ok())
        .collect()
}

/// `plan.md`'s planned / random ratio of `figure`.
fn ratio(md: &str, figure: &str) -> f64 {
    let row = md
        .lines()
        .find(|l| l.starts_with(&format!("| `{figure}`")))
        .unwrap_or_else(|| panic!("no {figure} row:\n{md}"));
    row.trim_end_matches(" |")
        .rsplit("| ")
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn plan_writes_twelve_ordered_stations_from_2000_candidates() {
    let scenario = repo("scenarios/studies/reference-analytic.toml");
    let out = plan(
        "plan-12",
        &scenario,
        &["--stations", "12", "--candidates", "2000", "--order"],
        0,
    );
    for file in ["plan.md", "stations.svg", "stations.png", "stations.pdf"] {
        assert!(out.join(file).is_file(), "{file}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    super::schemas::assert_matches(&schema("plan.v1.schema.json"), &json, "plan.json");
    assert_eq!(json["stations"].as_array().unwrap().len(), 12);
    assert_eq!(json["candidates"], 2000);
    let csv = std::fs::read_to_string(out.join("stations.csv")).unwrap();
    let bounds = prefix_bounds(&csv);
    assert_eq!(bounds.len(), 12, "{csv}");
    // Ordered: determined from the third station at the latest, and never worse for one more.
    let determined: Vec<f64> = bounds.iter().flatten().copied().collect();
    assert!(determined.len() >= 10, "{csv}");
    assert!(
        determined.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-9)),
        "{csv}"
    );
    let md = std::fs::read_to_string(out.join("plan.md")).unwrap();
    assert!(md.contains("2000 candidate stations"), "{md}");
    assert!(ratio(&md, "base_cam_trans_mm") < 0.6, "{md}");
    // The robot file a recorded set goes to `calibrate --images` with.
    let (frames, skipped) =
        handeye_solver::poses::read_robot_frames(&out.join("stations.csv")).unwrap();
    assert_eq!((frames.len(), skipped), (12, 0));
    assert_eq!(frames[0].0, "station_00");
    // Deterministic: the same plan again.
    let again = plan(
        "plan-12-again",
        &scenario,
        &["--stations", "12", "--candidates", "2000", "--order"],
        0,
    );
    assert_eq!(
        csv,
        std::fs::read_to_string(again.join("stations.csv")).unwrap()
    );
}

#[test]
fn plan_finds_the_smallest_set_for_a_target() {
    let scenario = repo("scenarios/studies/reference-analytic.toml");
    let out = plan("plan-target", &scenario, &["--target-mm", "0.05"], 0);
    let csv = std::fs::read_to_string(out.join("stations.csv")).unwrap();
    let bounds = prefix_bounds(&csv);
    let n = bounds.len();
    assert!(bounds[n - 1].unwrap() <= 0.05, "{csv}");
    let md = std::fs::read_to_string(out.join("plan.md")).unwrap();
    assert!(md.contains("smallest plan that reaches"), "{md}");
    // One station fewer, planned as well as it can be, misses the target.
    let fewer = (n - 1).to_string();
    let smaller = plan("plan-target-less", &scenario, &["--stations", &fewer], 0);
    let csv = std::fs::read_to_string(smaller.join("stations.csv")).unwrap();
    let last = prefix_bounds(&csv).last().copied().flatten().unwrap();
    assert!(
        last > 0.05,
        "{n} stations reach 0.05 mm, {fewer} give {last}"
    );
    // A target that needs far more stations than the most allowed (4x the file's 13 without
    // --stations, else --stations): the plan of that many, a warning and exit 1.
    for (extra, most) in [(None, 52), (Some("20"), 20)] {
        let out = scratch(&format!("plan-capped-{most}"));
        let mut args = vec![
            "plan",
            scenario.to_str().unwrap(),
            "--target-mm",
            "0.01",
            "--out",
            out.to_str().unwrap(),
        ];
        if let Some(n) = extra {
            args.extend(["--stations", n]);
        }
        let r = handeye(&args);
        assert_exit(&r, 1);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert!(
            stderr.contains(&format!(
                "warning: the target needs more than the {most} stations planned at most"
            )),
            "{stderr}"
        );
        let csv = std::fs::read_to_string(out.join("stations.csv")).unwrap();
        assert_eq!(prefix_bounds(&csv).len(), most, "{csv}");
        let md = std::fs::read_to_string(out.join("plan.md")).unwrap();
        assert!(md.contains("the most allowed, do not reach"), "{md}");
    }
    // A target no set of the candidates reaches: exit 1, saying so.
    let out = scratch("plan-unreachable");
    let r = handeye(&[
        "plan",
        scenario.to_str().unwrap(),
        "--target-mm",
        "0.0001",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&r, 1);
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("no plan from the 2000 candidates"),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
}

#[test]
fn plan_serves_eye_in_hand_and_custom_arms() {
    let out = plan(
        "plan-eye-in-hand",
        &repo("scenarios/studies/reference-eye-in-hand.toml"),
        &["--stations", "8"],
        0,
    );
    let md = std::fs::read_to_string(out.join("plan.md")).unwrap();
    assert!(md.contains("(eye-in-hand, two cameras)"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    super::schemas::assert_matches(&schema("plan.v1.schema.json"), &json, "plan.json");
    assert!(json["predicted"]["flange_cam_trans_mm"].as_f64().unwrap() > 0.0);
    assert!(ratio(&md, "flange_cam_trans_mm") < 0.7, "{md}");
    let base = std::fs::read_to_string(repo("scenarios/studies/reference-analytic.toml")).unwrap();
    let custom = scratch("plan-custom-arm.toml");
    std::fs::write(
        &custom,
        format!(
            "{base}\n[robot.arm]\nname = \"kr6-as-craig\"\nconvention = \"modified\"\n\
             a_mm = [0.0, 25.0, 455.0, 35.0, 0.0, 0.0]\n\
             d_mm = [400.0, 0.0, 0.0, 420.0, 0.0, 80.0]\n\
             alpha_deg = [0.0, -90.0, 0.0, -90.0, 90.0, -90.0]\n\
             theta_offset_deg = [0.0, 0.0, -90.0, 0.0, 0.0, 0.0]\n"
        ),
    )
    .unwrap();
    let out = plan(
        "plan-custom",
        &custom,
        &["--stations", "8", "--objective", "both"],
        0,
    );
    let md = std::fs::read_to_string(out.join("plan.md")).unwrap();
    assert!(md.contains("position and rotation"), "{md}");
    assert!(ratio(&md, "base_cam_trans_mm") < 0.8, "{md}");
    assert!(ratio(&md, "base_cam_rot_deg") < 0.8, "{md}");
}

#[test]
fn bad_plan_requests_are_exit_2_naming_the_option() {
    let scenario = repo("scenarios/studies/reference-analytic.toml");
    for (args, option) in [
        (vec!["--stations", "2"], "--stations"),
        (vec!["--stations", "8", "--candidates", "5"], "--candidates"),
    ] {
        let out = scratch("plan-bad");
        let mut all = vec![
            "plan",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        all.extend(args);
        let r = handeye(&all);
        assert_exit(&r, 2);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert!(stderr.contains(option), "{stderr}");
    }
}
