//! The scenarios crate's one integration-test binary (libtest-mimic harness): one named test per
//! `scenarios/ci/*.toml`, found from the files (`ci::<stem>`: its thresholds hold), and the
//! checks of the runner.
#![allow(clippy::unwrap_used)] // a panic is how a test fails

use std::path::PathBuf;

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{Experiment, RunResult};
use handeye_scenarios::scenario::{Observer, Scenario};

mod suite;

fn path(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative)
}

fn run(relative: &str, observer: Option<Observer>, trials: Option<usize>) -> RunResult {
    let scenario = Scenario::load(&path(relative)).unwrap();
    Experiment::new(scenario, observer, trials)
        .unwrap()
        .run(&|| {})
}

/// `studies/reference-analytic.toml` with `key` set to `value` and `trials` trials.
fn reference_analytic(key: &str, value: f64, trials: i64) -> Scenario {
    use handeye_scenarios::scenario::KeyValue;
    Scenario::load(&path("studies/reference-analytic.toml"))
        .unwrap()
        .with_overrides(&[
            ("test", key, KeyValue::Float(value)),
            ("test", "trials", KeyValue::Integer(trials)),
        ])
        .unwrap()
}

fn assert_thresholds_hold(result: &RunResult) {
    let failed: Vec<_> = result.thresholds.iter().filter(|t| !t.passed).collect();
    assert!(failed.is_empty(), "{}: {failed:#?}", result.name);
}

fn median(result: &RunResult, method: &str, metric: Metric) -> f64 {
    let s = result
        .summaries
        .iter()
        .find(|s| s.method == method)
        .unwrap();
    s.metric(metric).unwrap().median
}

/// The same scenario through wgpu renders and the detector, and through the analytic observer
/// at the pixel sigma the noise table predicts for its image noise: the detector's measured
/// pixel error within 10 % of that prediction, and median errors of `T_base_cam` per method
/// within 15 %.
fn rendered_and_analytic_observers_agree_within_15_percent() {
    observers_agree(Scenario::load(&path("ci/observers-agree.toml")).unwrap());
}

/// The same with a miscalibrated rig: lenses with k1 = 0.02 and the right camera turned
/// 0.03 deg about its x axis (0.6 px of vertical disparity), 40 trials. The rig error, not the
/// image noise, sets the errors now, and both observers see it alike.
fn observers_agree_with_distortion_and_rectification_error() {
    use handeye_scenarios::scenario::KeyValue;
    let scenario = Scenario::load(&path("ci/observers-agree.toml"))
        .unwrap()
        .with_overrides(&[
            ("test", "rig_error.k1", KeyValue::Float(0.02)),
            (
                "test",
                "rig_error.rectification_x_deg",
                KeyValue::Float(0.03),
            ),
            ("test", "trials", KeyValue::Integer(40)),
        ])
        .unwrap();
    observers_agree(scenario);
}

/// The same with one camera (`[rig] cameras = 1`): the left image alone rendered and detected,
/// against the analytic observer's left view of the pair. The closed forms agree within 15 %;
/// ml-refine's rendered errors are 14-16 % above the analytic ones at 2 and at 8 DN alike (the
/// same points, no outlier above 0.1 px; docs/rendering.md), so it is held to 25 %.
fn observers_agree_with_one_camera() {
    use handeye_scenarios::scenario::KeyValue;
    let scenario = Scenario::load(&path("ci/observers-agree.toml"))
        .unwrap()
        .with_overrides(&[("test", "rig.cameras", KeyValue::Integer(1))])
        .unwrap();
    observers_agree_within(scenario, 0.25);
}

fn observers_agree(scenario: Scenario) {
    observers_agree_within(scenario, 0.15);
}

/// [`observers_agree`] with ml-refine held to `ml_refine_tolerance` (a fraction).
fn observers_agree_within(scenario: Scenario, ml_refine_tolerance: f64) {
    let run = |observer| {
        Experiment::new(scenario.clone(), Some(observer), None)
            .unwrap()
            .run(&|| {})
    };
    let (rendered, analytic) = (run(Observer::Rendered), run(Observer::Analytic));
    let (predicted, measured) = (
        analytic.pixel_sigma_px,
        rendered.measured_pixel_error_px.unwrap(),
    );
    println!(
        "pixel sigma predicted {predicted:.4} px; rendered detections {measured:.4} px RMS per \
         coordinate"
    );
    // The noise table's prediction is what the detector does on these renders.
    assert!(
        (measured / predicted - 1.0).abs() < 0.1,
        "predicted {predicted} px, measured {measured} px"
    );
    for s in &rendered.summaries {
        for (k, name) in [
            (Metric::BaseCamRot, "rotation"),
            (Metric::BaseCamTrans, "translation"),
        ] {
            let (r, a) = (
                median(&rendered, &s.method, k),
                median(&analytic, &s.method, k),
            );
            println!(
                "{} {name}: rendered {r:.5}, analytic {a:.5}, ratio {:.3}",
                s.method,
                r / a
            );
            let tolerance = if s.method == "ml-refine" {
                ml_refine_tolerance
            } else {
                0.15
            };
            assert!(
                (r / a - 1.0).abs() < tolerance,
                "{} {name}: {r} vs {a}",
                s.method
            );
        }
    }
}

/// Under photon shot noise (1000 electrons of full well at 2 DN read noise, shot-noise
/// dominated) the noise table's pixel sigma is what the detector does on the renders, within
/// 5 %: the centroid weighs the bright plate around each dot more than its dark core, which the
/// prediction's shot level must follow (at the mean level, 0.5, it was 14 % low).
fn the_noise_table_predicts_the_detector_under_shot_noise() {
    use handeye_scenarios::scenario::KeyValue;
    let scenario = Scenario::load(&path("ci/observers-agree.toml"))
        .unwrap()
        .with_overrides(&[
            ("test", "image_noise.read_noise_dn", KeyValue::Float(2.0)),
            ("test", "image_noise.full_well_e", KeyValue::Float(1000.0)),
        ])
        .unwrap();
    let rendered = Experiment::new(scenario, Some(Observer::Rendered), Some(4))
        .unwrap()
        .run(&|| {});
    let (predicted, measured) = (
        rendered.pixel_sigma_px,
        rendered.measured_pixel_error_px.unwrap(),
    );
    println!("shot noise: predicted {predicted:.5} px, measured {measured:.5} px per coordinate");
    assert!(
        (measured / predicted - 1.0).abs() < 0.05,
        "predicted {predicted} px, measured {measured} px"
    );
}

