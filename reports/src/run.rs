//! Reports of a scenario run: `summary.json`, `trials.csv`, `report.md`, an SVG plot of every
//! trial's errors per method, and JUnit XML of the thresholds. Nothing here holds a timestamp,
//! host name or timing, so two runs of one scenario compare byte for byte.

use std::fmt::Write as _;

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{
    GroupStats, MethodSummary, PositioningTable, RunResult, SAMPLE_TRIALS, TrialResult,
};
use handeye_scenarios::sweep::{CellBound, CellRecord};
use plotters::coord::combinators::BindKeyPoints;
use plotters::prelude::*;

use crate::PlotError;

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
                .map(|m| Ok((m.name().to_string(), serde_json::to_value(s.metric(m))?)))
                .collect::<Result<_, serde_json::Error>>()?;
            Ok(json!({
                "method": s.method,
                "solved": s.solved,
                "failed": s.failed,
                "first_failure": s.first_failure,
                "rank_deficient_trials": s.rank_deficient_trials,
                "metrics": metrics,
            }))
        })
        .collect::<Result<_, serde_json::Error>>()?;
    let (seed_stations, spread_stations) = result.stations;
    let summary = json!({
        "schema_version": RUN_SUMMARY_SCHEMA_VERSION,
        "name": result.name,
        "description": result.description,
        "observer": result.observer.name(),
        "seed": result.seed,
        "trials": result.trials,
        "pixel_sigma_px": result.pixel_sigma_px,
        "measured_pixel_error_px": result.measured_pixel_error_px,
        "stations": {"seed": seed_stations, "spread": spread_stations},
        "cramer_rao": result.cramer_rao,
        "cramer_rao_median": result.cramer_rao_median,
        "passed": result.passed(),
        "methods": methods,
        "thresholds": result.thresholds,
        "table1": result.table1,
    });
    serde_json::to_string_pretty(&summary)
}

/// The header line of `trials.csv`.
pub fn trials_csv_header() -> String {
    format!(
        "trial,method,status,rank_deficient,stations_lost,pixel_error_px,{},message,stations_lost_why\n",
        Metric::ALL.map(Metric::name).join(",")
    )
}

/// The rows of `trials.csv` for one trial, one per method: status, every metric, the rank
/// flag, the failure message, and why the trial's lost stations were lost.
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
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{metrics},\"{}\",\"{}\"",
            t.trial,
            m.method,
            if m.error.is_some() { "error" } else { "ok" },
            m.rank_deficient,
            t.stations_lost,
            t.pixel_error_px
                .map_or(String::new(), |e| format!("{e:.6}")),
            m.error.as_deref().unwrap_or("").replace('"', "'"),
            t.stations_lost_why.join("; ").replace('"', "'")
        );
    }
    out
}

fn stat_cell(summary: &MethodSummary, metric: Metric) -> String {
    let digits = metric.digits();
    summary.metric(metric).map_or("-".into(), |s| {
        format!("{:.*} / {:.*}", digits, s.median, digits, s.p90)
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

/// The Markdown report: set-up, per-method medians and p90s of every metric, the bound, the
/// thresholds, the seed paper's Table 1 for trial 0, and notes.
pub fn markdown(result: &RunResult) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# {}\n", result.name);
    if !result.description.is_empty() {
        let _ = writeln!(out, "{}\n", result.description);
    }
    let _ = writeln!(
        out,
        "Observer `{}`, {} trials, seed {}; seed protocol {} stations, spread set {} stations. \
         Pixel sigma {:.4} px{}.\n",
        result.observer.name(),
        result.trials,
        result.seed,
        result.stations.0,
        result.stations.1,
        result.pixel_sigma_px,
        result
            .measured_pixel_error_px
            .map_or(String::new(), |m| format!(
                " (observed minus true image positions: {m:.4} px RMS per coordinate)"
            ))
    );
    let _ = writeln!(out, "## Errors (median / p90 over trials)\n");
    let _ = writeln!(
        out,
        "| method | solved | {} |",
        Metric::ALL.map(Metric::heading).join(" | ")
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
        let _ = writeln!(
            out,
            "| Cramer-Rao bound (RMS, spread stations) | | {:.4} | {:.3} | {:.4} | {:.3} | | | | |",
            b.base_cam_rot_deg,
            b.base_cam_trans_mm,
            b.flange_target_rot_deg,
            b.flange_target_trans_mm
        );
    }
    let _ = writeln!(out, "\n![errors per trial](errors.svg)\n");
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
        let _ = writeln!(
            out,
            "## Positioning test, Table 1 layout (trial 0)\n\nEq. (12): each test point \
             measured by the rig and mapped into the base by the calibration, against where the \
             robot reports it; one group per test station.\n"
        );
        for t in &result.table1 {
            table1(&mut out, t);
        }
    }
    let _ = writeln!(out, "## Notes\n");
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
    }
    out
}

