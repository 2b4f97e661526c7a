//! One look per method in every plot, and axis labels from key names.
//!
//! A method keeps its style in every figure: a colour from the Okabe-Ito palette (safe for
//! colour-blind readers; its yellow, too pale on white, is left out), a marker shape and a dash
//! pattern, so that a greyscale print still tells the methods apart. Built-in methods take their
//! place in [`Method::ALL`]; any other name (an external method) gets a place from its name, the
//! same in every plot.

use handeye_solver::Method;
use plotters::coord::CoordTranslate;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::RGBColor;

/// Okabe & Ito (2008) without yellow: orange, sky blue, bluish green, blue, vermillion, reddish
/// purple, and a dark grey in place of black (black is the bound's).
const PALETTE: [RGBColor; 7] = [
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 158, 115),
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
    RGBColor(90, 90, 90),
];

/// A marker shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// A filled circle.
    Circle,
    /// A filled square.
    Square,
    /// A filled triangle.
    Triangle,
    /// An open circle.
    Ring,
    /// A cross.
    Cross,
}

const MARKERS: [Marker; 5] = [
    Marker::Circle,
    Marker::Square,
    Marker::Triangle,
    Marker::Ring,
    Marker::Cross,
];

/// Dash and gap lengths (pixels) of a line; `None` draws it solid.
const DASHES: [Option<(u32, u32)>; 3] = [None, Some((10, 5)), Some((3, 3))];

/// How a method is drawn in every plot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodStyle {
    /// Line and marker colour.
    pub colour: RGBColor,
    /// Marker shape at each point.
    pub marker: Marker,
    /// Dash and gap of its lines; `None` is solid.
    pub dash: Option<(u32, u32)>,
}

/// The style of the method named `name`: fixed by its place in [`Method::ALL`], or for a method
/// that is not built in by its name (FNV-1a), after the built-in ones. Colour, marker and dash
/// cycle with coprime periods (7, 5, 3), so the first 105 places all differ.
pub fn method_style(name: &str) -> MethodStyle {
    let place = Method::ALL
        .iter()
        .position(|m| m.name() == name)
        .unwrap_or_else(|| {
            let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
            });
            Method::ALL.len() + (hash % 92) as usize
        });
    MethodStyle {
        colour: PALETTE[place % PALETTE.len()],
        marker: MARKERS[place % MARKERS.len()],
        dash: DASHES[place % DASHES.len()],
    }
}

impl MethodStyle {
    /// Draws the marker at `at` on `area` (in the area's coordinates: a chart's plotting area
    /// takes data points, a plain area pixels), `size` pixels across.
    pub fn draw_marker<DB: DrawingBackend, CT: CoordTranslate>(
        &self,
        area: &DrawingArea<DB, CT>,
        at: CT::From,
        size: i32,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
    where
        CT::From: Clone,
    {
        let colour = self.colour;
        let r = size / 2;
        let at = EmptyElement::at(at);
        match self.marker {
            Marker::Circle => area.draw(&(at + Circle::new((0, 0), r, colour.filled()))),
            Marker::Ring => area.draw(&(at + Circle::new((0, 0), r, colour.stroke_width(2)))),
            Marker::Square => {
                area.draw(&(at + Rectangle::new([(-r, -r), (r, r)], colour.filled())))
            }
            Marker::Triangle => area.draw(
                &(at + Polygon::new(vec![(0, -r - 1), (r + 1, r), (-r - 1, r)], colour.filled())),
            ),
            Marker::Cross => area.draw(
                &(at + PathElement::new(vec![(-r, -r), (r, r)], colour.stroke_width(2))
                    + PathElement::new(vec![(-r, r), (r, -r)], colour.stroke_width(2))),
            ),
        }
    }

    /// Draws a legend sample on `area` (pixel coordinates): a short line in the method's dash
    /// from `(x, y)` to `(x + width, y)` with its marker in the middle.
    pub fn draw_legend_sample<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        (x, y): (i32, i32),
        width: i32,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let line = self.colour.stroke_width(2);
        let path = vec![(x, y), (x + width, y)];
        match self.dash {
            Some((dash, gap)) => area.draw(&DashedPathElement::new(path, dash, gap, line))?,
            None => area.draw(&PathElement::new(path, line))?,
        }
        self.draw_marker(area, (x + width / 2, y), 8)
    }
}

/// A human axis label from a dotted scenario key whose last part ends in its unit
/// (`analytic.pixel_sigma_px` -> `pixel sigma (px)`, `image_noise.read_noise_dn` -> `read noise
/// (DN)`); a key without a known unit suffix is spelled out as it is.
pub fn axis_label(key: &str) -> String {
    const UNITS: [(&str, &str); 8] = [
        ("_px", "px"),
        ("_mm", "mm"),
        ("_deg", "deg"),
        ("_dn", "DN"),
        ("_e", "e-"),
        ("_m", "m"),
        ("_rad", "rad"),
        ("_s", "s"),
    ];
    let last = key.rsplit('.').next().unwrap_or(key);
    match UNITS.iter().find(|(suffix, _)| last.ends_with(suffix)) {
        Some((suffix, unit)) => format!(
            "{} ({unit})",
            last.trim_end_matches(suffix).replace('_', " ")
        ),
        None => last.replace('_', " "),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_built_in_method_has_its_own_style() {
        let styles: Vec<MethodStyle> = Method::ALL.iter().map(|m| method_style(m.name())).collect();
        for (i, a) in styles.iter().enumerate() {
            for b in &styles[i + 1..] {
                assert!(
                    a != b && (a.marker, a.dash) != (b.marker, b.dash),
                    "two methods share a greyscale style"
                );
            }
        }
        assert_eq!(method_style("my-method"), method_style("my-method"));
    }

    #[test]
    fn axis_labels_name_the_unit() {
        assert_eq!(axis_label("analytic.pixel_sigma_px"), "pixel sigma (px)");
        assert_eq!(axis_label("image_noise.read_noise_dn"), "read noise (DN)");
        assert_eq!(axis_label("rig.baseline_mm"), "baseline (mm)");
        assert_eq!(axis_label("protocol.spread_stations"), "spread stations");
    }
}
