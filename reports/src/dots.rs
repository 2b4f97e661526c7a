//! The dot chart of a one-level study: what [`crate::curves_svg`] draws where every curve has
//! one point (a smoke-tier track, a sweep of one value), since curves of one point are a
//! column of markers over each other. Per panel one row per method (methods whose medians
//! coincide on the axis share a row and are named together), its median a marker in its style
//! and its 95 % interval a bar, on a log axis fitted to the data, with the Cramer-Rao bound's
//! implied median (dashed) and RMS (dotted) as vertical lines.

use plotters::prelude::*;

use crate::{FigureWidth, Panel, PlotError, axis_tick, decade_ticks, scientific_axis, style};

/// Medians closer than this many pixels on the axis share a row.
const COINCIDE_PX: f64 = 3.0;

/// Width of a row's label column, pixels.
const LABEL_PX: u32 = 200;

/// Height of one row, pixels.
const ROW_PX: u32 = 26;

/// One row of a panel: the methods on it (indices into the panel's series, first the one whose
/// style it is drawn in), the median and its interval.
struct Row {
    methods: Vec<usize>,
    median: f64,
    ci95: Option<[f64; 2]>,
}

/// Whether every series of `panels` has at most one point: a one-level figure.
pub(crate) fn is_one_level(panels: &[Panel]) -> bool {
    panels
        .iter()
        .all(|p| p.series.iter().all(|c| c.points.len() <= 1))
}

/// The rows of `panel` on an axis from `lo` to `hi` drawn `plot_px` wide: each method with a
/// positive median, in the panel's order, joining the first row whose median is within
/// [`COINCIDE_PX`] of its own.
fn rows(panel: &Panel, lo: f64, hi: f64, plot_px: f64) -> Vec<Row> {
    let decades_per_px = (hi / lo).log10() / plot_px;
    let mut rows: Vec<Row> = Vec::new();
    for (k, curve) in panel.series.iter().enumerate() {
        let Some(&(_, median)) = curve.points.first().filter(|p| p.1 > 0.0) else {
            continue;
        };
        let ci95 = curve.ci95.first().map(|c| c.1);
        match rows
            .iter_mut()
            .find(|r| (r.median / median).log10().abs() < COINCIDE_PX * decades_per_px)
        {
            Some(row) => row.methods.push(k),
            None => rows.push(Row {
                methods: vec![k],
                median,
                ci95,
            }),
        }
    }
    rows
}

