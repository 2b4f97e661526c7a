//! Reports of scenario runs ([`run`]: JSON, CSV, Markdown, SVG plots; [`junit`]: the
//! thresholds as JUnit XML), of sweeps ([`sweep`]) and of the suite ([`leaderboard`]), the plots' shared style ([`style`]) and
//! their PNG rasterisation ([`png`]). It reads results and runs nothing: it depends on the
//! scenarios' result types and the solver's method names, never on the renderer or the physics.
//!
//! Output is deterministic: fixed float precision, rows in the results' order, no timestamps or
//! host names, so two runs of the same scenario or sweep diff cleanly.
#![deny(missing_docs)]

mod coverage;
mod dots;
mod fonts;
pub mod junit;
pub mod leaderboard;
pub mod pdf;
pub mod plan;
pub mod png;
pub mod run;
pub mod style;
pub mod sweep;
mod ticks;

pub use ticks::significant;
pub(crate) use ticks::{axis_tick, decade_ticks, linear_tick, scientific_axis, tick, x_ticks};

use plotters::coord::combinators::BindKeyPoints;
use plotters::prelude::*;

/// A plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the plot: {0}")]
pub struct PlotError(String);

/// A median for a table, `digits` after the point, with its 95 % interval in brackets where
/// known: `0.0123 [0.0110, 0.0135]`.
pub(crate) fn median_text(median: f64, ci95: Option<[f64; 2]>, digits: usize) -> String {
    match ci95 {
        Some([lo, hi]) => format!("{median:.digits$} [{lo:.digits$}, {hi:.digits$}]"),
        None => format!("{median:.digits$}"),
    }
}

/// One panel of [`curves_svg`]: per method a curve of (x, median error), and the bound.
pub struct Panel {
    /// Title above the panel.
    pub title: &'static str,
    /// Label of the error axis, with its unit.
    pub axis: &'static str,
    /// Per method: its curve.
    pub series: Vec<Curve>,
    /// The Cramer-Rao bound as an RMS error (dotted), one line per group of curves that
    /// share one (a sweep's second axis), if any.
    pub bound: Vec<Vec<(f64, f64)>>,
    /// The median error the bound implies (dashed), lines as `bound`'s: what a method's median
    /// curve is to be compared with; empty where it is not known.
    pub bound_median: Vec<Vec<(f64, f64)>>,
}

/// One method's curve in a [`Panel`].
#[derive(Clone)]
pub struct Curve {
    /// The method's name.
    pub method: String,
    /// Its points, (x, median error).
    pub points: Vec<(f64, f64)>,
    /// Error bars, (x, `[low, high]`): the median's 95 % interval at each x where known.
    pub ci95: Vec<(f64, [f64; 2])>,
}

/// Width of the legend column right of the panels, pixels.
const LEGEND_WIDTH: u32 = 250;

/// A panel's positive points and its axes' ranges `[x_lo, x_hi, y_lo, y_hi]`.
type PanelRange = (Vec<(f64, f64)>, [f64; 4]);

/// Characters of a legend line at its 14 px font before it wraps.
const LEGEND_CHARS: usize = 30;

/// Height of a panel's plotting area, pixels (500 less the caption and the axis labels).
const PLOT_HEIGHT_PX: f64 = 400.0;

/// The groups of two or more methods whose curves coincide: the same abscissae, and at every
/// one medians within `line_decades` of each other on the log axis (each joins the first group
/// whose first member it is that close to), in the series' order.
fn coinciding_groups(series: &[Curve], line_decades: f64) -> Vec<Vec<&str>> {
    let close = |a: &[(f64, f64)], b: &[(f64, f64)]| {
        !a.is_empty()
            && a.len() == b.len()
            && a.iter().zip(b).all(|(p, q)| {
                p.0 == q.0 && p.1 > 0.0 && q.1 > 0.0 && (p.1 / q.1).log10().abs() < line_decades
            })
    };
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, curve) in series.iter().enumerate() {
        match groups
            .iter_mut()
            .find(|g| close(&series[g[0]].points, &curve.points))
        {
            Some(group) => group.push(i),
            None => groups.push(vec![i]),
        }
    }
    groups
        .into_iter()
        .filter(|g| g.len() > 1)
        .map(|g| g.into_iter().map(|i| series[i].method.as_str()).collect())
        .collect()
}

