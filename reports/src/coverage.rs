//! The figure of how honest stated covariances were: one panel per uncertainty block (the two
//! unknowns' rotations and translations), a curve per method in its style against a dashed
//! reference line where honest covariances lie. A run draws its calibration curves with it, a
//! sweep its 95 % coverage against the swept value.

use plotters::prelude::*;

use crate::{FigureWidth, PlotError};

/// One method's curves of a [`CoverageFigure`]: its name (for its style), the legend's text and
/// per panel its points.
pub(crate) struct CoverageCurves {
    /// The method's name, which picks its style.
    pub method: String,
    /// What the legend says of it (its name, perhaps with whose covariance it is).
    pub label: String,
    /// Per panel, in the figure's order, its points `(x, fraction of trials inside)`.
    pub points: [Vec<(f64, f64)>; 4],
}

/// A 2 x 2 figure of coverage curves.
pub(crate) struct CoverageFigure<'a> {
    /// Every method of the figure in order (the styles are theirs, as in the other figures);
    /// only those in `curves` are drawn.
    pub methods: &'a [&'a str],
    /// Per panel its title.
    pub titles: [&'a str; 4],
    /// The horizontal axis: its label and range.
    pub x_desc: &'a str,
    /// The horizontal axis's range.
    pub x_range: (f64, f64),
    /// The vertical axis's label (its range is 0 to 1).
    pub y_desc: &'a str,
    /// The dashed line honest covariances lie on, data coordinates.
    pub reference: [(f64, f64); 2],
    /// A band of the vertical axis drawn in grey behind the curves (the binomial 95 % band of
    /// honest covariances' coverage for the trial count), where there is one.
    pub band: Option<[f64; 2]>,
    /// The methods' curves.
    pub curves: Vec<CoverageCurves>,
}

/// The figure as SVG: 900 px wide or laid out for `width` (the smallest text, the legend's, at
/// 7 pt), the legend below the panels in three columns.
pub(crate) fn coverage_panels_svg(
    figure: &CoverageFigure<'_>,
    width: Option<FigureWidth>,
) -> Result<String, PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError(e.to_string());
    let styles = crate::style::method_styles(figure.methods);
    let style_of = |name: &str| {
        figure
            .methods
            .iter()
            .position(|m| *m == name)
            .map(|i| styles[i])
    };
    let width = width.map_or(900, |w| w.canvas_px(12.0));
    let legend_rows = figure.curves.len().div_ceil(3) as u32;
    let panels_height = width * 5 / 6;
    let size = (width, panels_height + 20 + 22 * legend_rows);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (top, legend) = root.split_vertically(panels_height);
        for (b, panel) in top.split_evenly((2, 2)).iter().enumerate() {
            let mut chart = ChartBuilder::on(panel)
                .caption(figure.titles[b], ("sans-serif", 14))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(figure.x_range.0..figure.x_range.1, 0f64..1f64)
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc(figure.x_desc)
                .y_desc(figure.y_desc)
                .label_style(("sans-serif", 12))
                .light_line_style(TRANSPARENT)
                .bold_line_style(BLACK.mix(0.12))
                .draw()
                .map_err(|e| err(&e))?;
            if let Some([low, high]) = figure.band {
                chart
                    .draw_series([Rectangle::new(
                        [(figure.x_range.0, low), (figure.x_range.1, high)],
                        BLACK.mix(0.08).filled(),
                    )])
                    .map_err(|e| err(&e))?;
            }
            chart
                .draw_series(DashedLineSeries::new(
                    figure.reference,
                    6,
                    4,
                    BLACK.stroke_width(1),
                ))
                .map_err(|e| err(&e))?;
            for curve in &figure.curves {
                let Some(look) = style_of(&curve.method) else {
                    continue;
                };
                let points = curve.points[b].clone();
                let line = look.colour.stroke_width(2);
                match look.dash {
                    Some((dash, gap)) => chart
                        .draw_series(DashedLineSeries::new(points.clone(), dash, gap, line))
                        .map(|_| ()),
                    None => chart
                        .draw_series(LineSeries::new(points.clone(), line))
                        .map(|_| ()),
                }
                .map_err(|e| err(&e))?;
                for p in points {
                    look.draw_marker(chart.plotting_area(), p, 6)
                        .map_err(|e| err(&e))?;
                }
            }
        }
        let font = ("sans-serif", 12).into_font().color(&BLACK);
        let column = (width / 3) as i32;
        for (k, curve) in figure.curves.iter().enumerate() {
            let Some(look) = style_of(&curve.method) else {
                continue;
            };
            let (x, y) = (column * (k % 3) as i32, 14 + 22 * (k / 3) as i32);
            look.draw_legend_sample(&legend, (x + 14, y), 30)
                .map_err(|e| err(&e))?;
            legend
                .draw_text(&curve.label, &font, (x + 52, y - 7))
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}
