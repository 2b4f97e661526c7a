//! Planted outliers: their keys' checks, and the robust methods that recover from them.

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::Scenario;

use crate::{median, path};

checks!(
    "robust":
    outlier_and_robust_keys_are_checked_and_located,
    robust_methods_recover_from_outliers,
);

/// Each key of `[outliers]` and `[robust]`, the spread stations' axis cone, and the `-robust`
/// names: a malformed or
/// impossible value is an error naming the file, the line and the key.
fn outlier_and_robust_keys_are_checked_and_located() {
    // (the file's body after `name = "x"` and a blank line, the line of the offending key, the
    // key, what the message says was expected)
    let cases = [
        (
            "[outliers]\nrobot_fraction = 0.7\n",
            4,
            "outliers.robot_fraction",
            "0 to 0.5",
        ),
        (
            "[outliers]\nrobot_fraction = -0.1\n",
            4,
            "outliers.robot_fraction",
            "0 to 0.5",
        ),
        (
            "[outliers]\nrobot_fraction = 0.3\nboard_fraction = 0.3\n",
            5,
            "outliers.board_fraction",
            "together with robot_fraction",
        ),
        (
            "[outliers]\nrobot_rotation_deg = 200.0\n",
            4,
            "outliers.robot_rotation_deg",
            "0 to 180",
        ),
        (
            "[outliers]\nrobot_translation_mm = -5.0\n",
            4,
            "outliers.robot_translation_mm",
            "0 to 1000",
        ),
        (
            "[outliers]\npixel_t_dof = 1.5\n",
            4,
            "outliers.pixel_t_dof",
            "(2, 1e6]",
        ),
        (
            "[outliers]\nrobot_fraction = \"many\"\n",
            4,
            "outliers.robot_fraction",
            "expected f64",
        ),
        (
            "[outliers]\nfraction = 0.1\n",
            4,
            "outliers.fraction",
            "unknown field",
        ),
        (
            "[robust]\nsamples = 3\n",
            4,
            "robust.samples",
            "10 to 100000",
        ),
        ("[robust]\ncutoff = 0.5\n", 4, "robust.cutoff", "1 to 100"),
        (
            "[rig]\nplacement_sigma_mm = -1.0\n",
            4,
            "rig.placement_sigma_mm",
            "0 to 100 mm",
        ),
        (
            "[board]\nmount_sigma_deg = 20.0\n",
            4,
            "board.mount_sigma_deg",
            "0 to 10 degrees",
        ),
        (
            "[robot.dynamics]\nstiffness_scale = 0.0\n",
            4,
            "robot.dynamics.stiffness_scale",
            "(0, 100]",
        ),
        (
            "[robot.dynamics]\nsettle_time_s = 20.0\n",
            4,
            "robot.dynamics.settle_time_s",
            "(0, 10]",
        ),
        (
            "[robot.dynamics]\npayload_kg = -1.0\n",
            4,
            "robot.dynamics.payload_kg",
            "0 to 100 kg",
        ),
        (
            "[robot.dynamics]\nstiffness_nm_per_rad = [1.0, 1.0, 1.0, 1.0, 1.0, 0.0]\n",
            4,
            "robot.dynamics.stiffness_nm_per_rad",
            "six stiffnesses",
        ),
        (
            "[robot.dynamics]\nstifness = 1.0\n",
            4,
            "robot.dynamics.stifness",
            "unknown field",
        ),
        (
            "[workcell]\nlink_radius_mm = -1.0\n",
            4,
            "workcell.link_radius_mm",
            "(0, 500]",
        ),
        (
            "[[workcell.boxes]]\nname = \"fixture\"\ncenter_mm = [0.0, 0.0, 0.0]\nhalf_extents_mm = [0.0, 1.0, 1.0]\n",
            6,
            "workcell.boxes.0.half_extents_mm",
            "three half extents",
        ),
        (
            "[[workcell.boxes]]\nname = \"table\"\ncenter_mm = [0.0, 0.0, 0.0]\nhalf_extents_mm = [1.0, 1.0, 1.0]\n",
            4,
            "workcell.boxes.0.name",
            "not one of the cell's own bodies",
        ),
        (
            "[protocol]\nspread_axis_cone_deg = 0.0\n",
            4,
            "protocol.spread_axis_cone_deg",
            "(0, 180]",
        ),
        (
            "[protocol]\nspread_axis_cone_deg = 200.0\n",
            4,
            "protocol.spread_axis_cone_deg",
            "(0, 180]",
        ),
        (
            "[robust]\nlever_mm = 0.0\n",
            4,
            "robust.lever_mm",
            "(0, 10000]",
        ),
        (
            "methods = [\"tsai-lenz-robust-robust\"]\n",
            3,
            "methods",
            "-robust",
        ),
        (
            "methods = [\"tsai-lenz-robust\", \"tsai-lenz-robust\"]\n",
            3,
            "methods",
            "listed twice",
        ),
        (
            "[[external]]\nname = \"mine-robust\"\ncommand = [\"true\"]\n",
            4,
            "external.0.name",
            "station rejection",
        ),
        (
            "[rig_error]\nk1 = -0.5\nk2 = -0.5\n",
            4,
            "rig_error.k1",
            "folds over",
        ),
        ("[rig_error]\nk2 = 0.7\n", 4, "rig_error.k2", "-0.5 to 0.5"),
        (
            "[rig_error]\nbaseline_mm = -150.0\n",
            4,
            "rig_error.baseline_mm",
            "-100 to 100 mm",
        ),
        (
            "[rig]\nbaseline_mm = 60.0\n\n[rig_error]\nbaseline_mm = -60.0\n",
            7,
            "rig_error.baseline_mm",
            "must be positive",
        ),
        (
            "[rig_error]\nrectification_x_deg = 7.0\n",
            4,
            "rig_error.rectification_x_deg",
            "-5 to 5 degrees",
        ),
        (
            "[rig_error]\nfocal_sigma_px = -1.0\n",
            4,
            "rig_error.focal_sigma_px",
            "per-trial sigma",
        ),
        (
            "[rig_error]\nk1_sigma = 0.2\n",
            4,
            "rig_error.k1_sigma",
            "0 to 0.05",
        ),
        (
            "[robot.arm]\nconvention = \"craig\"\na_mm = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
            4,
            "robot.arm.convention",
            "modified",
        ),
        (
            "[robot.arm]\na_mm = [0.0, 400.0, 0.0, 0.0, 0.0]\nd_mm = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nalpha_deg = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
            4,
            "robot.arm.a_mm",
            "6",
        ),
        (
            "[robot.arm]\na_mm = [0.0, 400.0, 0.0, 0.0, 0.0, 0.0]\nd_mm = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nalpha_deg = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nmin_deg = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nmax_deg = [1.0, 1.0, -1.0, 1.0, 1.0, 1.0]\n",
            8,
            "robot.arm.max_deg",
            "joint 3 limits",
        ),
        (
            "[robot]\npreset = \"ur5e\"\n\n[robot.arm]\na_mm = [0.0, 400.0, 0.0, 0.0, 0.0, 0.0]\nd_mm = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nalpha_deg = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
            4,
            "robot.preset",
            "not both",
        ),
        (
            "[robot.arm]\na_mm = [0.0, 400.0, 0.0, 0.0, 0.0, 0.0]\nd_mm = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nalpha_deg = [0.0, 0.0, 0.0, 0.0, 0.0, 9000.0]\n",
            6,
            "robot.arm.alpha_deg",
            "joint 6",
        ),
        (
            "[rig_error]\nfocus_px = 1.0\n",
            4,
            "rig_error.focus_px",
            "focal_px",
        ),
    ];
    let file = path("inline.toml");
    for (body, line, key, expected) in cases {
        let text = format!("name = \"x\"\n\n{body}");
        let err = Scenario::parse(&text, &file).unwrap_err();
        assert_eq!((err.line, err.key.as_str()), (line, key), "{body}: {err}");
        assert!(err.message.contains(expected), "{body}: {err}");
        assert!(
            err.to_string()
                .starts_with(&format!("{}:{line}:", file.display())),
            "{err}"
        );
    }
}

