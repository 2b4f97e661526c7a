//! An experiment's stages, each built from the scenario and owning its data: the [`Cell`]
//! (what stands in the cell), the [`TrialPlan`] (what each trial draws and how it observes) and
//! the [`Evaluation`] (how the methods are scored). Each constructor checks what its stage needs
//! and names the key that makes it impossible.

use handeye_sim::arm::ik::IkOptions;
use handeye_sim::arm::protocol::{self, SpreadOptions, StationCheck, Stations};
use handeye_sim::arm::{Arm, Joints};
use handeye_sim::noise::image::ImageNoise;
use handeye_sim::noise::pixel::PixelNoise;
use handeye_sim::physics::collision::{self, Carried, Obstacle, Workcell};
use handeye_sim::physics::settling::{Dynamics, settle};
use handeye_sim::render::pattern::PrintedBoard;
use handeye_sim::rig::TrueRig;
use handeye_solver::detect::DetectorOptions;
use handeye_solver::eye_in_hand::EyeInHandTransforms;
use handeye_solver::{HandEyeTransforms, Pose, Rig, RobustOptions, SetUp};
use nalgebra::{Translation3, UnitQuaternion, Vector3};

use std::sync::Arc;

use crate::external::ExternalDetector;
use crate::observer;
use crate::scenario::{Observer, Scenario, ScenarioError, WorkcellSection};
use crate::sources::outliers::OutlierModel;
use crate::sources::rig_error::RigErrorModel;
use crate::sources::robot_noise::RobotNoise;
use crate::sources::setup_variation::SetupVariation;
use crate::sources::{dynamics, image_noise, pixel_noise};

use super::BoardInView;
use super::streams::{Stream, stream};

/// What stands in the cell, fixed before the trials: the arm, the rig (as told and as built),
/// the board, the true transforms, the home station, the obstacles and the arm's dynamics.
pub(super) struct Cell {
    /// Where the camera is: beside the robot or on its flange.
    pub setup: SetUp,
    /// The nominal arm (what the controller models).
    pub arm: Arm,
    /// The rig the methods are told (`[rig]`, [`Scenario::rig`]).
    pub rig: Rig,
    /// The rig as built with `[rig_error]`'s fixed error (every trial's where it has no
    /// sigmas).
    pub true_rig: TrueRig,
    /// The rendered board.
    pub board: PrintedBoard,
    /// The true unknowns in the eye-to-hand form: eye-to-hand `base_from_cam` and
    /// `flange_from_target`, eye-in-hand `flange_from_cam` (in `base_from_cam`) and
    /// `base_from_target` (in `flange_from_target`).
    pub truth: HandEyeTransforms,
    /// The home station's joints.
    pub home: Joints,
    /// The obstacles stations are checked against (`None`: no checks).
    pub workcell: Option<Workcell>,
    /// The arm's dynamics (`None`: kinematic).
    pub dynamics: Option<Dynamics>,
    /// The point the spread and test stations turn about, in the flange frame, metres: the
    /// flange origin eye-to-hand, the board's centre at home eye-in-hand (the camera orbits it).
    pub pivot_in_flange_m: Vector3<f64>,
}

/// What the flange carries in `setup`, `truth` in the eye-to-hand form: the board (5 mm thick
/// at the target frame) eye-to-hand, the rig's body eye-in-hand.
pub(super) fn carried(
    setup: SetUp,
    rig: &Rig,
    board: &PrintedBoard,
    truth: &HandEyeTransforms,
) -> Carried {
    match setup {
        SetUp::EyeToHand => Carried {
            name: collision::BOARD.into(),
            flange_from_box: truth.flange_from_target,
            half_extents_m: board_half_extents_m(board),
        },
        SetUp::EyeInHand => Carried::stereo_rig(&truth.base_from_cam, rig_width_m(rig)),
    }
}

/// The distance between a pair's optical centres (the rig body's width beyond the cameras'
/// own), metres; 0 for one camera.
pub(super) fn rig_width_m(rig: &Rig) -> f64 {
    rig.right
        .map_or(0.0, |r| r.right_from_left.translation.vector.norm())
}

/// The board as a box 5 mm thick, metres.
fn board_half_extents_m(board: &PrintedBoard) -> Vector3<f64> {
    let (hx, hy) = board.half_extents_m();
    Vector3::new(hx, hy, 0.0025)
}