/// A baseline 0.5 % longer than the methods are told scales every triangulated point by
/// `lambda = b_told / b_true` about the left camera: the consistent explanation of the images
/// is a camera moved by `(1 - lambda) |flange - camera|` towards the flange and a board mount
/// shortened by `(1 - lambda) |t_flange_target|`. Nearly noise-free, the methods' medians are
/// within 3 % of both predictions.
fn a_baseline_error_gives_the_predicted_translation_bias() {
    let scenario = reference_analytic("rig_error.baseline_mm", 0.75, 20)
        .with_overrides(&[(
            "test",
            "analytic.pixel_sigma_px",
            handeye_scenarios::scenario::KeyValue::Float(0.001),
        )])
        .unwrap();
    let experiment = Experiment::new(scenario, None, None).unwrap();
    let truth = *experiment.truth();
    let epsilon = 1.0 - 150.0 / 150.75;
    let flange_from_camera = (experiment.home_base_from_flange().translation.vector
        - truth.base_from_cam.translation.vector)
        .norm();
    let camera_mm = epsilon * flange_from_camera * 1e3;
    let mount_mm = epsilon * truth.flange_from_target.translation.vector.norm() * 1e3;
    println!(
        "predicted: T_base_cam {camera_mm:.4} mm ({:.1} mm from camera to flange), \
         T_flange_target {mount_mm:.4} mm",
        flange_from_camera * 1e3
    );
    let result = experiment.run(&|| {});
    for method in ["xie-peng-ls", "tsai-lenz", "park-martin", "shah"] {
        let camera = median(&result, method, Metric::BaseCamTrans);
        let mount = median(&result, method, Metric::FlangeTargetTrans);
        println!(
            "{method}: T_base_cam {camera:.4} mm ({:.3}x), T_flange_target {mount:.4} mm ({:.3}x)",
            camera / camera_mm,
            mount / mount_mm
        );
        assert!(
            (camera / camera_mm - 1.0).abs() < 0.03,
            "{method}: {camera} mm"
        );
        if method == "xie-peng-ls" {
            assert!(
                (mount / mount_mm - 1.0).abs() < 0.03,
                "{method}: {mount} mm"
            );
        }
    }
}

/// The paper scenario: Table 1's layout (5 groups of 88 points), positioning near the published
/// 0.53 mm for the corrected method, and the literal method's masking: as good as the others at
/// the calibration orientation, tens of millimetres off at varied ones, flagged rank deficient.
fn paper_scenario_reproduces_table_1_and_the_masking() {
    let result = run("paper/xie-peng-2018.toml", None, None);
    assert_thresholds_hold(&result);
    let literal = result
        .summaries
        .iter()
        .find(|s| s.method == "xie-peng")
        .unwrap();
    assert_eq!(literal.rank_deficient_trials, result.trials);
    let (fixed, varied) = (
        median(&result, "xie-peng", Metric::Positioning),
        median(&result, "xie-peng", Metric::PositioningVaried),
    );
    let tsai = median(&result, "tsai-lenz", Metric::Positioning);
    println!(
        "xie-peng positioning: {fixed:.3} mm at the calibration orientation, {varied:.2} mm varied; tsai-lenz {tsai:.3} mm"
    );
    assert!(
        fixed < 2.0 * tsai && varied > 20.0,
        "{fixed} {varied} {tsai}"
    );
    let table = result
        .table1
        .iter()
        .find(|t| t.method == "xie-peng-ls")
        .unwrap();
    assert_eq!(table.calibration_orientation.len(), 5);
    assert!(table.calibration_orientation.iter().all(|g| g.points == 88));
    let all = table.calibration_orientation_all.as_ref().unwrap();
    println!(
        "xie-peng-ls, trial 0: mean {:.3} mm, std {:.3} mm over {} points",
        all.mean_mm, all.std_mm, all.points
    );
    assert!(
        (all.mean_mm - 0.53).abs() < 0.15 && (all.std_mm - 0.19).abs() < 0.1,
        "{all:?}"
    );
}

/// A rendered station's truth agrees with the solver's own projection of the reference set-up,
/// the dots sit where the truth says (dark pixels at their centres), and a station past the
/// last is a typed error.
fn rendered_station_truth_matches_the_solver_projection_and_the_image() {
    use handeye_scenarios::station::{ImageNoise, StationError};
    use handeye_solver::reference::ReferenceSetup;
    let experiment = Experiment::reference().unwrap();
    let rendered = experiment
        .render_station(4, &ImageNoise::default(), 1)
        .unwrap();
    let exact = ReferenceSetup::seed_protocol().observe_exact().unwrap();
    let observed = &exact.stations[4];
    let visible: Vec<_> = rendered
        .truth
        .points
        .iter()
        .filter(|p| p.visible())
        .collect();
    assert!(
        visible.len() >= observed.points.len() - 10,
        "{} visible",
        visible.len()
    );
    for p in &observed.points {
        let t = &rendered.truth.points[p.id];
        assert!(
            (t.left_px[0] - p.pixel.left.x).abs() < 1e-6
                && (t.right_px[1] - p.pixel.right.y).abs() < 1e-6
        );
    }
    for t in &visible {
        let dark = rendered
            .left
            .get_pixel(t.left_px[0].round() as u32, t.left_px[1].round() as u32)[0];
        assert!(dark < 60, "dot {} centre has value {dark}", t.id);
    }
    assert!(matches!(
        experiment.render_station(26, &ImageNoise::default(), 1),
        Err(StationError::NoSuchStation {
            index: 26,
            count: 26
        })
    ));
}

/// The demo scenario builds (its rendered run is the README's main command; CI runs it).
fn demo_scenario_is_valid() {
    let scenario = Scenario::load(&path("demo.toml")).unwrap();
    let experiment = Experiment::new(scenario, None, None).unwrap();
    assert_eq!(experiment.observer(), Observer::Rendered);
}

/// Errors name the file, line, column and key.
fn errors_are_located() {
    let err = Scenario::parse(
        "name = \"x\"\n\n[rig]\nfocal_px = -3\n",
        &path("inline.toml"),
    )
    .unwrap_err();
    assert_eq!(
        (err.line, err.column, err.key.as_str()),
        (4, 12, "rig.focal_px"),
        "{err}"
    );
    assert!(err.to_string().starts_with(&format!(
        "{}:4:12: rig.focal_px:",
        path("inline.toml").display()
    )));
}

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

/// With encoder noise, ml-refine whitens each station by its pose covariance through the arm's
/// Jacobian: its RMS error is within 10 % of the Cramer-Rao bound under that noise (the mean
/// over the trials' station sets) and no closed form does better, at two noise levels.
fn encoder_aware_ml_refine_reaches_the_bound_and_beats_the_closed_forms() {
    for encoder_deg in [0.005, 0.02] {
        let scenario = reference_analytic("robot.encoder_sigma_deg", encoder_deg, 300);
        let result = Experiment::new(scenario, None, None).unwrap().run(&|| {});
        let bound = result.cramer_rao.unwrap();
        let rms = |method: &str, metric: Metric| {
            let s = result
                .summaries
                .iter()
                .find(|s| s.method == method)
                .unwrap();
            s.metric(metric).unwrap().rms
        };
        for (metric, limit) in [
            (Metric::BaseCamRot, bound.base_cam_rot_deg),
            (Metric::BaseCamTrans, bound.base_cam_trans_mm),
        ] {
            let ml = rms("ml-refine", metric);
            println!(
                "encoder {encoder_deg} deg, {}: ml-refine RMS {ml:.5}, bound {limit:.5}, ratio \
                 {:.3}",
                metric.name(handeye_solver::SetUp::EyeToHand),
                ml / limit
            );
            assert!(
                (ml / limit - 1.0).abs() < 0.1,
                "{}",
                metric.name(handeye_solver::SetUp::EyeToHand)
            );
            for s in result.summaries.iter().filter(|s| s.method != "ml-refine") {
                let closed = rms(&s.method, metric);
                assert!(
                    ml <= closed,
                    "{} beats ml-refine: {closed} < {ml}",
                    s.method
                );
            }
        }
    }
}

