//! Reports of a scenario run: `summary.json`, `trials.csv`, `report.md`, and (in `plots`) the
//! SVG plots of every trial's errors and of the positioning test. Nothing here holds a
//! timestamp, host name or timing, so two runs of one scenario compare byte for byte.

mod plots;

pub use plots::{coverage_svg, errors_svg, positioning_histogram_svg};

use std::fmt::Write as _;

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{
    Coverage, GroupStats, Honesty, MethodSummary, PositioningTable, RunResult, SAMPLE_TRIALS,
    TrialResult, UNCERTAINTY_BLOCKS,
};
use handeye_solver::SetUp;

/// The version of `summary.json`'s layout (`docs/schemas/run-summary.v1.schema.json`).
pub const RUN_SUMMARY_SCHEMA_VERSION: u32 = 1;

/// The run's `summary.json` (pretty JSON, `docs/schemas/run-summary.v1.schema.json`): the
/// set-up, the bound, per method its counts and the summary of every metric by name, the
/// thresholds, and Table 1 of trial 0. The trials themselves are in `trials.csv`.
pub fn summary_json(result: &RunResult) -> Result<String, serde_json::Error> {
    use serde_json::{Map, Value, json};
    let methods: Vec<Value> = result
        .summaries
        .iter()
        .map(|s| {
            let metrics: Map<String, Value> = Metric::ALL
                .into_iter()
                .map(|m| {
                    Ok((
                        m.name(result.setup).to_string(),
                        serde_json::to_value(s.metric(m))?,
                    ))
                })
                .collect::<Result<_, serde_json::Error>>()?;
            Ok(json!({
                "method": s.method,
                "solved": s.solved,
                "failed": s.failed,
                "first_failure": s.first_failure,
                "calibration_stations": s.station_loss.stations,
                "calibration_stations_lost": s.station_loss.lost,
                "first_station_lost": s.station_loss.first,
                "warned": s.warned,
                "first_warning": s.first_warning,
                "rank_deficient_trials": s.rank_deficient_trials,
                "rejection": s.rejection.map(|r| json!({
                    "trials": r.trials,
                    "planted": r.planted,
                    "rejected": r.rejected,
                    "rejected_planted": r.rejected_planted,
                    "precision": r.precision(),
                    "recall": r.recall(),
                })),
                "metrics": metrics,
                "uncertainty": serde_json::to_value(
                    s.coverage.as_ref().map(|c| c.record(result.setup))
                )?,
                "quality": serde_json::to_value(
                    s.quality.iter().map(|q| q.record(result.setup)).collect::<Vec<_>>()
                )?,
            }))
        })
        .collect::<Result<_, serde_json::Error>>()?;
    let (seed_stations, spread_stations) = result.stations;
    // The bound's figures are named for the set-up's unknowns, as the metrics are.
    let named =
        |sigma: &Option<handeye_solver::SolutionSigma>| -> Result<Value, serde_json::Error> {
            Ok(match serde_json::to_value(sigma)? {
                Value::Object(fields) => Value::Object(
                    fields
                        .into_iter()
                        .map(|(k, v)| (result.setup.error_name(&k), v))
                        .collect(),
                ),
                other => other,
            })
        };
    let mut summary = json!({
        "schema_version": RUN_SUMMARY_SCHEMA_VERSION,
        "name": result.name,
        "description": result.description,
        "observer": result.observer.name(),
        "seed": result.seed,
        "trials": result.trials,
        "pixel_sigma_px": result.pixel_sigma_px,
        "measured_pixel_error_px": result.measured_pixel_error_px,
        "stations": {"seed": seed_stations, "spread": spread_stations},
        "collision_redraws": result.collision_redraws,
        "flange_error_mm": result.flange_error_mm,
        "cramer_rao": named(&result.cramer_rao)?,
        "cramer_rao_median": named(&result.cramer_rao_median)?,
        "passed": result.passed(),
        "methods": methods,
        "thresholds": result.thresholds,
        "table1": result.table1,
    });
    if let Some(detector) = &result.detector {
        summary["detector"] = json!(detector);
    }
    // Eye-to-hand stereo files stay as they were; eye-in-hand and one-camera ones say so.
    if result.setup != SetUp::EyeToHand {
        summary["setup"] = json!(result.setup.name());
    }
    if result.cameras != 2 {
        summary["cameras"] = json!(result.cameras);
    }
    if let Some(c) = result.board_poses {
        summary["board_poses"] = json!(c);
    }
    serde_json::to_string_pretty(&summary)
}

