//! The analytic observer: exact stereo projections plus independent Gaussian pixel noise.

use handeye_solver::CalibrationData;
use rand::Rng;
use rand_distr::{Distribution, Normal};

/// An invalid noise setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoiseError {
    /// The pixel sigma is negative or not finite.
    #[error("pixel sigma must be finite and >= 0 px, got {0}")]
    InvalidSigma(f64),
}

/// Independent Gaussian noise on each of the four image coordinates of every observed point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelNoise {
    sigma_px: f64,
    normal: Normal<f64>,
}

impl PixelNoise {
    /// Noise of `sigma_px` pixels (1 sigma, per coordinate).
    pub fn new(sigma_px: f64) -> Result<Self, NoiseError> {
        if !(sigma_px.is_finite() && sigma_px >= 0.0) {
            return Err(NoiseError::InvalidSigma(sigma_px));
        }
        let normal = Normal::new(0.0, sigma_px).map_err(|_| NoiseError::InvalidSigma(sigma_px))?;
        Ok(Self { sigma_px, normal })
    }

    /// The sigma, pixels.
    pub fn sigma_px(&self) -> f64 {
        self.sigma_px
    }

    /// A copy of `exact` with noise drawn from `rng` added to every pixel coordinate, station by
    /// station and point by point in order (x_l, y_l, x_r, y_r).
    pub fn apply(&self, exact: &CalibrationData, rng: &mut impl Rng) -> CalibrationData {
        let mut noisy = exact.clone();
        for station in &mut noisy.stations {
            for point in &mut station.points {
                point.pixel.left.x += self.normal.sample(rng);
                point.pixel.left.y += self.normal.sample(rng);
                point.pixel.right.x += self.normal.sample(rng);
                point.pixel.right.y += self.normal.sample(rng);
            }
        }
        noisy
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handeye_solver::reference::ReferenceSetup;
    use rand::SeedableRng;

    #[test]
    fn noise_has_the_stated_sigma_and_is_reproducible() {
        let exact = ReferenceSetup::seed_protocol().observe_exact().unwrap();
        let noise = PixelNoise::new(0.4).unwrap();
        let a = noise.apply(&exact, &mut rand_chacha::ChaCha8Rng::seed_from_u64(3));
        let b = noise.apply(&exact, &mut rand_chacha::ChaCha8Rng::seed_from_u64(3));
        assert_eq!(a, b);
        let d: Vec<f64> = a
            .stations
            .iter()
            .zip(&exact.stations)
            .flat_map(|(n, e)| n.points.iter().zip(&e.points))
            .flat_map(|(n, e)| {
                [
                    n.pixel.left.x - e.pixel.left.x,
                    n.pixel.right.y - e.pixel.right.y,
                ]
            })
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let sd = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
        assert!(
            mean.abs() < 0.03 && (sd / 0.4 - 1.0).abs() < 0.05,
            "mean {mean} sd {sd}"
        );
    }

    #[test]
    fn negative_sigma_is_an_error() {
        assert!(PixelNoise::new(-1.0).is_err());
        assert!(PixelNoise::new(f64::NAN).is_err());
    }
}
