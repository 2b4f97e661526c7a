//! Reports of a sweep's finished cells: `cells.csv`, `summary.json`, the Markdown report and
//! the plot of median errors against the swept value.

mod cells_csv;

pub use cells_csv::cells_csv;

use std::fmt::Write as _;

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{CovarianceSource, UncertaintyRecord};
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
        SweepAxis::Value => value_axis(records),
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

/// The first axis's label and each cell's value of it as a number (a vector's length for
/// vector values; `None` where not numeric).
fn value_axis(records: &[CellRecord]) -> (String, Vec<Option<f64>>) {
    let Some(first) = records.first() else {
        return (String::new(), Vec::new());
    };
    let label = crate::style::axis_label(&first.values[0].key);
    if first.values[0].value.is_array() {
        (
            format!("|{label}|, length of the swept vector"),
            records
                .iter()
                .map(|r| r.values[0].vector_length())
                .collect(),
        )
    } else {
        (
            label,
            records.iter().map(|r| r.values[0].number()).collect(),
        )
    }
}

/// The 95 % coverage of each method's stated covariances (its own, or the bootstrap's) per
/// uncertainty block against the sweep's one numeric axis (a vector's length for vector
/// values), the dashed line at 0.95 where honest covariances lie: where a model error makes
/// them optimistic. `None` when no method stated one, the sweep has more than one axis or the
/// value is not numeric. Laid out for `width` where given.
pub fn sweep_coverage_svg(
    records: &[CellRecord],
    width: Option<FigureWidth>,
) -> Result<Option<String>, PlotError> {
    use crate::coverage::{CoverageCurves, CoverageFigure, coverage_panels_svg};
    use handeye_scenarios::runner::UNCERTAINTY_BLOCKS;
    let Some(first) = records.first() else {
        return Ok(None);
    };
    if first.values.len() != 1 {
        return Ok(None);
    }
    let (x_desc, x) = value_axis(records);
    let Some(x) = x.into_iter().collect::<Option<Vec<f64>>>() else {
        return Ok(None);
    };
    let methods: Vec<&str> = first.methods.iter().map(|c| c.method.as_str()).collect();
    let blocks = UNCERTAINTY_BLOCKS.map(|m| m.name(first.setup));
    let curves: Vec<CoverageCurves> = methods
        .iter()
        .filter_map(|&m| {
            let stated: Vec<(f64, &UncertaintyRecord)> = records
                .iter()
                .zip(&x)
                .filter_map(|(r, &x)| {
                    let cell = r.methods.iter().find(|c| c.method == m)?;
                    cell.uncertainty.as_ref().map(|u| (x, u))
                })
                .collect();
            let bootstrap = stated.first()?.1.covariance == CovarianceSource::Bootstrap;
            Some(CoverageCurves {
                method: m.to_string(),
                label: format!("{m}{}", if bootstrap { " (bootstrap)" } else { "" }),
                points: blocks.map(|block| {
                    stated
                        .iter()
                        .filter_map(|(x, u)| u.blocks.get(block).map(|c| (*x, c.coverage_95)))
                        .collect()
                }),
            })
        })
        .collect();
    if curves.is_empty() {
        return Ok(None);
    }
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    // The axis spans the data: a twentieth of the span beyond each end, and for one level half
    // of the value either side (half a unit about zero).
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else if lo != 0.0 {
        0.5 * lo.abs()
    } else {
        0.5
    };
    let x_range = (lo - pad, hi + pad);
    let trials = records.iter().map(|r| r.trials).min().unwrap_or(0);
    let figure = CoverageFigure {
        methods: &methods,
        titles: UNCERTAINTY_BLOCKS.map(|m| m.label(first.setup)),
        x_desc: &x_desc,
        x_range,
        y_desc: "95 % coverage",
        reference: [(x_range.0, 0.95), (x_range.1, 0.95)],
        band: coverage_band(trials),
        curves,
    };
    coverage_panels_svg(&figure, width).map(Some)
}