/// `text` in lines of at most `width` characters, broken at spaces.
pub(crate) fn wrapped(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(line) if line.len() + 1 + word.len() <= width => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// The printed width of a figure, millimetres: a figure made for it is laid out so that its
/// smallest text prints at [`SMALLEST_TEXT_PT`] or more, and its PDF page is that wide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FigureWidth {
    mm: f64,
}

/// The size plotters' SVG backend writes for a font of size 1 (`font-size` is the size over
/// 1.24).
const PLOTTERS_FONT_SCALE: f64 = 1.0 / 1.24;

/// The smallest text a figure made for a [`FigureWidth`] prints, points.
pub const SMALLEST_TEXT_PT: f64 = 7.0;

impl FigureWidth {
    /// A single column of a two-column paper, millimetres.
    pub const SINGLE_COLUMN_MM: f64 = 85.0;
    /// Both columns of a two-column paper, millimetres.
    pub const DOUBLE_COLUMN_MM: f64 = 178.0;

    /// `mm` millimetres wide, from 40 (a figure narrower cannot hold two labelled axes at 7 pt)
    /// to 500.
    pub fn new(mm: f64) -> Result<Self, PlotError> {
        if (40.0..=500.0).contains(&mm) {
            Ok(Self { mm })
        } else {
            Err(PlotError(format!(
                "a figure width of {mm} mm; give 40 to 500 (a paper's column is about {} mm, \
                 both columns {} mm)",
                Self::SINGLE_COLUMN_MM,
                Self::DOUBLE_COLUMN_MM
            )))
        }
    }

    /// Millimetres.
    pub fn mm(self) -> f64 {
        self.mm
    }

    /// The canvas width, SVG units, at which the plot's smallest font, `smallest_font_px` as
    /// given to plotters, prints at [`SMALLEST_TEXT_PT`].
    pub(crate) fn canvas_px(self, smallest_font_px: f64) -> u32 {
        let svg_px = smallest_font_px * PLOTTERS_FONT_SCALE;
        (self.mm / 25.4 * 72.0 * svg_px / SMALLEST_TEXT_PT).floor() as u32
    }
}

/// The legend's lines of [`curves_svg`]: the methods, the bounds and what the marks are, then
/// the methods whose curves coincide, per panel.
struct Legend<'a> {
    names: &'a [&'a str],
    styles: &'a [style::MethodStyle],
    bounds: [(bool, (u32, u32), &'static str); 2],
    intervals: bool,
    coinciding: &'a [(&'a str, Vec<Vec<&'a str>>)],
    /// Columns of method entries, and each column's width, pixels.
    columns: usize,
    column_px: i32,
    /// Characters of a line before it wraps.
    chars: usize,
}

impl Legend<'_> {
    /// Height of the methods' block, pixels, drawn from `top`.
    fn entries_height(&self, top: u32) -> u32 {
        let shown = self.bounds.iter().filter(|b| b.0).count();
        let rows = self.names.len().div_ceil(self.columns);
        top + (24 * (rows + shown) + 34 + 20 * usize::from(self.intervals)) as u32
    }

    /// Height of the coinciding block, pixels; 0 where nothing coincides.
    fn coinciding_height(&self) -> u32 {
        if self.coinciding.is_empty() {
            return 0;
        }
        let lines: usize = self
            .coinciding
            .iter()
            .map(|(title, groups)| {
                wrapped(&format!("{}:", panel_what(title)), self.chars).len()
                    + groups
                        .iter()
                        .map(|g| wrapped(&g.join(" = "), self.chars).len())
                        .sum::<usize>()
            })
            .sum();
        (42 + 20 * lines) as u32
    }

    /// Draws the methods' block on `area` from `y`; returns the y below it.
    fn draw_entries<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        mut y: i32,
    ) -> Result<i32, PlotError> {
        let err = |e: &dyn std::fmt::Display| PlotError(e.to_string());
        let font = ("sans-serif", 14).into_font().color(&BLACK);
        let rows = self.names.len().div_ceil(self.columns);
        for (k, (name, look)) in self.names.iter().zip(self.styles).enumerate() {
            let (x, row_y) = (
                self.column_px * (k / rows) as i32,
                y + 24 * (k % rows) as i32,
            );
            look.draw_legend_sample(area, (x + 14, row_y), 34)
                .map_err(|e| err(&e))?;
            area.draw_text(name, &font, (x + 58, row_y - 8))
                .map_err(|e| err(&e))?;
        }
        y += 24 * rows as i32;
        for (shown, (dash, gap), label) in self.bounds {
            if shown {
                area.draw(&plotters::element::DashedPathElement::new(
                    vec![(14, y), (48, y)],
                    dash,
                    gap,
                    BLACK.stroke_width(2),
                ))
                .map_err(|e| err(&e))?;
                area.draw_text(label, &font, (58, y - 8))
                    .map_err(|e| err(&e))?;
                y += 24;
            }
        }
        area.draw_text("curves: medians over trials", &font, (14, y + 10))
            .map_err(|e| err(&e))?;
        y += 20;
        if self.intervals {
            area.draw_text("bars: their 95 % intervals", &font, (14, y + 10))
                .map_err(|e| err(&e))?;
            y += 20;
        }
        Ok(y + 14)
    }

    /// Draws the coinciding block on `area` from `y`.
    fn draw_coinciding<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        mut y: i32,
    ) -> Result<(), PlotError> {
        let err = |e: &dyn std::fmt::Display| PlotError(e.to_string());
        let font = ("sans-serif", 14).into_font().color(&BLACK);
        if self.coinciding.is_empty() {
            return Ok(());
        }
        area.draw_text("coinciding (within the line):", &font, (14, y + 10))
            .map_err(|e| err(&e))?;
        y += 22;
        for (title, groups) in self.coinciding {
            for line in wrapped(&format!("{}:", panel_what(title)), self.chars) {
                area.draw_text(&line, &font, (14, y + 10))
                    .map_err(|e| err(&e))?;
                y += 20;
            }
            for group in groups {
                for line in wrapped(&group.join(" = "), self.chars) {
                    area.draw_text(&line, &font, (24, y + 10))
                        .map_err(|e| err(&e))?;
                    y += 18;
                }
            }
        }
        Ok(())
    }
}

