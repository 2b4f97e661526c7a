//! `handeye render`: one station of a scenario (default: the reference set-up) rendered with
//! wgpu, written as `left.png`, `right.png`, `truth.json` and `stereo.png` (both images at half
//! size with the detected dots marked).

use std::path::Path;

use anyhow::{Context, Result};
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::{KeyValue, Scenario};

use crate::console::outln;
use crate::output;

/// What to render.
pub struct Request<'a> {
    /// The scenario file; the reference set-up without one.
    pub scenario: Option<&'a Path>,
    /// The station (the seed protocol's, then trial 0's spread stations).
    pub station: usize,
    /// The output folder.
    pub out: &'a Path,
    /// Read noise override, DN.
    pub read_noise_dn: Option<f64>,
    /// Gaussian blur override, pixels.
    pub blur_px: Option<f64>,
    /// Full-well override, electrons (shot noise).
    pub full_well_e: Option<f64>,
    /// Seed of the image noise.
    pub seed: u64,
    /// Bit depth override (8 or 16).
    pub bit_depth: Option<i64>,
}

/// Renders `request.station` and writes its files; the noise options go through the range
/// checks of the scenario keys they replace.
pub fn render(request: &Request<'_>) -> Result<()> {
    let source = match request.scenario {
        Some(path) => Scenario::load(path)?,
        None => Scenario::reference(),
    };
    for warning in source.unit_warnings() {
        eprintln!("warning: {warning}");
    }
    let overrides: Vec<(&str, &str, KeyValue)> = [
        (
            "--read-noise-dn",
            "image_noise.read_noise_dn",
            request.read_noise_dn,
        ),
        ("--blur-px", "image_noise.blur_sigma_px", request.blur_px),
        (
            "--full-well-e",
            "image_noise.full_well_e",
            request.full_well_e,
        ),
    ]
    .into_iter()
    .filter_map(|(option, key, v)| v.map(|v| (option, key, KeyValue::Float(v))))
    .chain(request.bit_depth.map(|bits| {
        (
            "--bit-depth",
            "image_noise.bit_depth",
            KeyValue::Integer(bits),
        )
    }))
    .collect();
    let experiment = Experiment::new(source.with_overrides(&overrides)?, None, None)?;
    let noise = experiment.image_noise();
    let (station, out) = (request.station, request.out);
    let rendered = experiment.render_station(station, &noise, request.seed)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    for (name, img) in [("left.png", &rendered.left), ("right.png", &rendered.right)] {
        let path = out.join(name);
        rendered
            .save_png(img, &path)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let json = serde_json::to_string_pretty(&rendered.truth).context("truth to JSON")?;
    output::write_file(&out.join("truth.json"), json)?;
    let (left, right) = output::write_thumbnail(&experiment, &rendered, &out.join("stereo.png"))?;
    let visible = rendered.truth.points.iter().filter(|p| p.visible()).count();
    outln!(
        "station {station}: {visible} of {} board points visible in both images; rendered on {}",
        rendered.truth.points.len(),
        rendered.adapter
    );
    outln!(
        "detected {left} dots in the left image and {right} in the right; wrote \
         {}/{{left.png, right.png, truth.json, stereo.png}}",
        out.display()
    );
    Ok(())
}
