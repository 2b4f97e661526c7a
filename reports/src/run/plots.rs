//! The plots of a run: every trial's errors per method, and the positioning test's histograms.

use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::{GroupStats, PositioningTable, RunResult, SAMPLE_TRIALS};
use plotters::coord::combinators::BindKeyPoints;
use plotters::prelude::*;

use crate::{FigureWidth, PlotError};

/// Every trial's rotation and translation error of `T_base_cam` per method (one row per method
/// in its colour and marker, log error axis; at most [`SAMPLE_TRIALS`] evenly spaced trials), with
/// the median marked and the Cramer-Rao bound drawn across (dashed: the median error it
/// implies, dotted: its RMS): two panels side by side, 1100 px wide or laid out for `width`
/// (stacked where a panel would be under 400 px).
pub fn errors_svg(result: &RunResult, width: Option<FigureWidth>) -> Result<String, PlotError> {
    // The smallest text, the methods' names, is 12 px.
    let width = width.map_or(1100, |w| w.canvas_px(12.0));
    let stacked = width < 800;
    let size = if stacked { (width, 840) } else { (width, 480) };
    let panel_px = if stacked { width } else { width / 2 };
    // A caption as large as the panel allows, from 12 to 18 (about half its size a
    // character).
    let caption_size = |title: &str| {
        (f64::from(panel_px.saturating_sub(24)) / (0.5 * title.len().max(1) as f64))
            .clamp(12.0, 18.0)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| PlotError(e.to_string()))?;
        let panels = root.split_evenly(if stacked { (2, 1) } else { (1, 2) });
        let names: Vec<&str> = result.summaries.iter().map(|s| s.method.as_str()).collect();
        let styles = crate::style::method_styles(&names);
        for (panel, metric) in panels
            .iter()
            .zip([Metric::BaseCamRot, Metric::BaseCamTrans])
        {
            let title = format!(
                "{} ({})",
                metric.label(result.setup),
                metric.unit().symbol()
            );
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
            let x_keys = crate::decade_ticks(lo, hi);
            let x_scientific = crate::scientific_axis(&x_keys);
            let mut chart = ChartBuilder::on(panel)
                .caption(&title, ("sans-serif", caption_size(&title)))
                .margin(10)
                .x_label_area_size(45)
                .y_label_area_size(110)
                .build_cartesian_2d(
                    (lo..hi).log_scale().with_key_points(x_keys),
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
                .x_label_formatter(&|v| crate::axis_tick(*v, x_scientific))
                .x_desc(match (stacked, result.trials > SAMPLE_TRIALS) {
                    // Narrow, the report's caption says what the lines are.
                    (true, _) => "per trial, median (bar), bound (lines)",
                    (false, true) => "evenly spaced trials (markers), median of all (bar); Cramer-Rao: implied median (dashed), RMS (dotted)",
                    (false, false) => "per trial (markers), median (bar); Cramer-Rao: implied median (dashed), RMS (dotted)",
                })
                .light_line_style(TRANSPARENT)
                .draw()
                .map_err(|e| PlotError(e.to_string()))?;
            for (j, &(i, v)) in points.iter().enumerate() {
                // Deterministic vertical jitter so points do not hide each other.
                let dy = ((j * 7919) % 41) as f64 / 41.0 * 0.5 - 0.25;
                styles[i]
                    .draw_marker(chart.plotting_area(), (v, row(i) + dy), 5)
                    .map_err(|e| PlotError(e.to_string()))?;
            }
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

/// The positioning test (eq. 12) of trial 0 as histograms, one panel per method: the distances
/// of every test point at the calibration orientation and at varied orientations (mm), each
/// over 24 bins up to the 99th percentile of both, larger distances in an open overflow bar
/// right of the axis with their count written above. `None`
/// when the scenario has no test points. Four panels a row (330 px each), or as many as
/// `width` holds at 300 px or more.
pub fn positioning_histogram_svg(
    result: &RunResult,
    width: Option<FigureWidth>,
) -> Result<Option<String>, PlotError> {
    let tables: Vec<&PositioningTable> = result
        .table1
        .iter()
        .filter(|t| !t.calibration_orientation_mm.is_empty() || !t.varied_orientation_mm.is_empty())
        .collect();
    if tables.is_empty() {
        return Ok(None);
    }
    const BINS: usize = 24;
    // The smallest text, the overflow bars' counts, is 11 px.
    let canvas = width.map(|w| w.canvas_px(11.0));
    let cols = match canvas {
        Some(px) => (px / 300).clamp(1, 4) as usize,
        None => 4,
    }
    .min(tables.len());
    let rows = tables.len().div_ceil(cols);
    let canvas = canvas.unwrap_or(330 * cols as u32);
    // The title in lines that fit (15 px text, about 8 px a character).
    let title_lines = crate::wrapped(
        "positioning test of trial 0: distance of each test point (mm); blue at the \
         calibration orientation, orange at varied orientations",
        (canvas as usize).saturating_sub(24) / 8,
    );
    let title_height = 20 + 20 * title_lines.len() as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (canvas, title_height + 260 * rows as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| PlotError(e.to_string()))?;
        let (title, body) = root.split_vertically(title_height);
        for (k, line) in title_lines.iter().enumerate() {
            title
                .draw_text(
                    line,
                    &("sans-serif", 15).into_font().color(&BLACK),
                    (12, 12 + 20 * k as i32),
                )
                .map_err(|e| PlotError(e.to_string()))?;
        }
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
                .x_label_formatter(&|v| crate::linear_tick(*v, top + 2.0 * width))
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
                        format!("{overflow} points over {top:.2} mm"),
                        (0.35 * top, peak as f64 * 1.15),
                        ("sans-serif", 11).into_font(),
                    )])
                    .map_err(|e| PlotError(e.to_string()))?;
            }
        }
        root.present().map_err(|e| PlotError(e.to_string()))?;
    }
    Ok(Some(svg))
}

