//! Finding a chessboard: ChESS X-junction corners refined to the saddle point of a quadratic
//! surface fitted to the image (the `chess-corners` crate), labelled into a grid by the
//! `calib-targets-chessboard` crate, then identified here: the whole board's corners, the
//! labels turned to the board's own by the front face's handedness and the colour of the
//! squares (the square beside point 0 is black, a half turn would make it white).
//!
//! The corner finder reads 8-bit samples: images of a higher bit depth are rounded to 8 bits
//! first. A corner's image is the image of the corner through any lens (a point goes to a point),
//! so no correction is needed, unlike a dot's.

use calib_targets_chessboard::{
    ChessboardCorner, ChessboardDetection, ChessboardDetector, ChessboardParams, GrayImageView,
    detect_corner_frame,
};
use calib_targets_core::{DetectorConfig, ImageRefiner};
use nalgebra::{Matrix2, Point2};

use super::{BoardDetection, DetectError, DetectedPoint, DetectorOptions, GrayImage, homography};
use crate::target::Chessboard;

/// The corner finder's settings: ChESS, coarse-to-fine (seeds on a pyramid, refined in the
/// full image: fast) or on the full image alone (finds more corners of a steep board), and the
/// saddle-point refiner. Each corner's covariance is [`corner_sigma_px`]'s, from the image's
/// estimated noise and the squares' contrast (the corner finder's own adds a floor measured on
/// real lenses, 4x the error on these images).
fn corner_config(coarse_to_fine: bool) -> DetectorConfig {
    let mut config = if coarse_to_fine {
        DetectorConfig::chess_multiscale()
    } else {
        DetectorConfig::chess()
    };
    config.refiner = Some(ImageRefiner::saddle_point());
    config
}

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

/// Finds and identifies the inner corners of `board` in `image`: none unless every row and
/// column of corners is seen (a chessboard's labels are known only then); a corner inside may
/// be missing.
pub(super) fn detect(
    image: &GrayImage,
    board: &Chessboard,
    options: &DetectorOptions,
) -> Result<BoardDetection, DetectError> {
    board.validate()?;
    let samples: Vec<u8> = image
        .data()
        .iter()
        .map(|v| (v * 255.0 + 0.5).clamp(0.0, 255.0) as u8)
        .collect();
    let view = GrayImageView {
        width: image.width(),
        height: image.height(),
        data: &samples,
    };
    let need = board.cols * board.rows;
    let too_few = |found| DetectError::TooFewPoints {
        image: "the image",
        found,
        need: need.max(options.min_points),
    };
    let detector = ChessboardDetector::new(ChessboardParams::default())
        .map_err(|e| DetectError::InvalidSettings(e.to_string()))?;
    // Coarse to fine first; where that leaves corners out, the full image too, and the more
    // complete of the two identified grids (with its corner cloud's size).
    let mut best: Option<(ChessboardDetection, (Vec<usize>, f64), usize)> = None;
    let mut most = 0;
    for coarse_to_fine in [true, false] {
        let frame = detect_corner_frame(&view, &corner_config(coarse_to_fine));
        let Some(found) = detector.detect(&frame.corners) else {
            continue;
        };
        most = most.max(found.corners.len());
        let better = best
            .as_ref()
            .is_none_or(|(b, _, _)| found.corners.len() > b.corners.len());
        if better && let Some(identified) = identify(image, board, &found.corners) {
            best = Some((found, identified, frame.corners.len()));
        }
        if best
            .as_ref()
            .is_some_and(|(b, _, _)| b.corners.len() == need)
        {
            break;
        }
    }
    let (found, (ids, contrast), candidates) = best.ok_or(too_few(most))?;
    // The image's noise less the rounding the floor holds, in DN.
    let noise_dn = chess_corners::estimate_noise_sigma_u8(
        &samples,
        image.width() as u32,
        image.height() as u32,
    )
    .ok()
    .flatten()
    .map_or(0.0, |s| (f64::from(s).powi(2) - 1.0 / 12.0).max(0.0).sqrt());
    let variance = corner_sigma_px(noise_dn, contrast * 255.0).powi(2);
    let mut points: Vec<DetectedPoint> = found
        .corners
        .iter()
        .zip(ids)
        .map(|(c, id)| DetectedPoint {
            id,
            pixel: Point2::new(f64::from(c.position.x), f64::from(c.position.y)),
            covariance_px: Matrix2::identity() * variance,
        })
        .collect();
    points.sort_by_key(|p| p.id);
    let model = board.model();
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
    let homography_rms_px = (squared / points.len() as f64).sqrt();
    if points.len() < options.min_points {
        return Err(too_few(points.len()));
    }
    Ok(BoardDetection {
        unidentified: candidates.saturating_sub(points.len()),
        points,
        image_from_board,
        homography_rms_px,
    })
}