/// The dot chart of `panels` (side by side, each as tall as its rows), `value` naming the one
/// level (`pixel sigma (px) = 0.1`), laid out for `width` where given.
pub(crate) fn dot_chart_svg(
    panels: &[Panel],
    value: &str,
    width: Option<FigureWidth>,
) -> Result<String, PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError(e.to_string());
    let count = panels.len().max(1) as u32;
    let width = width.map_or(620 * count, |w| w.canvas_px(12.0));
    let panel_px = width / count;
    let plot_px = f64::from(panel_px.saturating_sub(LABEL_PX + 30).max(100));
    let names: Vec<&str> = panels
        .first()
        .map(|p| p.series.iter().map(|c| c.method.as_str()).collect())
        .unwrap_or_default();
    let styles = style::method_styles(&names);
    // Each panel's axis range, from its medians, intervals and bound lines.
    let ranges: Vec<(f64, f64)> = panels
        .iter()
        .map(|p| {
            let values = p
                .series
                .iter()
                .flat_map(|c| {
                    c.points
                        .iter()
                        .map(|q| q.1)
                        .chain(c.ci95.iter().flat_map(|q| q.1))
                })
                .chain(p.bound.iter().chain(&p.bound_median).flatten().map(|q| q.1))
                .filter(|v| *v > 0.0 && v.is_finite());
            let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
            if lo.is_finite() && hi > lo {
                (lo / 1.5, hi * 1.5)
            } else if lo.is_finite() {
                (lo / 3.0, lo * 3.0)
            } else {
                (1e-6, 1.0)
            }
        })
        .collect();
    let panel_rows: Vec<Vec<Row>> = panels
        .iter()
        .zip(&ranges)
        .map(|(p, &(lo, hi))| rows(p, lo, hi, plot_px))
        .collect();
    // A row of several methods is labelled by its first and a count; the notes under the
    // panels name them all.
    let label_of = |panel: &Panel, row: &Row| match row.methods.len() {
        1 => panel.series[row.methods[0]].method.clone(),
        n => format!("{} and {} more", panel.series[row.methods[0]].method, n - 1),
    };
    let mut notes = vec![
        "median (marker) and its 95 % interval (bar); Cramer-Rao bound: implied median (dashed), \
         RMS (dotted); methods on one row coincide"
            .to_string(),
    ];
    for (panel, rows) in panels.iter().zip(&panel_rows) {
        for row in rows.iter().filter(|r| r.methods.len() > 1) {
            let all: Vec<&str> = row
                .methods
                .iter()
                .map(|&k| panel.series[k].method.as_str())
                .collect();
            let line = format!(
                "{}, {}: {}",
                panel.title,
                label_of(panel, row),
                all.join(", ")
            );
            notes.extend(crate::wrapped(&line, (width / 7) as usize));
        }
    }
    let most_rows = panel_rows.iter().map(Vec::len).max().unwrap_or(1).max(1) as u32;
    let panels_px = ROW_PX * most_rows + 110;
    let height = panels_px + 18 * notes.len() as u32 + 12;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (top, bottom) = root.split_vertically(panels_px);
        let areas = top.split_evenly((1, count as usize));
        for (((area, panel), &(lo, hi)), rows) in
            areas.iter().zip(panels).zip(&ranges).zip(&panel_rows)
        {
            let n = rows.len().max(1);
            let y = |i: usize| (n - 1 - i) as f64;
            let keys = decade_ticks(lo, hi);
            let scientific = scientific_axis(&keys);
            let labels: Vec<String> = rows.iter().map(|r| label_of(panel, r)).collect();
            let mut chart = ChartBuilder::on(area)
                .caption(panel.title, ("sans-serif", 14))
                .margin(10)
                .x_label_area_size(50)
                .y_label_area_size(LABEL_PX)
                .build_cartesian_2d(
                    (lo..hi).log_scale().with_key_points(keys),
                    -0.5f64..(n as f64 - 0.5),
                )
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .y_labels(n)
                .y_label_formatter(&|v| {
                    let r = v.round();
                    if (v - r).abs() < 1e-6 && r >= 0.0 && (r as usize) < n {
                        labels.get(n - 1 - r as usize).cloned().unwrap_or_default()
                    } else {
                        String::new()
                    }
                })
                .y_label_style(("sans-serif", 12))
                .x_label_formatter(&|v| axis_tick(*v, scientific))
                .label_style(("sans-serif", 12))
                .x_desc(format!("{} at {value}", panel.axis))
                .light_line_style(TRANSPARENT)
                .bold_line_style(BLACK.mix(0.12))
                .draw()
                .map_err(|e| err(&e))?;
            let top = n as f64 - 0.5;
            for (lines, (dash, gap)) in [(&panel.bound_median, (8, 5)), (&panel.bound, (2, 4))] {
                for &(_, v) in lines.iter().flatten().filter(|q| q.1 > 0.0) {
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(v, -0.5), (v, top)],
                            dash,
                            gap,
                            BLACK.stroke_width(2),
                        ))
                        .map_err(|e| err(&e))?;
                }
            }
            for (i, row) in rows.iter().enumerate() {
                let look = styles[row.methods[0]];
                if let Some([low, high]) = row.ci95.filter(|c| c[0] > 0.0 && c[1] > 0.0) {
                    let bar = look.colour.stroke_width(2);
                    for path in [
                        vec![(low, y(i)), (high, y(i))],
                        vec![(low, y(i) - 0.2), (low, y(i) + 0.2)],
                        vec![(high, y(i) - 0.2), (high, y(i) + 0.2)],
                    ] {
                        chart
                            .draw_series([PathElement::new(path, bar)])
                            .map_err(|e| err(&e))?;
                    }
                }
                look.draw_marker(chart.plotting_area(), (row.median, y(i)), 7)
                    .map_err(|e| err(&e))?;
            }
        }
        let font = ("sans-serif", 12).into_font().color(&BLACK);
        for (k, note) in notes.iter().enumerate() {
            bottom
                .draw_text(note, &font, (10, 4 + 18 * k as i32))
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Curve;

    /// One level: a dot chart whose rows name coinciding methods together, with the level in
    /// the axis's description; two levels stay curves.
    #[test]
    fn a_one_level_figure_is_a_dot_chart_naming_coinciding_methods() {
        let curve = |method: &str, median: f64| Curve {
            method: method.into(),
            points: vec![(0.1, median)],
            ci95: vec![(0.1, [median * 0.9, median * 1.1])],
        };
        let panel = Panel {
            title: "rotation error of T_base_cam",
            axis: "median error (deg)",
            series: vec![
                curve("tsai-lenz", 0.0500),
                curve("park-martin", 0.05001),
                curve("ml-refine", 0.0055),
            ],
            bound: vec![vec![(0.1, 0.0057)]],
            bound_median: vec![vec![(0.1, 0.0050)]],
        };
        let panels = [panel];
        assert!(is_one_level(&panels));
        let svg = crate::curves_svg(&panels, "pixel sigma (px)", None).expect("drawn");
        assert!(
            svg.contains("tsai-lenz, park-martin"),
            "coinciding on one row"
        );
        assert!(svg.contains(">ml-refine<") || svg.contains("ml-refine"));
        assert!(
            svg.contains("at pixel sigma (px) = 0.1"),
            "the level is named"
        );
        assert!(crate::png::svg_to_png(&svg, 1.0).is_ok());
        let mut two = panels;
        two[0].series[0].points.push((1.0, 0.5));
        assert!(!is_one_level(&two));
    }
}
