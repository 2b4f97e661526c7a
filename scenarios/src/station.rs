//! One station of a scenario, rendered, with its ground truth (`handeye render`); by default the
//! reference set-up: the seed's rig and board, the KUKA KR 6 R900 holding the board at the seed
//! protocol's stations, exact robot.

pub use handeye_sim::render::noise::{BitDepth, Blur, Gray16, ImageNoise};
use handeye_sim::render::truth::PointTruth;
use handeye_solver::StereoRig;
use serde::Serialize;

use crate::external::Matrix4RowMajor;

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
    Noise(#[from] handeye_sim::render::noise::NoiseSettingError),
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
    /// The rig.
    pub rig: StereoRig,
    /// Commanded joints, radians.
    pub joints_rad: [f64; 6],
    /// The left camera in the base.
    pub base_from_cam: Matrix4RowMajor,
    /// The true flange pose in the base.
    pub base_from_flange: Matrix4RowMajor,
    /// The board on the flange.
    pub flange_from_target: Matrix4RowMajor,
    /// The board in the left camera.
    pub cam_from_target: Matrix4RowMajor,
    /// Every board point: exact pixel positions and visibility.
    pub points: Vec<PointTruth>,
}

/// A rendered station: both images and the truth.
pub struct RenderedStation {
    /// Left image, in DN of the noise model's bit depth (0-255 for 8-bit).
    pub left: Gray16,
    /// Right image, likewise.
    pub right: Gray16,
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

/// Renders station `index` of the reference set-up (the default scenario: the seed protocol on
/// the KR 6 R900, then trial 0's spread stations), exact robot, with `noise` drawn from `seed`.
pub fn render_reference_station(
    index: usize,
    noise: &ImageNoise,
    seed: u64,
) -> Result<RenderedStation, StationError> {
    let scenario = crate::scenario::Scenario::reference();
    crate::runner::Experiment::new(scenario, None, None)?.render_station(index, noise, seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use handeye_solver::reference::ReferenceSetup;

    /// The rendered station's truth agrees with the solver's own projection of the reference
    /// set-up, and the dots sit where the truth says (dark pixels at their centres).
    #[test]
    fn truth_matches_the_solver_projection_and_the_image() {
        let rendered = render_reference_station(4, &ImageNoise::default(), 1).unwrap();
        let setup = ReferenceSetup::seed_protocol();
        let exact = setup.observe_exact().unwrap();
        let observed = &exact.stations[4];
        let visible: Vec<&PointTruth> = rendered
            .truth
            .points
            .iter()
            .filter(|p| p.visible())
            .collect();
        assert!(
            visible.len() >= observed.points.len() - 10,
            "{} visible",
            visible.len()
        );
        for p in &observed.points {
            let t = &rendered.truth.points[p.id];
            assert!(
                (t.left_px[0] - p.pixel.left.x).abs() < 1e-6
                    && (t.right_px[1] - p.pixel.right.y).abs() < 1e-6
            );
        }
        for t in &visible {
            let dark = rendered
                .left
                .get_pixel(t.left_px[0].round() as u32, t.left_px[1].round() as u32)[0];
            assert!(dark < 60, "dot {} centre has value {dark}", t.id);
        }
        assert!(matches!(
            render_reference_station(26, &ImageNoise::default(), 1),
            Err(StationError::NoSuchStation {
                index: 26,
                count: 26
            })
        ));
    }
}
