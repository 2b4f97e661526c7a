//! Writing results: files with their folder made first, plots as SVG, PNG and PDF side by side, and
//! the thumbnail of a rendered stereo pair with its detected dots.

use std::path::Path;

use anyhow::{Context, Result};
use handeye_reports::FigureWidth;
use handeye_reports::pdf::svg_to_pdf;
use handeye_reports::png::{ThumbnailImage, stereo_thumbnail_png, svg_to_png};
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

/// Detects the board in `station` and writes both images side by side at half size with the
/// detected dots marked to `path`; returns how many dots each image showed.
pub fn write_thumbnail(
    experiment: &Experiment,
    station: &RenderedStation,
    path: &Path,
) -> Result<(usize, usize)> {
    let found = experiment
        .detect_station(station)
        .with_context(|| format!("no board detected in station {}", station.truth.station))?;
    let full_scale = station.bit_depth.full_scale() as u16;
    let centres = |d: &handeye_solver::detect::BoardDetection| -> Vec<(f64, f64)> {
        d.dots.iter().map(|d| (d.pixel.x, d.pixel.y)).collect()
    };
    let (left, right) = (centres(&found.left), centres(&found.right));
    let png = stereo_thumbnail_png(
        &ThumbnailImage {
            image: &station.left,
            full_scale,
            dots: &left,
        },
        &ThumbnailImage {
            image: &station.right,
            full_scale,
            dots: &right,
        },
        2,
    )?;
    write_file(path, png)?;
    Ok((left.len(), right.len()))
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
