//! The rendered observer against the analytic one: the detector's error against the noise table,
//! the observers' medians with lenses, rectification error and one camera, a rendered station's
//! truth.

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::{Observer, Scenario};

use crate::{median, path};

checks!(
    "observers":
    rendered_and_analytic_observers_agree_within_15_percent,
    observers_agree_with_distortion_and_rectification_error,
    observers_agree_with_one_camera,
    observers_agree_with_a_chessboard,
    the_noise_table_predicts_the_detector_under_shot_noise,
    rendered_station_truth_matches_the_solver_projection_and_the_image,
);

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

/// The same with a 9 x 6 chessboard of 30 mm squares instead of the dot board, 40 trials: the
/// corner noise model (`handeye_solver::detect::corner_sigma_px`) predicts the detector's
/// corners at 8 DN as the dot table predicts the dots, and the methods' errors agree.
fn observers_agree_with_a_chessboard() {
    use handeye_scenarios::scenario::KeyValue;
    let file = path("ci/observers-agree.toml");
    let source = std::fs::read_to_string(&file).unwrap()
        + "\n[board]\nkind = \"chessboard\"\ncols = 9\nrows = 6\nsquare_mm = 30.0\n";
    let scenario = Scenario::parse(&source, &file)
        .unwrap()
        .with_overrides(&[("test", "trials", KeyValue::Integer(40))])
        .unwrap();
    observers_agree(scenario);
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
