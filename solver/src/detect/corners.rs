//! What the chessboard and ChArUco detectors share: the 8-bit samples their corner finder reads,
//! a corner's covariance from the image's noise and the squares' contrast, and the detection
//! built from identified corners (sorted by id, with the board-to-image homography).
//!
//! A corner's image is the image of the corner through any lens (a point goes to a point), so
//! no correction is needed, unlike a dot's.

use calib_targets_core::GrayImageView;
use nalgebra::{Matrix2, Matrix3, Point2};

use super::{BoardDetection, DetectError, DetectedPoint, DetectorOptions, GrayImage, homography};
use crate::Board;

/// Corner error per image coordinate on noise-free 8-bit renders (the rounding to 8 bits
/// included), pixels: 40 views to 60 degrees of tilt, squares of 30-65 px
/// (`chessboard_corners_are_found_whole_and_within_hundredths_of_a_pixel` in the sim tests).
pub const CORNER_FLOOR_PX: f64 = 0.0108;

/// Corner error per image coordinate per DN of Gaussian read noise at a contrast of 204 DN
/// (plate 0.9, ink 0.1 of 8-bit full scale), pixels per DN: the same views at 2 DN with 0.8 px
/// of blur, the floor taken out in quadrature. It scales with the noise over the contrast.
pub const CORNER_PX_PER_DN: f64 = 0.0048;

/// A corner's standard error per image coordinate, pixels, at read noise `noise_dn` and
/// ink-to-plate `contrast_dn` (both in 8-bit DN): [`CORNER_FLOOR_PX`] and
/// [`CORNER_PX_PER_DN`] in quadrature.
pub fn corner_sigma_px(noise_dn: f64, contrast_dn: f64) -> f64 {
    let slope = CORNER_PX_PER_DN * 204.0 / contrast_dn.max(1.0);
    (CORNER_FLOOR_PX.powi(2) + (slope * noise_dn).powi(2)).sqrt()
}

/// The image rounded to 8-bit samples, as the corner finder reads it (images of a higher bit
/// depth lose their lower bits here): each sample scaled to 0-255, clamped, and rounded to the
/// nearest integer (a tie to the even one; an 8- or 16-bit source has no ties). The rounding
/// is the float adder's: adding 2^23 leaves the rounded integer in the low mantissa bits, a
/// loop the compiler vectorises (5x faster than a float-to-integer cast, which it does not).
pub(super) fn eight_bit(image: &GrayImage) -> Vec<u8> {
    const ROUNDER: f32 = 8_388_608.0; // 2^23: one unit in the last place is 1
    image
        .data()
        .iter()
        .map(|v| ((v * 255.0).clamp(0.0, 255.0) + ROUNDER).to_bits() as u8)
        .collect()
}

/// The corner finder's view of `samples`, the 8-bit samples of `image`.
pub(super) fn view_of<'a>(image: &GrayImage, samples: &'a [u8]) -> GrayImageView<'a> {
    GrayImageView {
        width: image.width(),
        height: image.height(),
        data: samples,
    }
}

/// The mean samples (0-1 of full scale) of the `(point, black)` sample points (in the units
/// `image_from_squares` maps from) that fall inside the image, black and white apart; `None`
/// where either colour has no sample.
pub(super) fn square_levels(
    image: &GrayImage,
    image_from_squares: &Matrix3<f64>,
    samples: impl IntoIterator<Item = (Point2<f64>, bool)>,
) -> Option<(f64, f64)> {
    let (mut black, mut white) = ((0.0, 0usize), (0.0, 0usize));
    for (at, is_black) in samples {
        let p = homography::apply(image_from_squares, &at)?;
        let (x, y) = (p.x.round(), p.y.round());
        if x < 0.0 || y < 0.0 || x >= image.width() as f64 || y >= image.height() as f64 {
            continue;
        }
        let slot = if is_black { &mut black } else { &mut white };
        slot.0 += f64::from(image.at(x as usize, y as usize));
        slot.1 += 1;
    }
    (black.1 > 0 && white.1 > 0).then(|| (black.0 / black.1 as f64, white.0 / white.1 as f64))
}

/// Corners identified by board id, each with its pixel.
pub(super) type IdentifiedCorners = Vec<(usize, Point2<f64>)>;

/// What a corner detector identified in one image.
pub(super) struct FoundCorners {
    /// The corners: board id, pixel.
    pub corners: IdentifiedCorners,
    /// The squares' contrast, white less black, 0-1 of full scale.
    pub contrast: f64,
    /// How many corners the corner finder found, identified or not.
    pub candidates: usize,
}

/// `find` (the corner finder's work) beside the estimate of `image`'s read noise from its
/// 8-bit `samples` (DN, the rounding the floor of [`corner_sigma_px`] holds taken out), on
/// two of rayon's threads where it has them: the grid stage of a corner finder runs on one
/// thread, and the estimate (0.2 ms of a 1280 x 960 image) then costs nothing. Either result
/// is the same on any thread count.
pub(super) fn beside_the_noise<T: Send>(
    image: &GrayImage,
    samples: &[u8],
    find: impl FnOnce() -> T + Send,
) -> (T, f64) {
    let noise_dn = || {
        chess_corners::estimate_noise_sigma_u8(samples, image.width() as u32, image.height() as u32)
            .ok()
            .flatten()
            .map_or(0.0, |s| (f64::from(s).powi(2) - 1.0 / 12.0).max(0.0).sqrt())
    };
    rayon::join(find, noise_dn)
}

/// The detection of the identified corners `found` of `model`: sorted by id, each with
/// [`corner_sigma_px`]'s covariance at the image's read noise `noise_dn` (DN, from
/// [`beside_the_noise`]) and the squares' contrast, the homography fitted to them, the corner
/// finder's other candidates as unidentified; too few (of the board's `need`) where fewer
/// than the options' minimum remain.
pub(super) fn corner_detection(
    noise_dn: f64,
    model: &Board,
    found: FoundCorners,
    need: usize,
    options: &DetectorOptions,
) -> Result<BoardDetection, DetectError> {
    let FoundCorners {
        corners: mut found,
        contrast,
        candidates,
    } = found;
    let too_few = |found| DetectError::TooFewPoints {
        image: "the image",
        found,
        need: need.max(options.min_points),
    };
    if found.len() < options.min_points {
        return Err(too_few(found.len()));
    }
    let variance = corner_sigma_px(noise_dn, contrast * 255.0).powi(2);
    found.sort_by_key(|(id, _)| *id);
    let points: Vec<DetectedPoint> = found
        .into_iter()
        .map(|(id, pixel)| DetectedPoint {
            id,
            pixel,
            covariance_px: Matrix2::identity() * variance,
        })
        .collect();
    let board_xy: Vec<Point2<f64>> = points
        .iter()
        .map(|p| Point2::new(model.points[p.id].x, model.points[p.id].y))
        .collect();
    let image_xy: Vec<Point2<f64>> = points.iter().map(|p| p.pixel).collect();
    let image_from_board =
        homography::fit_homography(&board_xy, &image_xy).ok_or(too_few(points.len()))?;
    let squared: f64 = board_xy
        .iter()
        .zip(&image_xy)
        .filter_map(|(b, i)| Some((homography::apply(&image_from_board, b)? - i).norm_squared()))
        .sum();
    Ok(BoardDetection {
        unidentified: candidates.saturating_sub(points.len()),
        homography_rms_px: (squared / points.len() as f64).sqrt(),
        points,
        image_from_board,
    })
}
