//! Finding a ChArUco board: ChESS corners refined to the image's saddle point (`chess-corners`,
//! as for a chessboard), the chessboard grid grown from them, the ArUco markers decoded in its
//! cells and the grid aligned to the board by them (the `calib-targets-charuco` crate). A
//! partial view is used: every corner the aligned grid holds keeps its OpenCV id. The
//! covariance and the detection's homography are `corners`'s.

use calib_targets_charuco::{CharucoDetector, CharucoParams, GrayImageView};
use nalgebra::{Matrix3, Point2};

use super::chessboard::corner_config;
use super::corners::{
    FoundCorners, IdentifiedCorners, beside_the_noise, corner_detection, eight_bit, square_levels,
    view_of,
};
use super::{BoardDetection, DetectError, DetectorOptions, GrayImage, homography};
use crate::target::Charuco;

/// Finds the inner corners of `board` in `image` that its decoded markers identify.
pub(super) fn detect(
    image: &GrayImage,
    board: &Charuco,
    options: &DetectorOptions,
) -> Result<BoardDetection, DetectError> {
    board.validate()?;
    let samples = eight_bit(image);
    let view = view_of(image, &samples);
    let (found, noise_dn) =
        beside_the_noise(image, &samples, || find(image, &view, board, options));
    // A part of the board is identified: the options' minimum is what it needs.
    corner_detection(
        noise_dn,
        &board.model(),
        found?,
        options.min_points,
        options,
    )
}

/// The corners of `board` in `image` (whose 8-bit samples `view` shows) that its markers
/// identify. Seeds on a half-size image first, then the full image, where each pass leaves
/// out corners the board's homography puts inside the image; then the image upscaled 2x
/// (ChESS's ring of 5 px then stays inside the white margin about a corner of small squares,
/// which a marker's border crosses otherwise), its corners refined again in the image itself
/// (a saddle fitted to interpolated samples is off by a hundredth of a pixel). A pass after
/// one that found part of the board looks only where that part puts the board. The pass that
/// identifies most is kept.
fn find(
    image: &GrayImage,
    view: &GrayImageView<'_>,
    board: &Charuco,
    options: &DetectorOptions,
) -> Result<FoundCorners, DetectError> {
    let upscaled = corner_config(1).with_upscale(chess_corners::UpscaleConfig::fixed(2));
    let passes = [
        (corner_config(2), false),
        (corner_config(1), false),
        (upscaled, true),
    ];
    let (mut corners, mut cloud): (IdentifiedCorners, usize) = (Vec::new(), 0);
    for (config, upscaled) in passes {
        let image_from_grid = image_from_grid(board, &corners);
        if image_from_grid.is_some_and(|h| corners.len() >= in_image(image, board, &h)) {
            break;
        }
        let region =
            image_from_grid.map_or(Region::whole(image), |h| Region::of_board(image, board, &h));
        let (more, more_cloud) = pass(view, region, board, config, upscaled)?;
        if more.len() > corners.len() {
            (corners, cloud) = (more, more_cloud);
        }
    }
    if corners.is_empty() {
        return Err(DetectError::TooFewPoints {
            image: "the image",
            found: 0,
            need: options.min_points,
        });
    }
    let contrast = contrast(image, board, &corners).unwrap_or(0.0);
    Ok(FoundCorners {
        corners,
        contrast,
        candidates: cloud,
    })
}

/// A rectangle of the image, pixels: its top-left sample and its size.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Region {
    x0: usize,
    y0: usize,
    width: usize,
    height: usize,
}

impl Region {
    /// The whole of `image`.
    fn whole(image: &GrayImage) -> Self {
        Self {
            x0: 0,
            y0: 0,
            width: image.width(),
            height: image.height(),
        }
    }

    /// The part of `image` that holds `board` where `image_from_grid` puts it: the bounding
    /// box of its squares (one square beyond the outer corners) grown by another square on
    /// every side, so that the corner finder's ring and the markers' cells about the outer
    /// corners are inside; the whole image where the board's image is not finite.
    fn of_board(image: &GrayImage, board: &Charuco, image_from_grid: &Matrix3<f64>) -> Self {
        let (cols, rows) = (board.inner_cols() as f64, board.inner_rows() as f64);
        let outline = [
            (-2.0, -2.0),
            (cols + 1.0, -2.0),
            (-2.0, rows + 1.0),
            (cols + 1.0, rows + 1.0),
        ];
        // The box of the outline's image (a quadrilateral, convex for a board seen from the
        // front); an edge of the board behind the camera leaves the whole image.
        let corners: Option<Vec<Point2<f64>>> = outline
            .iter()
            .map(|&(c, r)| homography::apply(image_from_grid, &Point2::new(c, r)))
            .collect();
        let Some(corners) =
            corners.filter(|c| c.iter().all(|p| p.x.is_finite() && p.y.is_finite()))
        else {
            return Self::whole(image);
        };
        // The pixels the coordinates `v` span, clamped to `0..size`.
        let span = |v: &mut dyn Iterator<Item = f64>, size: usize| {
            let (min, max) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
            let size = size as f64;
            (
                min.floor().clamp(0.0, size) as usize,
                max.ceil().clamp(0.0, size) as usize,
            )
        };
        let (x0, x1) = span(&mut corners.iter().map(|p| p.x), image.width());
        let (y0, y1) = span(&mut corners.iter().map(|p| p.y), image.height());
        if x1 <= x0 || y1 <= y0 {
            return Self::whole(image);
        }
        Self {
            x0,
            y0,
            width: x1 - x0,
            height: y1 - y0,
        }
    }