/// A run of `studies/reference-analytic.toml` with each line that starts with a key of
/// `replaced` replaced by its text, and `extra` appended.
fn run_reference_analytic(replaced: &[(&str, &str)], extra: &str) -> RunResult {
    let base = std::fs::read_to_string(path("studies/reference-analytic.toml")).unwrap();
    let lines: Vec<&str> = base
        .lines()
        .map(|l| {
            replaced
                .iter()
                .find(|(key, _)| l.starts_with(key))
                .map_or(l, |(_, text)| text)
        })
        .collect();
    let text = format!("{}\n{extra}", lines.join("\n"));
    let scenario = Scenario::parse(&text, &path("studies/reference-analytic.toml")).unwrap();
    Experiment::new(scenario, None, None).unwrap().run(&|| {})
}

/// ml-refine's stated covariance (the inverse Fisher information at its optimum) is honest over
/// 1000 analytic trials of the reference set-up, with pixel noise alone and with encoder noise:
/// each block's 95 % coverage within 0.93-0.97 (three binomial standard deviations about 0.95
/// at this count), its 68 % coverage within 0.64-0.72, and the verdict honest.
fn ml_refine_states_an_honest_covariance() {
    use handeye_scenarios::runner::{Honesty, UNCERTAINTY_BLOCKS};
    for (what, extra) in [
        ("pixel noise", ""),
        ("encoder noise", "\n[robot]\nencoder_sigma_deg = 0.005\n"),
    ] {
        let result = run_reference_analytic(
            &[
                ("methods", "methods = [\"ml-refine\"]"),
                ("trials", "trials = 1000"),
            ],
            extra,
        );
        let coverage = result.summaries[0].coverage.unwrap();
        for (b, metric) in UNCERTAINTY_BLOCKS.iter().enumerate() {
            let [c68, c95] = coverage.within[b];
            println!(
                "{what}, {}: 68 % coverage {c68:.3}, 95 % coverage {c95:.3} over {} trials",
                metric.name(handeye_solver::SetUp::EyeToHand),
                coverage.trials[b]
            );
            assert_eq!(coverage.trials[b], 1000);
            assert!((0.93..=0.97).contains(&c95), "{what}: {c95}");
            assert!((0.64..=0.72).contains(&c68), "{what}: {c68}");
            assert_eq!(coverage.honesty(b), Some(Honesty::Honest));
        }
    }
}

/// The parametric bootstrap (`[evaluation] bootstrap = 100`) gives the closed forms, which state
/// no covariance, an honest one on the reference set-up: over 200 trials each block's 95 %
/// coverage within three binomial standard deviations of 0.95 (0.904-0.996), and ml-refine keeps
/// its own.
fn the_bootstrap_gives_closed_forms_an_honest_covariance() {
    use handeye_scenarios::runner::{Honesty, UNCERTAINTY_BLOCKS};
    let result = run_reference_analytic(
        &[
            (
                "methods",
                "methods = [\"tsai-lenz\", \"shah\", \"ml-refine\"]",
            ),
            ("trials", "trials = 200"),
            ("groups", "groups = 5\nbootstrap = 100"),
        ],
        "",
    );
    for s in &result.summaries {
        let coverage = s.coverage.unwrap();
        assert_eq!(coverage.bootstrap, s.method != "ml-refine", "{}", s.method);
        for (b, metric) in UNCERTAINTY_BLOCKS.iter().enumerate() {
            let [c68, c95] = coverage.within[b];
            println!(
                "{} ({}), {}: 68 % coverage {c68:.3}, 95 % coverage {c95:.3}",
                s.method,
                if coverage.bootstrap {
                    "bootstrap"
                } else {
                    "stated"
                },
                metric.name(handeye_solver::SetUp::EyeToHand)
            );
            assert_eq!(coverage.trials[b], 200);
            assert_eq!(coverage.honesty(b), Some(Honesty::Honest), "{}", s.method);
        }
    }
}

/// With one camera (`[rig] cameras = 1`, the same stations and pixel noise as the stereo rig's
/// left images): ml-refine's RMS error within 10 % of the monocular Cramer-Rao bound over 400
/// trials, that bound above the stereo one, and the stereo ml-refine better than the monocular.
fn one_camera_ml_refine_reaches_the_monocular_bound() {
    use handeye_scenarios::scenario::KeyValue;
    let with_cameras = |cameras: i64| {
        let scenario = Scenario::load(&path("studies/reference-analytic.toml"))
            .unwrap()
            .with_overrides(&[
                ("test", "trials", KeyValue::Integer(400)),
                ("test", "rig.cameras", KeyValue::Integer(cameras)),
            ])
            .unwrap();
        Experiment::new(scenario, None, None).unwrap().run(&|| {})
    };
    let (mono, stereo) = (with_cameras(1), with_cameras(2));
    let rms = |result: &RunResult, metric: Metric| {
        let s = result.summaries.iter().find(|s| s.method == "ml-refine");
        s.unwrap().metric(metric).unwrap().rms
    };
    let (mono_bound, stereo_bound) = (mono.cramer_rao.unwrap(), stereo.cramer_rao.unwrap());
    for (metric, mono_limit, stereo_limit) in [
        (
            Metric::BaseCamRot,
            mono_bound.base_cam_rot_deg,
            stereo_bound.base_cam_rot_deg,
        ),
        (
            Metric::BaseCamTrans,
            mono_bound.base_cam_trans_mm,
            stereo_bound.base_cam_trans_mm,
        ),
    ] {
        let (one, two) = (rms(&mono, metric), rms(&stereo, metric));
        println!(
            "{}: one camera RMS {one:.5} / bound {mono_limit:.5} = {:.3}; two cameras RMS \
             {two:.5} / bound {stereo_limit:.5}",
            metric.name(handeye_solver::SetUp::EyeToHand),
            one / mono_limit
        );
        assert!(
            (one / mono_limit - 1.0).abs() < 0.1,
            "{one} against {mono_limit}"
        );
        assert!(mono_limit > stereo_limit && one > two);
    }
}