/// The binomial 95 % band of the coverage that honest 95 % regions give over `trials` trials:
/// `0.95 +- 1.96 sqrt(0.95 * 0.05 / trials)`, within [0, 1]; `None` without trials.
pub fn coverage_band(trials: usize) -> Option<[f64; 2]> {
    (trials > 0).then(|| {
        let half = 1.96 * (0.95 * 0.05 / trials as f64).sqrt();
        [(0.95 - half).max(0.0), (0.95 + half).min(1.0)]
    })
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
        cell_columns(&mut out, &["method"], records, &label);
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
        if records.iter().any(|r| r.measured_pixel_error_px.is_some()) {
            let _ = write!(out, "| measured pixel error, RMS (px) |");
            for r in records {
                match r.measured_pixel_error_px {
                    Some(e) => {
                        let _ = write!(out, " {e:.4} |");
                    }
                    None => out.push_str(" - |"),
                }
            }
            out.push('\n');
        }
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
    coverage_table(&mut out, records, &methods, &label);
    quality_table(&mut out, records, &methods, &label);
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

/// The sweep report's table of stated uncertainty: per method that stated a covariance in some
/// cell and per block, each cell's 95 % coverage with its verdict where not honest.
fn coverage_table(
    out: &mut String,
    records: &[CellRecord],
    methods: &[&str],
    label: &dyn Fn(&CellRecord) -> String,
) {
    use handeye_scenarios::runner::{Honesty, UNCERTAINTY_BLOCKS};
    fn stated<'a>(r: &'a CellRecord, m: &str) -> Option<&'a UncertaintyRecord> {
        r.methods
            .iter()
            .find(|c| c.method == m)
            .and_then(|c| c.uncertainty.as_ref())
    }
    let stating: Vec<&str> = methods
        .iter()
        .copied()
        .filter(|m| records.iter().any(|r| stated(r, m).is_some()))
        .collect();
    let Some(first) = records.first() else {
        return;
    };
    if stating.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "\n### Stated uncertainty: 95 % coverage\n\nThe fraction of each cell's trials whose \
         true error lay inside the method's stated 95 % region (per block, by its normalised \
         error squared: chi-square(3) for the method's own covariance, Hotelling's T-squared \
         of its draws for the bootstrap's); marked optimistic or pessimistic where \
         more than three binomial standard deviations from 0.95. The covariance is the method's \
         own, or the parametric bootstrap's (`[evaluation] bootstrap`).\n"
    );
    cell_columns(out, &["method", "unknown"], records, label);
    for m in stating {
        for metric in UNCERTAINTY_BLOCKS {
            let _ = write!(out, "| {m} | {} |", metric.label(first.setup));
            for r in records {
                let block = stated(r, m).and_then(|u| u.blocks.get(metric.name(r.setup)));
                match block {
                    Some(b) => {
                        let verdict = match b.honesty {
                            Some(h @ (Honesty::Optimistic | Honesty::Pessimistic)) => {
                                format!(" {}", h.name())
                            }
                            _ => String::new(),
                        };
                        let _ = write!(out, " {:.3}{verdict} |", b.coverage_95);
                    }
                    None => out.push_str(" - |"),
                }
            }
            out.push('\n');
        }
    }
}

/// The sweep report's table of quality figures: per method and figure some cell had, each
/// cell's rank correlation of the figure with the camera's true rotation and position errors.
fn quality_table(
    out: &mut String,
    records: &[CellRecord],
    methods: &[&str],
    label: &dyn Fn(&CellRecord) -> String,
) {
    let figures = cells_csv::quality_figures(records);
    let Some(first) = records.first() else {
        return;
    };
    if figures.is_empty() {
        return;
    }
    let camera = [Metric::BaseCamRot, Metric::BaseCamTrans].map(|m| m.name(first.setup));
    let _ = writeln!(
        out,
        "\n### Quality figures: rank correlation with the true errors\n\nSpearman's rho of each \
         figure a user can compute without ground truth with the true error of the camera's \
         rotation / position over each cell's trials (1: it orders the trials as their errors \
         do, 0: not at all).\n"
    );
    cell_columns(out, &["method", "figure"], records, label);
    let rho = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    for m in methods {
        for figure in &figures {
            let cells: Vec<Option<&handeye_scenarios::runner::QualityRecord>> = records
                .iter()
                .map(|r| {
                    let cell = r.methods.iter().find(|c| c.method == *m)?;
                    cell.quality.iter().find(|q| q.figure == *figure)
                })
                .collect();
            if cells.iter().all(Option::is_none) {
                continue;
            }
            let _ = write!(out, "| {m} | `{figure}` |");
            for q in cells {
                match q {
                    Some(q) => {
                        let [rot, trans] =
                            camera.map(|c| rho(q.rank_correlation.get(c).copied().flatten()));
                        let _ = write!(out, " {rot} / {trans} |");
                    }
                    None => out.push_str(" - |"),
                }
            }
            out.push('\n');
        }
    }
}

/// A table's header: the leading columns, then a right-aligned column per cell (its label).
fn cell_columns(
    out: &mut String,
    lead: &[&str],
    records: &[CellRecord],
    label: &dyn Fn(&CellRecord) -> String,
) {
    let _ = write!(out, "| {} |", lead.join(" | "));
    for r in records {
        let _ = write!(out, " {} |", label(r));
    }
    let _ = write!(out, "\n|{}", "---|".repeat(lead.len()));
    for _ in records {
        let _ = write!(out, "---:|");
    }
    out.push('\n');
}
