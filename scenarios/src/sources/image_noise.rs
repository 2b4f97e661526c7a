//! The image sensor of the rendered observer (`[image_noise]`): its keys, their checks and
//! documentation, and the sensor model they make (`handeye_sim::noise::image::ImageNoise`,
//! whose noise is keyed per image and pixel, not drawn from a stream).

use handeye_sim::noise::image::{BitDepth, Blur, ImageNoise};
use serde::{Deserialize, Serialize};

use crate::keys::{KeyDoc, KeyProblem, Unit, check_keys};

/// The sensor model of the rendered observer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImageNoiseSection {
    /// Gaussian read noise, DN of the output depth, 1 sigma.
    pub read_noise_dn: f64,
    /// Gaussian blur, pixels, 1 sigma; 0: none.
    pub blur_sigma_px: f64,
    /// Full-well capacity for photon shot noise, electrons; 0: none.
    pub full_well_e: f64,
    /// Exposure factor.
    pub exposure: f64,
    /// Light lost at the image corners, 0-1.
    pub vignetting: f64,
    /// Bits per sample: 8 or 16.
    pub bit_depth: u32,
}

impl Default for ImageNoiseSection {
    fn default() -> Self {
        Self {
            read_noise_dn: 0.0,
            blur_sigma_px: 0.0,
            full_well_e: 0.0,
            exposure: 1.0,
            vignetting: 0.0,
            bit_depth: 8,
        }
    }
}

/// The keys of `[image_noise]` with a range (`bit_depth` is 8 or 16).
pub const KEYS: &[KeyDoc<ImageNoiseSection>] = &[
    closed(
        "read_noise_dn",
        Unit::Dn,
        1e4,
        "Gaussian read noise, 1 sigma, in DN of the output depth",
        |s| s.read_noise_dn,
    ),
    closed(
        "blur_sigma_px",
        Unit::Px,
        20.0,
        "Gaussian blur, 1 sigma; 0 = none",
        |s| s.blur_sigma_px,
    ),
    closed(
        "full_well_e",
        Unit::Electrons,
        1e9,
        "electrons at full scale, for photon shot noise; 0 = none",
        |s| s.full_well_e,
    ),
    KeyDoc::closed(
        "exposure",
        Unit::Factor,
        "a factor",
        (0.0, 10.0),
        "exposure factor on the rendered radiance",
        |s: &ImageNoiseSection| s.exposure,
    )
    .open_low(),
    KeyDoc::closed(
        "vignetting",
        Unit::Fraction,
        "a fraction",
        (0.0, 1.0),
        "light lost at the image corners",
        |s: &ImageNoiseSection| s.vignetting,
    )
    .open_high(),
];

/// The key table's row of `bit_depth`.
pub const BIT_DEPTH_ROW: &str = "| `bit_depth` | bits | 8 or 16 | 8 | bits per sample of the images (and of the PNGs written) |\n";

/// A key of `[image_noise]` from 0 to `max`.
const fn closed(
    name: &'static str,
    unit: Unit,
    max: f64,
    meaning: &'static str,
    value: fn(&ImageNoiseSection) -> f64,
) -> KeyDoc<ImageNoiseSection> {
    KeyDoc::closed(name, unit, "a value", (0.0, max), meaning, value)
}

/// Checks `[image_noise]`: each key in its range, and 8 or 16 bits.
pub fn check(section: &ImageNoiseSection) -> Result<(), KeyProblem> {
    check_keys(KEYS, section)?;
    if section.bit_depth == 8 || section.bit_depth == 16 {
        Ok(())
    } else {
        Err(KeyProblem {
            key: "bit_depth",
            message: format!("expected 8 or 16, got {}", section.bit_depth),
        })
    }
}

/// The sensor model of `section`.
pub fn model(section: &ImageNoiseSection) -> ImageNoise {
    ImageNoise {
        blur: (section.blur_sigma_px > 0.0).then_some(Blur::Gaussian {
            sigma_px: section.blur_sigma_px,
        }),
        exposure: section.exposure,
        vignetting: section.vignetting,
        full_well_e: (section.full_well_e > 0.0).then_some(section.full_well_e),
        read_noise_dn: section.read_noise_dn,
        bit_depth: if section.bit_depth == 16 {
            BitDepth::Sixteen
        } else {
            BitDepth::Eight
        },
        ..ImageNoise::default()
    }
}