/// A panel by what it shows ("rotation error"): its title after the thing it names.
fn panel_what(title: &str) -> &str {
    title.rsplit(": ").next().unwrap_or(title)
}

/// Narrowest panel beside others, pixels: narrower, the panels are stacked.
const MIN_PANEL_WIDTH: u32 = 380;

/// Height of a stacked panel, pixels.
const STACKED_PANEL_HEIGHT: u32 = 330;

/// Median-error curves against a swept value (a dot chart where every curve has one point:
/// [`dots`]), one panel per entry of `panels`, log axes fitted
/// to the data, every method in its own style ([`style::method_styles`]), each median's 95 %
/// interval a bar, the bound's implied median dashed and its RMS dotted, and one legend that
/// names the methods whose curves coincide in a panel (drawn over each other within the line's
/// width). Side by side with the legend at the right (560 px a panel, or as `width` allows);
/// where `width` leaves a panel under 380 px, stacked, the legend below in two columns.
/// Points with a non-positive coordinate are left out.
///
/// With more methods than [`style::DISTINCT_STYLES`], the methods are grouped
/// ([`style::style_groups`]) and each group gets its own row of panels and legend, one above
/// the other, so that no style is shared within a panel.
pub fn curves_svg(
    panels: &[Panel],
    x_desc: &str,
    width: Option<FigureWidth>,
) -> Result<String, PlotError> {
    if dots::is_one_level(panels) {
        let x = panels
            .iter()
            .flat_map(|p| &p.series)
            .find_map(|c| c.points.first())
            .map(|p| p.0);
        let value = x.map_or(x_desc.to_string(), |x| format!("{x_desc} = {}", tick(x)));
        return dots::dot_chart_svg(panels, &value, width);
    }
    let names: Vec<&str> = panels
        .first()
        .map(|p| p.series.iter().map(|c| c.method.as_str()).collect())
        .unwrap_or_default();
    let groups = style::style_groups(&names);
    if groups.len() <= 1 {
        return grouped_curves_svg(panels, x_desc, width);
    }
    let parts = groups
        .iter()
        .map(|group| {
            let panels: Vec<Panel> = panels
                .iter()
                .map(|p| Panel {
                    title: p.title,
                    axis: p.axis,
                    series: group
                        .iter()
                        .filter_map(|&k| p.series.get(k))
                        .cloned()
                        .collect(),
                    bound: p.bound.clone(),
                    bound_median: p.bound_median.clone(),
                })
                .collect();
            grouped_curves_svg(&panels, x_desc, width)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(stacked_svg(&parts))
}

/// SVG documents one above the other in one document, as wide as the widest.
fn stacked_svg(parts: &[String]) -> String {
    use std::fmt::Write as _;
    let size = |svg: &str, attribute: &str| -> u32 {
        let key = format!("{attribute}=\"");
        svg.find(&key)
            .and_then(|i| {
                let rest = &svg[i + key.len()..];
                rest[..rest.find('"')?].parse().ok()
            })
            .unwrap_or(0)
    };
    let (mut body, mut top, mut width) = (String::new(), 0, 0);
    for part in parts {
        let start = part
            .find("<svg")
            .and_then(|s| part[s..].find('>').map(|e| s + e + 1))
            .unwrap_or(0);
        let end = part.rfind("</svg>").unwrap_or(part.len());
        let _ = writeln!(
            body,
            "<g transform=\"translate(0,{top})\">{}</g>",
            &part[start..end]
        );
        top += size(part, "height");
        width = width.max(size(part, "width"));
    }
    format!(
        "<svg width=\"{width}\" height=\"{top}\" viewBox=\"0 0 {width} {top}\" \
         xmlns=\"http://www.w3.org/2000/svg\">\n{body}</svg>\n"
    )
}

/// [`curves_svg`] of methods that all have distinct styles.
fn grouped_curves_svg(
    panels: &[Panel],
    x_desc: &str,
    width: Option<FigureWidth>,
) -> Result<String, PlotError> {
    let positive = |p: &&(f64, f64)| p.0 > 0.0 && p.1 > 0.0;
    let err = |e: &dyn std::fmt::Display| PlotError(e.to_string());
    let count = panels.len().max(1) as u32;
    // Every text is 14 px or more.
    let width = width.map_or(560 * count + LEGEND_WIDTH, |w| w.canvas_px(14.0));
    let side_by_side = width >= MIN_PANEL_WIDTH * count + LEGEND_WIDTH;
    let plot_height = if side_by_side {
        PLOT_HEIGHT_PX
    } else {
        f64::from(STACKED_PANEL_HEIGHT) - 100.0
    };
    // The first panel's methods name the legend; every panel lists them alike.
    let names: Vec<&str> = panels
        .first()
        .map(|p| p.series.iter().map(|c| c.method.as_str()).collect())
        .unwrap_or_default();
    let styles = style::method_styles(&names);
    // Each panel's points and axis ranges, and the methods whose curves coincide there (a 2 px
    // line over the plot's height, in decades: curves closer are drawn as one).
    let ranges: Vec<Option<PanelRange>> = panels
        .iter()
        .map(|panel| {
            let bar_ends: Vec<(f64, f64)> = panel
                .series
                .iter()
                .flat_map(|c| &c.ci95)
                .flat_map(|&(x, [lo, hi])| [(x, lo), (x, hi)])
                .collect();
            let all: Vec<(f64, f64)> = panel
                .series
                .iter()
                .flat_map(|c| &c.points)
                .chain(&bar_ends)
                .chain(panel.bound.iter().flatten())
                .chain(panel.bound_median.iter().flatten())
                .filter(positive)
                .copied()
                .collect();
            let x_lo = all.iter().map(|p| p.0).fold(f64::INFINITY, f64::min) * 0.85;
            let x_hi = all.iter().map(|p| p.0).fold(0.0, f64::max) * 1.15;
            let y_lo = all.iter().map(|p| p.1).fold(f64::INFINITY, f64::min) / 1.3;
            let y_hi = all.iter().map(|p| p.1).fold(0.0, f64::max) * 1.3;
            (!all.is_empty()).then_some((all, [x_lo, x_hi, y_lo, y_hi]))
        })
        .collect();
    let coinciding: Vec<(&str, Vec<Vec<&str>>)> = panels
        .iter()
        .zip(&ranges)
        .filter_map(|(panel, range)| {
            let [_, _, y_lo, y_hi] = range.as_ref()?.1;
            let line_decades = 2.0 * (y_hi / y_lo).log10() / plot_height;
            let groups = coinciding_groups(&panel.series, line_decades);
            (!groups.is_empty()).then_some((panel.title, groups))
        })
        .collect();
    let legend = Legend {
        names: &names,
        styles: &styles,
        bounds: [
            (
                panels
                    .iter()
                    .any(|p| p.bound_median.iter().any(|l| !l.is_empty())),
                (8, 5),
                "Cramer-Rao: implied median",
            ),
            (
                panels.iter().any(|p| p.bound.iter().any(|l| !l.is_empty())),
                (2, 4),
                "Cramer-Rao bound (RMS)",
            ),
        ],
        intervals: panels
            .iter()
            .any(|p| p.series.iter().any(|c| !c.ci95.is_empty())),
        coinciding: &coinciding,
        // Stacked, the legend spans the figure below the panels: two columns of methods,
        // lines as long as the width holds (about 7 px a character).
        columns: if side_by_side { 1 } else { 2 },
        column_px: (width / 2) as i32,
        chars: if side_by_side {
            LEGEND_CHARS
        } else {
            (width as usize).saturating_sub(40) / 7
        },
    };
    let legend_top = if side_by_side { 60 } else { 20 };
    let legend_height = legend.entries_height(legend_top) + legend.coinciding_height();
    let height = if side_by_side {
        legend_height.max(500)
    } else {
        STACKED_PANEL_HEIGHT * count + legend_height
    };
    // A caption as large as the panel's width allows, from 14 to 20 (about 0.56 of its size a
    // character).
    let panel_px = if side_by_side {
        (width - LEGEND_WIDTH) / count
    } else {
        width
    };
    let caption_size = |title: &str| {
        (f64::from(panel_px.saturating_sub(24)) / (0.56 * title.len().max(1) as f64))
            .clamp(14.0, 20.0)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (plots, legend_area) = if side_by_side {
            root.split_horizontally(width - LEGEND_WIDTH)
        } else {
            root.split_vertically(STACKED_PANEL_HEIGHT * count)
        };
        let areas = if side_by_side {
            plots.split_evenly((1, count as usize))
        } else {
            plots.split_evenly((count as usize, 1))
        };
        for ((area, panel), range) in areas.iter().zip(panels).zip(&ranges) {
            let Some((all, [x_lo, x_hi, y_lo, y_hi])) = range else {
                continue;
            };
            let (all, x_lo, x_hi, y_lo, y_hi) = (all, *x_lo, *x_hi, *y_lo, *y_hi);
            let (x_keys, y_keys) = (x_ticks(all), decade_ticks(y_lo, y_hi));
            let (x_scientific, y_scientific) = (scientific_axis(&x_keys), scientific_axis(&y_keys));
            let mut chart = ChartBuilder::on(area)
                .caption(panel.title, ("sans-serif", caption_size(panel.title)))
                .margin(12)
                .x_label_area_size(50)
                .y_label_area_size(75)
                .build_cartesian_2d(
                    (x_lo..x_hi).log_scale().with_key_points(x_keys),
                    (y_lo..y_hi).log_scale().with_key_points(y_keys),
                )
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_labels(8)
                .y_labels(8)
                .x_label_formatter(&|v| axis_tick(*v, x_scientific))
                .y_label_formatter(&|v| axis_tick(*v, y_scientific))
                .label_style(("sans-serif", 14))
                .light_line_style(TRANSPARENT)
                .bold_line_style(BLACK.mix(0.12))
                .x_desc(x_desc)
                .y_desc(panel.axis)
                .draw()
                .map_err(|e| err(&e))?;
            // An error bar's caps, half their width in decades of the x axis.
            let cap = 0.01 * (x_hi / x_lo).log10();
            for (curve, look) in panel.series.iter().zip(&styles) {
                for &(x, [lo, hi]) in &curve.ci95 {
                    if x <= 0.0 || lo <= 0.0 || hi <= 0.0 {
                        continue;
                    }
                    let (left, right) = (x / 10f64.powf(cap), x * 10f64.powf(cap));
                    let bar = look.colour.stroke_width(1);
                    for path in [
                        vec![(x, lo), (x, hi)],
                        vec![(left, lo), (right, lo)],
                        vec![(left, hi), (right, hi)],
                    ] {
                        chart
                            .draw_series([PathElement::new(path, bar)])
                            .map_err(|e| err(&e))?;
                    }
                }
                let points: Vec<(f64, f64)> =
                    curve.points.iter().filter(positive).copied().collect();
                if points.is_empty() {
                    continue;
                }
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
            let lines = [(&panel.bound_median, (8, 5)), (&panel.bound, (2, 4))];
            for (points, dash) in lines
                .iter()
                .flat_map(|(l, d)| l.iter().map(move |p| (p, *d)))
            {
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
        let y = legend.draw_entries(&legend_area, legend_top as i32)?;
        legend.draw_coinciding(&legend_area, y)?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A panel of one curve per name, each `factor` times the last.
    fn panel(names: &[&str], factor: f64) -> Panel {
        Panel {
            title: "rotation error of T_base_cam",
            axis: "median error (deg)",
            series: names
                .iter()
                .enumerate()
                .map(|(k, n)| {
                    let scale = factor.powi(k as i32);
                    Curve {
                        method: n.to_string(),
                        points: vec![(0.1, 0.01 * scale), (1.0, 0.1 * scale)],
                        ci95: vec![(0.1, [0.008 * scale, 0.012 * scale])],
                    }
                })
                .collect(),
            bound: Vec::new(),
            bound_median: Vec::new(),
        }
    }

    /// Curves within the line's width of each other are named as coinciding; curves apart are
    /// not.
    #[test]
    fn coinciding_curves_are_named() {
        let names = ["tsai-lenz", "park-martin", "shah"];
        let together = curves_svg(&[panel(&names, 1.0001)], "x", None).unwrap();
        assert!(
            together.contains("tsai-lenz = park-martin = shah"),
            "not named"
        );
        // Every curve's one interval is a bar and two caps; the legend says what they are.
        let bar_strokes = |svg: &str| {
            svg.lines()
                .filter(|l| l.contains("<polyline") && l.contains("stroke-width=\"1\""))
                .filter(|l| !l.contains("stroke=\"#000000\""))
                .count()
        };
        assert_eq!(bar_strokes(&together), 3 * names.len());
        let mut bare = panel(&names, 1.0001);
        bare.series.iter_mut().for_each(|c| c.ci95.clear());
        let bare = curves_svg(&[bare], "x", None).unwrap();
        assert_eq!(bar_strokes(&bare), 0);
        assert!(!bare.contains("bars:"));
        assert!(together.contains("bars: their 95 % intervals"));
        let apart = curves_svg(&[panel(&names, 1.5)], "x", None).unwrap();
        assert!(!apart.contains("coinciding"));
        assert_eq!(
            wrapped("park-martin = horaud-dornaika = daniilidis", 30),
            ["park-martin = horaud-dornaika", "= daniilidis"]
        );
    }

    /// With more methods than distinct styles, each group of methods has its own row of panels,
    /// no two methods of a group share a style, every method is in the legend once, and the
    /// stacked figure renders.
    #[test]
    fn more_methods_than_styles_are_grouped_into_panels() {
        let mut names: Vec<String> = handeye_solver::Method::ALL
            .iter()
            .map(|m| m.name().to_string())
            .collect();
        names.extend((0..108).map(|k| format!("m-{k:03}")));
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let groups = style::style_groups(&names);
        // The built-in methods and, after the block their -robust variants keep, the others:
        // the first group holds the places below DISTINCT_STYLES.
        let first = style::DISTINCT_STYLES - handeye_solver::Method::ALL.len();
        assert_eq!(
            groups.iter().map(Vec::len).collect::<Vec<_>>(),
            [first, names.len() - first]
        );
        for group in &groups {
            let members: Vec<&str> = group.iter().map(|&k| names[k]).collect();
            let styles = style::method_styles(&members);
            for (a, x) in styles.iter().enumerate() {
                assert!(styles[a + 1..].iter().all(|y| y != x), "{}", members[a]);
            }
        }
        assert_eq!(style::style_groups(&names[..first]).len(), 1);
        assert_eq!(style::style_groups(&names[..=first]).len(), 2);
        let svg = curves_svg(&[panel(&names, 1.1)], "x", None).unwrap();
        assert_eq!(svg.matches("<g transform=\"translate(0,").count(), 2);
        for name in &names {
            let shown = format!(">\n{name}\n</text>");
            assert_eq!(svg.matches(&shown).count(), 1, "{name}");
        }
        assert!(crate::png::svg_to_png(&svg, 1.0).is_ok());
    }
}
