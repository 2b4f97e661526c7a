//! Running a scenario: the set-up from the file, one seeded trial per index (independent
//! streams for station poses, joint error and image noise), every method on its fair protocol,
//! the metrics, their summaries and the thresholds.
//!
//! Both set-ups run through one path: the unknowns are kept in the eye-to-hand form
//! (eye-in-hand: `flange_from_cam` where eye-to-hand has `base_from_cam`, `base_from_target`
//! where it has `flange_from_target`), [`camera_and_board`] places the camera and the board at
//! each station, and the built-in methods solve eye-in-hand data in its own form.
//!
//! Fair comparison: `xie-peng` and `xie-peng-ls` get the seed protocol (home, pure translations,
//! rotations about the flange origin); the AX=XB / AX=YB methods and `ml-refine` get well-spread
//! stations, as many as the seed protocol has unless the file says otherwise.
//!
//! One file per job: `stages` builds the experiment's stages (the set-up, the trial plan, the
//! evaluation), `setup` puts them together with the methods (and offers preflight, methods
//! added from Rust, one rendered station), `streams` names each trial's random streams,
//! `trial` runs one seeded trial and streams the run, `summary` keeps what the summaries need
//! and makes them and the thresholds, `results` holds the result types, `positioning` the
//! seed's eq. (12) test, `outliers` the station rejection of the `-robust` methods, `observed`
//! a station as a trial keeps it (with its planted gross error).

mod bootstrap;
mod observed;
mod outliers;
mod planning;
mod positioning;
mod results;
mod set_data;
mod setup;
mod stages;
mod streams;
mod summary;
mod trial;

pub use bootstrap::MIN_BOOTSTRAP_DRAWS;
pub use planning::{
    PlanTarget, PlanView, PlannedStation, Planner, RANDOM_SETS, StationPlan, Targeted,
};
pub use results::*;
pub use summary::{MethodSample, SAMPLE_TRIALS, TRIAL_CHUNK};

use stages::{Cell, Evaluation, TrialPlan};

use handeye_sim::arm::protocol::StationCheck;
use handeye_sim::arm::{Arm, Joints};
use handeye_sim::physics::collision::{self, Workcell};
use handeye_sim::physics::settling::Dynamics;
use handeye_sim::render::pattern::PrintedBoard;
use handeye_sim::render::truth::board_truth;
use handeye_sim::render::{SolidBox, arm_links};
use handeye_sim::rig::TrueRig;
use handeye_solver::target::Target;
use handeye_solver::{HandEyeTransforms, Pose, Rig, SetUp};

use crate::calibrator::Registry;
use crate::scenario::Scenario;

/// Half-width of the arm's link boxes, metres.
const LINK_HALF_WIDTH_M: f64 = 0.04;

/// Tries per random test station before the trial gives up on it.
const TEST_STATION_ATTEMPTS: usize = 50;

/// An experiment, built in stages from its scenario: the set-up (the cell), the trial plan
/// (what each trial draws and observes), the evaluation (how methods are scored), and the
/// methods it can run.
pub struct Experiment {
    /// The scenario, its `methods` with those added from Rust.
    scenario: Scenario,
    /// Trials to run (the file's, or an override).
    trials: usize,
    /// What stands in the cell.
    setup: Cell,
    /// What each trial draws and how it observes.
    plan: TrialPlan,
    /// How the methods are scored.
    evaluation: Evaluation,
    /// Every method the experiment can run, by name: the built-in ones, the scenario's
    /// external ones, and those added from Rust.
    registry: Registry,
}

/// Where the camera and the board are, `(cam_from_base, cam_from_target)`, with the flange at
/// `base_from_flange` in `setup`, `truth` in its eye-to-hand form: eye-to-hand the camera stands
/// at `base_from_cam` and the board rides the flange; eye-in-hand the camera rides the flange at
/// `flange_from_cam` (the form's `base_from_cam`) and the board stands at `base_from_target`
/// (the form's `flange_from_target`).
fn camera_and_board(
    setup: SetUp,
    truth: &HandEyeTransforms,
    base_from_flange: &Pose,
) -> (Pose, Pose) {
    match setup {
        SetUp::EyeToHand => {
            let cam_from_base = truth.base_from_cam.inverse();
            (
                cam_from_base,
                cam_from_base * base_from_flange * truth.flange_from_target,
            )
        }
        SetUp::EyeInHand => {
            let cam_from_base = (base_from_flange * truth.base_from_cam).inverse();
            (cam_from_base, cam_from_base * truth.flange_from_target)
        }
    }
}

/// The fixed boxes of `workcell` the rig sees in `setup`: eye-in-hand every obstacle but the
/// board (the table, the board's stand, the boxes; the board is drawn as the board);
/// eye-to-hand none (the rig looks at the board on the flange; its stand stands behind it).
fn solids_of(setup: SetUp, workcell: Option<&Workcell>) -> Vec<SolidBox> {
    match (setup, workcell) {
        (SetUp::EyeInHand, Some(w)) => w
            .obstacles
            .iter()
            .filter(|o| o.name != collision::BOARD)
            .map(|o| SolidBox {
                base_from_box: o.base_from_box,
                half_extents_m: o.half_extents_m,
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// Accepts a station only if nothing of the arm or board touches the workcell (where there is
/// one) and the board shows at least `min_points` points to both cameras; counts the stations
/// it turned down for collisions.
struct BoardInView<'a> {
    /// The told rig (the stations are planned with what is known).
    rig: TrueRig,
    board: &'a PrintedBoard,
    setup: SetUp,
    /// The unknowns in the eye-to-hand form.
    truth: HandEyeTransforms,
    min_points: usize,
    workcell: Option<&'a Workcell>,
    /// The workcell's boxes that can hide the board.
    solids: Vec<SolidBox>,
    collisions: std::cell::Cell<usize>,
}

impl<'a> BoardInView<'a> {
    /// The check of a set-up: no collision, at least half the board's points (and 12) in view;
    /// a quarter of a ChArUco board's (its markers identify a part of it).
    fn new(
        setup: SetUp,
        rig: &'a Rig,
        board: &'a PrintedBoard,
        truth: &HandEyeTransforms,
        workcell: Option<&'a Workcell>,
    ) -> Self {
        Self {
            rig: TrueRig::exact(*rig),
            board,
            setup,
            truth: *truth,
            min_points: match board.target {
                Target::Charuco(_) => board.target.point_count() / 4,
                _ => board.target.point_count() / 2,
            }
            .max(12),
            workcell,
            solids: solids_of(setup, workcell),
            collisions: std::cell::Cell::new(0),
        }
    }
}

impl StationCheck for BoardInView<'_> {
    fn check(&self, arm: &Arm, q: &Joints) -> Result<(), String> {
        if let Some(Err(collision)) = self.workcell.map(|w| w.check(arm, q)) {
            self.collisions.set(self.collisions.get() + 1);
            return Err(collision.to_string());
        }
        let (cam_from_base, cam_from_target) =
            camera_and_board(self.setup, &self.truth, &arm.forward(q));
        let links = arm_links(arm, q, LINK_HALF_WIDTH_M);
        let seen = board_truth(
            &self.rig,
            self.board,
            &cam_from_target,
            &cam_from_base,
            &links,
            &self.solids,
        )
        .iter()
        .filter(|t| t.seen_by(&self.rig))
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
