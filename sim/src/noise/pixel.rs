//! The analytic observer's pixel noise: independent Gaussian noise on each image coordinate of
//! the exact projections, in place of rendering and detection.

use handeye_solver::{ObservedPoint, StereoPixel};
use nalgebra::Point2;
use rand::Rng;
use rand_distr::{Distribution, Normal};

/// `exact` with Gaussian noise of `sigma_px` pixels (1 sigma) added to each coordinate, drawn
/// from `rng` in the order left x, left y, right x, right y per point; `sigma_px` = 0 (or not a
/// valid sigma) leaves the points exact and draws nothing.
pub fn gaussian(exact: &[ObservedPoint], sigma_px: f64, rng: &mut impl Rng) -> Vec<ObservedPoint> {
    let normal = Normal::new(0.0, sigma_px).ok();
    let mut draw = || normal.map_or(0.0, |n| n.sample(rng));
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
