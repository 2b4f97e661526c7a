//! Reports of study results: a Markdown report, a CSV of every summary cell, a CSV of every
//! trial, and an SVG plot of error against pixel noise with the Cramer-Rao bound; and of
//! scenario runs ([`run`]).
//!
//! Output is deterministic: fixed float precision, rows in the study's order, no timestamps or
//! host names, so two runs of the same study diff cleanly.
#![deny(missing_docs)]

pub mod png;
pub mod run;
pub mod style;

use std::fmt::Write as _;

use handeye_scenarios::stats::Summary;
use handeye_scenarios::study::{CellSummary, StudyResult};
use handeye_solver::Method;
use handeye_solver::refine::SolutionSigma;
use plotters::coord::combinators::BindKeyPoints;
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

/// A log-axis tick label: three significant digits without trailing zeros, scientific below
/// 0.001 and from 10^5.
pub(crate) fn tick(v: f64) -> String {
    if !(v > 0.0) {
        return format!("{v}");
    }
    let exponent = v.log10().floor();
    if !(-3.0..5.0).contains(&exponent) {
        return format!("{v:.1e}");
    }
    let decimals = (2.0 - exponent).max(0.0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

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
    let panels: Vec<Panel> = METRICS
        .iter()
        .map(|metric| Panel {
            title: metric.title,
            axis: metric.axis,
            series: result
                .study
                .methods
                .iter()
                .map(|&method| {
                    let points = result
                        .cells
                        .iter()
                        .filter(|c| c.method == method)
                        .filter_map(|c| (metric.cell)(c).map(|s| (c.pixel_sigma_px, s.median)))
                        .collect();
                    (method.name().to_string(), points)
                })
                .collect(),
            bound: result
                .study
                .pixel_sigmas_px
                .iter()
                .zip(&result.bounds)
                .map(|(s, b)| (*s, (metric.bound)(b)))
                .collect(),
            bound_median: Vec::new(),
        })
        .collect();
    curves_svg(&panels, "pixel noise sigma (px)")
}

/// Ticks of a log x axis: the swept values themselves (at most 12, spread evenly).
fn x_ticks(points: &[(f64, f64)]) -> Vec<f64> {
    let mut x: Vec<f64> = points.iter().map(|p| p.0).collect();
    x.sort_by(f64::total_cmp);
    x.dedup();
    let step = x.len().div_ceil(12).max(1);
    x.into_iter().step_by(step).collect()
}

/// Ticks of a log axis at 1, 2 and 5 times each power of ten in `[lo, hi]`, thinned to the
/// powers of ten when that makes more than 12.
pub(crate) fn decade_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let all: Vec<f64> = (first..=last)
        .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
        .filter(|v| (lo..=hi).contains(v))
        .collect();
    if all.len() > 12 {
        all.into_iter()
            .filter(|v| (v.log10() - v.log10().round()).abs() < 1e-9)
            .collect()
    } else {
        all
    }
}

/// One panel of [`curves_svg`]: per method a curve of (x, median error), and the bound.
pub struct Panel {
    /// Title above the panel.
    pub title: &'static str,
    /// Label of the error axis, with its unit.
    pub axis: &'static str,
    /// Per method: its name and its points.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
    /// The Cramer-Rao bound as an RMS error (dotted), if any.
    pub bound: Vec<(f64, f64)>,
    /// The median error the bound implies (dashed): what a method's median curve is to be
    /// compared with; empty where it is not known.
    pub bound_median: Vec<(f64, f64)>,
}

/// Width of the legend column right of the panels, pixels.
const LEGEND_WIDTH: u32 = 250;