/// The header line of `trials.csv` of a run in `setup` with `cameras` cameras (one camera
/// adds the trial's board-pose counts, [`BOARD_POSE_COLUMNS`]).
pub fn trials_csv_header(setup: SetUp, cameras: u32) -> String {
    format!(
        "trial,method,status,rank_deficient,stations_lost,pixel_error_px,{},{},{},{},message,stations_lost_why,planted_stations,rejected_stations,rotation_axis_spread_deg,translation_condition,warning{}\n",
        Metric::ALL.map(|m| m.name(setup)).join(","),
        UNCERTAINTY_BLOCKS
            .map(|m| format!("sigma_{}", m.name(setup)))
            .join(","),
        UNCERTAINTY_BLOCKS
            .map(|m| format!("nees_{}", block_name(m, setup)))
            .join(","),
        QUALITY_COLUMNS.join(","),
        if cameras == 1 { BOARD_POSE_COLUMNS } else { "" }
    )
}

/// The quality figures' columns of `trials.csv` (`positioning_mm`, the fourth figure, is a
/// metric's column).
pub const QUALITY_COLUMNS: [&str; 3] = ["consistency_mm", "reprojection_px", "leave_one_out_mm"];

/// The columns of `trials.csv` a one-camera run adds: per trial, its calibration stations with a
/// board pose from their view, those whose pose is the flipped planar solution, and those
/// flagged ambiguous.
pub const BOARD_POSE_COLUMNS: &str = ",board_poses,flipped_board_poses,ambiguous_board_poses";

/// The rows of `trials.csv` for one trial, one per method: status, every metric, the rank
/// flag, the failure message, why the trial's lost stations were lost, and the stations of the
/// method's calibration set with a planted gross error and (`-robust` methods) those its
/// station rejection left out, as `;`-separated indices, and the set's observability
/// descriptors (rotation axis spread, translation condition).
pub fn trials_csv_rows(t: &TrialResult) -> String {
    let mut out = String::new();
    for m in &t.methods {
        let metrics = match &m.metrics {
            Some(v) => v
                .iter()
                .map(|x| x.map_or(String::new(), |x| format!("{x:.9}")))
                .collect::<Vec<_>>()
                .join(","),
            None => ",".repeat(Metric::ALL.len() - 1),
        };
        let uncertainty = match &m.uncertainty {
            Some(u) => u
                .sigmas()
                .iter()
                .map(|x| format!("{x:.9}"))
                .chain(
                    u.nees
                        .iter()
                        .map(|n| n.map_or(String::new(), |n| format!("{n:.6}"))),
                )
                .collect::<Vec<_>>()
                .join(","),
            None => ",".repeat(2 * UNCERTAINTY_BLOCKS.len() - 1),
        };
        let quality = {
            let q = m.quality.unwrap_or_default();
            [q.consistency_mm, q.reprojection_px, q.leave_one_out_mm]
                .map(|x| x.map_or(String::new(), |x| format!("{x:.9}")))
                .join(",")
        };
        let list = |stations: &[usize]| {
            stations
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(";")
        };
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{metrics},{uncertainty},{quality},\"{}\",\"{}\",{},{},{},{},\"{}\"",
            t.trial,
            m.method,
            if m.error.is_some() { "error" } else { "ok" },
            m.rank_deficient,
            t.stations_lost,
            t.pixel_error_px
                .map_or(String::new(), |e| format!("{e:.6}")),
            m.error.as_deref().unwrap_or("").replace('"', "'"),
            t.stations_lost_why.join("; ").replace('"', "'"),
            list(&m.planted_stations),
            m.rejected_stations.as_deref().map_or(String::new(), list),
            m.geometry.map_or(String::new(), |g| format!(
                "{:.4}",
                g.rotation_axis_spread_deg
            )),
            m.geometry
                .map_or(String::new(), |g| format!("{:.6}", g.translation_condition)),
            m.warning.as_deref().unwrap_or("").replace('"', "'"),
        );
        if let Some(c) = t.board_poses {
            out.pop();
            let _ = writeln!(out, ",{},{},{}", c.stations, c.flipped, c.ambiguous);
        }
    }
    out
}