/// Every trial's rotation and translation error of `T_base_cam` per method (one row per method
/// in its colour, log error axis; at most [`SAMPLE_TRIALS`] evenly spaced trials), with
/// the median marked and the Cramer-Rao bound drawn across (dashed: the median error it
/// implies, dotted: its RMS): two panels side by side.
pub fn errors_svg(result: &RunResult) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| PlotError(e.to_string()))?;
        let panels = root.split_evenly((1, 2));
        let names: Vec<&str> = result.summaries.iter().map(|s| s.method.as_str()).collect();
        for (panel, metric) in panels
            .iter()
            .zip([Metric::BaseCamRot, Metric::BaseCamTrans])
        {
            let title = format!("{} ({})", metric.label(), metric.unit().symbol());
            let bound = [
                result.cramer_rao_median.as_ref(),
                result.cramer_rao.as_ref(),
            ]
            .map(|b| b.and_then(|b| metric.bound(b)).filter(|v| *v > 0.0));
            let points: Vec<(usize, f64)> = result
                .samples
                .iter()
                .enumerate()
                .flat_map(|(i, sample)| {
                    sample.values[metric.index()]
                        .iter()
                        .filter(|v| **v > 0.0)
                        .map(move |v| (i, *v))
                })
                .collect();
            let values = points
                .iter()
                .map(|p| p.1)
                .chain(bound.iter().flatten().copied());
            let lo = values.clone().fold(f64::INFINITY, f64::min);
            let hi = values.fold(0.0, f64::max);
            let (lo, hi) = if lo.is_finite() && hi > lo {
                (lo / 1.5, hi * 1.5)
            } else {
                (1e-6, 1.0)
            };
            // Methods top to bottom on the vertical axis, errors on a log horizontal axis.
            let row = |i: usize| (names.len() - 1 - i) as f64;
            let mut chart = ChartBuilder::on(panel)
                .caption(title, ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(45)
                .y_label_area_size(110)
                .build_cartesian_2d(
                    (lo..hi)
                        .log_scale()
                        .with_key_points(crate::decade_ticks(lo, hi)),
                    -0.5f64..(names.len() as f64 - 0.5),
                )
                .map_err(|e| PlotError(e.to_string()))?;
            chart
                .configure_mesh()
                .y_labels(names.len())
                .y_label_formatter(&|y| {
                    let r = y.round();
                    if (y - r).abs() < 1e-6 && r >= 0.0 && (r as usize) < names.len() {
                        names[names.len() - 1 - r as usize].to_string()
                    } else {
                        String::new()
                    }
                })
                .y_label_style(("sans-serif", 12))
                .x_label_formatter(&|v| crate::tick(*v))
                .x_desc(if result.trials > SAMPLE_TRIALS {
                    "evenly spaced trials (dots), median of all (bar); Cramer-Rao: implied median (dashed), RMS (dotted)"
                } else {
                    "per trial (dots), median (bar); Cramer-Rao: implied median (dashed), RMS (dotted)"
                })
                .light_line_style(TRANSPARENT)
                .draw()
                .map_err(|e| PlotError(e.to_string()))?;
            chart
                .draw_series(points.iter().enumerate().map(|(j, &(i, v))| {
                    // Deterministic vertical jitter so points do not hide each other.
                    let dy = ((j * 7919) % 41) as f64 / 41.0 * 0.5 - 0.25;
                    let colour = crate::style::method_style(names[i]).colour;
                    Circle::new((v, row(i) + dy), 2, colour.mix(0.6).filled())
                }))
                .map_err(|e| PlotError(e.to_string()))?;
            for (value, (dash, gap)) in bound.iter().zip([(8, 5), (2, 4)]) {
                if let Some(v) = value {
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(*v, -0.5), (*v, names.len() as f64 - 0.5)],
                            dash,
                            gap,
                            BLACK.stroke_width(2),
                        ))
                        .map_err(|e| PlotError(e.to_string()))?;
                }
            }
            for (i, s) in result.summaries.iter().enumerate() {
                if let Some(m) = s.metric(metric).filter(|m| m.median > 0.0) {
                    chart
                        .draw_series(LineSeries::new(
                            [(m.median, row(i) - 0.35), (m.median, row(i) + 0.35)],
                            BLACK.stroke_width(3),
                        ))
                        .map_err(|e| PlotError(e.to_string()))?;
                }
            }
        }
        root.present().map_err(|e| PlotError(e.to_string()))?;
    }
    Ok(svg)
}