/// With 3 of 20 spread stations (2 of 13 seed ones) given a gross robot-report error or a
/// flipped board, every `-robust`
/// method rejects every planted station and comes within 2x of the plain method's error on the
/// same trials without the errors, while the plain methods are far off.
fn robust_methods_recover_from_outliers() {
    use handeye_scenarios::scenario::KeyValue;
    let scenario = Scenario::load(&path("ci/outliers-robust.toml")).unwrap();
    let clean = scenario
        .clone()
        .with_overrides(&[
            ("test", "outliers.robot_fraction", KeyValue::Float(0.0)),
            ("test", "outliers.board_fraction", KeyValue::Float(0.0)),
        ])
        .unwrap();
    let dirty = Experiment::new(scenario, None, None).unwrap().run(&|| {});
    let clean = Experiment::new(clean, None, None).unwrap().run(&|| {});
    for s in dirty.summaries.iter().filter(|s| s.rejection.is_some()) {
        let plain = s.method.strip_suffix("-robust").unwrap();
        let r = s.rejection.unwrap();
        println!(
            "{}: {}/{} solved, recall {:?}, precision {:?}",
            s.method,
            s.solved,
            s.solved + s.failed,
            r.recall(),
            r.precision()
        );
        assert_eq!(r.recall(), Some(1.0), "{}: {r:?}", s.method);
        assert!(r.precision().unwrap() >= 0.9, "{}: {r:?}", s.method);
        for metric in [Metric::BaseCamRot, Metric::BaseCamTrans] {
            let (robust, reference) = (
                median(&dirty, &s.method, metric),
                median(&clean, plain, metric),
            );
            // The plain method on the corrupted stations, where it solved any trial.
            let outlying = dirty
                .summaries
                .iter()
                .find(|p| p.method == plain)
                .and_then(|p| p.metric(metric))
                .map_or("no".to_string(), |m| format!("{:.5}", m.median));
            println!(
                "  {}: {robust:.5} robust, {reference:.5} clean, {outlying} plain",
                metric.name(handeye_solver::SetUp::EyeToHand)
            );
            assert!(
                robust <= 2.0 * reference,
                "{} {}",
                s.method,
                metric.name(handeye_solver::SetUp::EyeToHand)
            );
        }
    }
    // The planted errors matter: the plain closed forms are off by far more than 2x.
    for plain in ["tsai-lenz", "shah", "ml-refine"] {
        let (dirty, clean) = (
            median(&dirty, plain, Metric::BaseCamRot),
            median(&clean, plain, Metric::BaseCamRot),
        );
        assert!(dirty > 5.0 * clean, "{plain}: {dirty} vs {clean}");
    }
}