fn stat_cell(summary: &MethodSummary, metric: Metric) -> String {
    let digits = metric.digits();
    summary.metric(metric).map_or("-".into(), |s| {
        format!(
            "{} / {:.*}",
            crate::median_text(s.median, Some(s.median_ci95), digits),
            digits,
            s.p90
        )
    })
}

fn group_row(out: &mut String, label: &str, g: &GroupStats) {
    let _ = writeln!(
        out,
        "| {label} | {} | {:.3} | {:.3} | {:.3} | {:.3} |",
        g.points, g.min_mm, g.max_mm, g.mean_mm, g.std_mm
    );
}

fn table1(out: &mut String, t: &PositioningTable) {
    for (title, groups, all) in [
        (
            "at the calibration orientation",
            &t.calibration_orientation,
            &t.calibration_orientation_all,
        ),
        (
            "at varied orientations",
            &t.varied_orientation,
            &t.varied_orientation_all,
        ),
    ] {
        let Some(all) = all else { continue };
        let _ = writeln!(out, "`{}`, {title}:\n", t.method);
        let _ = writeln!(
            out,
            "| group | points | min mm | max mm | mean mm | std mm |"
        );
        let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|");
        for (i, g) in groups.iter().enumerate() {
            group_row(out, &(i + 1).to_string(), g);
        }
        group_row(out, "all", all);
        let _ = writeln!(out);
    }
}

/// The `-robust` methods' station rejection against the planted gross errors, where the run
/// has any.
fn rejection_table(out: &mut String, result: &RunResult) {
    let robust: Vec<_> = result
        .summaries
        .iter()
        .filter_map(|s| s.rejection.map(|r| (s.method.as_str(), r)))
        .collect();
    if robust.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "## Station rejection\n\nLeast median of squares over random sets of 4 stations, then \
         the method on the stations within the cutoff; planted: stations given a gross error by \
         `[outliers]`.\n\n| method | trials | planted | rejected | of them planted | precision \
         | recall |\n|---|---:|---:|---:|---:|---:|---:|"
    );
    let fraction = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    for (method, r) in robust {
        let _ = writeln!(
            out,
            "| {method} | {} | {} | {} | {} | {} | {} |",
            r.trials,
            r.planted,
            r.rejected,
            r.rejected_planted,
            fraction(r.precision()),
            fraction(r.recall())
        );
    }
    let _ = writeln!(out);
}

/// A block's name in files: its metric's name without the unit (`base_cam_rot`).
fn block_name(metric: Metric, setup: SetUp) -> &'static str {
    let name = metric.name(setup);
    name.strip_suffix("_deg")
        .or_else(|| name.strip_suffix("_mm"))
        .unwrap_or(name)
}