/// JUnit XML: one test suite per scenario, one test case per threshold (named
/// `method metric statistic <= limit`), failing with the measured value.
pub fn junit(results: &[RunResult]) -> Result<String, quick_junit::SerializeError> {
    use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
    let mut report = Report::new("handeye");
    for r in results {
        let mut suite = TestSuite::new(r.name.clone());
        for t in &r.thresholds {
            let name = format!("{} {} {} <= {}", t.method, t.metric, t.statistic, t.limit);
            let status = if t.passed {
                TestCaseStatus::success()
            } else {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
                s.set_message(format!(
                    "{} {} {} = {} exceeds {}",
                    t.method,
                    t.metric,
                    t.statistic,
                    t.value
                        .map_or("none (no trial produced it)".into(), |v| format!("{v:.6}")),
                    t.limit
                ));
                s
            };
            suite.add_test_case(TestCase::new(name, status));
        }
        report.add_test_suite(suite);
    }
    report.to_string()
}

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

/// Median `T_base_cam` errors per method against the sweep's one axis (`SweepAxis::Value`; a
/// vector's length for vector values) or
/// the cells' pixel sigma, with the Cramer-Rao bound: the plot of a sweep's `cells.csv`.
/// `None` when the sweep has more than one axis, the value is not numeric, or (for
/// `PixelSigma`) the pixel sigma is the same in every cell.
pub fn sweep_svg(records: &[CellRecord], axis: SweepAxis) -> Result<Option<String>, PlotError> {
    use crate::{Panel, curves_svg};
    let Some(first) = records.first() else {
        return Ok(None);
    };
    if first.values.len() != 1 {
        return Ok(None);
    }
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
    let bound_points = |bound: &dyn Fn(&CellRecord) -> Option<f64>| {
        records
            .iter()
            .zip(&x)
            .filter_map(|(r, x)| bound(r).map(|b| (*x, b)))
            .collect::<Vec<_>>()
    };
    let panel = |metric: Metric| Panel {
        title: metric.label(),
        axis: metric.unit().median_axis(),
        series: methods
            .iter()
            .map(|m| {
                let points = records
                    .iter()
                    .zip(&x)
                    .filter_map(|(r, x)| {
                        let cell = r.methods.iter().find(|c| &c.method == m)?;
                        cell.metric(metric).map(|v| (*x, v.median))
                    })
                    .collect();
                (m.clone(), points)
            })
            .collect(),
        bound: bound_points(&|r| r.cramer_rao.and_then(|b| b.get(metric))),
        bound_median: bound_points(&|r| r.cramer_rao_median.and_then(|b| b.get(metric))),
    };
    let panels = [panel(Metric::BaseCamRot), panel(Metric::BaseCamTrans)];
    curves_svg(&panels, &key).map(Some)
}