/// The calibration curves of the methods' covariances (stated, or the bootstrap's): one panel
/// per unknown and block, the fraction of trials whose true error lay inside the stated region
/// of each probability ([`handeye_scenarios::runner::CALIBRATION_LEVELS`]) against that
/// probability, each method in its style; on the dashed diagonal where honest, below it where
/// optimistic. `None` when no method has a covariance. 2 x 2 panels, 900 px wide or laid out for
/// `width`, the legend below.
pub fn coverage_svg(
    result: &RunResult,
    width: Option<FigureWidth>,
) -> Result<Option<String>, PlotError> {
    use crate::coverage::{CoverageCurves, CoverageFigure, coverage_panels_svg};
    use handeye_scenarios::runner::{CALIBRATION_LEVELS, UNCERTAINTY_BLOCKS};
    let methods: Vec<&str> = result.summaries.iter().map(|s| s.method.as_str()).collect();
    let curves: Vec<CoverageCurves> = result
        .summaries
        .iter()
        .filter_map(|s| {
            let c = s.coverage.as_ref()?;
            Some(CoverageCurves {
                method: s.method.clone(),
                label: format!(
                    "{}{}",
                    s.method,
                    if c.bootstrap { " (bootstrap)" } else { "" }
                ),
                points: c
                    .calibration
                    .map(|fractions| CALIBRATION_LEVELS.iter().copied().zip(fractions).collect()),
            })
        })
        .collect();
    if curves.is_empty() {
        return Ok(None);
    }
    let figure = CoverageFigure {
        methods: &methods,
        titles: UNCERTAINTY_BLOCKS.map(|m| m.label(result.setup)),
        x_desc: "probability of the stated region",
        x_range: (0.0, 1.0),
        y_desc: "fraction of trials inside",
        reference: [(0.0, 0.0), (1.0, 1.0)],
        band: None,
        curves,
    };
    coverage_panels_svg(&figure, width).map(Some)
}