/// The obstacles of `[workcell]` in `setup`, `truth` in the eye-to-hand form: the table, the
/// boxes, and eye-to-hand the camera and its stand (the board on the flange), eye-in-hand the
/// board and its stand (the rig's body on the flange).
pub(super) fn workcell_of(
    section: &WorkcellSection,
    setup: SetUp,
    rig: &Rig,
    board: &PrintedBoard,
    truth: &HandEyeTransforms,
) -> Workcell {
    let top_z_m = section.table_top_mm * 1e-3;
    let mut workcell = match setup {
        SetUp::EyeToHand => Workcell::standard(
            top_z_m,
            &truth.base_from_cam,
            truth.flange_from_target,
            board_half_extents_m(board),
        ),
        SetUp::EyeInHand => Workcell::eye_in_hand(
            top_z_m,
            carried(setup, rig, board, truth),
            &truth.flange_from_target,
            board_half_extents_m(board),
        ),
    };
    workcell.link_radius_m = section.link_radius_mm * 1e-3;
    workcell.obstacles.extend(section.boxes.iter().map(|b| {
        let [roll, pitch, yaw] = b.rpy_deg.map(f64::to_radians);
        Obstacle {
            name: b.name.clone(),
            base_from_box: Pose::from_parts(
                Translation3::from(Vector3::from(b.center_mm) * 1e-3),
                UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            ),
            half_extents_m: Vector3::from(b.half_extents_mm) * 1e-3,
        }
    }));
    workcell
}

/// The key a home-station problem is placed at.
const HOME_KEY: [&str; 2] = ["protocol", "home_in_camera_mm"];

impl Cell {
    /// The cell of `scenario`: fails where the arm cannot reach home, home collides, the board
    /// is not in view at home, or the arm cannot settle there.
    pub fn new(scenario: &Scenario) -> Result<Self, ScenarioError> {
        let f = &scenario.file;
        let arm = f
            .robot
            .arm()
            .ok_or_else(|| scenario.error_at(&["robot", "preset"], "unknown preset".into()))?;
        let g = &f.rig;
        let rig = scenario.rig;
        let true_rig = RigErrorModel::of(&f.rig_error)
            .fixed_rig(&rig)
            .map_err(|e| scenario.error_at(&["rig_error"], e.to_string()))?;
        let pose = |mm: [f64; 3], rpy_deg: [f64; 3]| {
            let [roll, pitch, yaw] = rpy_deg.map(f64::to_radians);
            Pose::from_parts(
                Translation3::from(Vector3::from(mm) * 1e-3),
                UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            )
        };
        let b = &f.board;
        let target = f.board.target();
        let board = PrintedBoard {
            target,
            margin_m: target.pitch_m(),
            ..PrintedBoard::reference()
        };
        // Board facing the rig with the reference set-up's slight tilt.
        let cam_from_target_home = Pose::from_parts(
            Translation3::from(Vector3::from(f.protocol.home_in_camera_mm) * 1e-3),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI + 0.05, 0.08, 0.02),
        );
        let (truth, home_pose, rig_at, pivot_in_flange_m) = match f.setup {
            SetUp::EyeToHand => {
                let (position_mm, looks_at_mm) = (g.position_mm(), g.looks_at_mm());
                let position = Vector3::from(position_mm) * 1e-3;
                let view = Vector3::from(looks_at_mm) * 1e-3 - position;
                let base_from_cam = Pose::from_parts(
                    Translation3::from(position),
                    UnitQuaternion::face_towards(&view, &-Vector3::z()),
                );
                let flange_from_target = pose(b.mount_mm(), b.mount_rpy_deg());
                let home = base_from_cam * cam_from_target_home * flange_from_target.inverse();
                let truth = HandEyeTransforms {
                    base_from_cam,
                    flange_from_target,
                };
                let rig_at = format!(
                    "from the rig at rig.position_mm = {position_mm:?} looking at \
                     rig.looks_at_mm = {looks_at_mm:?}"
                );
                (truth, home, rig_at, Vector3::zeros())
            }
            SetUp::EyeInHand => {
                let truth = EyeInHandTransforms {
                    flange_from_cam: pose(g.mount_mm(), g.mount_rpy_deg()),
                    base_from_target: pose(b.position_mm(), b.rpy_deg()),
                };
                let home = truth.base_from_target
                    * cam_from_target_home.inverse()
                    * truth.flange_from_cam.inverse();
                let rig_at = format!(
                    "from the rig on the flange at rig.mount_mm = {:?}, the board at \
                     board.position_mm = {:?}",
                    g.mount_mm(),
                    b.position_mm()
                );
                let pivot = truth.flange_from_cam * cam_from_target_home.translation.vector;
                (truth.eye_to_hand_form(), home, rig_at, pivot)
            }
        };
        let home = arm
            .inverse(
                &home_pose,
                &Joints::from(f.robot.home_hint_rad()),
                &IkOptions::default(),
            )
            .map_err(|e| {
                scenario.error_at(
                    &HOME_KEY,
                    format!(
                        "the {} cannot reach the home pose: {e} (the home pose is this offset \
                         {rig_at}, millimetres in the base frame)",
                        arm.name
                    ),
                )
            })?;
        let workcell = f
            .workcell
            .as_ref()
            .map(|w| workcell_of(w, f.setup, &rig, &board, &truth));
        let table_top_mm = f.workcell.as_ref().map_or(0.0, |w| w.table_top_mm);
        if let Some(lowest_z) = workcell.as_ref().and_then(|w| {
            (f.setup == SetUp::EyeInHand)
                .then(|| w.lowest_z_of(collision::BOARD))
                .flatten()
        }) && lowest_z * 1e3 < table_top_mm
        {
            return Err(scenario.error_at(
                &["workcell", "table_top_mm"],
                format!(
                    "the board (board.position_mm = {:?}) reaches {:.1} mm, below the table top \
                     at {table_top_mm} mm: lower the table (the robot then stands on a \
                     pedestal) or raise the board",
                    b.position_mm(),
                    lowest_z * 1e3
                ),
            ));
        }
        if let Some(Err(collision)) = workcell.as_ref().map(|w| w.check(&arm, &home)) {
            return Err(scenario.error_at(
                &["workcell"],
                format!(
                    "the home station collides: {collision} (move the table, the boxes or \
                     protocol.home_in_camera_mm)"
                ),
            ));
        }
        let setup = Self {
            setup: f.setup,
            pivot_in_flange_m,
            dynamics: f.robot.dynamics.as_ref().map(|d| {
                dynamics::model(d, f.setup, &board, &carried(f.setup, &rig, &board, &truth))
            }),
            arm,
            rig,
            true_rig,
            board,
            truth,
            home,
            workcell,
        };
        setup
            .check(&setup.truth, setup.workcell.as_ref())
            .check(&setup.arm, &setup.home)
            .map_err(|e| {
                scenario.error_at(&HOME_KEY, format!("the board is not in view at home: {e}"))
            })?;
        if let Some(d) = &setup.dynamics {
            // Settles home once: a model rapier cannot simulate fails here, not in a trial.
            settle(&setup.arm, &setup.home, d).map_err(|e| {
                scenario.error_at(
                    &["robot", "dynamics"],
                    format!("cannot settle the arm: {e}"),
                )
            })?;
        }
        Ok(setup)
    }

    /// The station check of this cell with `truth` in place of its own (a trial's) and
    /// `workcell`'s obstacles: no collision, the board in view of both cameras.
    pub fn check<'a>(
        &'a self,
        truth: &HandEyeTransforms,
        workcell: Option<&'a Workcell>,
    ) -> BoardInView<'a> {
        BoardInView::new(self.setup, &self.rig, &self.board, truth, workcell)
    }
}