/// The positioning test (eq. 12) of trial 0 as histograms, one panel per method: the distances
/// of every test point at the calibration orientation and at varied orientations (mm), each
/// over 24 bins up to the 99th percentile of both, larger distances in an open overflow bar
/// right of the axis with their count written above. `None`
/// when the scenario has no test points.
pub fn positioning_histogram_svg(result: &RunResult) -> Result<Option<String>, PlotError> {
    let tables: Vec<&PositioningTable> = result
        .table1
        .iter()
        .filter(|t| !t.calibration_orientation_mm.is_empty() || !t.varied_orientation_mm.is_empty())
        .collect();
    if tables.is_empty() {
        return Ok(None);
    }
    const BINS: usize = 24;
    let cols = tables.len().min(4);
    let rows = tables.len().div_ceil(cols);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (330 * cols as u32, 40 + 260 * rows as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| PlotError(e.to_string()))?;
        let (title, body) = root.split_vertically(40);
        title
            .draw_text(
                "positioning test of trial 0: distance of each test point (mm); blue at the \
                 calibration orientation, orange at varied orientations",
                &("sans-serif", 15).into_font().color(&BLACK),
                (12, 12),
            )
            .map_err(|e| PlotError(e.to_string()))?;
        let panels = body.split_evenly((rows, cols));
        let fixed_colour = RGBColor(31, 119, 180);
        let varied_colour = RGBColor(255, 127, 14);
        for (panel, table) in panels.iter().zip(&tables) {
            let mut all: Vec<f64> = table
                .calibration_orientation_mm
                .iter()
                .chain(&table.varied_orientation_mm)
                .copied()
                .filter(|d| d.is_finite())
                .collect();
            all.sort_by(f64::total_cmp);
            let top = all
                .get(((all.len() as f64 * 0.99) as usize).min(all.len().saturating_sub(1)))
                .copied()
                .unwrap_or(1.0)
                .max(1e-6);
            let width = top / BINS as f64;
            // Distances beyond the 99th percentile go to an overflow bin right of the axis's
            // end, drawn open and labelled, so that it is not read as the last bin.
            let histogram = |d: &[f64]| {
                let mut counts = [0usize; BINS + 1];
                for &v in d.iter().filter(|v| v.is_finite()) {
                    counts[((v / width) as usize).min(BINS)] += 1;
                }
                counts
            };
            let (fixed, varied) = (
                histogram(&table.calibration_orientation_mm),
                histogram(&table.varied_orientation_mm),
            );
            let peak = fixed
                .iter()
                .chain(&varied)
                .copied()
                .max()
                .unwrap_or(1)
                .max(1);
            let mean = |g: &Option<GroupStats>| {
                g.as_ref()
                    .map_or("-".into(), |g| format!("{:.3}", g.mean_mm))
            };
            let caption = format!(
                "{}: mean {} / {} mm",
                table.method,
                mean(&table.calibration_orientation_all),
                mean(&table.varied_orientation_all)
            );
            let mut chart = ChartBuilder::on(panel)
                .caption(caption, ("sans-serif", 13))
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(44)
                .build_cartesian_2d(0.0..top + 2.0 * width, 0.0..peak as f64 * 1.2)
                .map_err(|e| PlotError(e.to_string()))?;
            chart
                .configure_mesh()
                .x_labels(5)
                .y_labels(4)
                .x_label_formatter(&|v| format!("{v:.2}"))
                .y_label_formatter(&|v| format!("{v:.0}"))
                .x_desc("distance (mm)")
                .y_desc("points")
                .light_line_style(BLACK.mix(0.03))
                .draw()
                .map_err(|e| PlotError(e.to_string()))?;
            for (counts, colour) in [(fixed, fixed_colour), (varied, varied_colour)] {
                chart
                    .draw_series(
                        counts[..BINS]
                            .iter()
                            .enumerate()
                            .filter(|(_, c)| **c > 0)
                            .map(|(i, &c)| {
                                Rectangle::new(
                                    [(i as f64 * width, 0.0), ((i + 1) as f64 * width, c as f64)],
                                    colour.mix(0.55).filled(),
                                )
                            }),
                    )
                    .map_err(|e| PlotError(e.to_string()))?;
                if counts[BINS] > 0 {
                    let (x0, x1) = (top + 0.4 * width, top + 1.6 * width);
                    chart
                        .draw_series([Rectangle::new(
                            [(x0, 0.0), (x1, counts[BINS] as f64)],
                            colour.stroke_width(2),
                        )])
                        .map_err(|e| PlotError(e.to_string()))?;
                }
            }
            let overflow = fixed[BINS] + varied[BINS];
            if overflow > 0 {
                chart
                    .draw_series([Text::new(
                        format!("{overflow} > {top:.2}"),
                        (top - 3.0 * width, peak as f64 * 1.15),
                        ("sans-serif", 11).into_font(),
                    )])
                    .map_err(|e| PlotError(e.to_string()))?;
            }
        }
        root.present().map_err(|e| PlotError(e.to_string()))?;
    }
    Ok(Some(svg))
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

/// The Markdown report of a sweep's finished cells: per metric of `T_base_cam` (rotation deg,
/// translation mm) one table, a row per method and a column per cell (its axis values), of the
/// median over the cell's trials, with the cell's pixel sigma and Cramer-Rao bound (RMS) below.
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
        "Sweep of {} over {} cells ({} trials per cell); medians over the trials.",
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
        let title = format!("{} ({})", metric.label(), metric.unit().symbol());
        let _ = writeln!(out, "\n### Median {title}\n");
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
                    .and_then(|c| c.metric(metric));
                match value {
                    Some(v) => {
                        let _ = write!(out, " {:.*} |", digits, v.median);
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
