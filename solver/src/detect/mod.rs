//! Finding the board ([`Target`]) in one image or a pair and measuring it in 3-D: sub-pixel
//! dot centres or chessboard corners identified by id, the pair's agreement check (a rectified
//! pair's rows), triangulation with covariances (eq. (1) for a rectified pair), and the board
//! pose (Kabsch, then refined on the stereo reprojection error). A chessboard's corners are
//! found as `chessboard` says, a ChArUco board's as `charuco` says; the rest of this page is
//! the dot board's.
//!
//! # Pattern
//! The board is a [`DotGrid`]: dark dots on a light plate, dot `id = row * cols + col` at the
//! position of [`Board::grid`](crate::Board::grid), and three larger *marker* dots at ids 0, 1 and
//! `cols` (an L in the corner at the most negative board x and y) that fix the board's orientation.
//!
//! # Method
//! 1. **Candidates** (`blobs`): a local threshold halfway between the dark and light levels of
//!    each 16 px tile's neighbourhood, run-length connected components, and a shape test (filled,
//!    convex, elliptical, away from the image border).
//! 2. **Sub-pixel centre**: the centroid of `B - I` over an elliptical window around the dot, with
//!    `B` a plane fitted to the plate around it; a window whose surround is not clean plate (an
//!    occluding link, the plate's edge, a neighbour) rejects the dot rather than biasing it.
//! 3. **Identification** (`identify`): the three markers by size and their L's handedness
//!    (fixed, because only the board's front face is ever seen), then growth over grid neighbours
//!    with a homography refitted after every ring; a dot is accepted only when it lies within a
//!    fraction of the local pitch of its predicted position and its size matches the predicted
//!    ellipse, so a dot is missed rather than mislabelled.
//! 4. **Perspective correction**: the centroid of a circle's image is not the image of its
//!    centre. With the board-to-image homography `H`, the circle's image conic is
//!    `H^-T C H^-1`; each centroid is moved by `H(c) - centre(H^-T C H^-1)`, and `H` is refitted.
//!    Through a camera with a lens ([`detect_board_through`]) `H` is fitted in the undistorted
//!    image and each centroid is moved by the image of `H(c)` through the lens minus the area
//!    centroid of the dot's image through it (a quadrature over the disk).
//!
//! Images are single-channel, any bit depth ([`GrayImage`]); the board must be seen from its
//! front, whole dots only (a dot cut by the image border or an occluder is left out).

mod blobs;
mod charuco;
mod chessboard;
mod corners;
pub use corners::{CORNER_FLOOR_PX, CORNER_PX_PER_DN, corner_sigma_px};
pub(crate) mod homography;
pub use homography::{circle_image_centre, fit_homography};
mod identify;
#[cfg(feature = "png")]
pub mod io;
mod stereo;

use nalgebra::{Matrix2, Matrix3, Point2};

pub use stereo::{
    RectificationCheck, StereoDetection, TriangulatedPoint, detect_pair, detect_stereo, join_pair,
};

use crate::HandEyeError;
use crate::camera::{Camera, Lens};
pub use crate::target::DotGrid;
use crate::target::{InvalidTarget, Target};

/// A single-channel image, row-major, samples scaled to 0-1 of the source's full scale. The
/// default is the empty image (0 x 0), to [`GrayImage::refill`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GrayImage {
    width: usize,
    height: usize,
    data: Vec<f32>,
}

impl GrayImage {
    /// Wraps `data` (`width * height` samples, row by row from the top), dividing each by
    /// `full_scale` (255 for 8-bit images, 65535 for 16-bit).
    pub fn new<T: Copy + Into<f32>>(
        width: usize,
        height: usize,
        data: &[T],
        full_scale: f32,
    ) -> Result<Self, DetectError> {
        let mut image = Self::default();
        image.refill(width, height, data, full_scale)?;
        Ok(image)
    }

    /// Like [`GrayImage::new`], into this image's own allocation (for loops over many images);
    /// on an error the image is left as it was.
    pub fn refill<T: Copy + Into<f32>>(
        &mut self,
        width: usize,
        height: usize,
        data: &[T],
        full_scale: f32,
    ) -> Result<(), DetectError> {
        if width == 0 || height == 0 || data.len() != width * height || !(full_scale > 0.0) {
            return Err(DetectError::ImageSize {
                width,
                height,
                samples: data.len(),
            });
        }
        let scale = 1.0 / full_scale;
        self.width = width;
        self.height = height;
        // Resized, then written by index: a straight loop the compiler vectorises.
        self.data.resize(data.len(), 0.0);
        for (out, &v) in self.data.iter_mut().zip(data) {
            *out = v.into() * scale;
        }
        Ok(())
    }