/// The board ids of the labelled `corners` (in their order) and the contrast of the board's
/// squares (the white squares' mean sample less the black ones', 0-1 of full scale), or `None`
/// where their grid does
/// not span the board (every row and column of corners seen; a corner may be missing inside).
/// The grid labels `(u, v)` are the board's `(col, row)` up to a transposition and flips: the
/// grid's extent decides the transposition (the counts differ), the front face's handedness
/// leaves the labels or their half turn, and the half turn swaps every square's colour, so the
/// squares the labelling calls black must be the darker.
fn identify(
    image: &GrayImage,
    board: &Chessboard,
    corners: &[ChessboardCorner],
) -> Option<(Vec<usize>, f64)> {
    let (cols, rows) = (board.cols as i32, board.rows as i32);
    let u_max = corners.iter().map(|c| c.grid.u).max()?;
    let v_max = corners.iter().map(|c| c.grid.v).max()?;
    let u_min = corners.iter().map(|c| c.grid.u).min()?;
    let v_min = corners.iter().map(|c| c.grid.v).min()?;
    if (u_min, v_min) != (0, 0) {
        return None;
    }
    let transposed = match (u_max + 1, v_max + 1) {
        (u, v) if (u, v) == (cols, rows) => false,
        (u, v) if (u, v) == (rows, cols) => true,
        _ => return None,
    };
    let labels: Vec<(i32, i32)> = corners
        .iter()
        .map(|c| {
            if transposed {
                (c.grid.v, c.grid.u)
            } else {
                (c.grid.u, c.grid.v)
            }
        })
        .collect();
    let pixels: Vec<Point2<f64>> = corners
        .iter()
        .map(|c| Point2::new(f64::from(c.position.x), f64::from(c.position.y)))
        .collect();
    let at = |labels: &[(i32, i32)]| -> Option<nalgebra::Matrix3<f64>> {
        let grid: Vec<Point2<f64>> = labels
            .iter()
            .map(|&(c, r)| Point2::new(f64::from(c), f64::from(r)))
            .collect();
        homography::fit_homography(&grid, &pixels)
    };
    let image_from_labels = at(&labels)?;
    // Seen from its front, the board's x and y turn the other way round from the image's (the
    // camera looks along the board's -z): a labelling that turns them the same way is mirrored.
    let centre = Point2::new(0.5 * f64::from(cols - 1), 0.5 * f64::from(rows - 1));
    let mirrored = homography::jacobian(&image_from_labels, &centre)?.determinant() > 0.0;
    let labels: Vec<(i32, i32)> = if mirrored {
        labels.iter().map(|&(c, r)| (cols - 1 - c, r)).collect()
    } else {
        labels
    };
    let image_from_labels = at(&labels)?;
    // The mean sample of the inner squares by the colour these labels give them: square
    // (col + 1, row + 1) of the board lies between corners (col, row) and (col + 1, row + 1).
    let (mut black, mut white) = ((0.0, 0usize), (0.0, 0usize));
    for row in 0..rows - 1 {
        for col in 0..cols - 1 {
            let centre = Point2::new(f64::from(col) + 0.5, f64::from(row) + 0.5);
            let p = homography::apply(&image_from_labels, &centre)?;
            let (x, y) = (p.x.round(), p.y.round());
            if x < 0.0 || y < 0.0 || x >= image.width() as f64 || y >= image.height() as f64 {
                continue;
            }
            let value = f64::from(image.at(x as usize, y as usize));
            let slot = if Chessboard::is_black(col as usize + 1, row as usize + 1) {
                &mut black
            } else {
                &mut white
            };
            slot.0 += value;
            slot.1 += 1;
        }
    }
    if black.1 == 0 || white.1 == 0 {
        return None;
    }
    let (black, white) = (black.0 / black.1 as f64, white.0 / white.1 as f64);
    let turned = black > white;
    let ids = labels
        .iter()
        .map(|&(col, row)| {
            let (col, row) = if turned {
                (cols - 1 - col, rows - 1 - row)
            } else {
                (col, row)
            };
            (row * cols + col) as usize
        })
        .collect();
    Some((ids, (white - black).abs()))
}
