//! Eye-in-hand runs: the rig on the flange, the board in the cell, the unknowns named, the keys of
//! the other set-up refused.

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{Experiment, RunResult};
use handeye_scenarios::scenario::{Observer, Scenario};

use crate::{median, path};

checks!(
    "eye_in_hand":
    eye_in_hand_cells_carry_the_rig_and_stand_the_board,
    eye_in_hand_runs_recover_the_truth_and_name_their_unknowns,
);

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
