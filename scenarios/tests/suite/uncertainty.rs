//! Accuracy at the bound and honest uncertainties: ml-refine and the closed forms against the
//! Cramer-Rao bound, stated covariances' coverage, planned stations, the quality figures.

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{Experiment, RunResult};
use handeye_scenarios::scenario::Scenario;

use crate::{path, reference_analytic};

checks!(
    "uncertainty":
    encoder_aware_ml_refine_reaches_the_bound_and_beats_the_closed_forms,
    ml_refine_states_an_honest_covariance,
    the_bootstrap_gives_closed_forms_an_honest_covariance,
    one_camera_ml_refine_reaches_the_monocular_bound,
    planned_stations_beat_random_ones_at_their_bound,
    quality_figures_say_how_far_to_trust_them,
);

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
