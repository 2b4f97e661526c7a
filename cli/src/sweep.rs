//! `handeye sweep` and `handeye report`: sweeps cell by cell into a journal that survives
//! interruption, shards for job arrays, and the merged `cells.csv`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use handeye_reports::FigureWidth;
use handeye_reports::sweep::cells_csv;
use handeye_scenarios::calibrator::Calibrator;
use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{Experiment, RunResult};
use handeye_scenarios::scenario::Observer;
use handeye_scenarios::sweep::{Manifest, Sweep, read_journal};

use crate::console::{Progress, outln};
use crate::output::{write_file, write_plot, write_station_thumbnail};

/// A `--shard` as given, before the output folder is looked at ([`ShardRequest::resolve`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardRequest {
    /// The shard's index.
    pub index: usize,
    /// The shard count.
    pub count: usize,
    /// With `--shard auto`, the Slurm task's own `SLURM_ARRAY_TASK_ID`: the count came from
    /// `SLURM_ARRAY_TASK_COUNT`, which a task resubmitted on its own (`sbatch --array=K`) sets to
    /// 1.
    pub slurm_task_id: Option<usize>,
}

/// Parses `--shard`: `I/N` (0 <= I < N), `auto` (a Slurm job array's task: the index from
/// `SLURM_ARRAY_TASK_ID` less `SLURM_ARRAY_TASK_MIN`, the count from `SLURM_ARRAY_TASK_COUNT`)
/// or `auto/N` (the index from a Kubernetes Indexed Job's `JOB_COMPLETION_INDEX`, else from
/// Slurm, the count N given).
pub fn parse_shard(text: &str) -> Result<ShardRequest> {
    let env = |name: &str| -> Result<Option<usize>> {
        std::env::var(name)
            .ok()
            .map(|v| {
                v.trim()
                    .parse()
                    .with_context(|| format!("{name}={v:?} is not a whole number"))
            })
            .transpose()
    };
    let slurm_index = || -> Result<Option<usize>> {
        Ok(match env("SLURM_ARRAY_TASK_ID")? {
            Some(id) => Some(
                id.checked_sub(env("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0))
                    .context("SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")?,
            ),
            None => None,
        })
    };
    let mut slurm_task_id = None;
    let (i, n) = match text.split_once('/') {
        None if text == "auto" => {
            let i = slurm_index()?;
            let n = env("SLURM_ARRAY_TASK_COUNT")?;
            let (Some(i), Some(n)) = (i, n) else {
                bail!(
                    "--shard auto takes the shard from a Slurm job array (SLURM_ARRAY_TASK_ID \
                     and SLURM_ARRAY_TASK_COUNT are not both set); elsewhere give the count, \
                     --shard auto/N, or the shard, --shard I/N"
                );
            };
            slurm_task_id = env("SLURM_ARRAY_TASK_ID")?;
            (i, n)
        }
        Some(("auto", n)) => {
            let n: usize = n
                .trim()
                .parse()
                .context("--shard auto/N: N is not a number")?;
            let i = match env("JOB_COMPLETION_INDEX")? {
                Some(i) => i,
                None => slurm_index()?.context(
                    "--shard auto/N takes the index from JOB_COMPLETION_INDEX (a Kubernetes \
                     Indexed Job) or SLURM_ARRAY_TASK_ID; neither is set",
                )?,
            };
            (i, n)
        }
        Some((i, n)) => (
            i.trim().parse().context("--shard is I/N, e.g. 0/4")?,
            n.trim().parse().context("--shard is I/N, e.g. 0/4")?,
        ),
        None => bail!("--shard is I/N (e.g. 0/4), auto or auto/N"),
    };
    if n == 0 || i >= n {
        bail!("--shard {text}: need 0 <= I < N, got I = {i}, N = {n}");
    }
    Ok(ShardRequest {
        index: i,
        count: n,
        slurm_task_id,
    })
}

/// The counts `N` of the `shard-I-of-N` folders in `folders`, ascending, each once.
fn shard_counts(folders: &[PathBuf]) -> Vec<usize> {
    let mut counts: Vec<usize> = folders
        .iter()
        .flat_map(|f| std::fs::read_dir(f).into_iter().flatten().flatten())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let (_, n) = name.strip_prefix("shard-")?.split_once("-of-")?;
            n.parse().ok()
        })
        .collect();
    counts.sort_unstable();
    counts.dedup();
    counts
}

