//! The analytic observer's pixel noise (`[analytic]`, and `[outliers]`' `pixel_t_dof` for its
//! tails): its key, check and documentation, and the noise model, drawn from the trial's image
//! stream (stream 2) by `handeye_sim::noise::pixel`. Without a sigma of its own the analytic
//! observer takes the one the detector's noise table predicts for `[image_noise]`, as the
//! rendered observer's methods are told.

use handeye_sim::noise::pixel::PixelNoise;
use serde::{Deserialize, Serialize};

use crate::keys::{KeyDoc, KeyProblem, Unit};

/// The analytic observer.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalyticSection {
    /// Pixel noise per image coordinate, 1 sigma, pixels; absent: the detector's noise table's
    /// value for `[image_noise]`.
    pub pixel_sigma_px: Option<f64>,
}

/// The range of `pixel_sigma_px` where it is given.
pub const PIXEL_SIGMA: KeyDoc<f64> = KeyDoc::closed(
    "pixel_sigma_px",
    Unit::Px,
    "a sigma",
    (0.0, 20.0),
    "pixel noise per image coordinate, 1 sigma",
    |s: &f64| *s,
)
.open_low();

/// The key table of `[analytic]` (its one key may be absent).
pub fn key_table() -> String {
    format!(
        "| key | unit | range | default | meaning |\n|---|---|---|---|---|\n\
         | `{}` | px | {}, or absent | the detector noise table's value for `[image_noise]` at \
         the board's dot size (`handeye_scenarios::observer::predicted_pixel_sigma`) | {} |\n",
        PIXEL_SIGMA.name,
        PIXEL_SIGMA.range().trim_start_matches("in "),
        PIXEL_SIGMA.meaning
    )
}

/// Checks `[analytic]`: a given sigma in (0, 20] pixels.
pub fn check(section: &AnalyticSection) -> Result<(), KeyProblem> {
    section
        .pixel_sigma_px
        .map_or(Ok(()), |s| PIXEL_SIGMA.check(&s))
}

/// The pixel sigma per coordinate of the analytic observer, pixels: the file's, else
/// `predicted_px` (the noise table's for `[image_noise]`).
pub fn sigma_px(section: &AnalyticSection, predicted_px: f64) -> f64 {
    section.pixel_sigma_px.unwrap_or(predicted_px)
}

/// The analytic observer's noise at `sigma_px`: Student-t with `pixel_t_dof` degrees of
/// freedom where `[outliers]` gives them, else Gaussian.
pub fn model(sigma_px: f64, pixel_t_dof: Option<f64>) -> PixelNoise {
    match pixel_t_dof {
        Some(dof) => PixelNoise::StudentT { sigma_px, dof },
        None => PixelNoise::Gaussian { sigma_px },
    }
}
