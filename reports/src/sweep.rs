//! Reports of a sweep's finished cells: `summary.json`, the Markdown report and the plot of
//! median errors against the swept value.

use std::fmt::Write as _;

use handeye_scenarios::metric::Metric;
use handeye_scenarios::sweep::{CellBound, CellRecord, CellStatistics};

use crate::{FigureWidth, PlotError};

/// The most values a sweep's second axis may have for its plot (a curve per method and value).
const MAX_GROUPS: usize = 4;

/// What a sweep plot's horizontal axis shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepAxis {
    /// The swept value (numeric values only).
    Value,
    /// Each cell's pixel sigma (the analytic observer's, or the one the detector noise table
    /// predicts for the rendered observer's image noise), pixels: sweeps of image noise read as
    /// the pixel-noise study.
    PixelSigma,
}

/// Median errors of the camera's unknown (`T_base_cam`, eye-in-hand `T_ee_cam`) per method
/// (and per value of a second axis of at most four values) against the sweep's first axis
/// (`SweepAxis::Value`; a
/// vector's length for vector values) or
/// the cells' pixel sigma, with the Cramer-Rao bound: the plot of a sweep's `cells.csv`.
/// `None` when the sweep has more axes, the value is not numeric, or (for
/// `PixelSigma`) the pixel sigma is the same in every cell. Laid out for `width` where given
/// ([`crate::curves_svg`]).
pub fn sweep_svg(
    records: &[CellRecord],
    axis: SweepAxis,
    width: Option<FigureWidth>,
) -> Result<Option<String>, PlotError> {
    use crate::{Curve, Panel, curves_svg};
    let Some(first) = records.first() else {
        return Ok(None);
    };
    // A second axis of a few values (say `protocol.stations = "random", "planned"`) gives
    // each method a curve per value, and the bound a line per value.
    let groups: Vec<(Option<String>, Vec<usize>)> = match first.values.len() {
        1 => vec![(None, (0..records.len()).collect())],
        2 if axis == SweepAxis::Value => {
            let mut groups: Vec<(Option<String>, Vec<usize>)> = Vec::new();
            for (i, r) in records.iter().enumerate() {
                let v = &r.values[1];
                let key = v.key.rsplit('.').next().unwrap_or(&v.key);
                let label = Some(format!("{key} = {}", v.text().trim_matches('"')));
                match groups.iter_mut().find(|(l, _)| *l == label) {
                    Some((_, cells)) => cells.push(i),
                    None => groups.push((label, vec![i])),
                }
            }
            if groups.len() > MAX_GROUPS {
                return Ok(None);
            }
            groups
        }
        _ => return Ok(None),
    };
    let (key, x): (String, Vec<Option<f64>>) = match axis {
        SweepAxis::Value if first.values[0].value.is_array() => (
            format!(
                "|{}|, length of the swept vector",
                crate::style::axis_label(&first.values[0].key)
            ),
            records
                .iter()
                .map(|r| r.values[0].vector_length())
                .collect(),
        ),
        SweepAxis::Value => (
            crate::style::axis_label(&first.values[0].key),
            records.iter().map(|r| r.values[0].number()).collect(),
        ),
        SweepAxis::PixelSigma => {
            // Sweeping the pixel sigma itself, the value plot already is this one.
            if first.values[0].key == "analytic.pixel_sigma_px"
                || records
                    .iter()
                    .all(|r| r.pixel_sigma_px == first.pixel_sigma_px)
            {
                return Ok(None);
            }
            (
                format!(
                    "pixel noise sigma (px) the detector's noise table predicts for {}",
                    crate::style::axis_label(&first.values[0].key)
                ),
                records.iter().map(|r| Some(r.pixel_sigma_px)).collect(),
            )
        }
    };
    if x.iter().any(Option::is_none) {
        return Ok(None);
    }
    let x: Vec<f64> = x.into_iter().flatten().collect();
    let methods: Vec<String> = first.methods.iter().map(|c| c.method.clone()).collect();
    let bound_lines = |bound: &dyn Fn(&CellRecord) -> Option<f64>| {
        groups
            .iter()
            .map(|(_, cells)| {
                cells
                    .iter()
                    .filter_map(|&i| bound(&records[i]).map(|b| (x[i], b)))
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
    };
    let panel = |metric: Metric| Panel {
        title: metric.label(first.setup),
        axis: metric.unit().median_axis(),
        series: methods
            .iter()
            .flat_map(|m| groups.iter().map(move |g| (m, g)))
            .map(|(m, (label, cells))| {
                let statistics: Vec<(f64, &CellStatistics)> = cells
                    .iter()
                    .filter_map(|&i| {
                        let r = &records[i];
                        let cell = r.methods.iter().find(|c| &c.method == m)?;
                        cell.metric(metric, r.setup).map(|v| (x[i], v))
                    })
                    .collect();
                Curve {
                    method: match label {
                        Some(l) => format!("{m}, {l}"),
                        None => m.clone(),
                    },
                    points: statistics.iter().map(|(x, v)| (*x, v.median)).collect(),
                    ci95: statistics
                        .iter()
                        .filter_map(|(x, v)| v.median_ci95.map(|ci| (*x, ci)))
                        .collect(),
                }
            })
            .collect(),
        bound: bound_lines(&|r| r.cramer_rao.and_then(|b| b.get(metric))),
        bound_median: bound_lines(&|r| r.cramer_rao_median.and_then(|b| b.get(metric))),
    };
    let panels = [panel(Metric::BaseCamRot), panel(Metric::BaseCamTrans)];
    curves_svg(&panels, &key, width).map(Some)
}

/// The version of a sweep's `summary.json` layout
/// (`docs/schemas/sweep-summary.v1.schema.json`).
pub const SWEEP_SUMMARY_SCHEMA_VERSION: u32 = 1;

/// A sweep's `summary.json` (pretty JSON, `docs/schemas/sweep-summary.v1.schema.json`): its
/// name and every finished cell's record, in cell order, as `cells.jsonl` holds them.
pub fn sweep_summary_json(records: &[CellRecord], name: &str) -> Result<String, serde_json::Error> {
    serde_json::to_string_pretty(&serde_json::json!({
        "schema_version": SWEEP_SUMMARY_SCHEMA_VERSION,
        "sweep": name,
        "cells": records,
    }))
}

/// The Markdown report of a sweep's finished cells: per metric of the camera's unknown
/// (`T_base_cam`, eye-in-hand `T_ee_cam`; rotation deg,
/// translation mm) one table, a row per method and a column per cell (its axis values), of the
/// median over the cell's trials and its 95 % interval, with the cell's pixel sigma and Cramer-Rao bound (RMS) below.
/// Mean and p90, and every other metric, are in `cells.csv`. Titled with the sweep's `name`;
/// `plots` (file name, caption) are embedded under the title.
pub fn sweep_markdown(records: &[CellRecord], name: &str, plots: &[(&str, &str)]) -> String {
    let mut out = format!("# Sweep `{name}`\n\n");
    let Some(first) = records.first() else {
        out.push_str("No finished cells.\n");
        return out;
    };
    for (file, caption) in plots {
        let _ = writeln!(out, "![{caption}]({file})\n\n*{caption}*\n");
    }
    let label = |r: &CellRecord| {
        r.values
            .iter()
            .map(|v| {
                let key = v.key.rsplit('.').next().unwrap_or(&v.key);
                format!("{key} = {}", v.text())
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        out,
        "Sweep of {} over {} cells ({} trials per cell); medians over the trials, each with \
         its 95 % confidence interval in brackets (a seeded bootstrap over the trials).",
        first
            .values
            .iter()
            .map(|v| format!("`{}`", v.key))
            .collect::<Vec<_>>()
            .join(" x "),
        records.len(),
        first.trials
    );
    let methods: Vec<&str> = first.methods.iter().map(|c| c.method.as_str()).collect();
    for metric in [Metric::BaseCamRot, Metric::BaseCamTrans] {
        // One digit more than a run's tables: cells are compared with each other.
        let digits = metric.digits() + 1;
        let title = format!("{} ({})", metric.label(first.setup), metric.unit().symbol());
        let _ = writeln!(out, "\n### {title}, median over the trials\n");
        let _ = write!(out, "| method |");
        for r in records {
            let _ = write!(out, " {} |", label(r));
        }
        let _ = write!(out, "\n|---|");
        for _ in records {
            let _ = write!(out, "---:|");
        }
        out.push('\n');
        for m in &methods {
            let _ = write!(out, "| {m} |");
            for r in records {
                let value = r
                    .methods
                    .iter()
                    .find(|c| c.method == *m)
                    .and_then(|c| c.metric(metric, r.setup));
                match value {
                    Some(v) => {
                        let _ = write!(
                            out,
                            " {} |",
                            crate::median_text(v.median, v.median_ci95, digits)
                        );
                    }
                    None => out.push_str(" failed |"),
                }
            }
            out.push('\n');
        }
        type Bound = fn(&CellRecord) -> Option<CellBound>;
        let bounds: [(&str, Bound); 2] = [
            ("Cramer-Rao bound (RMS)", |r| r.cramer_rao),
            ("Cramer-Rao: implied median", |r| r.cramer_rao_median),
        ];
        for (row, bound) in bounds {
            let _ = write!(out, "| {row} |");
            for r in records {
                match bound(r).and_then(|b| b.get(metric)) {
                    Some(value) => {
                        let _ = write!(out, " {:.*} |", digits, value);
                    }
                    None => out.push_str(" - |"),
                }
            }
            out.push('\n');
        }
        let _ = write!(out, "| pixel sigma (px) |");
        for r in records {
            let _ = write!(out, " {:.4} |", r.pixel_sigma_px);
        }
        out.push('\n');
        if records.iter().any(|r| r.board_poses.is_some()) {
            let _ = write!(out, "| flipped board poses (ambiguous) |");
            for r in records {
                match r.board_poses {
                    Some(c) => {
                        let _ = write!(out, " {} of {} ({}) |", c.flipped, c.stations, c.ambiguous);
                    }
                    None => out.push_str(" - |"),
                }
            }
            out.push('\n');
        }
    }
    let failures: Vec<String> = records
        .iter()
        .flat_map(|r| {
            r.failures.iter().map(move |f| {
                format!(
                    "- {}: `{}` failed {} of {} trials; first: {}",
                    label(r),
                    f.method,
                    f.failed_trials,
                    r.trials,
                    f.first_error
                )
            })
        })
        .collect();
    if !failures.is_empty() {
        let _ = writeln!(out, "\n### Failures\n\n{}", failures.join("\n"));
    }
    out
}
