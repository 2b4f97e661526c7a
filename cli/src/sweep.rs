//! `handeye sweep` and `handeye report`: sweeps cell by cell into a journal that survives
//! interruption, shards for job arrays, and the merged `cells.csv`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use handeye_scenarios::runner::{Experiment, RunResult};
use handeye_scenarios::scenario::Observer;
use handeye_scenarios::sweep::{Sweep, cells_csv, read_journal};

use crate::console::{Progress, outln};
use crate::output::{write_file, write_plot, write_station_thumbnail};

/// Parses `I/N` (0 <= I < N).
pub fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let (i, n) = text.split_once('/').context("--shard is I/N, e.g. 0/4")?;
    let (i, n): (usize, usize) = (i.trim().parse()?, n.trim().parse()?);
    if n == 0 || i >= n {
        bail!("--shard {text}: need 0 <= I < N");
    }
    Ok((i, n))
}

/// Runs `file`'s cells of `shard` into `out/<name>/` (or `out/<name>/shard-I-of-N/`).
pub fn sweep(file: &Path, out: &Path, shard: Option<(usize, usize)>, resume: bool) -> Result<()> {
    let sweep = Sweep::load(file)?;
    let mut dir = out.join(&sweep.file.name);
    if let Some((i, n)) = shard {
        dir = dir.join(format!("shard-{i}-of-{n}"));
    }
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
    let progress = Progress::new(sweep.file.name.clone(), sweep.cells.len() as u64, "cells")?;
    let ran = sweep
        .run(
            &dir,
            shard.unwrap_or((0, 1)),
            &|done, total| progress.set(done as u64, total as u64),
            &|index, experiment, result| {
                cell_plots(&dir.join(format!("cell-{index}")), experiment, result)
                    .map_err(|e| std::io::Error::other(format!("{e:#}")))
            },
        )
        .with_context(|| format!("sweep into {}", dir.display()))?;
    progress.finish();
    let records = read_journal(&dir.join("cells.jsonl"), false)?;
    write_outputs(&records, &dir)?;
    outln!(
        "{}: ran {ran} cells, {} of {} done; wrote {}",
        sweep.file.name,
        records.len(),
        sweep.cells.len(),
        dir.join("cells.csv").display()
    );
    Ok(())
}

/// Merges the journals of `dirs` (shards of one sweep) into `out/cells.csv`.
pub fn report(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let mut records = Vec::new();
    for dir in dirs {
        let journal = dir.join("cells.jsonl");
        if !journal.exists() {
            bail!(
                "{}: no cells.jsonl (not a sweep output folder)",
                dir.display()
            );
        }
        records.extend(read_journal(&journal, false)?);
    }
    records.sort_by_key(|r| r.cell);
    records.dedup_by_key(|r| r.cell);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_outputs(&records, out)?;
    outln!(
        "{} cells merged into {}",
        records.len(),
        out.join("cells.csv").display()
    );
    Ok(())
}

/// One cell's own pictures in `dir`: the positioning-test histogram of its trial 0 (when the
/// scenario has test stations) and, for the rendered observer, the stereo thumbnail of its
/// station 0.
fn cell_plots(dir: &Path, experiment: &Experiment, result: &RunResult) -> Result<()> {
    if let Some(svg) = handeye_reports::run::positioning_histogram_svg(result)? {
        write_plot(dir, "positioning", &svg)?;
    }
    if experiment.observer == Observer::Rendered {
        write_station_thumbnail(experiment, &dir.join("stereo.png"));
    }
    Ok(())
}

/// `cells.csv`, `report.md`, `summary.json` (every cell record); `errors.{svg,png}` where the
/// sweep has one numeric axis, and `errors-vs-pixel-sigma.{svg,png}` where that axis changes
/// the pixel sigma (image noise).
fn write_outputs(records: &[handeye_scenarios::sweep::CellRecord], dir: &Path) -> Result<()> {
    use handeye_reports::run::{SweepAxis, sweep_markdown, sweep_svg};
    write_file(&dir.join("cells.csv"), cells_csv(records))?;
    write_file(&dir.join("report.md"), sweep_markdown(records))?;
    let summary = serde_json::to_string_pretty(records).context("summary.json")?;
    write_file(&dir.join("summary.json"), summary)?;
    if let Some(svg) = sweep_svg(records, SweepAxis::Value)? {
        write_plot(dir, "errors", &svg)?;
    }
    if let Some(svg) = sweep_svg(records, SweepAxis::PixelSigma)? {
        write_plot(dir, "errors-vs-pixel-sigma", &svg)?;
    }
    Ok(())
}