/// The report's section "which quality figures you can trust": per method and figure, the
/// rank correlation with the camera's true errors and the factor that turns the figure into
/// an expected true error.
fn quality_table(out: &mut String, result: &RunResult) {
    if result.summaries.iter().all(|s| s.quality.is_empty()) {
        return;
    }
    let _ = writeln!(
        out,
        "## Which quality figures you can trust\n\nWhat a user without ground truth can compute \
         of an answer, against the true errors of the camera ({}) over the {} trials: Spearman's \
         rank correlation rho (1: the figure orders the trials as their errors do, 0: not at \
         all) and the median of true error over figure (the factor that turns the figure into \
         an expected error). The consistency residual is the median over the calibration \
         stations of the robot's and the camera's disagreement about the board (rotation at \
         0.5 m plus translation); the reprojection RMS that of the board points; \
         leave-one-station-out the median disagreement at each station under the answer from \
         the others (`[evaluation] leave_one_out`); positioning the seed's test on held-out \
         stations.\n\n| method | figure | trials | rho, rotation | rho, translation | factor, \
         deg per unit | factor, mm per unit |\n|---|---|---:|---:|---:|---:|---:|",
        result.setup.unknown_matrices()[0],
        result.trials
    );
    let number = |v: Option<f64>, digits: usize| v.map_or("-".into(), |v| format!("{v:.digits$}"));
    for s in &result.summaries {
        for q in &s.quality {
            let _ = writeln!(
                out,
                "| {} | {} (`{}`) | {} | {} | {} | {} | {} |",
                s.method,
                q.figure.label(),
                q.figure.name(),
                q.trials,
                number(q.rank_correlation[0], 2),
                number(q.rank_correlation[1], 2),
                q.factor[0].map_or("-".into(), crate::tick),
                q.factor[1].map_or("-".into(), crate::tick),
            );
        }
    }
    out.push('\n');
}

/// The report's section on stated uncertainties: per method that states a covariance and per
/// block, the median 1-sigma, the coverage of the 68 % and 95 % regions and the verdict.
fn uncertainty_table(out: &mut String, result: &RunResult) {
    let stated: Vec<(&str, &Coverage)> = result
        .summaries
        .iter()
        .filter_map(|s| s.coverage.as_ref().map(|c| (s.method.as_str(), c)))
        .collect();
    if stated.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "## Stated uncertainty\n\nMethods that state a covariance with their answer: the \
         median 1-sigma it states, and how often the true error lay inside its 68 % and 95 % \
         regions (per block, the normalised error squared against chi-square with 3 degrees of \
         freedom, or against Hotelling's T-squared of the draws for a bootstrap's covariance); \
         optimistic or pessimistic where the 95 % coverage is more than three \
         binomial standard deviations from 0.95. Covariance: the method's own (stated), or a \
         parametric bootstrap's (`[evaluation] bootstrap`: data sets drawn around its answer \
         and solved by it).\n\n| method | unknown | median 1-sigma | 68 % \
         coverage | 95 % coverage | verdict | covariance |\n|---|---|---:|---:|---:|---|---|"
    );
    for (method, c) in stated {
        for (b, &m) in UNCERTAINTY_BLOCKS.iter().enumerate() {
            let _ = writeln!(
                out,
                "| {method} | {} | {:.*} {} | {:.3} | {:.3} | {} | {} |",
                m.label(result.setup),
                m.digits(),
                c.median_sigma[b],
                m.unit().symbol(),
                c.within[b][0],
                c.within[b][1],
                c.honesty(b).map_or("-", Honesty::name),
                if c.bootstrap { "bootstrap" } else { "stated" }
            );
        }
    }
    let _ = writeln!(
        out,
        "\n![calibration of the stated uncertainty](coverage.svg)\n\n*How honest each method's \
         covariance is: per unknown and block, the fraction of the {} trials whose true error lay \
         inside the stated region of each probability (the chi-square(3) distribution of the \
         normalised error squared), against that probability; honest on the dashed diagonal, \
         optimistic below it; {}.*\n",
        result.trials,
        noise_model(result)
    );
}

