//! The image sensor: noise applied to a rendered radiance image, in the order light takes:
//! optical blur, exposure, vignetting and contrast, photon shot noise, read noise, quantisation.
//!
//! The random draws are counter based, from the `pcg4d` hash (Jarzynski & Olano 2020, "Hash
//! Functions for GPU Rendering") with one [`NoiseKey`] per image. With shot noise, pixel (x, y)
//! takes four uniforms from the hash of `(x, y, key)`: two for its shot noise, two for its read
//! noise. Without, pixels (2j, y) and (2j + 1, y) share the hash of `(j, y, key)`, whose last
//! two words give both their read noise (the cosine and sine branches of Box-Muller, two
//! independent normals). An image's noise therefore depends on its key alone, never on the
//! order in which pixels, rows or images are computed, nor on the thread that computes them;
//! and the same arithmetic runs in a shader. Everything is single precision.

use image::{ImageBuffer, Luma};
use rand::Rng;

use crate::render::{RadianceImage, RadianceRows, StereoFrame};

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

/// The key of one image's noise (see the module docs): two 32-bit words, mixed from a seed and
/// a stream number by SplitMix64.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct NoiseKey(pub [u32; 2]);

impl NoiseKey {
    /// The key of image `stream` under `seed`.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mixed = splitmix64(seed ^ splitmix64(stream));
        Self([mixed as u32, (mixed >> 32) as u32])
    }

    /// A key drawn from `rng` (one `u64`).
    pub fn draw(rng: &mut impl Rng) -> Self {
        Self::new(rng.random(), 0)
    }
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The `pcg4d` hash: four well-mixed words from four.
#[inline(always)]
fn pcg4d(mut v: [u32; 4]) -> [u32; 4] {
    for x in &mut v {
        *x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
    }
    let mix = |v: &mut [u32; 4]| {
        v[0] = v[0].wrapping_add(v[1].wrapping_mul(v[3]));
        v[1] = v[1].wrapping_add(v[2].wrapping_mul(v[0]));
        v[2] = v[2].wrapping_add(v[0].wrapping_mul(v[1]));
        v[3] = v[3].wrapping_add(v[1].wrapping_mul(v[2]));
    };
    mix(&mut v);
    for x in &mut v {
        *x ^= *x >> 16;
    }
    mix(&mut v);
    v
}

/// A uniform in the open interval (0, 1) from the top 24 bits of `u`.
#[inline(always)]
fn unit(u: u32) -> f32 {
    ((u >> 8) as f32 + 0.5) * (1.0 / 16_777_216.0)
}

/// `ln x` for positive normal `x`, to about 1e-7 relative, without a library call (so the
/// pixel loop vectorises): `x = m 2^e` with `m` in [0.71, 1.41], then the series of
/// `2 atanh((m - 1) / (m + 1))` to its seventh power.
#[inline(always)]
fn ln(x: f32) -> f32 {
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 127;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    if m > std::f32::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let series = t * (2.0 + t2 * (2.0 / 3.0 + t2 * (2.0 / 5.0 + t2 * (2.0 / 7.0))));
    e as f32 * std::f32::consts::LN_2 + series
}

/// `cos(2 pi u)` for `u` in [0, 1], to about 1e-7, without a library call: reduced to a quarter
/// turn, then Taylor's series to the twelfth power.
#[inline(always)]
fn cos_turns(u: f32) -> f32 {
    let w = (u - 0.5).abs(); // cos(2 pi u) = -cos(2 pi w), w in [0, 0.5]
    let (w, sign) = if w > 0.25 { (0.5 - w, 1.0) } else { (w, -1.0) };
    let x = std::f32::consts::TAU * w;
    let x2 = x * x;
    let c = 1.0
        + x2 * (-1.0 / 2.0
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0
                    + x2 * (1.0 / 40_320.0
                        + x2 * (-1.0 / 3_628_800.0 + x2 * (1.0 / 479_001_600.0))))));
    sign * c
}

/// `sin(2 pi u)` for `u` in [0, 1]: `cos(2 pi (u + 3/4))`, the argument taken back into [0, 1].
#[inline(always)]
fn sin_turns(u: f32) -> f32 {
    let v = u + 0.75;
    cos_turns(if v >= 1.0 { v - 1.0 } else { v })
}