    /// The region's samples of the `width`-wide `samples`, row by row.
    fn samples(&self, samples: &[u8], width: usize) -> Vec<u8> {
        (self.y0..self.y0 + self.height)
            .flat_map(|y| &samples[y * width + self.x0..y * width + self.x0 + self.width])
            .copied()
            .collect()
    }
}

/// One detection with the corner finder's `config` in `region` of the image `view`: the
/// corners its markers identify, by id, in the image's pixels (`refine`d again in the image
/// where the finder ran on an upscaled one), less those that disagree with their neighbours,
/// and the size of the corner cloud.
fn pass(
    view: &GrayImageView<'_>,
    region: Region,
    board: &Charuco,
    config: calib_targets_core::DetectorConfig,
    refine: bool,
) -> Result<(IdentifiedCorners, usize), DetectError> {
    let cropped;
    let view = if region.width == view.width && region.height == view.height {
        *view
    } else {
        cropped = region.samples(view.data, view.width);
        GrayImageView {
            width: region.width,
            height: region.height,
            data: &cropped,
        }
    };
    let need = board.inner_cols() * board.inner_rows();
    let mut params = CharucoParams::for_board(board.spec());
    params.chess = config;
    let detector =
        CharucoDetector::new(params).map_err(|e| DetectError::InvalidSettings(e.to_string()))?;
    let cloud = detector.detect_corners(&view);
    let Ok(found) = detector.detect_with_corners(&view, &cloud) else {
        return Ok((Vec::new(), cloud.len()));
    };
    let corners = found
        .corners
        .iter()
        .filter(|c| (c.id as usize) < need)
        .map(|c| {
            let pixel = Point2::new(f64::from(c.position.x), f64::from(c.position.y));
            (c.id as usize, pixel)
        })
        .collect();
    let corners = if refine {
        refined_in_the_image(&view, corners)
    } else {
        corners
    };
    let offset = nalgebra::Vector2::new(region.x0 as f64, region.y0 as f64);
    let corners = corners
        .into_iter()
        .map(|(id, p)| (id, p + offset))
        .collect();
    Ok((
        consistent_with_neighbours(corners, board.inner_cols()),
        cloud.len(),
    ))
}

/// The `corners` (found on the image upscaled) refined to the saddle point of the image's own
/// samples; a corner the refiner rejects keeps its place.
fn refined_in_the_image(view: &GrayImageView<'_>, corners: IdentifiedCorners) -> IdentifiedCorners {
    use chess_corners_core::{CornerRefiner, RefineContext, RefineStatus};
    let Some(image) =
        chess_corners_core::ImageView::from_u8_slice(view.width, view.height, view.data)
    else {
        return corners;
    };
    let mut refiner = chess_corners_core::SaddlePointRefiner::new(
        chess_corners_core::SaddlePointConfig::default(),
    );
    let reach = f64::from(refiner.radius()) + 2.0;
    let (w, h) = (view.width as f64, view.height as f64);
    corners
        .into_iter()
        .map(|(id, p)| {
            if p.x < reach || p.y < reach || p.x > w - 1.0 - reach || p.y > h - 1.0 - reach {
                return (id, p);
            }
            let r = refiner.refine(
                [p.x as f32, p.y as f32],
                RefineContext::new(Some(image), None),
            );
            if r.status == RefineStatus::Accepted {
                (id, Point2::new(f64::from(r.x), f64::from(r.y)))
            } else {
                (id, p)
            }
        })
        .collect()
}

/// Corner `id`'s place in the board's corner grid of `cols` columns: (column, row).
fn grid_point(id: usize, cols: usize) -> Point2<f64> {
    Point2::new((id % cols) as f64, (id / cols) as f64)
}

