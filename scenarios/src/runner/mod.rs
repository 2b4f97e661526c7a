//! Running a scenario: the set-up from the file, one seeded trial per index (independent
//! streams for station poses, joint error and image noise), every method on its fair protocol,
//! the metrics, their summaries and the thresholds.
//!
//! Fair comparison: `xie-peng` and `xie-peng-ls` get the seed protocol (home, pure translations,
//! rotations about the flange origin); the AX=XB / AX=YB methods and `ml-refine` get well-spread
//! stations, as many as the seed protocol has unless the file says otherwise.
//!
//! One file per job: `setup` builds the experiment (and offers preflight, methods added from
//! Rust, one rendered station), `trial` runs one seeded trial and streams the run, `summary`
//! keeps what the summaries need and makes them and the thresholds, `results` holds the result
//! types, `positioning` the seed's eq. (12) test, `outliers` the planted gross errors and the
//! station rejection of the `-robust` methods, `observed` a station as a trial keeps it.

mod observed;
mod outliers;
mod positioning;
mod results;
mod setup;
mod summary;
mod trial;

pub use results::*;
pub use summary::{MethodSample, SAMPLE_TRIALS, TRIAL_CHUNK};

use std::cell::Cell;

use handeye_sim::arm::protocol::{SpreadOptions, StationCheck, Stations};
use handeye_sim::arm::{Arm, Joints};
use handeye_sim::noise::image::ImageNoise;
use handeye_sim::noise::pixel::PixelNoise;
use handeye_sim::noise::robot::JointErrorModel;
use handeye_sim::physics::collision::Workcell;
use handeye_sim::physics::settling::Dynamics;
use handeye_sim::render::arm_links;
use handeye_sim::render::pattern::DotBoard;
use handeye_sim::render::truth::board_truth;
use handeye_sim::rig::TrueRig;
use handeye_solver::{HandEyeTransforms, Pose, StereoRig};
use handeye_solver::{PoseSigma, RobustOptions};

use crate::calibrator::Registry;
use crate::scenario::{Observer, Scenario};

use crate::sources::outliers::OutlierModel;
use crate::sources::rig_error::RigErrorModel;

/// Half-width of the arm's link boxes, metres.
const LINK_HALF_WIDTH_M: f64 = 0.04;

/// Tries per random test station before the trial gives up on it.
const TEST_STATION_ATTEMPTS: usize = 50;

/// Everything fixed before the trials: the arm, rig, board, truth and seed protocol.
pub struct Experiment {
    /// The scenario, its `methods` with those added from Rust.
    scenario: Scenario,
    /// Observer used (the file's, or an override).
    observer: Observer,
    /// Trials to run (the file's, or an override).
    trials: usize,
    arm: Arm,
    /// The rig the methods are told (`[rig]`).
    rig: StereoRig,
    /// The rig as built with `[rig_error]`'s fixed error (every trial's where it has no
    /// sigmas).
    true_rig: TrueRig,
    /// `[rig_error]`.
    rig_error: RigErrorModel,
    board: DotBoard,
    truth: HandEyeTransforms,
    home: Joints,
    seed: Stations,
    spread0: Stations,
    spread_count: usize,
    spread_options: SpreadOptions,
    joint_error: JointErrorModel,
    joint_offset_sigma_rad: f64,
    image_noise: ImageNoise,
    /// Per-trial variation of the rig placement and of the board mount, as right
    /// perturbations of `truth` (camera and target frames).
    setup_sigma: [PoseSigma; 2],
    /// The analytic observer's pixel noise.
    pixel_noise: PixelNoise,
    /// The arm's dynamics (`None`: kinematic).
    dynamics: Option<Dynamics>,
    /// The obstacles stations are checked against (`None`: no checks).
    workcell: Option<Workcell>,
    /// Gross errors planted in the calibration stations.
    outliers: OutlierModel,
    /// Station rejection of the `-robust` methods.
    robust: RobustOptions,
    /// Pixel sigma of the analytic observer, or the one the noise table predicts for the
    /// rendered observer's image noise, pixels.
    pixel_sigma_px: f64,
    /// Every method the experiment can run, by name: the built-in ones, the scenario's
    /// external ones, and those added from Rust.
    registry: Registry,
}

/// Accepts a station only if nothing of the arm or board touches the workcell (where there is
/// one) and the board shows at least `min_points` points to both cameras; counts the stations
/// it turned down for collisions.
struct BoardInView<'a> {
    /// The told rig (the stations are planned with what is known).
    rig: TrueRig,
    board: &'a DotBoard,
    cam_from_base: Pose,
    flange_from_target: Pose,
    min_points: usize,
    workcell: Option<&'a Workcell>,
    collisions: Cell<usize>,
}

impl<'a> BoardInView<'a> {
    /// The check of a set-up: no collision, at least half the board's points (and 12) in view.
    fn new(
        rig: &'a StereoRig,
        board: &'a DotBoard,
        truth: &HandEyeTransforms,
        workcell: Option<&'a Workcell>,
    ) -> Self {
        Self {
            rig: TrueRig::exact(*rig),
            board,
            cam_from_base: truth.base_from_cam.inverse(),
            flange_from_target: truth.flange_from_target,
            min_points: (board.grid.cols * board.grid.rows / 2).max(12),
            workcell,
            collisions: Cell::new(0),
        }
    }
}

impl StationCheck for BoardInView<'_> {
    fn check(&self, arm: &Arm, q: &Joints) -> Result<(), String> {
        if let Some(Err(collision)) = self.workcell.map(|w| w.check(arm, q)) {
            self.collisions.set(self.collisions.get() + 1);
            return Err(collision.to_string());
        }
        let cam_from_target = self.cam_from_base * arm.forward(q) * self.flange_from_target;
        let links = arm_links(arm, q, LINK_HALF_WIDTH_M);
        let seen = board_truth(
            &self.rig,
            self.board,
            &cam_from_target,
            &self.cam_from_base,
            &links,
        )
        .iter()
        .filter(|t| t.visible())
        .count();
        if seen >= self.min_points {
            Ok(())
        } else {
            Err(format!(
                "only {seen} board points are in view of both cameras (need {})",
                self.min_points
            ))
        }
    }
}