/// What each trial draws and how it observes: the station protocols, the observer, and every
/// error source's model.
pub(super) struct TrialPlan {
    /// The observer (the file's, or an override).
    pub observer: Observer,
    /// The seed protocol's stations (the same in every trial).
    pub seed: Stations,
    /// Trial 0's spread stations (a dry run at set-up; each trial draws its own), or the
    /// planned ones.
    pub spread0: Stations,
    /// The planned spread stations every trial measures (`[protocol] stations = "planned"`,
    /// set by the experiment once the plan is built); `None`: each trial draws its own.
    pub planned: Option<Stations>,
    /// Spread stations per trial.
    pub spread_count: usize,
    /// How the spread stations are drawn.
    pub spread_options: SpreadOptions,
    /// `[robot]`'s errors.
    pub robot_noise: RobotNoise,
    /// `[rig_error]`.
    pub rig_error: RigErrorModel,
    /// Per-trial variation of the rig placement and of the board mount.
    pub setup_variation: SetupVariation,
    /// The rendered observer's sensor.
    pub image_noise: ImageNoise,
    /// The analytic observer's pixel noise.
    pub pixel_noise: PixelNoise,
    /// Pixel sigma of the analytic observer, or the one the noise table predicts for the
    /// rendered observer's image noise, pixels.
    pub pixel_sigma_px: f64,
    /// Gross errors planted in the calibration stations.
    pub outliers: OutlierModel,
    /// The rendered observer's external detector (`detector`); `None`: handeye's own.
    pub detector: Option<Arc<ExternalDetector>>,
    /// handeye's detector's options (`[board] correct_perspective`); the joining of an external
    /// detector's two images takes them too.
    pub detector_options: DetectorOptions,
}