/// The homography from the board's corner grid (column, row) to the image that the found
/// `corners` fit; `None` with fewer than 4.
fn image_from_grid(board: &Charuco, corners: &[(usize, Point2<f64>)]) -> Option<Matrix3<f64>> {
    let cols = board.inner_cols();
    let (from, to): (Vec<Point2<f64>>, Vec<Point2<f64>>) = corners
        .iter()
        .map(|(id, p)| (grid_point(*id, cols), *p))
        .unzip();
    homography::fit_homography(&from, &to)
}

/// How many of the board's corners `image_from_grid` puts inside the image, at least a corner
/// finder's reach (6 px) from its edge.
fn in_image(image: &GrayImage, board: &Charuco, image_from_grid: &Matrix3<f64>) -> usize {
    let cols = board.inner_cols();
    let (w, h) = (image.width() as f64, image.height() as f64);
    (0..cols * board.inner_rows())
        .map(|id| grid_point(id, cols))
        .filter_map(|g| homography::apply(image_from_grid, &g))
        .filter(|p| p.x >= 6.0 && p.y >= 6.0 && p.x <= w - 7.0 && p.y <= h - 7.0)
        .count()
}

/// How far (pixels) a corner may lie from where the homography of its neighbours puts it: a
/// corner's noise is hundredths of a pixel and a lens bends a square's image by less than this,
/// while a corner beside an occluder or the plate's edge, re-found on an edge that is not the
/// board's, lies a pixel and more off.
const NEIGHBOUR_TOLERANCE_PX: f64 = 0.3;

/// The corners less those that disagree with their neighbours: each corner is predicted by the
/// homography of the corners within one square of it (two where one gives fewer than five),
/// and the one furthest from its prediction is dropped while it is over
/// [`NEIGHBOUR_TOLERANCE_PX`] off. A corner with too few neighbours to predict it is kept.
fn consistent_with_neighbours(mut corners: IdentifiedCorners, cols: usize) -> IdentifiedCorners {
    let grid = |id: usize| grid_point(id, cols);
    loop {
        let worst = (0..corners.len())
            .filter_map(|k| {
                let at = grid(corners[k].0);
                let neighbours = |reach: f64| -> (Vec<Point2<f64>>, Vec<Point2<f64>>) {
                    corners
                        .iter()
                        .enumerate()
                        .filter(|&(j, (id, _))| {
                            let g = grid(*id);
                            j != k && (g.x - at.x).abs() <= reach && (g.y - at.y).abs() <= reach
                        })
                        .map(|(_, (id, pixel))| (grid(*id), *pixel))
                        .unzip()
                };
                let (mut from, mut to) = neighbours(1.0);
                if from.len() < 5 {
                    (from, to) = neighbours(2.0);
                }
                if from.len() < 5 {
                    return None;
                }
                let h = homography::fit_homography(&from, &to)?;
                let off = (homography::apply(&h, &at)? - corners[k].1).norm();
                Some((k, off))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match worst {
            Some((k, off)) if off > NEIGHBOUR_TOLERANCE_PX => {
                corners.remove(k);
            }
            _ => return corners,
        }
    }
}

/// The squares' contrast (white less black, 0-1 of full scale) about the found corners: the
/// black squares' centres against the white squares' margins (the middle of the strip above
/// each marker), through the homography from OpenCV's board frame in squares to the image.
fn contrast(image: &GrayImage, board: &Charuco, corners: &[(usize, Point2<f64>)]) -> Option<f64> {
    let cols = board.inner_cols();
    let squares: Vec<Point2<f64>> = corners
        .iter()
        .map(|(id, _)| Point2::new((id % cols + 1) as f64, (id / cols + 1) as f64))
        .collect();
    let pixels: Vec<Point2<f64>> = corners.iter().map(|(_, p)| *p).collect();
    let image_from_squares: Matrix3<f64> = homography::fit_homography(&squares, &pixels)?;
    let margin = 0.25 * (1.0 - board.marker_m / board.square_m);
    let seen = |i: usize, j: usize| {
        squares
            .iter()
            .any(|s| (s.x - i as f64 - 0.5).abs() <= 0.5 && (s.y - j as f64 - 0.5).abs() <= 0.5)
    };
    let samples = (0..board.squares_y).flat_map(|j| {
        (0..board.squares_x).filter_map(move |i| {
            let black = board.marker_at(i as i64, j as i64).is_none();
            let y = if black { 0.5 } else { margin };
            seen(i, j).then_some((Point2::new(i as f64 + 0.5, j as f64 + y), black))
        })
    });
    let (black, white) = square_levels(image, &image_from_squares, samples.collect::<Vec<_>>())?;
    Some((white - black).max(0.0))
}
