//! Reports of study results: a Markdown report, a CSV of every summary cell, a CSV of every
//! trial, and an SVG plot of error against pixel noise with the Cramer-Rao bound; and of
//! scenario runs ([`run`]).
//!
//! Output is deterministic: fixed float precision, rows in the study's order, no timestamps or
//! host names, so two runs of the same study diff cleanly.
#![deny(missing_docs)]

pub mod run;

use std::fmt::Write as _;

use handeye_scenarios::stats::Summary;
use handeye_scenarios::study::{CellSummary, StudyResult};
use handeye_solver::Method;
use handeye_solver::refine::SolutionSigma;
use plotters::prelude::*;

/// One reported error metric of `base_from_cam`: how to read it from a summary cell and from
/// the Cramer-Rao bound.
struct Metric {
    title: &'static str,
    axis: &'static str,
    digits: usize,
    cell: fn(&CellSummary) -> &Option<Summary>,
    bound: fn(&SolutionSigma) -> f64,
}

const METRICS: [Metric; 2] = [
    Metric {
        title: "rotation error of base_from_cam",
        axis: "median error (deg)",
        digits: 5,
        cell: |c| &c.base_cam_rot_deg,
        bound: |b| b.base_cam_rot_deg,
    },
    Metric {
        title: "translation error of base_from_cam",
        axis: "median error (mm)",
        digits: 4,
        cell: |c| &c.base_cam_trans_mm,
        bound: |b| b.base_cam_trans_mm,
    },
];

/// A plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the plot: {0}")]
pub struct PlotError(String);

fn fmt_opt(s: &Option<Summary>, pick: fn(&Summary) -> f64, digits: usize) -> String {
    s.as_ref()
        .map(|s| format!("{:.*}", digits, pick(s)))
        .unwrap_or_else(|| "-".into())
}

/// The Markdown report: the set-up, one table of median errors per method and noise level next
/// to the Cramer-Rao bound, and the notes a reader needs (failures, rank deficiency).
pub fn markdown(result: &StudyResult) -> String {
    let study = &result.study;
    let mut out = String::new();
    let _ = writeln!(out, "# {}\n", study.name);
    let _ = writeln!(
        out,
        "Analytic observer (exact projection + Gaussian pixel noise, exact robot) on the seed's \
         reference rig: f = {:.0} px, c1 = {:.0}, c2 = {:.0}, c_y = {:.0}, baseline {:.0} mm, \
         {} board points, {} stations. {} trials per noise level, seed {}.\n",
        study.setup.rig.focal_px,
        study.setup.rig.left_cx_px,
        study.setup.rig.right_cx_px,
        study.setup.rig.cy_px,
        study.setup.rig.baseline_m * 1e3,
        study.setup.board.points.len(),
        study.setup.base_from_flange.len(),
        study.trials,
        study.seed
    );
    for metric in &METRICS {
        let _ = writeln!(out, "## {}, {}\n", metric.title, metric.axis);
        let _ = write!(out, "| method |");
        for s in &study.pixel_sigmas_px {
            let _ = write!(out, " {s:.2} px |");
        }
        let _ = writeln!(out);
        let _ = writeln!(out, "|---|{}", "---:|".repeat(study.pixel_sigmas_px.len()));
        for &method in &study.methods {
            let _ = write!(out, "| {method} |");
            for cell in result.cells.iter().filter(|c| c.method == method) {
                let _ = write!(
                    out,
                    " {} |",
                    fmt_opt((metric.cell)(cell), |s| s.median, metric.digits)
                );
            }
            let _ = writeln!(out);
        }
        let _ = write!(out, "| Cramer-Rao bound (RMS) |");
        for b in &result.bounds {
            let _ = write!(out, " {:.*} |", metric.digits, (metric.bound)(b));
        }
        let _ = writeln!(out, "\n");
    }
    let _ = writeln!(out, "## Notes\n");
    if result
        .cells
        .iter()
        .any(|c| c.method == Method::XiePeng && c.rank_deficient)
    {
        let _ = writeln!(
            out,
            "- `xie-peng` (literal): eq. (11) is rank deficient with a single rotation; the row \
             shows its minimum-norm solution, whose translation error does not shrink with the \
             noise."
        );
    }
    for cell in result.cells.iter().filter(|c| c.failed > 0) {
        let _ = writeln!(
            out,
            "- `{}` at {:.2} px failed {} of {} trials: {}",
            cell.method,
            cell.pixel_sigma_px,
            cell.failed,
            cell.failed + cell.solved,
            cell.first_failure.as_deref().unwrap_or("")
        );
    }
    let _ = writeln!(out, "\n![error against pixel noise](pixel-noise.svg)");
    out
}