/// `studies/reference-planning.toml` at 8 spread stations, drawn (`random`) or planned, 200 trials:
/// the planned set halves ml-refine's RMS error of the camera's position and meets its own
/// predicted bound; a plan is the same on one thread as on all; bad plan keys are located.
fn planned_stations_beat_random_ones_at_their_bound() {
    use handeye_scenarios::scenario::KeyValue;
    let base = std::fs::read_to_string(path("studies/reference-planning.toml")).unwrap();
    let with = |stations: &str, extra: &str| {
        let text =
            format!("{base}\n[protocol]\nspread_stations = 8\nstations = \"{stations}\"\n{extra}");
        Scenario::parse(&text, &path("planning.toml"))
    };
    let run = |stations: &str| {
        let scenario = with(stations, "")
            .unwrap()
            .with_overrides(&[("test", "trials", KeyValue::Integer(200))])
            .unwrap();
        let experiment = Experiment::new(scenario, None, None).unwrap();
        let predicted = experiment
            .planner(None)
            .unwrap()
            .plan(8, true)
            .unwrap()
            .predicted;
        (experiment.run(&|| {}), predicted)
    };
    let ((random, _), (planned, predicted)) = (run("random"), run("planned"));
    let rms = |result: &RunResult, metric: Metric| {
        let s = result.summaries.iter().find(|s| s.method == "ml-refine");
        s.unwrap().metric(metric).unwrap().rms
    };
    let (r, p) = (
        rms(&random, Metric::BaseCamTrans),
        rms(&planned, Metric::BaseCamTrans),
    );
    println!(
        "ml-refine base_cam_trans_mm RMS: random {r:.5}, planned {p:.5} (ratio {:.3}), \
         predicted {:.5}",
        p / r,
        predicted.base_cam_trans_mm
    );
    assert!(p <= 0.5 * r, "planned {p} against random {r}");
    assert!(
        (p / predicted.base_cam_trans_mm - 1.0).abs() < 0.15,
        "{p} against the predicted {}",
        predicted.base_cam_trans_mm
    );
    let rot = rms(&planned, Metric::BaseCamRot);
    assert!(
        (rot / predicted.base_cam_rot_deg - 1.0).abs() < 0.15,
        "{rot}"
    );
    // The candidates come from their own streams, chunk by chunk: one thread plans the same.
    let plan = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let experiment = Experiment::new(with("planned", "").unwrap(), None, Some(1)).unwrap();
            experiment.planner(None).unwrap().plan(8, true).unwrap()
        })
    };
    assert_eq!(plan(1), plan(2));
    for (extra, key, expected) in [
        (
            "plan_candidates = 5\n",
            "protocol.plan_candidates",
            "at least spread_stations",
        ),
        (
            "plan_objective = \"volume\"\n",
            "protocol.plan_objective",
            "translation",
        ),
    ] {
        let err = with("planned", extra).unwrap_err();
        assert_eq!(err.key, key, "{err}");
        assert!(err.to_string().contains(expected), "{err}");
    }
    let err = with("best", "").unwrap_err();
    assert_eq!(err.key, "protocol.stations", "{err}");
    assert!(err.to_string().contains("planned"), "{err}");
}

/// `studies/reference-quality.toml` (leave-one-out on), 150 trials: every method gets the four
/// quality figures; none predicts ml-refine's error (an efficient estimator's residuals are
/// independent of its error), while the residuals of andreff's biased answers order its
/// translation errors; without `leave_one_out` that figure is absent.
fn quality_figures_say_how_far_to_trust_them() {
    use handeye_scenarios::runner::QualityFigure;
    let trust = |file: &str| {
        let result = Experiment::new(Scenario::load(&path(file)).unwrap(), None, Some(150))
            .unwrap()
            .run(&|| {});
        result.summaries
    };
    let summaries = trust("studies/reference-quality.toml");
    let of = |method: &str, figure: QualityFigure| {
        let s = summaries.iter().find(|s| s.method == method).unwrap();
        *s.quality.iter().find(|q| q.figure == figure).unwrap()
    };
    for s in &summaries {
        assert_eq!(s.quality.len(), 4, "{}", s.method);
        for q in &s.quality {
            assert_eq!(q.trials, 150, "{} {:?}", s.method, q.figure);
            assert!(q.factor.iter().all(|f| f.is_some_and(|f| f > 0.0)), "{q:?}");
        }
    }
    for figure in QualityFigure::ALL {
        let ml = of("ml-refine", figure);
        let andreff = of("andreff", figure);
        println!(
            "{}: ml-refine rho {:?}, andreff rho {:?}",
            figure.name(),
            ml.rank_correlation,
            andreff.rank_correlation
        );
        assert!(ml.rank_correlation[1].unwrap().abs() < 0.3, "{ml:?}");
        assert!(andreff.rank_correlation[1].unwrap() > 0.7, "{andreff:?}");
    }
    let plain = trust("studies/reference-analytic.toml");
    let figures: Vec<QualityFigure> = plain[0].quality.iter().map(|q| q.figure).collect();
    assert_eq!(
        figures,
        [
            QualityFigure::Consistency,
            QualityFigure::Reprojection,
            QualityFigure::Positioning
        ]
    );
}

/// Spread stations whose rotation axes lie within 2 deg of the tool axis make a nearly
/// degenerate set: every trial's descriptors say so (axis spread and translation condition far
/// below the default set's), and the closed forms' errors grow.
fn degenerate_station_sets_show_in_the_descriptors() {
    use handeye_scenarios::runner::SetGeometry;
    // (smallest and largest axis spread, smallest and largest translation condition over the
    // trials, tsai-lenz's median translation error)
    let descriptors = |cone_deg: f64| {
        let scenario = reference_analytic("protocol.spread_axis_cone_deg", cone_deg, 6);
        let experiment = Experiment::new(scenario, None, None).unwrap();
        let mut seen: Vec<SetGeometry> = Vec::new();
        let result = experiment
            .run_streaming(&|| {}, &mut |trial| {
                let tsai = trial.methods.iter().find(|m| m.method == "tsai-lenz");
                seen.push(tsai.unwrap().geometry.unwrap());
                Ok::<(), ()>(())
            })
            .unwrap();
        let range = |f: fn(&SetGeometry) -> f64| {
            let values = seen.iter().map(f);
            (
                values.clone().fold(f64::INFINITY, f64::min),
                values.fold(0.0, f64::max),
            )
        };
        let (spread, condition) = (
            range(|g| g.rotation_axis_spread_deg),
            range(|g| g.translation_condition),
        );
        (
            spread,
            condition,
            median(&result, "tsai-lenz", Metric::BaseCamTrans),
        )
    };
    let wide = descriptors(180.0);
    let narrow = descriptors(2.0);
    println!(
        "axis spread (min, max) deg, condition (min, max), tsai-lenz median mm: default {wide:?}, \
         2 deg cone {narrow:?}"
    );
    assert!(narrow.0.1 < 10.0 && wide.0.0 > 30.0, "{wide:?} {narrow:?}");
    assert!(narrow.1.1 < 0.2 && wide.1.0 > 0.4, "{wide:?} {narrow:?}");
    assert!(narrow.2 > 5.0 * wide.2, "{wide:?} {narrow:?}");
}