impl ShardRequest {
    /// The shard `(I, N)` to run into `folders` (a sweep's output folder, or every track's):
    /// the one asked for where they hold no shards or shards of its count; with `--shard auto`
    /// where they hold shards of one other count (a Slurm task resubmitted on its own counts
    /// 1), that count, the task's id the index. Shards of another count than an explicit one,
    /// or of several counts, are refused (exit 2), naming both.
    pub fn resolve(&self, folders: &[PathBuf]) -> Result<(usize, usize)> {
        let counts = shard_counts(folders);
        let held = || {
            let places: Vec<String> = folders.iter().map(|f| f.display().to_string()).collect();
            let shards: Vec<String> = counts.iter().map(|n| format!("shard-*-of-{n}")).collect();
            format!("{} holds {}", places.join(", "), shards.join(" and "))
        };
        match (counts.as_slice(), self.slurm_task_id) {
            ([], _) => Ok((self.index, self.count)),
            ([n], _) if *n == self.count => Ok((self.index, self.count)),
            ([n], Some(id)) if id < *n => {
                eprintln!(
                    "--shard auto: {}; running shard {id}/{n} there (SLURM_ARRAY_TASK_COUNT \
                     says {}, as for a task resubmitted on its own)",
                    held(),
                    self.count
                );
                Ok((id, *n))
            }
            _ => bail!(
                "--shard asks for shard {}/{} but {}: run every shard with the count already \
                 there (--shard I/N with that N), or into another --out",
                self.index,
                self.count,
                held()
            ),
        }
    }
}

/// Methods added from a library (Rust or the Python package) by name, run in every cell or
/// track they calibrate.
pub type LibraryMethods = [(String, Arc<dyn Calibrator>)];

/// Called after each cell of a sweep or suite: an error stops the run there (the cell not
/// journaled, so `--resume` runs it again) and is the run's error.
pub type Stop<'a> = &'a (dyn Fn() -> Result<()> + Sync);

/// Runs `file`'s cells of `shard` into `out/<name>/` (or `out/<name>/shard-I-of-N/`), with
/// `library`'s methods in every cell, asking `stop` after each; returns that folder.
pub fn sweep(
    file: &Path,
    out: &Path,
    (shard, resume): (Option<ShardRequest>, bool),
    (library, stop): (&LibraryMethods, Stop),
    width: Option<FigureWidth>,
) -> Result<PathBuf> {
    let mut sweep = Sweep::load(file)?;
    for (name, method) in library {
        sweep.add_method(name, Arc::clone(method));
    }
    let mut dir = out.join(&sweep.file.name);
    let shard = shard
        .map(|s| s.resolve(std::slice::from_ref(&dir)))
        .transpose()?;
    if let Some((i, n)) = shard {
        dir = dir.join(format!("shard-{i}-of-{n}"));
    }
    run_sweep(&sweep, &dir, shard, resume, width, &|_| stop())?;
    Ok(dir)
}

/// Runs `sweep`'s cells of `shard` into `dir` (refusing a folder with results unless `resume`)
/// and writes its outputs; `on_cell` sees each cell's result as it finishes (the suite takes
/// its solve times), and an error from it stops the sweep there.
pub fn run_sweep(
    sweep: &Sweep,
    dir: &Path,
    shard: Option<(usize, usize)>,
    resume: bool,
    width: Option<FigureWidth>,
    on_cell: &dyn Fn(&RunResult) -> Result<()>,
) -> Result<()> {
    let file = &sweep.path;
    for warning in sweep.unit_warnings() {
        eprintln!("warning: {warning}");
    }
    let dir = dir.to_path_buf();
    if dir.join("cells.jsonl").exists() && !resume {
        bail!(
            "{} already holds results: add --resume to finish it, or choose another --out",
            dir.display()
        );
    }
    if sweep
        .cells
        .iter()
        .any(|(_, scenario)| scenario.file.observer == Observer::Rendered)
    {
        handeye_scenarios::observer::check_adapter().with_context(|| {
            format!(
                "{}: the rendered observer needs a graphics adapter (install \
                 mesa-vulkan-drivers for the CPU one, or check WGPU_BACKEND)",
                file.display()
            )
        })?;
    }
    // External methods' commands must start (the same in every cell).
    if let Some((_, first)) = sweep
        .cells
        .iter()
        .find(|(_, s)| !s.file.external.is_empty())
    {
        Experiment::new(first.clone(), None, None)?
            .preflight()
            .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    }
    let progress = Progress::new(sweep.file.name.clone(), sweep.cells.len() as u64, "cells")?;
    let ran = sweep
        .run(
            &dir,
            shard.unwrap_or((0, 1)),
            &|done, total| progress.set(done as u64, total as u64),
            &|index, experiment, result| {
                on_cell(result).map_err(|e| std::io::Error::other(format!("{e:#}")))?;
                cell_plots(
                    &dir.join(format!("cell-{index}")),
                    experiment,
                    result,
                    width,
                )
                .map_err(|e| std::io::Error::other(format!("{e:#}")))
            },
        )
        .with_context(|| format!("sweep into {}", dir.display()))?;
    progress.finish();
    let records = read_journal(&dir.join("cells.jsonl"), false)?;
    write_outputs(&records, &dir, &sweep.file.name, width)?;
    outln!(
        "{}: ran {ran} cells, {} of {} done; wrote {}",
        sweep.file.name,
        records.len(),
        sweep.cells.len(),
        dir.join("cells.csv").display()
    );
    for line in failed_every_trial(&records) {
        outln!("{line}");
    }
    Ok(())
}

