//! `handeye run`: scenario files to reports, with thresholds as the exit code.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{Experiment, RunResult, TrialResult};
use handeye_scenarios::scenario::{Observer, Scenario};
use serde_json::json;

use crate::console::{Progress, out, outln};
use crate::output::{write_file, write_plot, write_station_thumbnail};
use crate::workers::Workers;

/// How a run ended, for the exit code.
pub enum Outcome {
    /// Every threshold held.
    Passed,
    /// At least one threshold failed.
    Failed,
}

/// Options of `handeye run`.
pub struct RunOptions {
    /// Scenario files.
    pub files: Vec<PathBuf>,
    /// Output folder.
    pub out: PathBuf,
    /// Observer override.
    pub observer: Option<Observer>,
    /// Trial-count override.
    pub trials: Option<usize>,
    /// Worker threads.
    pub threads: Option<usize>,
    /// JUnit file.
    pub junit: Option<PathBuf>,
    /// Estimates computed offline (`handeye score`) to score in place of their methods.
    pub estimates: Option<Estimates>,
    /// The printed width the figures are laid out for, where given.
    pub figure_width: Option<handeye_reports::FigureWidth>,
}

/// `handeye score`'s answers file.
pub struct Estimates {
    /// The JSON-lines file.
    pub file: PathBuf,
    /// Whether trials without an answer may fail instead of stopping the run.
    pub partial: bool,
}

/// Loads every file first (so bad input stops the run before any work), then runs each. With
/// `--junit`, a run that ends in an error (exit 2) still writes the JUnit file, with the error.
pub fn run(options: &RunOptions) -> Result<Outcome> {
    let outcome = run_files(options);
    if let (Err(e), Some(path)) = (&outcome, &options.junit) {
        // The run's error is what the user must see, whether or not the file can be written.
        if let Ok(xml) = handeye_reports::junit::error_report(&format!("{e:#}")) {
            let _ = write_file(path, &xml);
        }
    }
    outcome
}

fn run_files(options: &RunOptions) -> Result<Outcome> {
    let mut experiments = options
        .files
        .iter()
        .map(|path| {
            let scenario = Scenario::load(path)?;
            for warning in scenario.unit_warnings() {
                eprintln!("warning: {warning}");
            }
            let experiment = Experiment::new(scenario, options.observer, options.trials)?;
            for warning in experiment.view_warnings() {
                eprintln!("warning: {warning}");
            }
            Ok::<_, handeye_scenarios::scenario::ScenarioError>(experiment)
        })
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(estimates) = &options.estimates {
        for experiment in &mut experiments {
            crate::offline::replay(experiment, &estimates.file, estimates.partial)?;
        }
    }
    preflight(&mut experiments, options)?;
    let workers = Workers::start(options.threads)?;
    let pool = workers.pool();
    let mut results = Vec::new();
    for experiment in &experiments {
        let progress = Progress::new(
            format!(
                "{} ({})",
                experiment.scenario().file.name,
                experiment.observer().name()
            ),
            experiment.trials() as u64,
            "trials",
        )?;
        let dir = options.out.join(&experiment.scenario().file.name);
        let result = run_experiment(
            experiment,
            (pool, &|| progress.inc()),
            Some((&dir, options.figure_width)),
            &mut |_| Ok(()),
        )?;
        progress.finish();
        print_table(&result);
        outln!("report: {}\n", dir.join("report.md").display());
        results.push(result);
    }
    if let Some(path) = &options.junit {
        let xml = handeye_reports::junit::junit(&results).context("JUnit report")?;
        write_file(path, &xml)?;
    }
    Ok(if results.iter().all(RunResult::passed) {
        Outcome::Passed
    } else {
        Outcome::Failed
    })
}