/// `[robot.dynamics]`: the stations settle under gravity with rapier3d, and halving the motor
/// stiffness doubles the flange sag. `[workcell]`: a home station inside the table, and a seed
/// station inside a box, are errors naming the station's bodies.
fn dynamics_sag_follows_the_stiffness_and_collisions_are_named() {
    let sag = |scale: f64| {
        let scenario = reference_analytic("robot.dynamics.stiffness_scale", scale, 2);
        let result = Experiment::new(scenario, None, None).unwrap().run(&|| {});
        assert!(result.dynamics);
        result.flange_error_mm.unwrap()
    };
    let (stiff, soft) = (sag(1.0), sag(0.5));
    println!("mean flange sag: {stiff:.4} mm at the default stiffness, {soft:.4} mm at half");
    assert!(stiff > 0.05 && stiff < 2.0, "{stiff}");
    assert!((soft / stiff - 2.0).abs() < 0.1, "{stiff} -> {soft}");

    let base = "name = \"x\"\nobserver = \"analytic\"\n";
    let set_up_error = |text: &str| {
        let scenario = Scenario::parse(text, &path("inline.toml")).unwrap();
        let err = Experiment::new(scenario, None, None).err().unwrap();
        println!("{err}");
        err
    };
    let err = set_up_error(&format!("{base}\n[workcell]\ntable_top_mm = 450.0\n"));
    assert_eq!((err.key.as_str(), err.line), ("workcell", 4), "{err}");
    assert!(err.message.contains("collides with table"), "{err}");

    // A small box 80 mm along base x from the board's centre at home: clear of the board there,
    // but one of the seed protocol's +-80 mm x stations puts the board inside it.
    let reference = Experiment::new(Scenario::reference(), Some(Observer::Analytic), None).unwrap();
    let truth = reference.truth();
    let beside = truth.base_from_cam * nalgebra::Point3::new(0.075, 0.0, 0.8)
        + nalgebra::Vector3::new(0.08, 0.0, 0.0);
    let in_box = format!(
        "{base}\n[workcell]\ntable_top_mm = -300.0\n\n[[workcell.boxes]]\nname = \"fixture\"\n\
         center_mm = [{:.1}, {:.1}, {:.1}]\nhalf_extents_mm = [10.0, 10.0, 10.0]\n",
        beside.x * 1e3,
        beside.y * 1e3,
        beside.z * 1e3
    );
    let err = set_up_error(&in_box);
    assert!(
        err.message.contains("seed protocol")
            && err.message.contains("station")
            && err.message.contains("collides with fixture"),
        "{err}"
    );
}

/// Eye-in-hand cells: the rig is the payload (the sag doubles at half the stiffness and
/// ml-refine's error grows with it), the rig's body on the flange and the board on its stand are
/// checked (a seed station that drives the rig into a box is an error naming the camera), and a
/// board below the table top is an error at the table.
fn eye_in_hand_cells_carry_the_rig_and_stand_the_board() {
    use handeye_scenarios::scenario::KeyValue;
    let base = std::fs::read_to_string(path("ci/eye-in-hand.toml")).unwrap();
    let with = |extra: &str| Scenario::parse(&format!("{base}\n{extra}"), &path("eih.toml"));
    let cell = "[workcell]\ntable_top_mm = -300.0\n\n[robot.dynamics]\n";
    let run = |scale: f64| {
        let scenario = with(cell)
            .unwrap()
            .with_overrides(&[
                (
                    "test",
                    "robot.dynamics.stiffness_scale",
                    KeyValue::Float(scale),
                ),
                ("test", "trials", KeyValue::Integer(4)),
            ])
            .unwrap();
        let result = Experiment::new(scenario, None, None).unwrap().run(&|| {});
        assert!(result.dynamics);
        (
            result.flange_error_mm.unwrap(),
            median(&result, "ml-refine", Metric::BaseCamRot),
        )
    };
    let ((stiff, stiff_rot), (soft, soft_rot)) = (run(1.0), run(0.5));
    println!(
        "eye-in-hand flange sag {stiff:.4} mm ({stiff_rot:.5} deg ml-refine) at the default \
         stiffness, {soft:.4} mm ({soft_rot:.5} deg) at half"
    );
    assert!(stiff > 0.05 && stiff < 2.0, "{stiff}");
    assert!((soft / stiff - 2.0).abs() < 0.1, "{stiff} -> {soft}");
    assert!(soft_rot > 1.5 * stiff_rot, "{stiff_rot} -> {soft_rot}");

    let err = Experiment::new(with("[workcell]\n").unwrap(), None, None)
        .err()
        .expect("the board below the table top");
    assert_eq!(err.key, "workcell.table_top_mm", "{err}");
    assert!(err.message.contains("below the table top"), "{err}");

    // A small box 80 mm along base y from the rig's body at home: clear of it there, but the
    // seed protocol's +80 mm y station drives the rig into it.
    let plain = Experiment::new(with("").unwrap(), None, Some(1)).unwrap();
    let body = plain.home_base_from_flange()
        * plain.truth().base_from_cam
        * nalgebra::Point3::new(0.075, 0.0, -0.04);
    let in_box = format!(
        "[workcell]\ntable_top_mm = -300.0\n\n[[workcell.boxes]]\nname = \"fixture\"\n\
         center_mm = [{:.1}, {:.1}, {:.1}]\nhalf_extents_mm = [10.0, 10.0, 10.0]\n",
        body.x * 1e3,
        body.y * 1e3 + 80.0,
        body.z * 1e3
    );
    let err = Experiment::new(with(&in_box).unwrap(), None, None)
        .err()
        .expect("a seed station in the box");
    println!("{err}");
    assert!(
        err.message.contains("seed protocol")
            && err.message.contains("camera collides with fixture"),
        "{err}"
    );

    // Rendered, the hand rig sees the table around the board (the links' grey, brighter than
    // the empty background); the board's dots are found as without it.
    use handeye_scenarios::station::ImageNoise;
    let corner = |extra: &str| {
        let experiment = Experiment::new(with(extra).unwrap(), Some(Observer::Rendered), Some(1));
        let rendered = experiment
            .unwrap()
            .render_station(0, &ImageNoise::default(), 1)
            .unwrap();
        let seen = rendered.truth.points.iter().filter(|p| p.visible()).count();
        (rendered.left.get_pixel(8, 8)[0], seen)
    };
    let (table, background) = (corner("[workcell]\ntable_top_mm = -300.0\n"), corner(""));
    println!("corner pixel: {table:?} with the table, {background:?} without");
    assert!(
        table.0 > background.0 + 20 && table.1 == background.1,
        "{table:?} {background:?}"
    );
}

