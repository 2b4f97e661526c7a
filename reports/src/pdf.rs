//! PDF renditions of the SVG plots, text kept as text in embedded (subset) fonts, for papers.

use crate::PlotError;

/// Millimetres per inch.
const MM_PER_INCH: f64 = 25.4;

/// Points (PDF units) per inch.
const POINTS_PER_INCH: f64 = 72.0;

/// `svg` as a one-page PDF with its text in embedded subsets of the system's sans-serif font.
/// The page is `width_mm` wide (the height in proportion), or one point per SVG unit where
/// `None`. Fails when no sans-serif font is installed, as [`crate::png::svg_to_png`] does.
pub fn svg_to_pdf(svg: &str, width_mm: Option<f64>) -> Result<Vec<u8>, PlotError> {
    let tree = crate::fonts::svg_tree(svg)?;
    let dpi = match width_mm {
        Some(mm) if mm.is_finite() && mm > 0.0 => {
            f64::from(tree.size().width()) / (mm / MM_PER_INCH)
        }
        Some(mm) => return Err(PlotError(format!("a figure {mm} mm wide"))),
        None => POINTS_PER_INCH,
    };
    svg2pdf::to_pdf(
        &tree,
        svg2pdf::ConversionOptions::default(),
        svg2pdf::PageOptions { dpi: dpi as f32 },
    )
    .map(in_stable_order)
    .map_err(|e| PlotError(format!("cannot write the PDF: {e}")))
}

/// `pdf` with the entries of every resource dictionary (lines `/name N 0 R`, which svg2pdf
/// writes in a hash map's order, different in every process) sorted, so that the same figure
/// is the same bytes in every run. A run of such lines sorted keeps its length, so the
/// cross-reference table's offsets stay right; streams are left as they are.
fn in_stable_order(pdf: Vec<u8>) -> Vec<u8> {
    let is_reference = |line: &[u8]| {
        let text = line.trim_ascii_start();
        let mut words = text.split(|b| *b == b' ');
        let name = words.next().unwrap_or_default();
        let rest: Vec<&[u8]> = words.collect();
        name.len() > 1
            && name[0] == b'/'
            && name[1..].iter().all(u8::is_ascii_alphanumeric)
            && rest.len() == 3
            && !rest[0].is_empty()
            && rest[0].iter().all(u8::is_ascii_digit)
            && rest[1] == b"0"
            && rest[2] == b"R"
    };
    let mut out = Vec::with_capacity(pdf.len());
    let mut run: Vec<&[u8]> = Vec::new();
    let mut in_stream = false;
    for line in pdf.split_inclusive(|b| *b == b'\n') {
        let bare = line.strip_suffix(b"\n").unwrap_or(line);
        if !in_stream && line.ends_with(b"\n") && is_reference(bare) {
            run.push(line);
            continue;
        }
        run.sort_unstable();
        out.extend(run.drain(..).flatten());
        out.extend_from_slice(line);
        if bare == b"stream" {
            in_stream = true;
        } else if in_stream && bare.ends_with(b"endstream") {
            in_stream = false;
        }
    }
    run.sort_unstable();
    out.extend(run.drain(..).flatten());
    out
}

/// The smallest text of `svg` in points on a page `width_mm` wide (as [`svg_to_pdf`] lays it
/// out); `None` where the SVG has no sized text or no width.
pub fn smallest_text_pt(svg: &str, width_mm: f64) -> Option<f64> {
    let number_after = |text: &str, key: &str| -> Vec<f64> {
        text.split(key)
            .skip(1)
            .filter_map(|rest| {
                let digits: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_digit() || *c == '.')
                    .collect();
                digits.parse().ok()
            })
            .collect()
    };
    let head = svg.split('>').next()?;
    let width_px = *number_after(head, "width=\"").first()?;
    let smallest_px = number_after(svg, "font-size=\"")
        .into_iter()
        .reduce(f64::min)?;
    Some(smallest_px * (width_mm / MM_PER_INCH * POINTS_PER_INCH) / width_px)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SVG: &str = r#"<svg width="400" height="200" viewBox="0 0 400 200" xmlns="http://www.w3.org/2000/svg"><rect width="400" height="200" fill="white"/><text x="20" y="100" font-size="14" font-family="sans-serif">rotation error (deg)</text></svg>"#;

    /// A figure's PDF is a PDF, its page the asked width, its font embedded, the same bytes
    /// every time.
    #[test]
    fn pdf_has_its_width_and_an_embedded_font() {
        let pdf = svg_to_pdf(SVG, Some(85.0)).unwrap();
        assert!(pdf.starts_with(b"%PDF-"));
        assert!(pdf.trim_ascii_end().ends_with(b"%%EOF"));
        let text = String::from_utf8_lossy(&pdf);
        assert!(
            text.contains("/FontFile2") || text.contains("/FontFile3"),
            "no font"
        );
        let width_pt: f64 = 85.0 / 25.4 * 72.0;
        let media: f64 = text
            .split("/MediaBox [0 0 ")
            .nth(1)
            .and_then(|rest| rest.split_whitespace().next())
            .and_then(|w| w.parse().ok())
            .unwrap();
        assert!((media - width_pt).abs() < 0.01, "{media} pt");
        assert_eq!(svg_to_pdf(SVG, Some(85.0)).unwrap(), pdf);
        assert!(svg_to_pdf(SVG, Some(0.0)).is_err());
        // 14 px over 400 px printed 85 mm wide: 14 * 240.9 / 400 pt.
        let pt = smallest_text_pt(SVG, 85.0).unwrap();
        assert!((pt - 14.0 * width_pt / 400.0).abs() < 1e-9, "{pt}");
    }
}