impl TrialPlan {
    /// The trials of `scenario` in `setup`, observed by `observer`: fails where the seed
    /// protocol or trial 0's spread stations cannot be placed.
    pub fn new(
        scenario: &Scenario,
        setup: &Cell,
        observer: Observer,
    ) -> Result<Self, ScenarioError> {
        let f = &scenario.file;
        let p = &f.protocol;
        let check = setup.check(&setup.truth, setup.workcell.as_ref());
        let seed = protocol::seed(
            &setup.arm,
            &setup.home,
            p.seed_translation_mm * 1e-3,
            p.seed_rotation_deg.to_radians(),
            &check,
        )
        .map_err(|e| {
            scenario.error_at(
                &["protocol", "seed_translation_mm"],
                format!("the seed protocol is not feasible: {e}"),
            )
        })?;
        let spread_count = if p.spread_stations == 0 {
            seed.joints.len()
        } else {
            p.spread_stations
        };
        let spread_options = SpreadOptions {
            min_angle_rad: p.spread_min_angle_deg.to_radians(),
            max_angle_rad: p.spread_max_angle_deg.to_radians(),
            max_shift_m: p.spread_shift_mm * 1e-3,
            axis_cone_rad: p.spread_axis_cone_deg.to_radians(),
            pivot_in_flange_m: setup.pivot_in_flange_m,
            ..SpreadOptions::default()
        };
        // A dry run of trial 0's spread stations: an impossible spread fails here, not in
        // every trial; its true poses give the Cramer-Rao bound.
        let spread0 = protocol::spread(
            &setup.arm,
            &setup.home,
            spread_count,
            &spread_options,
            &check,
            &mut stream(f.seed, 0, Stream::Poses),
        )
        .map_err(|e| {
            scenario.error_at(
                &["protocol", "spread_max_angle_deg"],
                format!("cannot place {spread_count} spread stations: {e}"),
            )
        })?;
        let image_noise = image_noise::model(&f.image_noise);
        // The rendered observer's methods are told what the noise table predicts.
        let predicted_px = observer::predicted_pixel_sigma(
            &image_noise,
            &setup.board.target,
            setup.rig.left.intrinsics.fx_px / (p.home_in_camera_mm[2] * 1e-3),
        );
        let pixel_sigma_px = match observer {
            Observer::Analytic => pixel_noise::sigma_px(&f.analytic, predicted_px),
            Observer::Rendered => predicted_px,
        };
        Ok(Self {
            observer,
            seed,
            spread0,
            planned: None,
            spread_count,
            spread_options,
            robot_noise: RobotNoise::of(&f.robot.noise),
            rig_error: RigErrorModel::of(&f.rig_error),
            setup_variation: SetupVariation::of(&f.setup_variation()),
            image_noise,
            pixel_noise: pixel_noise::model(pixel_sigma_px, f.outliers.pixel_t_dof),
            pixel_sigma_px,
            outliers: OutlierModel::of(&f.outliers),
            detector: external_detector(scenario, observer),
            detector_options: DetectorOptions {
                correct_perspective: f.board.correct_perspective,
                ..DetectorOptions::default()
            },
        })
    }
}

/// The file's external detector where the rendered observer runs it (the checks make sure
/// `detector` names one), its program resolved against the scenario's folder.
fn external_detector(scenario: &Scenario, observer: Observer) -> Option<Arc<ExternalDetector>> {
    let f = &scenario.file;
    let spec = f.external_detector.iter().find(|d| d.name == f.detector)?;
    if observer != Observer::Rendered {
        return None;
    }
    let dir = scenario.path.parent().unwrap_or(std::path::Path::new("."));
    let dir = spec.dir.as_ref().map_or(dir.to_path_buf(), |d| dir.join(d));
    Some(Arc::new(ExternalDetector::new(spec, &dir)))
}

/// How the methods are scored: the positioning test's stations and the station rejection of
/// the `-robust` methods.
pub(super) struct Evaluation {
    /// Test stations at the calibration orientation, and as many at varied ones.
    pub groups: usize,
    /// Largest shift of a test station from home, metres.
    pub shift_m: f64,
    /// Rotation of a varied-orientation test station from home, radians.
    pub rotation_rad: f64,
    /// Station rejection of the `-robust` methods.
    pub robust: RobustOptions,
    /// Bootstrap draws per trial for methods that state no covariance; 0: none.
    pub bootstrap: usize,
    /// Whether to compute the leave-one-station-out quality figure.
    pub leave_one_out: bool,
}

impl Evaluation {
    /// The evaluation of `scenario`.
    pub fn of(scenario: &Scenario) -> Self {
        let (e, r) = (&scenario.file.evaluation, &scenario.file.robust);
        Self {
            groups: e.groups,
            shift_m: e.shift_mm * 1e-3,
            rotation_rad: e.rotation_deg.to_radians(),
            bootstrap: e.bootstrap,
            leave_one_out: e.leave_one_out,
            robust: RobustOptions {
                samples: r.samples,
                cutoff: r.cutoff,
                lever_m: r.lever_mm * 1e-3,
                ..RobustOptions::default()
            },
        }
    }
}