    /// Width, pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The samples, row by row.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }
}

/// Settings of the detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorOptions {
    /// Fewest identified dots for a detection to count. Default: 12.
    pub min_points: usize,
    /// Smallest dot image, pixels of area. Default: 12.
    pub min_dot_area_px: f64,
    /// Smallest dark-to-light difference that counts as contrast, fraction of full scale.
    /// Default: 0.08.
    pub min_contrast: f32,
    /// Largest accepted distance of a dot from its predicted position while identifying, as a
    /// fraction of the local pitch. Default: 0.25.
    pub match_fraction: f64,
    /// Largest median disagreement of a pair's two images, pixels: a rectified pair's
    /// `|y_l - y_r|`, any other pair's [`crate::rig::CameraPair::disagreement`]; more fails with
    /// [`DetectError::NotRectified`] (or [`DetectError::ImagesDisagree`]). Default: 1.0.
    pub max_row_disagreement_px: f64,
    /// A point whose images disagree by more than this is dropped from a pair, pixels.
    /// Default: 3.0.
    pub max_point_row_disagreement_px: f64,
    /// Pixel noise (1 sigma per coordinate) for the triangulation covariances, pixels; `None`
    /// uses each dot's own [`DetectedPoint::covariance_px`]. Default: `None`.
    pub pixel_sigma_px: Option<f64>,
    /// Whether each dot's centroid is moved to the image of its centre (the perspective
    /// correction, step 4 above); `false` keeps the centroids, to measure the bias the
    /// correction removes. A corner needs none. Default: `true`.
    pub correct_perspective: bool,
}

impl Default for DetectorOptions {
    fn default() -> Self {
        Self {
            min_points: 12,
            min_dot_area_px: 12.0,
            min_contrast: 0.08,
            match_fraction: 0.25,
            max_row_disagreement_px: 1.0,
            max_point_row_disagreement_px: 3.0,
            pixel_sigma_px: None,
            correct_perspective: true,
        }
    }
}