/// What would otherwise fail after the trials, or fail every trial, checked before any runs
/// (each an exit 2): two scenarios writing one folder, an output folder or JUnit file that
/// cannot be written, a rendered observer without a graphics adapter, an external method's
/// command that does not start. Each external method's stderr goes to
/// `OUT/<name>/external/<method>.log`.
fn preflight(experiments: &mut [Experiment], options: &RunOptions) -> Result<()> {
    let mut names: Vec<&str> = experiments
        .iter()
        .map(|e| e.scenario().file.name.as_str())
        .collect();
    names.sort_unstable();
    if let Some(pair) = names.windows(2).find(|w| w[0] == w[1]) {
        bail!(
            "two scenarios are named {:?}: their outputs would overwrite each other in {}",
            pair[0],
            options.out.join(pair[0]).display()
        );
    }
    if let Some(path) = &options.junit {
        write_file(path, "").with_context(|| "the --junit file cannot be written")?;
    }
    for experiment in experiments.iter_mut() {
        let dir = options.out.join(&experiment.scenario().file.name);
        prepare(experiment, Some(&dir))?;
    }
    Ok(())
}

/// What would otherwise fail every trial of `experiment`, checked before any runs (an exit 2):
/// the report folder `dir` that cannot be made, a rendered observer without a graphics
/// adapter, an external method's command that does not start. Each external method's stderr
/// goes to `dir/external/<method>.log`.
pub fn prepare(experiment: &mut Experiment, dir: Option<&Path>) -> Result<()> {
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the output folder {}", dir.display()))?;
    }
    experiment
        .preflight()
        .map_err(|e| anyhow::anyhow!("{}: {e}", experiment.scenario().path.display()))?;
    if let Some(dir) = dir {
        let logs = dir.join("external");
        experiment.log_externals_to(&logs).with_context(|| {
            format!(
                "cannot write the external methods' logs in {}",
                logs.display()
            )
        })?;
    }
    Ok(())
}

/// Runs `experiment`'s trials on `pool`, calling `progress` after each and handing each to
/// `on_trial` as it finishes (in trial order; an error from it stops the run after the trials
/// under way, and is the run's error). With a report folder (and the printed width its
/// figures are laid out for), writes `run`'s files there: `trials.csv` a trial at a time (so
/// a long run holds only what its summaries need), then the summary, report, plots, timings
/// and, rendered, the station thumbnail.
pub fn run_experiment(
    experiment: &Experiment,
    (pool, progress): (&rayon::ThreadPool, &(dyn Fn() + Sync)),
    report: Option<(&Path, Option<handeye_reports::FigureWidth>)>,
    on_trial: &mut (dyn FnMut(&TrialResult) -> Result<()> + Send),
) -> Result<RunResult> {
    use std::io::Write as _;
    let started = Instant::now();
    let Some((dir, width)) = report else {
        return pool.install(|| experiment.run_streaming(progress, on_trial));
    };
    let path = dir.join("trials.csv");
    let cannot = |e: std::io::Error| anyhow::anyhow!("cannot write {}: {e}", path.display());
    let file = std::fs::File::create(&path).map_err(cannot)?;
    let mut csv = std::io::BufWriter::new(file);
    csv.write_all(
        handeye_reports::run::trials_csv_header(
            experiment.scenario().file.setup,
            experiment.cameras(),
        )
        .as_bytes(),
    )
    .map_err(cannot)?;
    let result = pool.install(|| {
        experiment.run_streaming(progress, &mut |trial| {
            on_trial(trial)?;
            csv.write_all(handeye_reports::run::trials_csv_rows(trial).as_bytes())
                .map_err(cannot)
        })
    })?;
    csv.flush().map_err(cannot)?;
    let wall_s = started.elapsed().as_secs_f64();
    write(&result, dir, wall_s, pool.current_num_threads(), width)?;
    if experiment.observer() == Observer::Rendered {
        write_station_thumbnail(experiment, &dir.join("stereo.png"));
    }
    Ok(result)
}

fn write(
    result: &RunResult,
    dir: &Path,
    wall_s: f64,
    threads: usize,
    width: Option<handeye_reports::FigureWidth>,
) -> Result<()> {
    use handeye_reports::run;
    write_file(&dir.join("summary.json"), &run::summary_json(result)?)?;
    write_file(&dir.join("report.md"), run::markdown(result))?;
    write_plot(dir, "errors", &run::errors_svg(result, width)?, width)?;
    if let Some(svg) = run::coverage_svg(result, width)? {
        write_plot(dir, "coverage", &svg, width)?;
    }
    if let Some(svg) = run::positioning_histogram_svg(result, width)? {
        write_plot(dir, "positioning", &svg, width)?;
    }
    // Timings vary from run to run, so they live apart from the results.
    let per_method: serde_json::Map<String, serde_json::Value> = result
        .summaries
        .iter()
        .zip(&result.samples)
        .map(|(s, sample)| {
            let median = sample.median_solve_ms;
            (s.method.clone(), json!({ "median_solve_ms": median }))
        })
        .collect();
    let timing = json!({
        "wall_s": wall_s,
        "threads": threads,
        "trials": result.trials,
        "methods": per_method,
        "adapter": result.adapter,
    });
    write_file(
        &dir.join("timing.json"),
        &serde_json::to_string_pretty(&timing)?,
    )
}

