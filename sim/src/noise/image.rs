//! The image sensor: noise applied to a rendered radiance image with its own random stream, in the order light takes:
//! optical blur, exposure, vignetting and contrast, photon shot noise, read noise, quantisation.

use image::{ImageBuffer, Luma};
use rand::Rng;
use rand_distr::{Distribution, Normal, Poisson};

use crate::render::RadianceImage;

/// A point spread function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Blur {
    /// Gaussian PSF of `sigma_px` pixels (1 sigma).
    Gaussian {
        /// Standard deviation, pixels.
        sigma_px: f64,
    },
    /// Uniform disk PSF (defocus) of `radius_px` pixels.
    Disk {
        /// Radius, pixels.
        radius_px: f64,
    },
}

/// Output sample depth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BitDepth {
    /// 8-bit, 0-255 DN.
    #[default]
    Eight,
    /// 16-bit, 0-65535 DN.
    Sixteen,
}

impl BitDepth {
    /// Full-scale value in DN.
    pub fn full_scale(self) -> f64 {
        match self {
            BitDepth::Eight => 255.0,
            BitDepth::Sixteen => 65535.0,
        }
    }
}

/// Settings of the sensor model. The default is noise-free 8-bit quantisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageNoise {
    /// Optical blur before the sensor. Default: none.
    pub blur: Option<Blur>,
    /// Multiplies the radiance (exposure time x gain), unitless. Default: 1.
    pub exposure: f64,
    /// Uneven exposure: the fraction of light lost at the image corners, falling off with the
    /// square of the distance from the image centre (`gain = 1 - v r^2 / r_corner^2`), 0-1.
    /// Default: 0.
    pub vignetting: f64,
    /// Contrast about mid-grey: `0.5 + contrast (I - 0.5)`, unitless. Default: 1.
    pub contrast: f64,
    /// Electrons at full scale (radiance 1); photon shot noise is Poisson in electrons.
    /// `None`: no shot noise. Default: `None`.
    pub full_well_e: Option<f64>,
    /// Gaussian read noise, DN of the output depth (1 sigma). Default: 0.
    pub read_noise_dn: f64,
    /// Output depth. Default: 8-bit.
    pub bit_depth: BitDepth,
}

impl Default for ImageNoise {
    fn default() -> Self {
        Self {
            blur: None,
            exposure: 1.0,
            vignetting: 0.0,
            contrast: 1.0,
            full_well_e: None,
            read_noise_dn: 0.0,
            bit_depth: BitDepth::Eight,
        }
    }
}

/// A quantised grayscale image.
pub type Gray16 = ImageBuffer<Luma<u16>, Vec<u16>>;

/// An invalid noise setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid image noise setting `{key}`: {reason}")]
pub struct NoiseSettingError {
    /// The setting.
    pub key: &'static str,
    /// What was expected.
    pub reason: String,
}

fn kernel(blur: &Blur) -> Vec<Vec<f64>> {
    match *blur {
        Blur::Gaussian { sigma_px } => {
            let r = (3.0 * sigma_px).ceil() as i64;
            let k: Vec<f64> = (-r..=r)
                .map(|i| (-(i * i) as f64 / (2.0 * sigma_px * sigma_px)).exp())
                .collect();
            let s: f64 = k.iter().sum();
            vec![k.iter().map(|v| v / s).collect()]
        }
        Blur::Disk { radius_px } => {
            // Coverage of each pixel by the disk, 8 x 8 samples per pixel.
            let r = radius_px.ceil() as i64 + 1;
            let mut k = vec![vec![0.0; (2 * r + 1) as usize]; (2 * r + 1) as usize];
            let mut total = 0.0;
            for (y, row) in k.iter_mut().enumerate() {
                for (x, value) in row.iter_mut().enumerate() {
                    let mut inside = 0.0;
                    for i in 0..8 {
                        for j in 0..8 {
                            let dx = x as f64 - r as f64 + (i as f64 + 0.5) / 8.0 - 0.5;
                            let dy = y as f64 - r as f64 + (j as f64 + 0.5) / 8.0 - 0.5;
                            if dx * dx + dy * dy <= radius_px * radius_px {
                                inside += 1.0;
                            }
                        }
                    }
                    *value = inside;
                    total += inside;
                }
            }
            k.iter()
                .map(|row| row.iter().map(|v| v / total).collect())
                .collect()
        }
    }
}

