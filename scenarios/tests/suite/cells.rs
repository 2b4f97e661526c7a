//! The cell a run simulates: a rig's baseline error, degenerate station sets, the arm's dynamics
//! and custom DH tables, set-ups that vary per trial.

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{Experiment, RunResult};
use handeye_scenarios::scenario::{Observer, Scenario};

use crate::{median, path, reference_analytic};

checks!(
    "cells":
    a_baseline_error_gives_the_predicted_translation_bias,
    degenerate_station_sets_show_in_the_descriptors,
    dynamics_sag_follows_the_stiffness_and_collisions_are_named,
    varied_set_ups_are_scored_against_each_trials_truth,
    custom_arms_from_dh_tables,
);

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
