//! The analytic observer's pixel noise: independent noise on each image coordinate of the exact
//! projections, in place of rendering and detection. Gaussian, or Student-t for the heavy tails
//! of real detections (occasional gross errors).

use handeye_solver::{ObservedPoint, StereoPixel};
use nalgebra::Point2;
use rand::Rng;
use rand_distr::{Distribution, Normal, StudentT};

/// The distribution of the noise on one image coordinate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PixelNoise {
    /// Normal, with this standard deviation in pixels.
    Gaussian {
        /// Standard deviation, pixels.
        sigma_px: f64,
    },
    /// Student-t with `dof` degrees of freedom (> 2), scaled to this standard deviation.
    StudentT {
        /// Standard deviation, pixels.
        sigma_px: f64,
        /// Degrees of freedom.
        dof: f64,
    },
}

/// `exact` with `noise` added to each coordinate, drawn from `rng` in the order left x, left y,
/// right x, right y per point; a zero (or invalid) sigma or, for Student-t, degrees of freedom
/// not above 2 leave the points exact and draw nothing.
pub fn perturbed(
    exact: &[ObservedPoint],
    noise: PixelNoise,
    rng: &mut impl Rng,
) -> Vec<ObservedPoint> {
    let normal = match noise {
        PixelNoise::Gaussian { sigma_px } => Normal::new(0.0, sigma_px).ok(),
        PixelNoise::StudentT { .. } => None,
    };
    let student = match noise {
        PixelNoise::StudentT { sigma_px, dof } if dof > 2.0 && sigma_px > 0.0 => StudentT::new(dof)
            .ok()
            .map(|t| (t, sigma_px * ((dof - 2.0) / dof).sqrt())),
        _ => None,
    };
    let mut draw = || match (&normal, &student) {
        (Some(n), _) => n.sample(rng),
        (None, Some((t, scale))) => scale * t.sample(rng),
        (None, None) => 0.0,
    };
    exact
        .iter()
        .map(|e| ObservedPoint {
            id: e.id,
            pixel: StereoPixel {
                left: Point2::new(e.pixel.left.x + draw(), e.pixel.left.y + draw()),
                right: Point2::new(e.pixel.right.x + draw(), e.pixel.right.y + draw()),
            },
            pixel_covariance: None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The Student-t noise has the standard deviation asked for and the heavy tails the
    /// Gaussian lacks.
    #[test]
    fn student_t_noise_has_the_asked_sigma_and_heavy_tails() {
        let exact = vec![
            ObservedPoint {
                id: 0,
                pixel: StereoPixel {
                    left: Point2::new(100.0, 200.0),
                    right: Point2::new(80.0, 200.0),
                },
                pixel_covariance: None,
            };
            50_000
        ];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let noise = PixelNoise::StudentT {
            sigma_px: 0.1,
            dof: 5.0,
        };
        let noisy = perturbed(&exact, noise, &mut rng);
        let d: Vec<f64> = noisy
            .iter()
            .zip(&exact)
            .flat_map(|(p, e)| {
                let l = p.pixel.left - e.pixel.left;
                let r = p.pixel.right - e.pixel.right;
                [l.x, l.y, r.x, r.y]
            })
            .collect();
        let n = d.len() as f64;
        let sigma = (d.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
        assert!((sigma - 0.1).abs() < 0.004, "sigma {sigma}");
        // Beyond 4 sigma: a Gaussian puts 6.3e-5 there, t(5) scaled to unit variance 2.7e-3.
        let tail = d.iter().filter(|x| x.abs() > 0.4).count() as f64 / n;
        assert!(tail > 1.5e-3 && tail < 4e-3, "tail {tail}");
    }
}