/// One row per method and noise level: counts and the median, mean, p90 and max of both errors,
/// and the bound.
pub fn cells_csv(result: &StudyResult) -> String {
    let mut out = String::from(
        "method,pixel_sigma_px,solved,failed,rank_deficient,rot_median_deg,rot_mean_deg,\
         rot_p90_deg,rot_max_deg,trans_median_mm,trans_mean_mm,trans_p90_mm,trans_max_mm,\
         crb_rot_deg,crb_trans_mm\n",
    );
    // Cells come noise level by noise level, one per method.
    let per_level = result.study.methods.len().max(1);
    for ((cells, bound), sigma) in result
        .cells
        .chunks(per_level)
        .zip(&result.bounds)
        .zip(&result.study.pixel_sigmas_px)
    {
        for cell in cells {
            let stats = |s: &Option<Summary>| {
                [
                    fmt_opt(s, |s| s.median, 6),
                    fmt_opt(s, |s| s.mean, 6),
                    fmt_opt(s, |s| s.p90, 6),
                    fmt_opt(s, |s| s.max, 6),
                ]
                .join(",")
            };
            let _ = writeln!(
                out,
                "{},{:.3},{},{},{},{},{},{:.6},{:.6}",
                cell.method,
                sigma,
                cell.solved,
                cell.failed,
                cell.rank_deficient,
                stats(&cell.base_cam_rot_deg),
                stats(&cell.base_cam_trans_mm),
                bound.base_cam_rot_deg,
                bound.base_cam_trans_mm
            );
        }
    }
    out
}

/// One row per trial and method: the four errors, or the failure message.
pub fn trials_csv(result: &StudyResult) -> String {
    let mut out = String::from(
        "pixel_sigma_px,trial,method,status,base_cam_rot_deg,base_cam_trans_mm,\
         flange_target_rot_deg,flange_target_trans_mm,message\n",
    );
    for o in &result.outcomes {
        let sigma = result.study.pixel_sigmas_px[o.sigma_index];
        match &o.result {
            Ok(e) => {
                let _ = writeln!(
                    out,
                    "{sigma:.3},{},{},ok,{:.9},{:.9},{:.9},{:.9},",
                    o.trial,
                    o.method,
                    e.base_cam_rot_deg,
                    e.base_cam_trans_mm,
                    e.flange_target_rot_deg,
                    e.flange_target_trans_mm
                );
            }
            Err(msg) => {
                let _ = writeln!(
                    out,
                    "{sigma:.3},{},{},error,,,,,\"{}\"",
                    o.trial,
                    o.method,
                    msg.replace('"', "'")
                );
            }
        }
    }
    out
}

/// Two log-log panels, rotation (deg) and translation (mm) error of `base_from_cam` against the
/// pixel noise: the median of each method and the Cramer-Rao bound (dashed).
pub fn pixel_noise_svg(result: &StudyResult) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| PlotError(e.to_string()))?;
        let panels = root.split_evenly((1, 2));
        let sigmas = &result.study.pixel_sigmas_px;
        let (x_lo, x_hi) = (
            sigmas.iter().copied().fold(f64::INFINITY, f64::min) * 0.8,
            sigmas.iter().copied().fold(0.0, f64::max) * 1.25,
        );
        for (panel, metric) in panels.iter().zip(&METRICS) {
            let pick = |c: &CellSummary| (metric.cell)(c).map(|s| s.median);
            let crb = metric.bound;
            let values: Vec<f64> = result
                .cells
                .iter()
                .filter_map(&pick)
                .chain(result.bounds.iter().map(crb))
                .filter(|v| *v > 0.0)
                .collect();
            let y_lo = values.iter().copied().fold(f64::INFINITY, f64::min) * 0.6;
            // Headroom above the data for the legend.
            let y_hi = values.iter().copied().fold(0.0, f64::max) * 40.0;
            let mut chart = ChartBuilder::on(panel)
                .caption(metric.title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d((x_lo..x_hi).log_scale(), (y_lo..y_hi).log_scale())
                .map_err(|e| PlotError(e.to_string()))?;
            chart
                .configure_mesh()
                .x_labels(8)
                .y_labels(8)
                .x_label_formatter(&|v| format!("{v:.2}"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .light_line_style(BLACK.mix(0.04))
                .x_desc("pixel noise sigma (px)")
                .y_desc(metric.axis)
                .draw()
                .map_err(|e| PlotError(e.to_string()))?;
            for (i, &method) in result.study.methods.iter().enumerate() {
                let points: Vec<(f64, f64)> = result
                    .cells
                    .iter()
                    .filter(|c| c.method == method)
                    .filter_map(|c| pick(c).map(|v| (c.pixel_sigma_px, v)))
                    .filter(|(_, v)| *v > 0.0)
                    .collect();
                if points.is_empty() {
                    continue;
                }
                let color = Palette99::pick(i).to_rgba();
                chart
                    .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                    .map_err(|e| PlotError(e.to_string()))?
                    .label(method.name())
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 18, y)], color.stroke_width(2))
                    });
                chart
                    .draw_series(points.iter().map(|p| Circle::new(*p, 3, color.filled())))
                    .map_err(|e| PlotError(e.to_string()))?;
            }
            let bound: Vec<(f64, f64)> = sigmas
                .iter()
                .zip(&result.bounds)
                .map(|(s, b)| (*s, crb(b)))
                .collect();
            chart
                .draw_series(DashedLineSeries::new(bound, 6, 4, BLACK.stroke_width(2)))
                .map_err(|e| PlotError(e.to_string()))?
                .label("Cramer-Rao bound (RMS)")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK.stroke_width(2)));
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(|e| PlotError(e.to_string()))?;
        }
        root.present().map_err(|e| PlotError(e.to_string()))?;
    }
    Ok(svg)
}