/// With the rig's pose (20 mm, 2 deg) and the board's (5 mm, 1 deg) varied per trial, every
/// method is scored against its own trial's truth: the errors stay those of a fixed set-up, two
/// orders of magnitude below the variation. Eye-to-hand the rig's placement and the board's
/// mount vary; eye-in-hand the rig's mount (5 mm, 1 deg) and the board's placement (20 mm, 2
/// deg).
fn varied_set_ups_are_scored_against_each_trials_truth() {
    use handeye_scenarios::scenario::KeyValue;
    for (file, rig, board, bounds) in [
        (
            "studies/reference-analytic.toml",
            ["rig.placement_sigma_mm", "rig.placement_sigma_deg"],
            ["board.mount_sigma_mm", "board.mount_sigma_deg"],
            [(20.0, 2.0), (5.0, 1.0)],
        ),
        (
            "ci/eye-in-hand.toml",
            ["rig.mount_sigma_mm", "rig.mount_sigma_deg"],
            ["board.placement_sigma_mm", "board.placement_sigma_deg"],
            [(5.0, 1.0), (20.0, 2.0)],
        ),
    ] {
        let [(rig_mm, rig_deg), (board_mm, board_deg)] = bounds;
        let scenario = Scenario::load(&path(file))
            .unwrap()
            .with_overrides(&[
                ("test", rig[0], KeyValue::Float(rig_mm)),
                ("test", rig[1], KeyValue::Float(rig_deg)),
                ("test", board[0], KeyValue::Float(board_mm)),
                ("test", board[1], KeyValue::Float(board_deg)),
                ("test", "trials", KeyValue::Integer(20)),
            ])
            .unwrap();
        let experiment = Experiment::new(scenario, None, None).unwrap();
        let result = experiment.run(&|| {});
        for (method, rot_deg, trans_mm) in [("ml-refine", 0.01, 0.1), ("tsai-lenz", 0.1, 2.0)] {
            for (rot, trans) in [
                (Metric::BaseCamRot, Metric::BaseCamTrans),
                (Metric::FlangeTargetRot, Metric::FlangeTargetTrans),
            ] {
                let (rot_err, trans_err) =
                    (median(&result, method, rot), median(&result, method, trans));
                println!(
                    "{file} {method}: {} {rot_err:.5} deg, {} {trans_err:.4} mm with the \
                     set-up varied per trial",
                    rot.name(result.setup),
                    trans.name(result.setup)
                );
                assert!(
                    rot_err < rot_deg && trans_err < 5.0 * trans_mm,
                    "{file} {method}: {rot_err} deg {trans_err} mm"
                );
                if rot == Metric::BaseCamRot {
                    assert!(trans_err < trans_mm, "{file} {method}: {trans_err} mm");
                }
            }
        }
    }
}

/// `studies/reference-analytic.toml` with `[robot.arm]` set to `table`, `trials` trials.
fn with_arm_table(table: &str, trials: usize) -> Experiment {
    let base = std::fs::read_to_string(path("studies/reference-analytic.toml")).unwrap();
    let scenario =
        Scenario::parse(&format!("{base}\n[robot.arm]\n{table}"), &path("arm.toml")).unwrap();
    Experiment::new(scenario, None, Some(trials)).unwrap()
}

/// Every method's median of every metric, for comparing two runs.
fn medians(result: &RunResult) -> Vec<(String, Metric, f64)> {
    result
        .summaries
        .iter()
        .flat_map(|s| {
            Metric::ALL
                .iter()
                .filter_map(move |&m| s.metric(m).map(|x| (s.method.clone(), m, x.median)))
        })
        .collect()
}

/// A custom arm from a DH table: the KR 6 R900 preset's own standard table gives the preset's
/// results bit for bit; the same arm as a modified (Craig) table (each link's `a` and `alpha`
/// moved to the next joint) reaches the same home to 1e-12 m and calibrates as well.
fn custom_arms_from_dh_tables() {
    let standard = "a_mm = [25.0, 455.0, 35.0, 0.0, 0.0, 0.0]\n\
                    d_mm = [400.0, 0.0, 0.0, 420.0, 0.0, 80.0]\n\
                    alpha_deg = [-90.0, 0.0, -90.0, 90.0, -90.0, 0.0]\n\
                    theta_offset_deg = [0.0, 0.0, -90.0, 0.0, 0.0, 0.0]\n\
                    min_deg = [-170.0, -140.0, -120.0, -185.0, -120.0, -350.0]\n\
                    max_deg = [170.0, 95.0, 156.0, 185.0, 120.0, 350.0]\n";
    let modified = "convention = \"modified\"\n\
                    a_mm = [0.0, 25.0, 455.0, 35.0, 0.0, 0.0]\n\
                    d_mm = [400.0, 0.0, 0.0, 420.0, 0.0, 80.0]\n\
                    alpha_deg = [0.0, -90.0, 0.0, -90.0, 90.0, -90.0]\n\
                    theta_offset_deg = [0.0, 0.0, -90.0, 0.0, 0.0, 0.0]\n\
                    min_deg = [-170.0, -140.0, -120.0, -185.0, -120.0, -350.0]\n\
                    max_deg = [170.0, 95.0, 156.0, 185.0, 120.0, 350.0]\n";
    let preset = Experiment::new(
        Scenario::load(&path("studies/reference-analytic.toml")).unwrap(),
        None,
        Some(10),
    )
    .unwrap();
    let (table, craig) = (with_arm_table(standard, 10), with_arm_table(modified, 10));
    let home = preset.home_base_from_flange();
    assert_eq!(table.home_base_from_flange(), home);
    let offset =
        (craig.home_base_from_flange().translation.vector - home.translation.vector).norm();
    let turn = craig
        .home_base_from_flange()
        .rotation
        .angle_to(&home.rotation);
    println!("modified-DH home: {offset:.2e} m, {turn:.2e} rad from the preset's");
    assert!(offset < 1e-12 && turn < 1e-12);
    let reference = medians(&preset.run(&|| {}));
    assert_eq!(medians(&table.run(&|| {})), reference);
    let craig = craig.run(&|| {});
    for method in ["tsai-lenz", "ml-refine"] {
        let (a, b) = (
            median(&craig, method, Metric::BaseCamRot),
            reference
                .iter()
                .find(|(m, k, _)| m == method && *k == Metric::BaseCamRot)
                .unwrap()
                .2,
        );
        println!("{method}: {a:.5} deg with the modified table, {b:.5} with the preset");
        assert!((a / b - 1.0).abs() < 0.01, "{method}: {a} vs {b}");
    }
}

/// Every shipped study loads (all its cells build and pass the checks), and `cells` picks a
/// subset of the grid: only those run, and one outside the grid is an error naming the key.
fn studies_load_and_cells_select_a_subset() {
    use handeye_scenarios::sweep::{Sweep, read_journal};
    let studies = path("studies");
    for entry in std::fs::read_dir(&studies).unwrap() {
        let file = entry.unwrap().path();
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        if !name.starts_with("reference-") {
            let sweep = Sweep::load(&file).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!sweep.cells.is_empty(), "{name}");
        }
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sweep-subset");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let base = path("studies/reference-analytic.toml")
        .display()
        .to_string();
    let sweep_file = |cells: &str| {
        let file = dir.join(format!("subset-{}.toml", cells.len()));
        let text = format!(
            "name = \"subset\"\nscenario = {base:?}\ntrials = 3\ncells = {cells}\n\n[[axis]]\n\
             key = \"analytic.pixel_sigma_px\"\nvalues = [0.05, 0.1, 0.2, 0.5, 1.0]\n"
        );
        std::fs::write(&file, text).unwrap();
        file
    };
    let sweep = Sweep::load(&sweep_file("[1, 3]")).unwrap();
    let ran = sweep
        .run(&dir.join("out"), (0, 1), &|_, _| {}, &|_, _, _| Ok(()))
        .unwrap();
    assert_eq!(ran, 2);
    let cells: Vec<usize> = read_journal(&dir.join("out/cells.jsonl"), false)
        .unwrap()
        .iter()
        .map(|r| r.cell)
        .collect();
    assert_eq!(cells, [1, 3]);
    let err = Sweep::load(&sweep_file("[0, 7]"))
        .err()
        .expect("cell 7 is outside the grid");
    assert_eq!(err.key, "cells", "{err}");
    assert!(err.to_string().contains("not in the grid"), "{err}");
    // One set-up per sweep: its metrics are named for that set-up's unknowns.
    let file = dir.join("both-set-ups.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"both\"\nscenario = {base:?}\n\n[[axis]]\nkey = \"setup\"\n\
             values = [\"eye-to-hand\", \"eye-in-hand\"]\n"
        ),
    )
    .unwrap();
    let err = Sweep::load(&file).err().expect("two set-ups in one sweep");
    assert!(
        err.key == "axis" && err.message.contains("a sweep runs one set-up"),
        "{err}"
    );
}

