//! The noise tables: the pixel sigma per coordinate the rendered observer's detectors give for
//! an image noise and a target (the README's dot table, the corners' model), which the methods
//! are told and the analytic observer draws.

use handeye_sim::noise::image::ImageNoise;
use handeye_sim::render::pattern::PrintedBoard;
use handeye_solver::detect::corner_sigma_px;
use handeye_solver::target::Target;

/// Detector error per image coordinate on noise-free 8-bit renders of the reference board,
/// pixels (README, detection: 0.0011 px RMS distance to the truth over 400 images).
pub const DETECTOR_FLOOR_PX: f64 = 0.0011;

/// Detector error per DN of Gaussian read noise at a dot contrast of 204 DN (plate 0.9, dots
/// 0.1 of 8-bit full scale) on the reference set-up's stations (dots of
/// [`REFERENCE_DOT_RADIUS_PX`]), pixels per DN (README, detection: the noise table's slope at
/// the reference stations).
pub const DETECTOR_PX_PER_DN: f64 = 0.00267;

/// Dot radius in the image at the reference home (7.5 mm at 0.8 m, f = 1200 px), pixels.
pub const REFERENCE_DOT_RADIUS_PX: f64 = 11.25;

/// The detector's centroid window reaches this far past a dot's edge, pixels.
const WINDOW_MARGIN_PX: f64 = 3.0;

/// The detector's pixel sigma per coordinate that the noise tables predict for `noise` and
/// `target` seen at `focal_over_depth_px_per_m` (the focal length over the board's distance,
/// pixels per metre): for dots, the README's table of dots of that image radius; for a
/// chessboard's or a ChArUco board's corners, [`corner_sigma_px`] (a corner's fit window does
/// not grow with the square), at the contrast and noise in 8-bit DN.
pub fn predicted_pixel_sigma(
    noise: &ImageNoise,
    target: &Target,
    focal_over_depth_px_per_m: f64,
) -> f64 {
    match target {
        Target::Dots(grid) => dot_pixel_sigma(noise, focal_over_depth_px_per_m * grid.dot_radius_m),
        Target::Chessboard(_) | Target::Charuco(_) => {
            let (contrast_dn, sigma_dn) = contrast_and_noise_dn(noise, 0.68);
            let to_8_bit = 255.0 / noise.bit_depth.full_scale();
            corner_sigma_px(sigma_dn * to_8_bit, contrast_dn * to_8_bit)
        }
    }
}

/// Sensor levels (0-1 of full scale) of the rendered board's plate and ink under `noise`:
/// `0.5 + contrast (I - 0.5)`, exposed.
fn board_levels(noise: &ImageNoise) -> (f64, f64) {
    let level = |albedo: f64| (0.5 + noise.contrast * (albedo - 0.5)) * noise.exposure;
    let board = PrintedBoard::reference();
    (level(board.plate_albedo), level(board.ink_albedo))
}

/// The rendered board's ink-to-plate contrast in DN, and the noise in DN where shot noise
/// counts as read noise at `shot_level` (0-1 of full scale).
fn contrast_and_noise_dn(noise: &ImageNoise, shot_level: f64) -> (f64, f64) {
    let full = noise.bit_depth.full_scale();
    let (plate, ink) = board_levels(noise);
    let shot_var_dn = noise
        .full_well_e
        .map_or(0.0, |e| shot_level * full * full / e);
    (
        (plate - ink) * full,
        (noise.read_noise_dn.powi(2) + shot_var_dn).sqrt(),
    )
}

/// The dot detector's pixel sigma per coordinate that the README's noise table predicts for
/// `noise` with dots of `dot_radius_px`: the noise-free floor and the read-noise slope scaled to
/// the dot contrast in DN and to the dot size (the centroid's first-order variance grows as
/// `((R + 3) / R)^4` with the 3 px window margin), with photon shot noise as extra read noise
/// at the level [`centroid_shot_level`] weighs the samples by. Blur is not modelled (it changes
/// the error little).
fn dot_pixel_sigma(noise: &ImageNoise, dot_radius_px: f64) -> f64 {
    let radius = dot_radius_px.max(1.0);
    let size = |r: f64| ((r + WINDOW_MARGIN_PX) / r).powi(2);
    let size_factor = size(radius) / size(REFERENCE_DOT_RADIUS_PX);
    let (plate, dot) = board_levels(noise);
    let (contrast_dn, sigma_dn) =
        contrast_and_noise_dn(noise, centroid_shot_level(radius, plate, dot));
    let slope = DETECTOR_PX_PER_DN * 204.0 / contrast_dn * size_factor;
    (DETECTOR_FLOOR_PX.powi(2) + (slope * sigma_dn).powi(2)).sqrt()
}

/// The sensor level (0-1 of full scale) at which uniform noise would move the detector's
/// centroid as much as shot noise does, whose variance is proportional to each sample's level:
/// the mean of the plate and dot levels weighed by each sample's share of the centroid's
/// first-order variance. That share is the squared distance from the centre over the window
/// (the dot of `radius_px` and its 3 px margin of plate), plus the plate ring whose fitted plane
/// the darkness is measured against (its slope moves the centroid by the window's second
/// moment of `I / B`). For the reference dots (11.25 px, plate 0.9, dots 0.1) it is 0.68: the
/// plate counts for more than the dot's dark core (the mean level, 0.5, understates the shot
/// noise's effect by a third).
fn centroid_shot_level(radius_px: f64, plate: f64, dot: f64) -> f64 {
    // Per-axis second moments of a disk of radius r, in units of pi / 4: r^4.
    let inner = radius_px + WINDOW_MARGIN_PX;
    let outer = inner + (2.5f64).max(0.25 * radius_px);
    let (dot4, window4) = (radius_px.powi(4), inner.powi(4));
    let margin4 = window4 - dot4;
    let ring4 = outer.powi(4) - window4;
    // The window's second moment of I / B, which the plane's slope error multiplies.
    let darkness_moment = margin4 + dot4 * dot / plate;
    let plane = darkness_moment * darkness_moment / ring4;
    (plate * (margin4 + plane) + dot * dot4) / (window4 + plane)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shot level of the reference dots is the weighed mean the doc states, between the
    /// dot's and the plate's; read noise alone keeps the README noise table's 2 DN figure.
    #[test]
    fn shot_noise_weighs_the_plate_more_than_the_dark_core() {
        let level = centroid_shot_level(REFERENCE_DOT_RADIUS_PX, 0.9, 0.1);
        assert!((level - 0.679).abs() < 0.001, "{level}");
        let read_only = ImageNoise {
            read_noise_dn: 2.0,
            ..ImageNoise::default()
        };
        let sigma = dot_pixel_sigma(&read_only, REFERENCE_DOT_RADIUS_PX);
        assert!((sigma - 0.00545).abs() < 0.00001, "{sigma}");
        // Shot noise adds at the weighed level, not at the mean of plate and dot.
        let shot = ImageNoise {
            full_well_e: Some(1000.0),
            ..read_only
        };
        let with_shot = dot_pixel_sigma(&shot, REFERENCE_DOT_RADIUS_PX);
        let sigma_dn = (4.0 + level * 255.0 * 255.0 / 1000.0_f64).sqrt();
        let expected = (DETECTOR_FLOOR_PX.powi(2) + (DETECTOR_PX_PER_DN * sigma_dn).powi(2)).sqrt();
        assert!(
            (with_shot / expected - 1.0).abs() < 1e-12,
            "{with_shot} vs {expected}"
        );
    }
}
