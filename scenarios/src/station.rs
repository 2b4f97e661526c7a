//! One station of a scenario, rendered, with its ground truth (`handeye render`); by default the
//! reference set-up: the seed's rig and board, the KUKA KR 6 R900 holding the board at the seed
//! protocol's stations, exact robot.

pub use handeye_sim::noise::image::{BitDepth, Blur, Gray16, ImageNoise};
use handeye_sim::render::truth::PointTruth;
use handeye_solver::StereoRig;
use handeye_solver::camera::OpenCvCamera;
use serde::Serialize;

use handeye_solver::Matrix4RowMajor;

/// Why a station cannot be rendered.
#[derive(Debug, thiserror::Error)]
pub enum StationError {
    /// The station index is out of range.
    #[error("station {index} does not exist: the protocol has {count} stations (0-{})", count - 1)]
    NoSuchStation {
        /// The requested index.
        index: usize,
        /// Stations in the protocol.
        count: usize,
    },
    /// The scenario is unusable.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// Rendering failed.
    #[error(transparent)]
    Render(#[from] handeye_sim::render::RenderError),
    /// The noise settings are invalid.
    #[error(transparent)]
    Noise(#[from] handeye_sim::noise::image::NoiseSettingError),
}

/// The version of `truth.json`'s layout (`docs/schemas/render-truth.v1.schema.json`).
pub const TRUTH_SCHEMA_VERSION: u32 = 1;

/// Everything true about one rendered station (`truth.json`,
/// `docs/schemas/render-truth.v1.schema.json`).
#[derive(Debug, Clone, Serialize)]
pub struct StationTruth {
    /// The layout's version, [`TRUTH_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Station index in the protocol.
    pub station: usize,
    /// The rectified pair the methods are told (`[rig]`; the images show the rig as built,
    /// with `[rig_error]`'s fixed error, and `points` are its exact projections); absent where
    /// the told rig is not a rectified pair (`cameras` lists every camera as built).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rig: Option<StereoRig>,
    /// The cameras as built (what drew the images and projects `points`), in OpenCV's form,
    /// each with the board in its frame: the left camera, then the right one.
    pub cameras: Vec<TruthCamera>,
    /// Commanded joints, radians.
    pub joints_rad: [f64; 6],
    /// The left camera in the base (eye-in-hand: where the flange carries it at this station).
    pub base_from_cam: Matrix4RowMajor,
    /// The true flange pose in the base.
    pub base_from_flange: Matrix4RowMajor,
    /// The board relative to the flange (eye-to-hand its mount; eye-in-hand the board in the
    /// cell seen from this station's flange).
    pub flange_from_target: Matrix4RowMajor,
    /// The board in the left camera.
    pub cam_from_target: Matrix4RowMajor,
    /// Every board point: exact pixel positions and visibility.
    pub points: Vec<PointTruth>,
}

/// One camera of a rendered station's rig as built.
#[derive(Debug, Clone, Serialize)]
pub struct TruthCamera {
    /// Its intrinsics, lens and image size.
    #[serde(flatten)]
    pub camera: OpenCvCamera,
    /// The board in this camera's optical frame (4x4 row-major, metres).
    pub cam_from_target: Matrix4RowMajor,
}

impl TruthCamera {
    /// Both cameras of `rig` (as built) with the board at `cam_from_target` (left camera).
    pub fn of_rig(rig: &handeye_solver::Rig, cam_from_target: &handeye_solver::Pose) -> Vec<Self> {
        let left = Self {
            camera: rig.left.opencv_form("left"),
            cam_from_target: handeye_solver::pose_rows(cam_from_target),
        };
        let right = rig.right.iter().map(|right| Self {
            camera: right.camera.opencv_form("right"),
            cam_from_target: handeye_solver::pose_rows(&(right.right_from_left * cam_from_target)),
        });
        std::iter::once(left).chain(right).collect()
    }
}

/// A rendered station: its images (both, or the left alone for `[rig] cameras = 1`) and the
/// truth.
pub struct RenderedStation {
    /// Left image, in DN of the noise model's bit depth (0-255 for 8-bit).
    pub left: Gray16,
    /// Right image, likewise; `None` where the left camera sees alone.
    pub right: Option<Gray16>,
    /// The bit depth of the samples.
    pub bit_depth: BitDepth,
    /// Ground truth.
    pub truth: StationTruth,
    /// The adapter that rendered it.
    pub adapter: String,
}

impl RenderedStation {
    /// Writes one image as PNG: 8-bit grayscale for 8-bit samples, 16-bit otherwise.
    pub fn save_png(&self, image: &Gray16, path: &std::path::Path) -> image::ImageResult<()> {
        match self.bit_depth {
            BitDepth::Eight => image::GrayImage::from_fn(image.width(), image.height(), |x, y| {
                image::Luma([image.get_pixel(x, y)[0].min(255) as u8])
            })
            .save(path),
            BitDepth::Sixteen => image.save(path),
        }
    }
}