/// What a run estimated and from what: the unknown, the set-up, the cameras and the station
/// sets (`T_base_cam, eye-to-hand, 2 cameras; stations: seed protocol 13, spread 13 drawn in
/// each trial`).
fn what_ran(result: &RunResult) -> String {
    let (seed, spread) = result.stations;
    format!(
        "{}, {}, {} camera{}; stations: seed protocol {seed}, spread {spread} {}",
        result.setup.unknown_matrices()[0],
        result.setup,
        result.cameras,
        if result.cameras == 1 { "" } else { "s" },
        if result.planned {
            "planned (the same in every trial)"
        } else {
            "drawn in each trial"
        }
    )
}

fn print_table(result: &RunResult) {
    outln!(
        "\n{} ({}, {} trials)",
        result.name,
        result.observer.name(),
        result.trials
    );
    outln!("{}", what_ran(result));
    // The method column fits the longest name (`daniilidis-robust`).
    let name_width = result
        .summaries
        .iter()
        .map(|s| s.method.len() + 1)
        .max()
        .unwrap_or(0)
        .max(16);
    outln!(
        "{:<name_width$}{:>8}{:>14}{:>14}{:>16}{:>16}",
        "median",
        "solved",
        "rot (deg)",
        "trans (mm)",
        "position (mm)",
        "varied (mm)"
    );
    let pick = [
        Metric::BaseCamRot,
        Metric::BaseCamTrans,
        Metric::Positioning,
        Metric::PositioningVaried,
    ];
    for s in &result.summaries {
        out!(
            "{:<name_width$}{:>8}",
            s.method,
            format!("{}/{}", s.solved, s.solved + s.failed)
        );
        for (k, width) in pick.iter().zip([14, 14, 16, 16]) {
            match s.metric(*k) {
                Some(m) => out!("{:>width$.5}", m.median),
                None => out!("{:>width$}", "-"),
            }
        }
        outln!();
    }
    for line in result.summaries.iter().filter_map(|s| s.failure_line()) {
        outln!("{line}");
    }
    // Methods of one station set lost the same stations: one line for them together.
    let mut lost: Vec<(Vec<&str>, &handeye_scenarios::runner::StationLoss)> = Vec::new();
    for s in result.summaries.iter().filter(|s| s.station_loss.lost > 0) {
        match lost.iter_mut().find(|(_, loss)| **loss == s.station_loss) {
            Some((methods, _)) => methods.push(&s.method),
            None => lost.push((vec![&s.method], &s.station_loss)),
        }
    }
    for (methods, loss) in lost {
        outln!(
            "{}: {} of {} calibration stations lost: {}",
            methods.join(", "),
            loss.lost,
            loss.stations,
            loss.first.as_deref().unwrap_or("no reason recorded")
        );
    }
    for line in result.summaries.iter().filter_map(|s| s.warning_line()) {
        eprintln!("{line}");
    }
    for t in result.thresholds.iter().filter(|t| !t.passed) {
        match t.value {
            Some(v) => outln!(
                "FAIL {} {} {} = {v:.6} > {} (by {:.6}{})",
                t.method,
                t.metric,
                t.statistic,
                t.limit,
                v - t.limit,
                // A ratio to a zero limit says nothing.
                if t.limit > 0.0 {
                    format!(", {:.1}x", v / t.limit)
                } else {
                    String::new()
                }
            ),
            None => outln!(
                "FAIL {} {} {}: no trial produced it (limit {})",
                t.method,
                t.metric,
                t.statistic,
                t.limit
            ),
        }
    }
    let passed = result.thresholds.iter().filter(|t| t.passed).count();
    if !result.thresholds.is_empty() {
        outln!("thresholds: {passed} of {} held", result.thresholds.len());
    }
}
