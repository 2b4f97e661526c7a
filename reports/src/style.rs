//! One look per method in every plot, and axis labels from key names.
//!
//! A method keeps its style in every figure: a colour from the Okabe-Ito palette (safe for
//! colour-blind readers; its yellow, too pale on white, is left out), a marker shape and a dash
//! pattern, so that a greyscale print still tells the methods apart. Built-in methods take their
//! place in [`Method::ALL`], their `-robust` variants the same place in a second block; any
//! other method the next free place after both, in the figure's order.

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

/// The styles of a figure's methods, in the order given: a built-in method keeps its fixed
/// style (its place in [`Method::ALL`]), and so does its `-robust` variant (the same place in a
/// second block of as many); every other method (an external or library one, or its `-robust`
/// variant) takes the next place after both blocks, in the order the methods are given. So an
/// external method keeps its style in every figure of a suite, whichever tracks add `-robust`
/// variants before it. Colour, marker and dash cycle with coprime periods (7, 5, 3): the first
/// 105 places all differ, and the first 35 already in colour and marker together (what a
/// scatter of points shows).
pub fn method_styles(names: &[&str]) -> Vec<MethodStyle> {
    places(names).into_iter().map(style_at).collect()
}

/// Each method's place: a built-in one's in [`Method::ALL`], its `-robust` variant's the same
/// in the block after, any other the next after both blocks in the order given.
fn places(names: &[&str]) -> Vec<usize> {
    let built_in = Method::ALL.len();
    let place_of = |name: &str| Method::ALL.iter().position(|m| m.name() == name);
    let mut next = 2 * built_in;
    names
        .iter()
        .map(|name| {
            place_of(name)
                .or_else(|| {
                    name.strip_suffix(handeye_scenarios::scenario::ROBUST_SUFFIX)
                        .and_then(place_of)
                        .map(|k| built_in + k)
                })
                .unwrap_or_else(|| {
                    next += 1;
                    next - 1
                })
        })
        .collect()
}

/// How many methods a figure can style apart: colour, marker and dash cycle with periods 7, 5
/// and 3, so places repeat after 105.
pub const DISTINCT_STYLES: usize = PALETTE.len() * MARKERS.len() * DASHES.len();

/// The methods of a figure grouped so that no two of a group share a style: the indices into
/// `names` whose places ([`method_styles`]) fall in the same run of [`DISTINCT_STYLES`], in
/// order. One group while the figure has at most [`DISTINCT_STYLES`] methods; a figure with
/// more draws each group in panels of its own.
pub fn style_groups(names: &[&str]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (k, place) in places(names).into_iter().enumerate() {
        let group = place / DISTINCT_STYLES;
        if groups.len() <= group {
            groups.resize(group + 1, Vec::new());
        }
        groups[group].push(k);
    }
    groups.retain(|g| !g.is_empty());
    groups
}

/// The style of place `place`.
fn style_at(place: usize) -> MethodStyle {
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

    /// Built-in methods keep their style wherever they stand; other methods take the free places
    /// in order; no two share a style, nor (for a scatter) a colour and marker, nor (in grey) a
    /// marker and dash among the built-in ones.
    #[test]
    fn every_method_of_a_figure_has_its_own_style() {
        let built_in: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        let mut names = vec!["my-axyb", "tsai-lenz-robust"];
        names.extend(&built_in);
        names.push("other");
        let styles = method_styles(&names);
        for (i, a) in styles.iter().enumerate() {
            for b in &styles[i + 1..] {
                assert!(a != b && (a.colour, a.marker) != (b.colour, b.marker));
            }
        }
        let alone = method_styles(&built_in);
        assert_eq!(&styles[2..2 + built_in.len()], &alone[..]);
        for (i, a) in alone.iter().enumerate() {
            for b in &alone[i + 1..] {
                assert!((a.marker, a.dash) != (b.marker, b.dash), "a greyscale twin");
            }
        }
        assert_eq!(method_styles(&["my-axyb"]), method_styles(&["my-axyb"]));
        // An external method's style does not move with the -robust variants before it (as the
        // suite's tracks list them: the outliers track adds them, the others do not).
        let plain = method_styles(&["tsai-lenz", "ml-refine", "mine"]);
        let robust = method_styles(&["tsai-lenz", "tsai-lenz-robust", "ml-refine-robust", "mine"]);
        assert_eq!(plain[2], robust[3]);
        assert_ne!(robust[0], robust[1]);
    }

    #[test]
    fn axis_labels_name_the_unit() {
        assert_eq!(axis_label("analytic.pixel_sigma_px"), "pixel sigma (px)");
        assert_eq!(axis_label("image_noise.read_noise_dn"), "read noise (DN)");
        assert_eq!(axis_label("rig.baseline_mm"), "baseline (mm)");
        assert_eq!(axis_label("protocol.spread_stations"), "spread stations");
    }
}
