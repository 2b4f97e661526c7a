//! Writing results: files with their folder made first, plots as SVG, PNG and PDF side by side, and
//! the thumbnail of a rendered stereo pair with its detected points.

use std::path::Path;

use anyhow::{Context, Result};
use handeye_reports::FigureWidth;
use handeye_reports::pdf::svg_to_pdf;
use handeye_reports::png::{ThumbnailImage, svg_to_png, thumbnail_png};
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::station::RenderedStation;

/// PNG pixels per SVG unit: a 1100-unit-wide plot becomes 2200 pixels, sharp in a paper.
const PNG_SCALE: f32 = 2.0;

/// Writes `bytes` to `path`, creating its folder.
pub fn write_file(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// Writes the plot `svg` as `dir/stem.svg`, rasterised as `dir/stem.png`, and as
/// `dir/stem.pdf` with its fonts embedded, its page `width` wide where given (the plot laid
/// out for it).
pub fn write_plot(dir: &Path, stem: &str, svg: &str, width: Option<FigureWidth>) -> Result<()> {
    write_file(&dir.join(format!("{stem}.svg")), svg)?;
    let png = svg_to_png(svg, PNG_SCALE).with_context(|| format!("{stem}.png"))?;
    write_file(&dir.join(format!("{stem}.png")), png)?;
    let pdf = svg_to_pdf(svg, width.map(FigureWidth::mm)).with_context(|| format!("{stem}.pdf"))?;
    write_file(&dir.join(format!("{stem}.pdf")), pdf)
}

/// Detects the board in `station` and writes its images (both, or the one camera's) side by
/// side at half size with the detected points marked to `path`; returns how many points each image
/// showed (the left, then the right).
pub fn write_thumbnail(
    experiment: &Experiment,
    station: &RenderedStation,
    path: &Path,
) -> Result<Vec<usize>> {
    let found = experiment
        .detect_station(station)
        .with_context(|| format!("no board detected in station {}", station.truth.station))?;
    let full_scale = station.bit_depth.full_scale() as u16;
    let dots: Vec<Vec<(f64, f64)>> = found
        .iter()
        .map(|d| d.points.iter().map(|d| (d.pixel.x, d.pixel.y)).collect())
        .collect();
    let images: Vec<ThumbnailImage> = std::iter::once(&station.left)
        .chain(&station.right)
        .zip(&dots)
        .map(|(image, dots)| ThumbnailImage {
            image,
            full_scale,
            dots,
        })
        .collect();
    write_file(path, thumbnail_png(&images, 2)?)?;
    Ok(dots.iter().map(Vec::len).collect())
}

/// What the detector saw: the experiment's station 0 rendered with its image noise and seed,
/// thumbnailed to `path`. The picture is a courtesy: a station it cannot show is a warning on
/// stderr, not a failed run.
pub fn write_station_thumbnail(experiment: &Experiment, path: &Path) {
    let written = experiment
        .render_station(
            0,
            &experiment.image_noise(),
            experiment.scenario().file.seed,
        )
        .map_err(anyhow::Error::from)
        .and_then(|station| write_thumbnail(experiment, &station, path));
    if let Err(e) = written {
        eprintln!("warning: no {}: {e:#}", path.display());
    }
}