/// A method that answers the truth it is given: what a library method's results look like.
struct Oracle(handeye_solver::HandEyeTransforms);

impl handeye_scenarios::calibrator::Calibrator for Oracle {
    fn calibrate(
        &self,
        _trial: usize,
        _data: handeye_scenarios::calibrator::TrialData<'_>,
        _seed_roles: Option<&handeye_solver::SeedProtocol>,
    ) -> Result<handeye_scenarios::calibrator::Answer, handeye_scenarios::calibrator::MethodError>
    {
        Ok(self.0.into())
    }
}

/// Methods added from Rust run in every trial and every sweep cell with the built-in ones'
/// metrics (the truth scores 0 error); a taken or malformed name is refused.
fn library_methods_run_in_experiments_and_sweeps() {
    use std::sync::Arc;
    let scenario = Scenario::load(&path("ci/analytic-exact-robot.toml")).unwrap();
    let mut experiment = Experiment::new(scenario, None, Some(2)).unwrap();
    let truth = *experiment.truth();
    experiment
        .add_method("oracle", Arc::new(Oracle(truth)))
        .unwrap();
    assert!(
        experiment
            .add_method("oracle", Arc::new(Oracle(truth)))
            .is_err()
    );
    assert!(
        experiment
            .add_method("tsai-lenz", Arc::new(Oracle(truth)))
            .is_err()
    );
    assert!(
        experiment
            .add_method("Bad Name", Arc::new(Oracle(truth)))
            .is_err()
    );
    let result = experiment.run(&|| {});
    let oracle = result
        .summaries
        .iter()
        .find(|s| s.method == "oracle")
        .unwrap();
    assert_eq!(oracle.solved, 2);
    assert!(oracle.metric(Metric::BaseCamRot).unwrap().max < 1e-9);

    let mut sweep =
        handeye_scenarios::sweep::Sweep::load(&path("studies/pixel-noise.toml")).unwrap();
    let before = sweep.manifest((0, 1)).definition_sha256;
    sweep.add_method("oracle", Arc::new(Oracle(truth)));
    assert_ne!(sweep.manifest((0, 1)).definition_sha256, before);
    let dir = std::env::temp_dir().join(format!("handeye-library-sweep-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let cells = std::cell::RefCell::new(Vec::new());
    sweep
        .run(&dir, (0, 5), &|_, _| {}, &|_, _, result| {
            cells
                .borrow_mut()
                .push(result.summaries.iter().any(|s| s.method == "oracle"));
            Ok(())
        })
        .unwrap();
    assert_eq!(*cells.borrow(), vec![true]);
}

/// Eye-in-hand runs (the rig on the flange, the board in the cell): with next to no pixel noise
/// every method recovers both unknowns to 1e-9 (rad, m) and the positioning test is exact (the
/// literal `xie-peng` rank deficient in every trial, its rotation exact); the metrics and
/// thresholds are named for `T_ee_cam` and `T_base_target`; and keys of the other set-up, of
/// what eye-in-hand cells do not model yet, or an external method that does not list the
/// set-up, are located errors naming it.
fn eye_in_hand_runs_recover_the_truth_and_name_their_unknowns() {
    let base = r#"
name = "eih-exact"
setup = "eye-in-hand"
trials = 2
[protocol]
seed_rotation_deg = 8.0
[analytic]
pixel_sigma_px = 1e-12
"#;
    let parse = |extra: &str| Scenario::parse(&format!("{base}{extra}"), &path("eih.toml"));
    let threshold = "[thresholds.ml-refine]\nflange_cam_rot_deg = { max = 1e-7 }\n";
    // Both rigs: the pair and its left camera alone.
    for cameras in ["", "[rig]\ncameras = 1\n"] {
        let scenario = parse(&format!("{cameras}{threshold}")).unwrap();
        exact_eye_in_hand_run(Experiment::new(scenario, None, None).unwrap().run(&|| {}));
    }
    // One camera rendered without image noise: every method solves (each dot's covariance
    // has the detector's floor) and ml-refine is near the truth.
    let one_trial = [(
        "test",
        "trials",
        handeye_scenarios::scenario::KeyValue::Integer(1),
    )];
    let scenario = parse("[rig]\ncameras = 1\n").unwrap();
    let scenario = scenario.with_overrides(&one_trial).unwrap();
    let rendered = Experiment::new(scenario, Some(Observer::Rendered), None)
        .unwrap()
        .run(&|| {});
    for s in &rendered.summaries {
        assert_eq!(s.solved, 1, "{}: {:?}", s.method, s.first_failure);
    }
    let ml = rendered
        .summaries
        .iter()
        .find(|s| s.method == "ml-refine")
        .unwrap();
    let (rot, trans) = (
        ml.metric(Metric::BaseCamRot).unwrap().max,
        ml.metric(Metric::BaseCamTrans).unwrap().max,
    );
    assert!(
        rot < 1e-3 && trans < 1e-2,
        "rendered one camera: {rot} deg, {trans} mm"
    );
    eye_in_hand_keys_are_checked(&parse);
}

/// An eye-in-hand run at 1e-12 px: every method exact to 1e-9 (the literal seed method rank
/// deficient, its translation unobservable), the threshold named for the unknowns.
fn exact_eye_in_hand_run(result: RunResult) {
    use handeye_solver::SetUp;
    assert_eq!(result.setup, SetUp::EyeInHand);
    assert_eq!(result.summaries.len(), handeye_solver::Method::ALL.len());
    for s in &result.summaries {
        assert_eq!(s.solved, 2, "{}: {:?}", s.method, s.first_failure);
        let max = |m: Metric| s.metric(m).unwrap().max;
        let literal = s.method == "xie-peng";
        assert_eq!(
            s.rank_deficient_trials,
            if literal { 2 } else { 0 },
            "{}",
            s.method
        );
        let rotations = [Metric::BaseCamRot, Metric::FlangeTargetRot].map(|m| max(m).to_radians());
        let lengths = [
            Metric::BaseCamTrans,
            Metric::FlangeTargetTrans,
            Metric::CalibrationPositioning,
            Metric::CalibrationPositioningVaried,
        ]
        .map(|m| max(m) * 1e-3);
        assert!(
            rotations.iter().all(|e| *e < 1e-9),
            "{}: {rotations:?}",
            s.method
        );
        if !literal {
            assert!(
                lengths.iter().all(|e| *e < 1e-9),
                "{}: {lengths:?}",
                s.method
            );
        }
    }
    assert_eq!(result.thresholds[0].metric, "flange_cam_rot_deg");
    assert!(result.passed());
    let bound = result.cramer_rao.expect("the spread set has a bound");
    assert!(bound.base_cam_rot_deg > 0.0 && bound.base_cam_rot_deg < 1e-9);
}

/// Keys of the other set-up, eye-to-hand metric names, and what eye-in-hand does not model:
/// errors naming them (`parse` adds its text to an eye-in-hand scenario).
fn eye_in_hand_keys_are_checked(
    parse: &dyn Fn(&str) -> Result<Scenario, handeye_scenarios::scenario::ScenarioError>,
) {
    // Keys of the other set-up, eye-to-hand metric names, and what eye-in-hand does not model.
    for (extra, key, needle) in [
        (
            "[rig]\nposition_mm = [1400.0, 0.0, 700.0]\n",
            "rig.position_mm",
            "belongs to the other set-up",
        ),
        (
            "[board]\nmount_mm = [0.0, 0.0, 60.0]\n",
            "board.mount_mm",
            "eye-in-hand",
        ),
        (
            "[thresholds.tsai-lenz]\nbase_cam_rot_deg = { median = 0.1 }\n",
            "thresholds.tsai-lenz.base_cam_rot_deg",
            "flange_cam_rot_deg",
        ),
        (
            "[rig]\nplacement_sigma_mm = 1.0\n",
            "rig.placement_sigma_mm",
            "eye-in-hand",
        ),
        (
            "[board]\nmount_sigma_deg = 0.0\n",
            "board.mount_sigma_deg",
            "belongs to the other set-up",
        ),
        (
            "[board]\nplacement_sigma_deg = 20.0\n",
            "board.placement_sigma_deg",
            "0 to 10 degrees",
        ),
        (
            "[[external]]\nname = \"mine\"\ncommand = [\"python3\", \"mine.py\"]\n",
            "external.0.setups",
            "add \"eye-in-hand\" to its setups",
        ),
    ] {
        let e = parse(extra).unwrap_err();
        assert_eq!(e.key, key, "{e}");
        assert!(e.message.contains(needle), "{e}");
        assert!(e.line > 0, "{e}");
    }
    let e = Scenario::parse(
        "name = \"x\"\n[board]\nposition_mm = [500.0, 0.0, 0.0]\n",
        &path("eth.toml"),
    )
    .unwrap_err();
    assert!(
        e.key == "board.position_mm" && e.message.contains("eye-to-hand"),
        "{e}"
    );
    let e = Scenario::parse(
        "name = \"x\"\n[rig]\nmount_sigma_mm = 1.0\n",
        &path("eth.toml"),
    )
    .unwrap_err();
    assert!(
        e.key == "rig.mount_sigma_mm" && e.message.contains("eye-to-hand"),
        "{e}"
    );
    let e =
        Scenario::parse("name = \"x\"\nsetup = \"eye-on-hand\"\n", &path("x.toml")).unwrap_err();
    assert!(e.message.contains("`eye-to-hand` or `eye-in-hand`"), "{e}");
}

fn main() -> std::process::ExitCode {
    let args = libtest_mimic::Arguments::from_args();
    let mut ci: Vec<PathBuf> = std::fs::read_dir(path("ci"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    ci.sort();
    assert!(!ci.is_empty(), "no scenarios/ci/*.toml");
    let mut trials: Vec<libtest_mimic::Trial> = ci
        .into_iter()
        .map(|file| {
            let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
            libtest_mimic::Trial::test(format!("ci::{stem}"), move || {
                let scenario = Scenario::load(&file).map_err(|e| e.to_string())?;
                let result = Experiment::new(scenario, None, None)
                    .map_err(|e| e.to_string())?
                    .run(&|| {});
                assert_thresholds_hold(&result);
                Ok(())
            })
        })
        .collect();
    let checks: [(&str, fn()); 25] = [
        (
            "quality_figures_say_how_far_to_trust_them",
            quality_figures_say_how_far_to_trust_them,
        ),
        (
            "planned_stations_beat_random_ones_at_their_bound",
            planned_stations_beat_random_ones_at_their_bound,
        ),
        (
            "eye_in_hand_runs_recover_the_truth_and_name_their_unknowns",
            eye_in_hand_runs_recover_the_truth_and_name_their_unknowns,
        ),
        ("custom_arms_from_dh_tables", custom_arms_from_dh_tables),
        (
            "observers_agree_with_distortion_and_rectification_error",
            observers_agree_with_distortion_and_rectification_error,
        ),
        (
            "observers_agree_with_one_camera",
            observers_agree_with_one_camera,
        ),
        (
            "the_noise_table_predicts_the_detector_under_shot_noise",
            the_noise_table_predicts_the_detector_under_shot_noise,
        ),
        (
            "a_baseline_error_gives_the_predicted_translation_bias",
            a_baseline_error_gives_the_predicted_translation_bias,
        ),
        (
            "varied_set_ups_are_scored_against_each_trials_truth",
            varied_set_ups_are_scored_against_each_trials_truth,
        ),
        (
            "eye_in_hand_cells_carry_the_rig_and_stand_the_board",
            eye_in_hand_cells_carry_the_rig_and_stand_the_board,
        ),
        (
            "dynamics_sag_follows_the_stiffness_and_collisions_are_named",
            dynamics_sag_follows_the_stiffness_and_collisions_are_named,
        ),
        (
            "degenerate_station_sets_show_in_the_descriptors",
            degenerate_station_sets_show_in_the_descriptors,
        ),
        (
            "one_camera_ml_refine_reaches_the_monocular_bound",
            one_camera_ml_refine_reaches_the_monocular_bound,
        ),
        (
            "encoder_aware_ml_refine_reaches_the_bound_and_beats_the_closed_forms",
            encoder_aware_ml_refine_reaches_the_bound_and_beats_the_closed_forms,
        ),
        (
            "ml_refine_states_an_honest_covariance",
            ml_refine_states_an_honest_covariance,
        ),
        (
            "the_bootstrap_gives_closed_forms_an_honest_covariance",
            the_bootstrap_gives_closed_forms_an_honest_covariance,
        ),
        (
            "outlier_and_robust_keys_are_checked_and_located",
            outlier_and_robust_keys_are_checked_and_located,
        ),
        (
            "robust_methods_recover_from_outliers",
            robust_methods_recover_from_outliers,
        ),
        (
            "rendered_and_analytic_observers_agree_within_15_percent",
            rendered_and_analytic_observers_agree_within_15_percent,
        ),
        (
            "paper_scenario_reproduces_table_1_and_the_masking",
            paper_scenario_reproduces_table_1_and_the_masking,
        ),
        ("demo_scenario_is_valid", demo_scenario_is_valid),
        (
            "rendered_station_truth_matches_the_solver_projection_and_the_image",
            rendered_station_truth_matches_the_solver_projection_and_the_image,
        ),
        ("errors_are_located", errors_are_located),
        (
            "studies_load_and_cells_select_a_subset",
            studies_load_and_cells_select_a_subset,
        ),
        (
            "library_methods_run_in_experiments_and_sweeps",
            library_methods_run_in_experiments_and_sweeps,
        ),
    ];
    trials.extend(
        checks
            .into_iter()
            .chain(suite::told_rig::CHECKS)
            .map(|(name, check)| {
                libtest_mimic::Trial::test(name, move || {
                    check();
                    Ok(())
                })
            }),
    );
    libtest_mimic::run(&args, trials).exit_code()
}