/// Median-error curves against a swept value, one panel per entry of `panels` side by side, log
/// axes fitted to the data, every method in its own style ([`style::method_style`]), the bound's
/// implied median dashed and its RMS dotted, one legend right of the panels. Points with a
/// non-positive coordinate are left out.
pub fn curves_svg(panels: &[Panel], x_desc: &str) -> Result<String, PlotError> {
    let positive = |p: &&(f64, f64)| p.0 > 0.0 && p.1 > 0.0;
    let err = |e: &dyn std::fmt::Display| PlotError(e.to_string());
    let mut svg = String::new();
    {
        let width = 560 * panels.len().max(1) as u32 + LEGEND_WIDTH;
        let root = SVGBackend::with_string(&mut svg, (width, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (plots, legend) = root.split_horizontally(width - LEGEND_WIDTH);
        let areas = plots.split_evenly((1, panels.len().max(1)));
        for (area, panel) in areas.iter().zip(panels) {
            let all: Vec<(f64, f64)> = panel
                .series
                .iter()
                .flat_map(|(_, s)| s.iter())
                .chain(&panel.bound)
                .chain(&panel.bound_median)
                .filter(positive)
                .copied()
                .collect();
            if all.is_empty() {
                continue;
            }
            let x_lo = all.iter().map(|p| p.0).fold(f64::INFINITY, f64::min) * 0.85;
            let x_hi = all.iter().map(|p| p.0).fold(0.0, f64::max) * 1.15;
            let y_lo = all.iter().map(|p| p.1).fold(f64::INFINITY, f64::min) / 1.3;
            let y_hi = all.iter().map(|p| p.1).fold(0.0, f64::max) * 1.3;
            let mut chart = ChartBuilder::on(area)
                .caption(panel.title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(50)
                .y_label_area_size(75)
                .build_cartesian_2d(
                    (x_lo..x_hi).log_scale().with_key_points(x_ticks(&all)),
                    (y_lo..y_hi)
                        .log_scale()
                        .with_key_points(decade_ticks(y_lo, y_hi)),
                )
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_labels(8)
                .y_labels(8)
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .label_style(("sans-serif", 14))
                .light_line_style(TRANSPARENT)
                .bold_line_style(BLACK.mix(0.12))
                .x_desc(x_desc)
                .y_desc(panel.axis)
                .draw()
                .map_err(|e| err(&e))?;
            for (name, series) in &panel.series {
                let points: Vec<(f64, f64)> = series.iter().filter(positive).copied().collect();
                if points.is_empty() {
                    continue;
                }
                let look = style::method_style(name);
                let line = look.colour.stroke_width(2);
                match look.dash {
                    Some((dash, gap)) => chart
                        .draw_series(DashedLineSeries::new(points.clone(), dash, gap, line))
                        .map(drop),
                    None => chart
                        .draw_series(LineSeries::new(points.clone(), line))
                        .map(drop),
                }
                .map_err(|e| err(&e))?;
                for &p in &points {
                    look.draw_marker(chart.plotting_area(), p, 8)
                        .map_err(|e| err(&e))?;
                }
            }
            for (points, dash) in [(&panel.bound_median, (8, 5)), (&panel.bound, (2, 4))] {
                let points: Vec<(f64, f64)> = points.iter().filter(positive).copied().collect();
                if !points.is_empty() {
                    chart
                        .draw_series(DashedLineSeries::new(
                            points,
                            dash.0,
                            dash.1,
                            BLACK.stroke_width(2),
                        ))
                        .map_err(|e| err(&e))?;
                }
            }
        }
        // The legend, once for all panels, outside the data.
        let names: Vec<&str> = panels
            .first()
            .map(|p| p.series.iter().map(|(n, _)| n.as_str()).collect())
            .unwrap_or_default();
        let font = ("sans-serif", 14).into_font().color(&BLACK);
        let mut y = 60;
        for name in &names {
            style::method_style(name)
                .draw_legend_sample(&legend, (14, y), 34)
                .map_err(|e| err(&e))?;
            legend
                .draw_text(name, &font, (58, y - 8))
                .map_err(|e| err(&e))?;
            y += 24;
        }
        let bounds = [
            (
                panels.iter().any(|p| !p.bound_median.is_empty()),
                (8, 5),
                "Cramer-Rao: implied median",
            ),
            (
                panels.iter().any(|p| !p.bound.is_empty()),
                (2, 4),
                "Cramer-Rao bound (RMS)",
            ),
        ];
        for (shown, (dash, gap), label) in bounds {
            if shown {
                legend
                    .draw(&plotters::element::DashedPathElement::new(
                        vec![(14, y), (48, y)],
                        dash,
                        gap,
                        BLACK.stroke_width(2),
                    ))
                    .map_err(|e| err(&e))?;
                legend
                    .draw_text(label, &font, (58, y - 8))
                    .map_err(|e| err(&e))?;
                y += 24;
            }
        }
        legend
            .draw_text("curves: medians over trials", &font, (14, y + 10))
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn ticks_are_short() {
        let cases = [
            (0.01, "0.01"),
            (0.005, "0.005"),
            (0.0001, "1.0e-4"),
            (2.5, "2.5"),
            (100.0, "100"),
            (1e6, "1.0e6"),
        ];
        for (v, text) in cases {
            assert_eq!(tick(v), text);
        }
    }
}
