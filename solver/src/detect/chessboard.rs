//! Finding a chessboard: ChESS X-junction corners refined to the saddle point of a quadratic
//! surface fitted to the image (the `chess-corners` crate), labelled into a grid by the
//! `calib-targets-chessboard` crate, then identified here: the whole board's corners, the
//! labels turned to the board's own by the front face's handedness and the colour of the
//! squares (the square beside point 0 is black, a half turn would make it white).
//! The covariance and the detection's homography are `corners`'s.

use calib_targets_chessboard::{
    ChessboardCorner, ChessboardDetection, ChessboardDetector, ChessboardParams,
    detect_corner_frame,
};
use calib_targets_core::{DetectorConfig, GrayImageView, ImageRefiner};
use chess_corners::MultiscaleConfig;
use nalgebra::Point2;

use super::corners::{
    FoundCorners, beside_the_noise, corner_detection, eight_bit, square_levels, view_of,
};
use super::{BoardDetection, DetectError, DetectorOptions, GrayImage, homography};
use crate::target::Chessboard;

/// The corner finder's settings: ChESS with the saddle-point refiner, seeded on an image
/// pyramid of `levels` (each half the one before; 1 = the full image alone). Coarse to fine
/// is fast (ChESS runs on the coarsest level, then about each seed in the full image); the
/// full image alone finds more corners of a steep board, and a ChArUco board's corners need a
/// finer coarsest level than a chessboard's (a marker's border blurs into the white margin
/// about a corner at a quarter of the size). Each corner's covariance is
/// `corners::corner_sigma_px`'s, from the image's estimated noise and the squares' contrast
/// (the corner finder's own adds a floor measured on real lenses, 4x the error on these
/// images).
pub(super) fn corner_config(levels: u8) -> DetectorConfig {
    let mut config = DetectorConfig::chess();
    if levels > 1 {
        config.multiscale = MultiscaleConfig::pyramid(levels, MIN_LEVEL_PX, SEED_REACH_PX);
    }
    config.refiner = Some(ImageRefiner::saddle_point());
    config
}

/// The smallest side of a pyramid level, pixels (`chess-corners`'s default): a level smaller
/// than this is not made.
const MIN_LEVEL_PX: usize = 128;

/// The half-width about a coarse seed searched in the full image, coarsest-level pixels
/// (`chess-corners`'s default: 12 px of a 1280 px image seeded on a quarter of it).
const SEED_REACH_PX: u32 = 3;

/// The chessboard's corner-finder passes, each run only where those before leave corners
/// out: seeds on a quarter-size image, then the full image.
const CHESSBOARD_PASSES: [u8; 2] = [3, 1];

/// Finds and identifies the inner corners of `board` in `image`: none unless every row and
/// column of corners is seen (a chessboard's labels are known only then); a corner inside may
/// be missing.
pub(super) fn detect(
    image: &GrayImage,
    board: &Chessboard,
    options: &DetectorOptions,
) -> Result<BoardDetection, DetectError> {
    board.validate()?;
    let samples = eight_bit(image);
    let view = view_of(image, &samples);
    let need = board.cols * board.rows;
    let (found, noise_dn) =
        beside_the_noise(image, &samples, || find(image, &view, board, need, options));
    corner_detection(noise_dn, &board.model(), found?, need, options)
}

/// The identified corners of `board` (`need` of them) in `image`, whose 8-bit samples `view`
/// shows: each corner-finder pass where those before leave corners out, the most complete
/// identified grid kept (with its corner cloud's size).
fn find(
    image: &GrayImage,
    view: &GrayImageView<'_>,
    board: &Chessboard,
    need: usize,
    options: &DetectorOptions,
) -> Result<FoundCorners, DetectError> {
    let too_few = |found| DetectError::TooFewPoints {
        image: "the image",
        found,
        need: need.max(options.min_points),
    };
    let detector = ChessboardDetector::new(ChessboardParams::default())
        .map_err(|e| DetectError::InvalidSettings(e.to_string()))?;
    let mut best: Option<(ChessboardDetection, (Vec<usize>, f64), usize)> = None;
    let mut most = 0;
    for levels in CHESSBOARD_PASSES {
        let frame = detect_corner_frame(view, &corner_config(levels));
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
    let corners = ids
        .into_iter()
        .zip(&found.corners)
        .map(|(id, c)| {
            (
                id,
                Point2::new(f64::from(c.position.x), f64::from(c.position.y)),
            )
        })
        .collect();
    Ok(FoundCorners {
        corners,
        contrast,
        candidates,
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
    let squares = (0..rows - 1).flat_map(|row| {
        (0..cols - 1).map(move |col| {
            let centre = Point2::new(f64::from(col) + 0.5, f64::from(row) + 0.5);
            let black = Chessboard::is_black(col as usize + 1, row as usize + 1);
            (centre, black)
        })
    });
    let (black, white) = square_levels(image, &image_from_labels, squares)?;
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