/// Why no board was found or measured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectError {
    /// The image buffer does not match its size.
    #[error("image of {width} x {height} px cannot hold {samples} samples (or a bad full scale)")]
    ImageSize {
        /// Stated width.
        width: usize,
        /// Stated height.
        height: usize,
        /// Samples given.
        samples: usize,
    },
    /// The two images of a pair differ in size from each other or from the rig.
    #[error("image size {got:?} px does not match {expected:?} px ({what})")]
    SizeMismatch {
        /// What was compared.
        what: &'static str,
        /// The image's size.
        got: (usize, usize),
        /// The expected size.
        expected: (usize, usize),
    },
    /// The detector's settings are unusable.
    #[error("invalid detector settings: {0}")]
    InvalidSettings(String),
    /// A detector outside handeye failed or broke its protocol: its name and what happened.
    #[error("external detector {0}")]
    External(String),
    /// The image has no contrast at all.
    #[error("blank image: no tile has a dark-to-light difference of {min_contrast} of full scale")]
    Blank {
        /// The contrast asked for.
        min_contrast: f32,
    },
    /// The three marker dots were not found.
    #[error(
        "no marker L found among {candidates} dot-like blobs ({markers} marker-sized): the board \
         is not in view, its corner is hidden, or this is another pattern"
    )]
    NoMarkers {
        /// Dot-like blobs found.
        candidates: usize,
        /// Of them, marker-sized.
        markers: usize,
    },
    /// More than one marker L fits.
    #[error("{count} candidate marker L shapes: cannot tell the board's orientation")]
    AmbiguousMarkers {
        /// L shapes found.
        count: usize,
    },
    /// Too few board points (dots or corners) were identified.
    #[error("only {found} board points identified in {image}, need {need}")]
    TooFewPoints {
        /// Where: `the left image`, `the right image`, `both images` or `the image`.
        image: &'static str,
        /// Points identified.
        found: usize,
        /// Points needed.
        need: usize,
    },
    /// The rows of the two images disagree: the pair is not rectified or the rig is wrong.
    #[error(
        "the pair is not rectified: median |y_l - y_r| = {median_px:.3} px (max {max_px:.3} px) \
         over {points} dots, tolerance {tolerance_px} px"
    )]
    NotRectified {
        /// Median row disagreement, pixels.
        median_px: f64,
        /// Largest row disagreement, pixels.
        max_px: f64,
        /// Dots compared.
        points: usize,
        /// The tolerance, pixels.
        tolerance_px: f64,
    },
    /// The two images of a pair that is not rectified do not see one point per dot: their
    /// positions disagree with the told pair's geometry (a camera or its pose is not what the
    /// rig says).
    #[error(
        "the two images disagree with the pair's geometry: median triangulation residual \
         {median_px:.3} px (max {max_px:.3} px, both images summed) over {points} dots, \
         tolerance {tolerance_px} px: are the cameras and right_from_left those of the rig?"
    )]
    ImagesDisagree {
        /// Median disagreement ([`crate::rig::CameraPair::disagreement`]), pixels.
        median_px: f64,
        /// Largest disagreement, pixels.
        max_px: f64,
        /// Dots compared.
        points: usize,
        /// The tolerance, pixels.
        tolerance_px: f64,
    },
    /// The board layout is unusable ([`Target::validate`]).
    #[error(transparent)]
    InvalidTarget(#[from] InvalidTarget),
    /// Triangulation or the pose fit failed.
    #[error(transparent)]
    Geometry(#[from] HandEyeError),
    /// An image or rig file could not be read.
    #[error("{path}: {reason}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
}

/// One identified board point in one image: a dot's centre or a chessboard's corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectedPoint {
    /// The point's id on the board.
    pub id: usize,
    /// Its image: the image of the dot's centre (perspective-corrected), or the corner's
    /// sub-pixel saddle point, pixels.
    pub pixel: Point2<f64>,
    /// Covariance of `pixel` from the image noise (first order, with the noise level measured
    /// in the image), px^2.
    pub covariance_px: Matrix2<f64>,
}

/// The board found in one image.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardDetection {
    /// The identified dots, by increasing id.
    pub points: Vec<DetectedPoint>,
    /// Homography from board coordinates (x, y, 1), metres, to pixels (homogeneous).
    pub image_from_board: Matrix3<f64>,
    /// RMS distance of the dots from the homography's prediction, pixels.
    pub homography_rms_px: f64,
    /// Dot-like blobs that were not identified (clutter, occluded or cut dots).
    pub unidentified: usize,
}

impl BoardDetection {
    /// The dot with `id`, if identified.
    pub fn dot(&self, id: usize) -> Option<&DetectedPoint> {
        self.points
            .binary_search_by_key(&id, |d| d.id)
            .ok()
            .map(|i| &self.points[i])
    }
}

/// Finds and identifies the points of `target` in `image`: the dots, a chessboard's inner
/// corners (all of them), or the inner corners of a ChArUco board its markers identify.
pub fn detect_board(
    image: &GrayImage,
    target: &Target,
    options: &DetectorOptions,
) -> Result<BoardDetection, DetectError> {
    target.validate()?;
    match target {
        Target::Dots(grid) => {
            let candidates = blobs::candidates(image, options)?;
            identify::identify(image, &candidates, grid, options, None)
        }
        Target::Chessboard(board) => chessboard::detect(image, board, options),
        Target::Charuco(board) => charuco::detect(image, board, options),
    }
}

/// [`detect_board`] in an image of `camera`: where it has a lens, each dot's perspective
/// correction is made in the undistorted image and its centre distorted back (the pixels stay
/// the image's own); a corner needs no correction. An ideal pinhole detects as
/// [`detect_board`] does.
pub fn detect_board_through(
    image: &GrayImage,
    camera: &Camera,
    target: &Target,
    options: &DetectorOptions,
) -> Result<BoardDetection, DetectError> {
    target.validate()?;
    camera.validate()?;
    match target {
        Target::Dots(grid) => {
            let candidates = blobs::candidates(image, options)?;
            let lens = (camera.lens != Lens::None).then_some(camera);
            identify::identify(image, &candidates, grid, options, lens)
        }
        Target::Chessboard(board) => chessboard::detect(image, board, options),
        Target::Charuco(board) => charuco::detect(image, board, options),
    }
}
