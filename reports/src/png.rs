//! PNG renditions: every SVG plot rasterised (so a plot is drawn once and both files show the
//! same thing), and the thumbnail of a rendered stereo pair with its detected dots.

use image::{ImageBuffer, Luma, Rgb, RgbImage, imageops};
use resvg::tiny_skia;

use crate::PlotError;

/// Rasterises `svg` at `scale` pixels per SVG unit onto white, as PNG bytes. Fails when no
/// sans-serif font is installed (the text would silently vanish): install `fonts-dejavu-core`.
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>, PlotError> {
    let tree = crate::fonts::svg_tree(svg)?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * scale).ceil() as u32,
        (size.height() * scale).ceil() as u32,
    );
    let mut pixmap = tiny_skia::Pixmap::new(w, h)
        .ok_or_else(|| PlotError(format!("cannot allocate a {w}x{h} image")))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| PlotError(e.to_string()))
}

/// One image of a station for [`thumbnail_png`]: samples in DN up to `full_scale`,
/// and the detected dot centres, pixels (x right, y down, origin at the top-left pixel's centre).
#[derive(Clone, Copy)]
pub struct ThumbnailImage<'a> {
    /// The image.
    pub image: &'a ImageBuffer<Luma<u16>, Vec<u16>>,
    /// Its white level, DN.
    pub full_scale: u16,
    /// Detected dot centres, pixels.
    pub dots: &'a [(f64, f64)],
}

/// A station's images side by side (the left, then the right of a pair; one image for one
/// camera), each downscaled by `shrink` (1 = full size), with a green cross on every detected
/// dot and faint rows every 60 output pixels (a rectified pair's dots sit on the same row in
/// both images), as PNG bytes.
pub fn thumbnail_png(images: &[ThumbnailImage], shrink: u32) -> Result<Vec<u8>, PlotError> {
    let shrink = shrink.max(1);
    let half = |t: &ThumbnailImage| -> RgbImage {
        let scale = 255.0 / f32::from(t.full_scale.max(1));
        let gray =
            ImageBuffer::<Luma<u8>, Vec<u8>>::from_fn(t.image.width(), t.image.height(), |x, y| {
                Luma([(f32::from(t.image.get_pixel(x, y)[0]) * scale).min(255.0) as u8])
            });
        let small = imageops::resize(
            &gray,
            (t.image.width() / shrink).max(1),
            (t.image.height() / shrink).max(1),
            imageops::FilterType::Triangle,
        );
        let mut rgb = RgbImage::from_fn(small.width(), small.height(), |x, y| {
            let v = small.get_pixel(x, y)[0];
            Rgb([v, v, v])
        });
        for y in (0..rgb.height()).step_by(60) {
            for x in 0..rgb.width() {
                let p = rgb.get_pixel_mut(x, y);
                *p = Rgb([p[0] / 2, p[1] / 2 + 64, p[2] / 2 + 96]);
            }
        }
        let arm = 4i64;
        for &(px, py) in t.dots {
            let (cx, cy) = (
                ((px + 0.5) / shrink as f64).round() as i64,
                ((py + 0.5) / shrink as f64).round() as i64,
            );
            for d in -arm..=arm {
                for (x, y) in [(cx + d, cy), (cx, cy + d)] {
                    if x >= 0 && y >= 0 && (x as u32) < rgb.width() && (y as u32) < rgb.height() {
                        rgb.put_pixel(x as u32, y as u32, Rgb([0, 220, 0]));
                    }
                }
            }
        }
        rgb
    };
    let small: Vec<RgbImage> = images.iter().map(half).collect();
    let gap = 8;
    let width = small.iter().map(|s| s.width() + gap).sum::<u32>().max(gap) - gap;
    let height = small.iter().map(RgbImage::height).max().unwrap_or(1);
    let mut out = RgbImage::from_pixel(width.max(1), height, Rgb([255, 255, 255]));
    let mut x = 0;
    for image in &small {
        imageops::replace(&mut out, image, i64::from(x), 0);
        x += image.width() + gap;
    }
    let mut bytes = Vec::new();
    out.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(|e| PlotError(e.to_string()))?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(png: &[u8]) -> RgbImage {
        image::load_from_memory(png).expect("a PNG").to_rgb8()
    }

    /// Text in an SVG comes out as dark pixels: a font was found and used.
    #[test]
    fn svg_text_is_rasterised() {
        let svg = r##"<svg xmlns="http://www.w3.org/2000/svg" width="120" height="40">
            <text x="4" y="30" font-family="sans-serif" font-size="28" fill="#000">Tsai</text>
            </svg>"##;
        let image = decode(&svg_to_png(svg, 2.0).expect("rasterised"));
        assert_eq!((image.width(), image.height()), (240, 80));
        let dark = image.pixels().filter(|p| p[0] < 128).count();
        assert!(dark > 500, "{dark} dark pixels: the text did not render");
    }

    /// The thumbnail puts both halves side by side at the shrink factor and marks each dot.
    #[test]
    fn thumbnail_marks_dots() {
        let gray = ImageBuffer::from_pixel(200, 100, Luma([100u16]));
        let dots = [(50.0, 50.0)];
        let side = ThumbnailImage {
            image: &gray,
            full_scale: 255,
            dots: &dots,
        };
        let image = decode(&thumbnail_png(&[side, side], 2).expect("drawn"));
        assert_eq!((image.width(), image.height()), (100 + 8 + 100, 50));
        assert_eq!(image.get_pixel(25, 25), &Rgb([0, 220, 0]));
        assert_eq!(image.get_pixel(108 + 25, 25), &Rgb([0, 220, 0]));
        assert_eq!(image.get_pixel(10, 10)[0], 100);
        // One camera: its image alone.
        let one = decode(&thumbnail_png(&[side], 2).expect("drawn"));
        assert_eq!((one.width(), one.height()), (100, 50));
    }
}