/// A standard normal from two uniform words (Box-Muller, cosine branch).
#[inline(always)]
fn gaussian(a: u32, b: u32) -> f32 {
    (-2.0 * ln(unit(a))).sqrt() * cos_turns(unit(b))
}

/// Two independent standard normals from two uniform words (Box-Muller, both branches); the
/// first is [`gaussian`]'s.
#[inline(always)]
fn gaussian_pair(a: u32, b: u32) -> [f32; 2] {
    let r = (-2.0 * ln(unit(a))).sqrt();
    [r * cos_turns(unit(b)), r * sin_turns(unit(b))]
}

/// Below this mean the shot noise is drawn exactly (Poisson by inversion); from it on, by the
/// normal approximation `N(lambda, lambda)`, whose skewness `lambda^-1/2` is then under 0.18.
const POISSON_EXACT_BELOW: f32 = 32.0;

/// A Poisson draw of mean `lambda` electrons, at or above [`POISSON_EXACT_BELOW`], from the
/// uniform words `a` and `b`: the normal approximation.
#[inline(always)]
fn poisson_approximate(lambda: f32, a: u32, b: u32) -> f32 {
    lambda + lambda.sqrt() * gaussian(a, b)
}

/// A Poisson draw of mean `lambda` electrons, below [`POISSON_EXACT_BELOW`], from the uniform
/// word `a`: exact, by inversion of the distribution function.
fn poisson_exact(lambda: f32, a: u32) -> f32 {
    let u = unit(a);
    let (mut k, mut p) = (0.0f32, (-lambda).exp());
    let mut cdf = p;
    // The tail beyond lambda + 12 sqrt(lambda) + 12 holds no single-precision mass.
    while u > cdf && k < 12.0 * lambda.sqrt() + lambda + 12.0 {
        k += 1.0;
        p *= lambda / k;
        cdf += p;
    }
    k
}

/// The point spread function as taps: one row applied along both axes (Gaussian), or a square
/// 2-D kernel (disk); each sums to 1.
pub(crate) enum Kernel {
    /// Taps of one row, applied along rows, then columns.
    Separable(Vec<f32>),
    /// Rows of a square kernel.
    Square(Vec<Vec<f32>>),
}

impl Kernel {
    /// The taps of `blur`.
    pub(crate) fn of(blur: &Blur) -> Kernel {
        match *blur {
            Blur::Gaussian { sigma_px } => {
                let r = (3.0 * sigma_px).ceil() as i64;
                let k: Vec<f64> = (-r..=r)
                    .map(|i| (-(i * i) as f64 / (2.0 * sigma_px * sigma_px)).exp())
                    .collect();
                let s: f64 = k.iter().sum();
                Kernel::Separable(k.iter().map(|v| (v / s) as f32).collect())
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
                Kernel::Square(
                    k.iter()
                        .map(|row| row.iter().map(|v| (v / total) as f32).collect())
                        .collect(),
                )
            }
        }
    }
}

/// Convolves row `src` (length `w`) with `taps` into `dst`, clamping at both ends: the interior
/// runs without index checks on the border.
#[inline(always)]
fn convolve_row(src: &[f32], taps: &[f32], dst: &mut [f32]) {
    let w = src.len();
    let r = taps.len() / 2;
    let at = |x: usize, i: usize| src[(x + i).saturating_sub(r).min(w - 1)];
    let edge = |x: usize| taps.iter().enumerate().map(|(i, k)| k * at(x, i)).sum();
    if w <= 2 * r {
        for (x, d) in dst.iter_mut().enumerate() {
            *d = edge(x);
        }
        return;
    }
    for x in (0..r).chain(w - r..w) {
        dst[x] = edge(x);
    }
    // The interior tap by tap along the row, which vectorises.
    let interior = &mut dst[r..w - r];
    interior.fill(0.0);
    for (i, k) in taps.iter().enumerate() {
        for (d, v) in interior.iter_mut().zip(&src[i..]) {
            *d += k * v;
        }
    }
}