/// Convolves with clamped borders; a one-row kernel is applied separably.
fn convolve(img: &[f64], w: usize, h: usize, k: &[Vec<f64>]) -> Vec<f64> {
    let clamp = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
    if k.len() == 1 {
        let k = &k[0];
        let r = (k.len() / 2) as i64;
        let mut tmp = vec![0.0; w * h];
        for y in 0..h {
            for x in 0..w {
                tmp[y * w + x] = k
                    .iter()
                    .enumerate()
                    .map(|(i, kv)| kv * img[y * w + clamp(x as i64 + i as i64 - r, w)])
                    .sum();
            }
        }
        let mut out = vec![0.0; w * h];
        for y in 0..h {
            for x in 0..w {
                out[y * w + x] = k
                    .iter()
                    .enumerate()
                    .map(|(i, kv)| kv * tmp[clamp(y as i64 + i as i64 - r, h) * w + x])
                    .sum();
            }
        }
        return out;
    }
    let r = (k.len() / 2) as i64;
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for (ky, row) in k.iter().enumerate() {
                let yy = clamp(y as i64 + ky as i64 - r, h);
                for (kx, kv) in row.iter().enumerate() {
                    if *kv != 0.0 {
                        s += kv * img[yy * w + clamp(x as i64 + kx as i64 - r, w)];
                    }
                }
            }
            out[y * w + x] = s;
        }
    }
    out
}

impl ImageNoise {
    /// Checks every setting's range.
    pub fn validate(&self) -> Result<(), NoiseSettingError> {
        let bad = |key, reason: &str| {
            Err(NoiseSettingError {
                key,
                reason: reason.into(),
            })
        };
        match self.blur {
            Some(Blur::Gaussian { sigma_px }) if !(sigma_px > 0.0 && sigma_px < 50.0) => {
                return bad("blur.sigma_px", "a Gaussian sigma in (0, 50) pixels");
            }
            Some(Blur::Disk { radius_px }) if !(radius_px > 0.0 && radius_px < 50.0) => {
                return bad("blur.radius_px", "a disk radius in (0, 50) pixels");
            }
            _ => {}
        }
        if !(self.exposure > 0.0 && self.exposure.is_finite()) {
            return bad("exposure", "a positive factor");
        }
        if !(self.vignetting >= 0.0 && self.vignetting < 1.0) {
            return bad("vignetting", "a fraction in [0, 1)");
        }
        if !(self.contrast > 0.0 && self.contrast.is_finite()) {
            return bad("contrast", "a positive factor");
        }
        if let Some(e) = self.full_well_e
            && !(e >= 1.0 && e.is_finite())
        {
            return bad("full_well_e", "at least 1 electron");
        }
        if !(self.read_noise_dn >= 0.0 && self.read_noise_dn.is_finite()) {
            return bad("read_noise_dn", "a sigma >= 0 DN");
        }
        Ok(())
    }

    /// The sensor's output for radiance `image`, as 16-bit samples (8-bit depth uses 0-255),
    /// drawing noise from `rng`.
    pub fn apply(
        &self,
        image: &RadianceImage,
        rng: &mut impl Rng,
    ) -> Result<Gray16, NoiseSettingError> {
        self.validate()?;
        let (w, h) = (image.width as usize, image.height as usize);
        let blurred = self.blur.as_ref().map(|blur| {
            let signal: Vec<f64> = image.data.iter().map(|&v| f64::from(v)).collect();
            convolve(&signal, w, h, &kernel(blur))
        });
        let at = |i: usize| blurred.as_ref().map_or(f64::from(image.data[i]), |b| b[i]);
        let full = self.bit_depth.full_scale();
        let read = (self.read_noise_dn > 0.0)
            .then(|| Normal::new(0.0, self.read_noise_dn).expect("validated sigma"));
        let (cx, cy) = (0.5 * (w as f64 - 1.0), 0.5 * (h as f64 - 1.0));
        let corner_sq = cx * cx + cy * cy;
        let mut data = Vec::with_capacity(w * h);
        for y in 0..h {
            let dy = y as f64 - cy;
            for x in 0..w {
                let gain = if self.vignetting > 0.0 {
                    let dx = x as f64 - cx;
                    1.0 - self.vignetting * (dx * dx + dy * dy) / corner_sq
                } else {
                    1.0
                };
                let mut v = (0.5 + self.contrast * (at(y * w + x) - 0.5)) * self.exposure * gain;
                if let Some(e) = self.full_well_e {
                    let electrons = (v * e).max(0.0);
                    v = if electrons > 0.0 {
                        Poisson::new(electrons).map_or(electrons, |p| p.sample(rng)) / e
                    } else {
                        0.0
                    };
                }
                let mut dn = v * full;
                if let Some(n) = &read {
                    dn += n.sample(rng);
                }
                data.push(dn.round().clamp(0.0, full) as u16);
            }
        }
        Ok(ImageBuffer::from_raw(image.width, image.height, data).expect("size matches"))
    }

    /// The output as an 8-bit image (16-bit output is scaled down).
    pub fn to_gray8(&self, samples: &Gray16) -> image::GrayImage {
        let scale = 255.0 / self.bit_depth.full_scale();
        ImageBuffer::from_fn(samples.width(), samples.height(), |x, y| {
            Luma([(f64::from(samples.get_pixel(x, y)[0]) * scale).round() as u8])
        })
    }
}