/// The noise model of a run, in words for a caption: the observer and the pixel noise.
fn noise_model(result: &RunResult) -> String {
    let observer = match (result.observer.name(), &result.detector) {
        ("rendered", Some(detector)) => format!(
            "rendered images seen by the external detector `{detector}`, handeye's detector's \
             noise table predicting"
        ),
        ("rendered", None) => "rendered images, the detector's noise table predicting".into(),
        _ => "analytic observer,".into(),
    };
    format!(
        "{observer} {:.4} px of pixel noise per coordinate",
        result.pixel_sigma_px
    )
}

/// The Markdown report: set-up, per-method medians and p90s of every metric, the bound, the
/// thresholds, the seed paper's Table 1 for trial 0, the figures with their captions, and
/// notes.
pub fn markdown(result: &RunResult) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# {}\n", result.name);
    if !result.description.is_empty() {
        let _ = writeln!(out, "{}\n", result.description);
    }
    let _ = writeln!(
        out,
        "Observer `{}`{}, {} trials, seed {}; seed protocol {} stations, spread set {} stations \
         {}. Pixel sigma {:.4} px{}.\n",
        result.observer.name(),
        result
            .detector
            .as_ref()
            .map_or(String::new(), |d| format!(" (the external detector `{d}`)")),
        result.trials,
        result.seed,
        result.stations.0,
        result.stations.1,
        if result.planned {
            "planned (`[protocol] stations = \"planned\"`: the same in every trial)"
        } else {
            "drawn in each trial"
        },
        result.pixel_sigma_px,
        result
            .measured_pixel_error_px
            .map_or(String::new(), |m| format!(
                " (observed minus true image positions: {m:.4} px RMS per coordinate)"
            ))
    );
    if result.setup == SetUp::EyeInHand {
        let _ = writeln!(
            out,
            "Eye-in-hand: the rig on the flange (`T_ee_cam`), the board in the cell \
             (`T_base_target`).\n"
        );
    }
    if result.cameras == 1 {
        let _ = writeln!(
            out,
            "One camera: the rig's left camera alone; every station's board pose from its view \
             by PnP, the positioning test's points where those poses put the board, the \
             Cramer-Rao bound the monocular one.\n"
        );
    }
    if let Some(c) = result.board_poses {
        let _ = writeln!(
            out,
            "Board poses: {} of the {} calibration stations' poses over all trials are the \
             flipped planar solution (the other one is nearer the truth), {} ambiguous (the other \
             explained the view within {}x the residual); per trial in `trials.csv`.\n",
            c.flipped,
            c.stations,
            c.ambiguous,
            handeye_solver::pnp::AMBIGUITY_RATIO
        );
    }
    if let Some(e) = result.flange_error_mm.filter(|e| *e > 0.0) {
        let _ = writeln!(
            out,
            "The real flange is {e:.4} mm from the reported one on average over the calibration \
             stations (joint errors{}).\n",
            if result.dynamics {
                " and settling under gravity"
            } else {
                ""
            }
        );
    }
    let _ = writeln!(
        out,
        "## Errors (median [95 % interval] / p90 over trials)\n"
    );
    let _ = writeln!(
        out,
        "| method | solved | {} |",
        Metric::ALL.map(|m| m.heading(result.setup)).join(" | ")
    );
    let _ = writeln!(out, "|---|---:|{}", "---:|".repeat(Metric::ALL.len()));
    for s in &result.summaries {
        let _ = write!(
            out,
            "| {} | {}/{} |",
            s.method,
            s.solved,
            s.solved + s.failed
        );
        for metric in Metric::ALL {
            let _ = write!(out, " {} |", stat_cell(s, metric));
        }
        let _ = writeln!(out);
    }
    if let Some(b) = &result.cramer_rao {
        let _ = write!(out, "| Cramer-Rao bound (RMS, spread stations) | |");
        for metric in Metric::ALL {
            match metric.bound(b) {
                Some(v) => {
                    let _ = write!(out, " {:.*} |", metric.digits(), v);
                }
                None => out.push_str(" |"),
            }
        }
        let _ = writeln!(out);
    }
    let camera = Metric::BaseCamRot.label(result.setup);
    let camera = camera.split(':').next().unwrap_or(camera);
    let _ = writeln!(
        out,
        "\n![errors per trial](errors.svg)\n\n*The rotation and translation errors of the {camera} \
         of every method in {} (a marker per trial, the bar at the median; dashed: the median \
         error the Cramer-Rao bound implies, dotted: the bound as RMS); {}.*\n",
        if result.trials > SAMPLE_TRIALS {
            format!("{SAMPLE_TRIALS} evenly spaced trials of {}", result.trials)
        } else {
            format!("{} trials", result.trials)
        },
        noise_model(result)
    );
    if result
        .table1
        .iter()
        .any(|t| !t.calibration_orientation_mm.is_empty() || !t.varied_orientation_mm.is_empty())
    {
        let _ = writeln!(
            out,
            "![positioning test](positioning.svg)\n\n*The seed paper's positioning test (eq. 12) \
             in trial 0: histograms of the distances of the test points from where the \
             calibration and the robot's reported pose put them, at the calibration orientation \
             (blue) and at varied ones (orange), distances over the 99th percentile counted \
             right of the axis; {}.*\n",
            noise_model(result)
        );
    }
    rejection_table(&mut out, result);
    uncertainty_table(&mut out, result);
    quality_table(&mut out, result);
    if !result.thresholds.is_empty() {
        let _ = writeln!(out, "## Thresholds\n");
        let _ = writeln!(
            out,
            "| method | metric | statistic | limit | value | result |"
        );
        let _ = writeln!(out, "|---|---|---|---:|---:|---|");
        for t in &result.thresholds {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} |",
                t.method,
                t.metric,
                t.statistic,
                t.limit,
                t.value.map_or("-".into(), |v| format!("{v:.6}")),
                if t.passed { "pass" } else { "**FAIL**" }
            );
        }
        let _ = writeln!(out);
    }
    if !result.table1.is_empty() {
        let against = match result.setup {
            SetUp::EyeToHand => {
                "measured by the rig and mapped into the base by the calibration, against where \
                 the robot reports it"
            }
            SetUp::EyeInHand => {
                "measured by the hand rig and mapped into the base by the robot's reported pose \
                 and the calibration, against the board's true point"
            }
        };
        let _ = writeln!(
            out,
            "## Positioning test, Table 1 layout (trial 0)\n\nEq. (12): each test point \
             {against}; one group per test station.\n"
        );
        for t in &result.table1 {
            table1(&mut out, t);
        }
    }
    let _ = writeln!(out, "## Notes\n");
    if result.collision_redraws > 0 {
        let _ = writeln!(
            out,
            "- {} spread and test station draws over the {} trials would have touched the \
             workcell (`[workcell]`) and were drawn again.",
            result.collision_redraws, result.trials
        );
    }
    for s in &result.summaries {
        if s.rank_deficient_trials > 0 {
            let _ = writeln!(
                out,
                "- `{}` was rank deficient (eq. 11, one rotation axis) in {} of {} trials: its \
                 translation along the rotation axis is the minimum-norm guess.",
                s.method,
                s.rank_deficient_trials,
                s.solved + s.failed
            );
        }
        if let Some(f) = &s.first_failure {
            let _ = writeln!(
                out,
                "- `{}` failed {} of {} trials; first: {f}",
                s.method,
                s.failed,
                s.solved + s.failed
            );
        }
        let loss = &s.station_loss;
        if loss.lost > 0 {
            let _ = writeln!(
                out,
                "- `{}` lost {} of its {} calibration stations over the trials; first: {}",
                s.method,
                loss.lost,
                loss.stations,
                loss.first.as_deref().unwrap_or("-")
            );
        }
        if let Some(w) = &s.first_warning {
            let _ = writeln!(
                out,
                "- **warning**: `{}`'s answer looks wrong in {} of {} trials; first: {w}",
                s.method,
                s.warned,
                s.solved + s.failed
            );
        }
    }
    out
}