/// Reusable working memory of [`ImageNoise::apply_into`], so that a loop over images does not
/// allocate per image.
#[derive(Debug, Default)]
pub struct SensorScratch {
    /// The horizontal pass of a separable blur.
    horizontal: Vec<f32>,
    /// The blurred image.
    blurred: Vec<f32>,
    /// One row of output in DN before quantisation.
    row: Vec<f32>,
    /// One row's expected electrons (with shot noise).
    electrons: Vec<f32>,
}

/// Samples the vertical blur pass keeps in registers at once (two AVX2 vectors).
const LANES: usize = 16;

/// Blurs `image` by `kernel` into `scratch.blurred` (rows unpadded), clamped at the borders: the
/// Gaussian as a horizontal pass over each row and a vertical pass down the rows, `LANES`
/// samples at a time, so both run along memory.
#[inline(always)]
fn blur_into(image: RadianceRows<'_>, kernel: &Kernel, scratch: &mut SensorScratch) {
    let (w, h) = (image.width, image.height);
    let out = &mut scratch.blurred;
    // Every sample is written below, so a reused buffer is not cleared first.
    out.resize(w * h, 0.0);
    match kernel {
        Kernel::Separable(taps) => {
            let r = taps.len() / 2;
            // Horizontal pass of every row, then rows accumulated with their vertical weights.
            let horizontal = &mut scratch.horizontal;
            horizontal.resize(w * h, 0.0);
            for (src, dst) in image.iter().zip(horizontal.chunks_exact_mut(w)) {
                convolve_row(src, taps, dst);
            }
            for (y, dst) in out.chunks_exact_mut(w).enumerate() {
                let row = |i: usize| {
                    let yy = (y + i).saturating_sub(r).min(h - 1);
                    &horizontal[yy * w..(yy + 1) * w]
                };
                // LANES samples at a time with every tap accumulated in registers (one store per
                // sample, not one per tap), the taps in order as a tap-by-tap pass adds them.
                let whole = w - w % LANES;
                for x in (0..whole).step_by(LANES) {
                    let mut acc = [0.0f32; LANES];
                    for (i, k) in taps.iter().enumerate() {
                        let src = &row(i)[x..x + LANES];
                        for (a, s) in acc.iter_mut().zip(src) {
                            *a += k * s;
                        }
                    }
                    dst[x..x + LANES].copy_from_slice(&acc);
                }
                for (x, d) in dst.iter_mut().enumerate().skip(whole) {
                    *d = taps
                        .iter()
                        .enumerate()
                        .fold(0.0, |acc, (i, k)| acc + k * row(i)[x]);
                }
            }
        }
        Kernel::Square(k) => {
            let r = (k.len() / 2) as i64;
            let clamp = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
            for y in 0..h {
                for x in 0..w {
                    let mut s = 0.0;
                    for (ky, row) in k.iter().enumerate() {
                        let source = image.row(clamp(y as i64 + ky as i64 - r, h));
                        for (kx, kv) in row.iter().enumerate() {
                            if *kv != 0.0 {
                                s += kv * source[clamp(x as i64 + kx as i64 - r, w)];
                            }
                        }
                    }
                    out[y * w + x] = s;
                }
            }
        }
    }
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
    /// its noise keyed by one draw from `rng` ([`NoiseKey::draw`]).
    pub fn apply(
        &self,
        image: &RadianceImage,
        rng: &mut impl Rng,
    ) -> Result<Gray16, NoiseSettingError> {
        self.apply_keyed(image, NoiseKey::draw(rng))
    }

    /// The sensor's output for radiance `image` with the noise of `key`.
    pub fn apply_keyed(
        &self,
        image: &RadianceImage,
        key: NoiseKey,
    ) -> Result<Gray16, NoiseSettingError> {
        let mut samples = Vec::new();
        self.apply_into(image, key, &mut SensorScratch::default(), &mut samples)?;
        Ok(ImageBuffer::from_raw(image.width, image.height, samples).expect("size matches"))
    }

    /// [`ImageNoise::apply_keyed`] into `samples` (row by row, `width * height` values),
    /// reusing its allocation and `scratch`'s.
    pub fn apply_into(
        &self,
        image: &RadianceImage,
        key: NoiseKey,
        scratch: &mut SensorScratch,
        samples: &mut Vec<u16>,
    ) -> Result<(), NoiseSettingError> {
        let rows = image.rows().ok_or_else(|| NoiseSettingError {
            key: "image",
            reason: format!(
                "a radiance image of {} x {} values (it holds {})",
                image.width,
                image.height,
                image.data.len()
            ),
        })?;
        self.apply_rows_into(rows, key, scratch, samples)
    }

    /// [`ImageNoise::apply_into`] on radiance rows that may be padded (a mapped readback
    /// buffer's, read in place). On an x86-64 CPU with AVX2 the same code runs eight lanes wide
    /// (no fused multiply-adds: the results are the same bit for bit).
    pub fn apply_rows_into(
        &self,
        image: RadianceRows<'_>,
        key: NoiseKey,
        scratch: &mut SensorScratch,
        samples: &mut Vec<u16>,
    ) -> Result<(), NoiseSettingError> {
        self.validate()?;
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: `sense_avx2` needs AVX2, which the CPU was just found to have.
            #[allow(unsafe_code)]
            unsafe {
                self.sense_avx2(image, key, scratch, samples);
            }
            return Ok(());
        }
        self.sense(image, key, scratch, samples);
        Ok(())
    }

    /// [`ImageNoise::sense`] compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[allow(unsafe_code)]
    #[target_feature(enable = "avx2")]
    unsafe fn sense_avx2(
        &self,
        image: RadianceRows<'_>,
        key: NoiseKey,
        scratch: &mut SensorScratch,
        samples: &mut Vec<u16>,
    ) {
        self.sense(image, key, scratch, samples);
    }

    /// The model on validated settings (inlined into each instruction-set variant).
    #[inline(always)]
    fn sense(
        &self,
        image: RadianceRows<'_>,
        key: NoiseKey,
        scratch: &mut SensorScratch,
        samples: &mut Vec<u16>,
    ) {
        let (w, h) = (image.width, image.height);
        let signal = match &self.blur {
            Some(blur) if w > 0 && h > 0 => {
                blur_into(image, &Kernel::of(blur), scratch);
                RadianceRows {
                    width: w,
                    height: h,
                    stride: w,
                    data: &scratch.blurred,
                }
            }
            _ => image,
        };
        let full = self.bit_depth.full_scale() as f32;
        let (contrast, exposure) = (self.contrast as f32, self.exposure as f32);
        let vignetting = self.vignetting as f32;
        let read = self.read_noise_dn as f32;
        let full_well = self.full_well_e.map(|e| e as f32);
        let (cx, cy) = (0.5 * (w as f32 - 1.0), 0.5 * (h as f32 - 1.0));
        let inv_corner_sq = 1.0 / (cx * cx + cy * cy).max(f32::MIN_POSITIVE);
        // Row by row in separate passes, each a straight loop the compiler vectorises.
        // Filled by index, not by `extend`: `extend` is a call of its own that the instruction
        // set variants do not inline, so it would run unvectorised.
        samples.resize(w * h, 0);
        let dn = &mut scratch.row;
        dn.resize(w, 0.0);
        let expected = &mut scratch.electrons;
        expected.resize(w, 0.0);
        for ((y, row), out) in signal
            .iter()
            .enumerate()
            .zip(samples.chunks_exact_mut(w.max(1)))
        {
            for (v, &radiance) in dn.iter_mut().zip(row) {
                *v = (0.5 + contrast * (radiance - 0.5)) * exposure;
            }
            if vignetting > 0.0 {
                let dy = y as f32 - cy;
                for (x, v) in dn.iter_mut().enumerate() {
                    let dx = x as f32 - cx;
                    *v *= 1.0 - vignetting * (dx * dx + dy * dy) * inv_corner_sq;
                }
            }
            let y32 = y as u32;
            if let Some(e) = full_well {
                // Shot and read noise from one hash per pixel: every pixel by the normal
                // approximation in one straight loop, then the dim ones again, exactly.
                let mut any_dim = false;
                for (electrons, v) in expected.iter_mut().zip(dn.iter()) {
                    *electrons = (*v * e).max(0.0);
                    any_dim |= *electrons < POISSON_EXACT_BELOW;
                }
                // A pixel's DN from its electrons drawn and the last two words of its hash.
                let exposed = |electrons: f32, [c, d]: [u32; 2]| {
                    let shot = electrons / e * full;
                    if read > 0.0 {
                        shot + read * gaussian(c, d)
                    } else {
                        shot
                    }
                };
                for (x, (v, &electrons)) in dn.iter_mut().zip(expected.iter()).enumerate() {
                    let [a, b, c, d] = pcg4d([x as u32, y32, key.0[0], key.0[1]]);
                    *v = exposed(poisson_approximate(electrons, a, b), [c, d]);
                }
                if any_dim {
                    for (x, (v, &electrons)) in dn.iter_mut().zip(expected.iter()).enumerate() {
                        if electrons < POISSON_EXACT_BELOW {
                            let [a, _, c, d] = pcg4d([x as u32, y32, key.0[0], key.0[1]]);
                            // No light draws no electrons: `poisson_exact(0, _)` is 0.
                            *v = exposed(poisson_exact(electrons, a), [c, d]);
                        }
                    }
                }
            } else {
                for v in dn.iter_mut() {
                    *v *= full;
                }
                if read > 0.0 {
                    // Two pixels from one hash, both branches of one Box-Muller draw.
                    let mut pairs = dn.chunks_exact_mut(2);
                    for (j, pair) in (&mut pairs).enumerate() {
                        let [_, _, c, d] = pcg4d([j as u32, y32, key.0[0], key.0[1]]);
                        let [n0, n1] = gaussian_pair(c, d);
                        pair[0] += read * n0;
                        pair[1] += read * n1;
                    }
                    if let [last] = pairs.into_remainder() {
                        let [_, _, c, d] = pcg4d([(w / 2) as u32, y32, key.0[0], key.0[1]]);
                        *last += read * gaussian(c, d);
                    }
                }
            }
            // Clamped first (NaN to 0), then rounded half up: the same as rounding, then
            // clamping. The integer is read from the low bits of `floor + 2^23`, exact below
            // 2^23, where a saturating `as u16` would not vectorise.
            for (sample, v) in out.iter_mut().zip(dn.iter()) {
                let rounded = (v.max(0.0).min(full) + 0.5).floor();
                *sample = ((rounded + 8_388_608.0).to_bits() & 0xffff) as u16;
            }
        }
    }

    /// [`ImageNoise::apply_into`] on both images of `frame`, each with its key (left, right).
    pub fn apply_pair_into(
        &self,
        frame: &StereoFrame,
        keys: [NoiseKey; 2],
        scratch: &mut SensorScratch,
        [left, right]: [&mut Vec<u16>; 2],
    ) -> Result<(), NoiseSettingError> {
        self.apply_into(&frame.left, keys[0], scratch, left)?;
        self.apply_into(&frame.right, keys[1], scratch, right)
    }

    /// The output as an 8-bit image (16-bit output is scaled down).
    pub fn to_gray8(&self, samples: &Gray16) -> image::GrayImage {
        let scale = 255.0 / self.bit_depth.full_scale();
        ImageBuffer::from_fn(samples.width(), samples.height(), |x, y| {
            Luma([(f64::from(samples.get_pixel(x, y)[0]) * scale).round() as u8])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The loop's own `ln`, `cos` and `sin` agree with the library's to single precision.
    #[test]
    fn fast_ln_cos_and_sin_match_the_library() {
        for k in 1..=100_000u32 {
            let u = k as f32 / 100_001.0;
            assert!(
                (ln(u) - u.ln()).abs() <= 2e-7 * u.ln().abs().max(1.0),
                "ln {u}"
            );
            let c = (std::f32::consts::TAU * u).cos();
            assert!(
                (cos_turns(u) - c).abs() < 1e-6,
                "cos {u}: {} {c}",
                cos_turns(u)
            );
            let s = (std::f32::consts::TAU * u).sin();
            assert!(
                (sin_turns(u) - s).abs() < 1e-6,
                "sin {u}: {} {s}",
                sin_turns(u)
            );
        }
        assert!((ln(unit(0)) - unit(0).ln()).abs() < 1e-5);
    }
}