/// A warning line per method that failed every trial of some cell: `warning: M failed every
/// trial in K of N cells; cell C: <the first reason>`.
fn failed_every_trial(records: &[handeye_scenarios::sweep::CellRecord]) -> Vec<String> {
    let mut found: Vec<(&str, usize, String)> = Vec::new();
    for r in records {
        for f in r.failures.iter().filter(|f| f.failed_trials >= r.trials) {
            match found.iter_mut().find(|(m, _, _)| *m == f.method) {
                Some((_, cells, _)) => *cells += 1,
                None => found.push((&f.method, 1, format!("cell {}: {}", r.cell, f.first_error))),
            }
        }
    }
    found
        .into_iter()
        .map(|(method, cells, first)| {
            format!(
                "warning: {method} failed every trial in {cells} of {} cells; {first}",
                records.len()
            )
        })
        .collect()
}

/// Merges the journals of `dirs` (shards of one sweep) into `out/`. Every folder must hold the
/// same sweep definition (its `sweep.json`), and together they must hold every cell of it;
/// with `partial` a merge with cells missing is written, and its report says which.
pub fn report(
    dirs: &[PathBuf],
    out: &Path,
    partial: bool,
    width: Option<FigureWidth>,
) -> Result<()> {
    let mut records = Vec::new();
    let mut first: Option<(&PathBuf, Manifest)> = None;
    for dir in dirs {
        let journal = dir.join("cells.jsonl");
        if !journal.exists() {
            bail!(
                "{}: no cells.jsonl (not a sweep output folder)",
                dir.display()
            );
        }
        let manifest = Manifest::read(dir)?.with_context(|| {
            format!(
                "{}: no sweep.json, so its sweep definition is unknown (an older handeye wrote \
                 it)",
                dir.display()
            )
        })?;
        match &first {
            Some((first_dir, theirs)) => {
                let differences = theirs.differences(&manifest);
                if !differences.is_empty() {
                    bail!(
                        "{} and {} hold different sweeps (different: {})",
                        first_dir.display(),
                        dir.display(),
                        differences.join("; ")
                    );
                }
            }
            None => first = Some((dir, manifest)),
        }
        records.extend(read_journal(&journal, false)?);
    }
    records.sort_by_key(|r| r.cell);
    records.dedup_by_key(|r| r.cell);
    let (name, expected) = first.map(|(_, m)| (m.sweep, m.cells)).unwrap_or_default();
    let missing: Vec<String> = expected
        .iter()
        .filter(|c| !records.iter().any(|r| r.cell == **c))
        .map(ToString::to_string)
        .collect();
    if !missing.is_empty() && !partial {
        bail!(
            "the folders hold {} of the sweep's {} cells; missing: {} (run the missing shards, \
             or merge anyway with --partial)",
            records.len(),
            expected.len(),
            missing.join(", ")
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_outputs(&records, out, &name, width)?;
    if !missing.is_empty() {
        let report = out.join("report.md");
        let text = std::fs::read_to_string(&report).unwrap_or_default();
        let note = format!(
            "**Partial merge: {} of {} cells; missing cells {}.**\n\n",
            records.len(),
            expected.len(),
            missing.join(", ")
        );
        // Under the title.
        let (title, body) = text.split_once("\n\n").unwrap_or(("", &text));
        write_file(&report, format!("{title}\n\n{note}{body}"))?;
    }
    outln!(
        "{} of {} cells merged into {}{}",
        records.len(),
        expected.len(),
        out.join("cells.csv").display(),
        if missing.is_empty() { "" } else { " (partial)" }
    );
    Ok(())
}

/// One cell's own pictures in `dir`: the positioning-test histogram of its trial 0 (when the
/// scenario has test stations) and, for the rendered observer, the stereo thumbnail of its
/// station 0.
fn cell_plots(
    dir: &Path,
    experiment: &Experiment,
    result: &RunResult,
    width: Option<FigureWidth>,
) -> Result<()> {
    if let Some(svg) = handeye_reports::run::positioning_histogram_svg(result, width)? {
        write_plot(dir, "positioning", &svg, width)?;
    }
    if experiment.observer() == Observer::Rendered {
        write_station_thumbnail(experiment, &dir.join("stereo.png"));
    }
    Ok(())
}

/// The trials of a sweep's cells in words: `20 trials`, or `12 to 20 trials` where they differ.
fn trials_per_cell(records: &[handeye_scenarios::sweep::CellRecord]) -> String {
    let fewest = records.iter().map(|r| r.trials).min().unwrap_or(0);
    let most = records.iter().map(|r| r.trials).max().unwrap_or(0);
    if fewest == most {
        format!("{most} trials")
    } else {
        format!("{fewest} to {most} trials")
    }
}

/// `cells.csv`, `report.md`, `summary.json` (the sweep's name and every cell record); `errors.{svg,png}` where the
/// sweep has one numeric axis (and at most a second of a few values), `errors-vs-pixel-sigma.{svg,png}` where that axis changes
/// the pixel sigma (image noise), and `coverage.{svg,png}` where a method stated covariances
/// and the sweep has one numeric axis.
fn write_outputs(
    records: &[handeye_scenarios::sweep::CellRecord],
    dir: &Path,
    name: &str,
    width: Option<FigureWidth>,
) -> Result<()> {
    use handeye_reports::sweep::{SweepAxis, sweep_markdown, sweep_summary_json, sweep_svg};
    write_file(&dir.join("cells.csv"), cells_csv(records))?;
    let summary = sweep_summary_json(records, name).context("summary.json")?;
    write_file(&dir.join("summary.json"), summary)?;
    let mut plots = Vec::new();
    let setup = records.first().map_or_else(Default::default, |r| r.setup);
    let camera = Metric::BaseCamRot.label(setup);
    let camera = camera.split(':').next().unwrap_or(camera);
    let trials = trials_per_cell(records);
    let levels: std::collections::BTreeSet<String> = records
        .iter()
        .filter_map(|r| r.values.first().map(|v| v.text()))
        .collect();
    let errors_caption = if levels.len() == 1 {
        format!(
            "The median rotation and translation errors of the {camera} per method at the one \
             swept value, over {trials} a cell, each with its 95 % confidence interval (bars; a \
             seeded bootstrap over the trials); methods on one row coincide; dashed: the median \
             error the Cramer-Rao bound implies, dotted: the bound as RMS."
        )
    } else {
        format!(
            "The median rotation and translation errors of the {camera} per method against \
             the swept value, over {trials} a cell, each with its 95 % confidence interval \
             (bars; a seeded bootstrap over the trials); dashed: the median error the \
             Cramer-Rao bound implies, dotted: the bound as RMS."
        )
    };
    let captions = [
        (SweepAxis::Value, "errors", errors_caption),
        (
            SweepAxis::PixelSigma,
            "errors-vs-pixel-sigma",
            "The same medians and intervals against the pixel sigma the detector's noise table \
             predicts."
                .into(),
        ),
    ];
    for (axis, stem, caption) in captions {
        if let Some(svg) = sweep_svg(records, axis, width)? {
            write_plot(dir, stem, &svg, width)?;
            plots.push((format!("{stem}.png"), caption));
        }
    }
    if let Some(svg) = handeye_reports::sweep::sweep_coverage_svg(records, width)? {
        write_plot(dir, "coverage", &svg, width)?;
        plots.push((
            "coverage.png".into(),
            format!(
                "How honest the stated covariances stay: per unknown and block, the fraction of \
                 the {trials} a cell whose true error lay inside the method's stated 95 % \
                 region, against the swept value; honest on the dashed line at 0.95 (grey: \
                 the binomial 95 % band honest regions fall in at this trial count), \
                 optimistic below it."
            ),
        ));
    }
    let plots: Vec<(&str, &str)> = plots
        .iter()
        .map(|(f, c)| (f.as_str(), c.as_str()))
        .collect();
    write_file(
        &dir.join("report.md"),
        sweep_markdown(records, name, &plots),
    )
}
