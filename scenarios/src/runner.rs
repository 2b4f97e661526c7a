//! Running a scenario: the set-up from the file, one seeded trial per index (independent
//! streams for station poses, joint error and image noise), every method on its fair protocol,
//! the metrics, their summaries and the thresholds.
//!
//! Fair comparison: `xie-peng` and `xie-peng-ls` get the seed protocol (home, pure translations,
//! rotations about the flange origin); the AX=XB / AX=YB methods and `ml-refine` get well-spread
//! stations, as many as the seed protocol has unless the file says otherwise.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use handeye_sim::arm::ik::IkOptions;
use handeye_sim::arm::joint_error::{DhSigma, JointErrorModel, RobotStation};
use handeye_sim::arm::protocol::{self, SpreadOptions, StationCheck, Stations};
use handeye_sim::arm::{Arm, Joints, presets};
use handeye_sim::render::noise::ImageNoise;
use handeye_sim::render::pattern::DotBoard;
use handeye_sim::render::truth::board_truth;
use handeye_sim::render::{LinkBox, arm_links};
use handeye_solver::data::{ObservedPoint, StationObservation};
use handeye_solver::detect::DotGrid;
use handeye_solver::refine::{PoseSigma, SolutionSigma, cramer_rao_bound};
use handeye_solver::{
    Board, CalibrationData, HandEyeTransforms, Method, Pose, SolveOptions, StereoRig, calibrate,
};
use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};
use rayon::prelude::*;
use serde::Serialize;

use crate::calibrator::Calibrator;
use crate::external::ExternalMethod;
use crate::metric::{Metric, PerMetric};
use crate::observer::{self, RendererPool, Seen, View};
use crate::scenario::{ExternalStations, KeyValue, MethodId, Observer, Scenario, ScenarioError};
use crate::stats::Summary;

/// Half-width of the arm's link boxes, metres.
const LINK_HALF_WIDTH_M: f64 = 0.04;

/// Joints near which the home pose is looked for (elbow up, wrist towards the rig).
const HOME_HINT: [f64; 6] = [0.2, -0.3, 0.3, 0.0, 0.8, 0.0];

/// Tries per random test station before the trial gives up on it.
const TEST_STATION_ATTEMPTS: usize = 50;

/// Everything fixed before the trials: the arm, rig, board, truth and seed protocol.
pub struct Experiment {
    /// The scenario.
    pub scenario: Scenario,
    /// Observer used (the file's, or an override).
    pub observer: Observer,
    /// Trials to run (the file's, or an override).
    pub trials: usize,
    arm: Arm,
    rig: StereoRig,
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
    /// Pixel sigma of the analytic observer, or the one the noise table predicts for the
    /// rendered observer's image noise, pixels.
    pub pixel_sigma_px: f64,
    /// The Cramer-Rao bound (RMS) and the median errors it implies.
    bound: Option<(SolutionSigma, SolutionSigma)>,
    /// The scenario's external methods, in `[[external]]` order.
    externals: Vec<ExternalMethod>,
    /// Methods added from Rust, with their names.
    library: Vec<(String, Arc<dyn Calibrator>)>,
    /// Per external method, what answers in its place (`replace_method`), if anything.
    replacements: Vec<Option<Arc<dyn Calibrator>>>,
}

/// Accepts a station only if the board shows at least `min_points` points to both cameras.
struct BoardInView<'a> {
    rig: &'a StereoRig,
    board: &'a DotBoard,
    cam_from_base: Pose,
    flange_from_target: Pose,
    min_points: usize,
}

impl<'a> BoardInView<'a> {
    /// The check of a set-up: at least half the board's points (and 12) in view.
    fn new(rig: &'a StereoRig, board: &'a DotBoard, truth: &HandEyeTransforms) -> Self {
        Self {
            rig,
            board,
            cam_from_base: truth.base_from_cam.inverse(),
            flange_from_target: truth.flange_from_target,
            min_points: (board.grid.cols * board.grid.rows / 2).max(12),
        }
    }
}

impl StationCheck for BoardInView<'_> {
    fn check(&self, arm: &Arm, q: &Joints) -> Result<(), String> {
        let cam_from_target = self.cam_from_base * arm.forward(q) * self.flange_from_target;
        let links = arm_links(arm, q, LINK_HALF_WIDTH_M);
        let seen = board_truth(
            self.rig,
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

impl Experiment {
    /// The reference set-up ([`Scenario::reference`]: the seed protocol on the KR 6 R900,
    /// rendered observer, the file's defaults).
    pub fn reference() -> Result<Self, ScenarioError> {
        Self::new(Scenario::reference(), None, None)
    }

    /// Builds the set-up of `scenario`, with optional overrides of the observer and trial
    /// count. Impossible set-ups (home out of reach, board out of view, unreachable protocol)
    /// are errors naming the key that causes them.
    pub fn new(
        scenario: Scenario,
        observer: Option<Observer>,
        trials: Option<usize>,
    ) -> Result<Self, ScenarioError> {
        let scenario = match trials {
            Some(n) => scenario.with_overrides(&[(
                "--trials",
                "trials",
                KeyValue::Integer(i64::try_from(n).unwrap_or(i64::MAX)),
            )])?,
            None => scenario,
        };
        let f = &scenario.file;
        let arm = presets::by_name(&f.robot.preset)
            .ok_or_else(|| scenario.error_at(&["robot", "preset"], "unknown preset".into()))?;
        let g = &f.rig;
        let rig = StereoRig {
            focal_px: g.focal_px,
            left_cx_px: g.left_cx_px,
            right_cx_px: g.right_cx_px,
            cy_px: g.cy_px,
            baseline_m: g.baseline_mm * 1e-3,
            width_px: g.width_px,
            height_px: g.height_px,
        };
        let position = Vector3::from(g.position_mm) * 1e-3;
        let view = Vector3::from(g.looks_at_mm) * 1e-3 - position;
        let base_from_cam = Pose::from_parts(
            Translation3::from(position),
            UnitQuaternion::face_towards(&view, &-Vector3::z()),
        );
        let b = &f.board;
        let grid = DotGrid {
            cols: b.cols,
            rows: b.rows,
            pitch_m: b.pitch_mm * 1e-3,
            dot_radius_m: b.dot_radius_mm * 1e-3,
            marker_radius_m: b.marker_radius_mm * 1e-3,
        };
        let board = DotBoard {
            grid,
            margin_m: grid.pitch_m,
            ..DotBoard::reference()
        };
        let [roll, pitch, yaw] = b.mount_rpy_deg.map(f64::to_radians);
        let flange_from_target = Pose::from_parts(
            Translation3::from(Vector3::from(b.mount_mm) * 1e-3),
            UnitQuaternion::from_euler_angles(roll, pitch, yaw),
        );
        let truth = HandEyeTransforms {
            base_from_cam,
            flange_from_target,
        };
        let p = &f.protocol;
        // Board facing the rig with the reference set-up's slight tilt.
        let cam_from_target_home = Pose::from_parts(
            Translation3::from(Vector3::from(p.home_in_camera_mm) * 1e-3),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI + 0.05, 0.08, 0.02),
        );
        let home_pose = base_from_cam * cam_from_target_home * flange_from_target.inverse();
        let home_key = ["protocol", "home_in_camera_mm"];
        let home = arm
            .inverse(&home_pose, &Joints::from(HOME_HINT), &IkOptions::default())
            .map_err(|e| {
                scenario.error_at(
                    &home_key,
                    format!(
                        "the {} cannot reach the home pose: {e} (the home pose is this offset \
                         from the rig at rig.position_mm = {:?} looking at rig.looks_at_mm = \
                         {:?}, millimetres in the base frame)",
                        arm.name, g.position_mm, g.looks_at_mm
                    ),
                )
            })?;
        let check = BoardInView::new(&rig, &board, &truth);
        check.check(&arm, &home).map_err(|e| {
            scenario.error_at(&home_key, format!("the board is not in view at home: {e}"))
        })?;
        let seed = protocol::seed(
            &arm,
            &home,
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
            ..SpreadOptions::default()
        };
        // A dry run of trial 0's spread stations: an impossible spread fails here, not in
        // every trial; its true poses give the Cramer-Rao bound.
        let spread0 = protocol::spread(
            &arm,
            &home,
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
        let r = &f.robot;
        let reported_pose_sigma = (r.reported_rotation_sigma_deg > 0.0
            || r.reported_translation_sigma_mm > 0.0)
            .then(|| PoseSigma {
                rotation_rad: r.reported_rotation_sigma_deg.to_radians(),
                translation_m: r.reported_translation_sigma_mm * 1e-3,
            });
        let joint_error = JointErrorModel {
            encoder_sigma_rad: [r.encoder_sigma_deg.to_radians(); 6],
            joint_offsets_rad: [0.0; 6],
            dh_sigma: DhSigma {
                length_m: r.dh_length_sigma_mm * 1e-3,
                angle_rad: r.dh_angle_sigma_deg.to_radians(),
            },
            reported_pose_sigma,
        };
        let observer = observer.unwrap_or(f.observer);
        let image_noise = observer::image_noise(&f.image_noise);
        let pixel_sigma_px = match (observer, f.analytic.pixel_sigma_px) {
            (Observer::Analytic, Some(s)) => s,
            _ => observer::predicted_pixel_sigma(
                &image_noise,
                g.focal_px * grid.dot_radius_m / (p.home_in_camera_mm[2] * 1e-3),
            ),
        };
        let bound = cramer_rao_bound(
            &rig,
            &grid.model(),
            &spread0.base_from_flange,
            &base_from_cam,
            &flange_from_target,
            pixel_sigma_px,
            reported_pose_sigma,
        )
        .ok()
        .map(|b| (b.sigma, crate::bound::implied_median(&b)));
        let trials = f.trials;
        Ok(Self {
            observer,
            trials,
            arm,
            rig,
            board,
            truth,
            home,
            seed,
            spread0,
            spread_count,
            spread_options,
            joint_error,
            joint_offset_sigma_rad: r.joint_offset_sigma_deg.to_radians(),
            image_noise,
            pixel_sigma_px,
            bound,
            externals: f
                .external
                .iter()
                .map(|spec| {
                    ExternalMethod::new(spec, scenario.path.parent().unwrap_or(Path::new(".")))
                })
                .collect(),
            library: Vec::new(),
            replacements: vec![None; f.external.len()],
            scenario,
        })
    }
}

impl Experiment {
    /// Checks what the trials need from this machine before any of them runs: with the rendered
    /// observer, that a graphics adapter opens; for each external method, that its command
    /// starts. A failure here is a fault of the set-up, to be reported as such (exit 2) rather
    /// than as every method failing.
    pub fn preflight(&self) -> Result<(), String> {
        if self.observer == Observer::Rendered {
            observer::check_adapter().map_err(|e| {
                format!(
                    "the rendered observer needs a graphics adapter (install \
                     mesa-vulkan-drivers for the CPU one, check WGPU_BACKEND, or run with \
                     --observer analytic): {e}"
                )
            })?;
        }
        for (external, replacement) in self.externals.iter().zip(&self.replacements) {
            if replacement.is_none() {
                external.check_starts()?;
            }
        }
        Ok(())
    }

    /// Adds a method implemented in Rust under `name`, after the scenario's methods: it runs in
    /// every trial like them. Fails when `name` is not a method name (1-64 lowercase letters,
    /// digits or '-') or is already taken.
    pub fn add_method(
        &mut self,
        name: &str,
        method: Arc<dyn Calibrator>,
    ) -> Result<(), ScenarioError> {
        let valid = crate::scenario::is_method_name(name);
        let taken = self
            .scenario
            .methods
            .iter()
            .any(|&m| self.method_name(m) == name)
            || name.parse::<Method>().is_ok();
        if !valid || taken {
            return Err(ScenarioError {
                file: "Experiment::add_method".into(),
                line: 0,
                column: 0,
                key: name.into(),
                message: if valid {
                    "the name is taken by another method of the experiment".into()
                } else {
                    "a method name is 1-64 lowercase letters, digits or '-'".into()
                },
            });
        }
        self.scenario
            .methods
            .push(MethodId::Library(self.library.len()));
        self.library.push((name.into(), method));
        Ok(())
    }

    /// Answers the requests of the scenario's external method `name` with `method` instead of
    /// its command (which is then never started): how `handeye export` records the requests
    /// and `handeye score` replays answers computed offline. Fails when the scenario has no
    /// external method of that name.
    pub fn replace_method(
        &mut self,
        name: &str,
        method: Arc<dyn Calibrator>,
    ) -> Result<(), ScenarioError> {
        let k = self
            .externals
            .iter()
            .position(|e| e.spec.name == name)
            .ok_or_else(|| ScenarioError {
                file: self.scenario.path.display().to_string(),
                line: 0,
                column: 0,
                key: name.into(),
                message: "the scenario has no [[external]] method of this name".into(),
            })?;
        self.replacements[k] = Some(method);
        Ok(())
    }

    /// Whether the scenario declares the external method `name`.
    pub fn has_external(&self, name: &str) -> bool {
        self.externals.iter().any(|e| e.spec.name == name)
    }

    /// The true `base_from_cam` and `flange_from_target` of the set-up.
    pub fn truth(&self) -> &HandEyeTransforms {
        &self.truth
    }

    /// The name of `method` in this experiment.
    pub fn method_name(&self, method: MethodId) -> &str {
        match method {
            MethodId::BuiltIn(m) => m.name(),
            MethodId::External(k) => &self.externals[k].spec.name,
            MethodId::Library(k) => &self.library[k].0,
        }
    }

    /// Sends each external method's stderr to `dir/<method>.log` (capped at 1 MiB).
    pub fn log_externals_to(&mut self, dir: &Path) -> std::io::Result<()> {
        for external in &mut self.externals {
            let path = dir.join(format!("{}.log", external.spec.name));
            external.log_to(&path)?;
        }
        Ok(())
    }

    /// Stations `render_station` numbers: the seed protocol's, then trial 0's spread stations.
    pub fn station_count(&self) -> usize {
        self.seed.joints.len() + self.spread0.joints.len()
    }

    /// Renders station `index` (see [`Experiment::station_count`]) with an exact robot, image
    /// noise `noise` drawn from `seed` (one stream per image), and its ground truth.
    pub fn render_station(
        &self,
        index: usize,
        noise: &ImageNoise,
        seed: u64,
    ) -> Result<crate::station::RenderedStation, crate::station::StationError> {
        use crate::external::rows;
        use crate::station::{RenderedStation, StationError, StationTruth, TRUTH_SCHEMA_VERSION};
        noise.validate()?;
        let count = self.station_count();
        let q = *self
            .seed
            .joints
            .iter()
            .chain(&self.spread0.joints)
            .nth(index)
            .ok_or(StationError::NoSuchStation { index, count })?;
        let base_from_flange = self.arm.forward(&q);
        let cam_from_base = self.truth.base_from_cam.inverse();
        let cam_from_target = cam_from_base * base_from_flange * self.truth.flange_from_target;
        let links = arm_links(&self.arm, &q, LINK_HALF_WIDTH_M);
        let renderers = RendererPool::new();
        let view = View {
            cam_from_target,
            cam_from_base,
            links: &links,
        };
        let frame = observer::render_frame(&renderers, &self.rig, &self.board, &view)?;
        let mut left_rng = ChaCha8Rng::seed_from_u64(seed);
        left_rng.set_stream(2 * index as u64);
        let mut right_rng = ChaCha8Rng::seed_from_u64(seed);
        right_rng.set_stream(2 * index as u64 + 1);
        let left = noise.apply(&frame.left, &mut left_rng)?;
        let right = noise.apply(&frame.right, &mut right_rng)?;
        Ok(RenderedStation {
            left,
            right,
            bit_depth: noise.bit_depth,
            truth: StationTruth {
                station: index,
                rig: self.rig,
                joints_rad: std::array::from_fn(|i| q[i]),
                schema_version: TRUTH_SCHEMA_VERSION,
                base_from_cam: rows(&self.truth.base_from_cam),
                base_from_flange: rows(&base_from_flange),
                flange_from_target: rows(&self.truth.flange_from_target),
                cam_from_target: rows(&cam_from_target),
                points: board_truth(
                    &self.rig,
                    &self.board,
                    &cam_from_target,
                    &cam_from_base,
                    &links,
                ),
            },
            adapter: renderers.adapter().unwrap_or_default(),
        })
    }

    /// Runs the detector on a station from [`Experiment::render_station`] with the scenario's
    /// rig and board, as the rendered observer does.
    pub fn detect_station(
        &self,
        station: &crate::station::RenderedStation,
    ) -> Result<handeye_solver::detect::StereoDetection, handeye_solver::detect::DetectError> {
        observer::detect_pair(
            &self.rig,
            &self.board,
            &station.left,
            &station.right,
            station.bit_depth.full_scale(),
        )
    }

    /// The sensor model of the file's `[image_noise]`.
    pub fn image_noise(&self) -> ImageNoise {
        self.image_noise
    }
}

/// The independent random streams of a trial.
#[derive(Clone, Copy)]
enum Stream {
    /// Spread and test station poses.
    Poses = 0,
    /// Joint offsets, DH errors, encoder and reported-pose noise.
    Robot = 1,
    /// Image or pixel noise.
    Images = 2,
}

fn stream(seed: u64, trial: usize, which: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(((trial as u64) << 8) | which as u64);
    rng
}

/// Distances of one group of test points (one test station), millimetres.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupStats {
    /// Points in the group.
    pub points: usize,
    /// Smallest distance, mm.
    pub min_mm: f64,
    /// Largest distance, mm.
    pub max_mm: f64,
    /// Mean distance, mm.
    pub mean_mm: f64,
    /// Standard deviation of the distances, mm.
    pub std_mm: f64,
}

impl GroupStats {
    fn of(d: &[f64]) -> Option<Self> {
        if d.is_empty() {
            return None;
        }
        let n = d.len() as f64;
        let mean = d.iter().sum::<f64>() / n;
        let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        Some(Self {
            points: d.len(),
            min_mm: d.iter().copied().fold(f64::INFINITY, f64::min),
            max_mm: d.iter().copied().fold(0.0, f64::max),
            mean_mm: mean,
            std_mm: var.sqrt(),
        })
    }
}

/// The seed paper's Table 1 for one method: per test group and for all points together.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PositioningTable {
    /// The method.
    pub method: String,
    /// Groups at the calibration orientation.
    pub calibration_orientation: Vec<GroupStats>,
    /// All of them together.
    pub calibration_orientation_all: Option<GroupStats>,
    /// Groups at varied orientations.
    pub varied_orientation: Vec<GroupStats>,
    /// All of them together.
    pub varied_orientation_all: Option<GroupStats>,
    /// Every point's distance at the calibration orientation, mm, group after group (for the
    /// histogram; not in summary.json).
    #[serde(skip)]
    pub calibration_orientation_mm: Vec<f64>,
    /// Every point's distance at varied orientations, mm, likewise.
    #[serde(skip)]
    pub varied_orientation_mm: Vec<f64>,
}

/// One method's outcome in one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodTrial {
    /// The method.
    pub method: String,
    /// Every metric (`None`: not computable, e.g. no test points); `None` when it failed.
    pub metrics: Option<PerMetric<Option<f64>>>,
    /// The method's error, when it failed.
    pub error: Option<String>,
    /// Whether its equations were rank deficient (the literal `xie-peng`'s eq. 11).
    pub rank_deficient: bool,
    /// Solve time, milliseconds (kept out of the results files).
    pub runtime_ms: f64,
}

/// One trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialResult {
    /// Trial index.
    pub trial: usize,
    /// Stations that could not be observed (detector failures) or placed.
    pub stations_lost: usize,
    /// Why each lost station was lost (`spread station 3: ...`), in station order.
    pub stations_lost_why: Vec<String>,
    /// RMS of the observed minus true image positions per coordinate, pixels.
    pub pixel_error_px: Option<f64>,
    /// Every method.
    pub methods: Vec<MethodTrial>,
    /// Table 1 (kept for trial 0 only).
    pub tables: Vec<PositioningTable>,
}

/// A method's summary over trials.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSummary {
    /// The method.
    pub method: String,
    /// Trials it solved.
    pub solved: usize,
    /// Trials it failed.
    pub failed: usize,
    /// Its first failure's message.
    pub first_failure: Option<String>,
    /// Trials in which it was rank deficient.
    pub rank_deficient_trials: usize,
    /// Per metric: the summary over the trials that have it.
    pub metrics: PerMetric<Option<Summary>>,
}

impl MethodSummary {
    /// The summary of `metric`, where some trial produced it.
    pub fn metric(&self, metric: Metric) -> Option<&Summary> {
        self.metrics[metric.index()].as_ref()
    }
}

/// One threshold and whether it held.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ThresholdCheck {
    /// The method.
    pub method: String,
    /// The metric (or `failure_fraction`).
    pub metric: String,
    /// The statistic (`median`, `mean`, `p90`, `max`, or `fraction`).
    pub statistic: String,
    /// The limit.
    pub limit: f64,
    /// The measured value (`None`: no trial produced the metric).
    pub value: Option<f64>,
    /// Whether `value <= limit`.
    pub passed: bool,
}

/// Everything a run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Scenario name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// Observer used.
    pub observer: Observer,
    /// Master seed.
    pub seed: u64,
    /// Trials run.
    pub trials: usize,
    /// Pixel sigma of the analytic observer, or the noise table's prediction for the rendered
    /// one, pixels.
    pub pixel_sigma_px: f64,
    /// Observed minus true image positions over all trials, per coordinate RMS, pixels.
    pub measured_pixel_error_px: Option<f64>,
    /// Stations of the seed protocol, and of the spread set.
    pub stations: (usize, usize),
    /// The Cramer-Rao bound of the spread stations at `pixel_sigma_px`, as RMS errors.
    pub cramer_rao: Option<SolutionSigma>,
    /// The median errors that bound implies (see [`crate::bound`]): what median errors compare
    /// with.
    pub cramer_rao_median: Option<SolutionSigma>,
    /// Per method.
    pub summaries: Vec<MethodSummary>,
    /// Every threshold of the file.
    pub thresholds: Vec<ThresholdCheck>,
    /// Table 1 of trial 0, per method.
    pub table1: Vec<PositioningTable>,
    /// Per method in `summaries`' order, a sample of its trials for plots and its median solve
    /// time (the trials themselves went to [`Experiment::run_streaming`]'s callback).
    pub samples: Vec<MethodSample>,
}

impl RunResult {
    /// Whether every threshold held.
    pub fn passed(&self) -> bool {
        self.thresholds.iter().all(|t| t.passed)
    }
}

/// A station as commanded, what the robot did, and what the rig saw.
struct Observed {
    robot: RobotStation,
    /// What the rig saw, or why it saw nothing (the detector's error).
    seen: Result<Seen, String>,
    exact: Vec<ObservedPoint>,
}

impl Experiment {
    fn observe(
        &self,
        renderers: &RendererPool,
        real: &Arm,
        model: &JointErrorModel,
        joints: &[Joints],
        robot_rng: &mut ChaCha8Rng,
        image_rng: &mut ChaCha8Rng,
    ) -> Vec<Observed> {
        let cam_from_base = self.truth.base_from_cam.inverse();
        joints
            .iter()
            .enumerate()
            .map(|(i, q)| {
                let robot = model.station(&self.arm, real, q, robot_rng);
                let links: Vec<LinkBox> = arm_links(real, &robot.true_joints, LINK_HALF_WIDTH_M);
                let view = View {
                    cam_from_target: cam_from_base
                        * robot.true_base_from_flange
                        * self.truth.flange_from_target,
                    cam_from_base,
                    links: &links,
                };
                let exact = observer::exact(&self.rig, &self.board, &view);
                let seen = match self.observer {
                    Observer::Analytic => {
                        Ok(observer::analytic(&exact, self.pixel_sigma_px, image_rng))
                    }
                    Observer::Rendered => observer::rendered(
                        renderers,
                        &self.rig,
                        &self.board,
                        &view,
                        &exact,
                        &self.image_noise,
                        i,
                        image_rng,
                    )
                    .map_err(|e| e.to_string()),
                };
                Observed { robot, exact, seen }
            })
            .collect()
    }

    /// Random reachable test stations around home: at the calibration orientation (shifted
    /// only) or at a varied one (shifted and rotated by the evaluation angle).
    fn test_stations(&self, varied: bool, rng: &mut ChaCha8Rng) -> Vec<Joints> {
        let e = &self.scenario.file.evaluation;
        let home = self.arm.forward(&self.home);
        let check = self.check();
        let mut out = Vec::new();
        for _ in 0..e.groups {
            for _ in 0..TEST_STATION_ATTEMPTS {
                let shift: Vector3<f64> = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
                let shift = shift.normalize() * (e.shift_mm * 1e-3 * rng.random::<f64>());
                let mut pose = Translation3::from(shift) * home;
                if varied {
                    let axis: Vector3<f64> = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
                    pose *= UnitQuaternion::from_axis_angle(
                        &Unit::new_normalize(axis),
                        e.rotation_deg.to_radians(),
                    );
                }
                if let Ok(q) = protocol::reach(&self.arm, &[pose], &self.home, &check) {
                    out.push(q[0]);
                    break;
                }
            }
        }
        out
    }

    fn check(&self) -> BoardInView<'_> {
        BoardInView::new(&self.rig, &self.board, &self.truth)
    }

    fn trial(&self, renderers: &RendererPool, t: usize) -> TrialResult {
        let f = &self.scenario.file;
        let mut poses = stream(f.seed, t, Stream::Poses);
        let mut robot_rng = stream(f.seed, t, Stream::Robot);
        let mut image_rng = stream(f.seed, t, Stream::Images);
        let mut model = self.joint_error;
        if let Some(n) = Normal::new(0.0, self.joint_offset_sigma_rad)
            .ok()
            .filter(|_| self.joint_offset_sigma_rad > 0.0)
        {
            model.joint_offsets_rad = std::array::from_fn(|_| n.sample(&mut robot_rng));
        }
        let real = model.realise(&self.arm, &mut robot_rng);
        let spread = protocol::spread(
            &self.arm,
            &self.home,
            self.spread_count,
            &self.spread_options,
            &self.check(),
            &mut poses,
        );
        let tests_fixed = self.test_stations(false, &mut poses);
        let tests_varied = self.test_stations(true, &mut poses);
        let mut lost = 0;
        let mut why_lost = Vec::new();
        // Only the station sets some method uses are observed (rendering is the cost).
        let seeded = |m: &MethodId| match m {
            MethodId::BuiltIn(m) => matches!(m, Method::XiePeng | Method::XiePengLs),
            MethodId::External(k) => self.externals[*k].spec.stations == ExternalStations::Seed,
            MethodId::Library(k) => self.library[*k].1.stations() == ExternalStations::Seed,
        };
        let needs_seed = self.scenario.methods.iter().any(seeded);
        let needs_spread = self.scenario.methods.iter().any(|m| !seeded(m));
        let seed_obs = if needs_seed {
            self.observe(
                renderers,
                &real,
                &model,
                &self.seed.joints,
                &mut robot_rng,
                &mut image_rng,
            )
        } else {
            Vec::new()
        };
        let spread_obs = match &spread {
            Ok(s) if needs_spread => self.observe(
                renderers,
                &real,
                &model,
                &s.joints,
                &mut robot_rng,
                &mut image_rng,
            ),
            Ok(_) => Vec::new(),
            Err(e) => {
                lost += self.spread_count;
                why_lost.push(format!("spread stations not placed: {e}"));
                Vec::new()
            }
        };
        let fixed_obs = self.observe(
            renderers,
            &real,
            &model,
            &tests_fixed,
            &mut robot_rng,
            &mut image_rng,
        );
        let varied_obs = self.observe(
            renderers,
            &real,
            &model,
            &tests_varied,
            &mut robot_rng,
            &mut image_rng,
        );
        let groups = f.evaluation.groups;
        let unplaced = 2 * groups - tests_fixed.len() - tests_varied.len();
        if unplaced > 0 {
            lost += unplaced;
            why_lost.push(format!(
                "{unplaced} of {} test stations not placed",
                2 * groups
            ));
        }
        let all = [&seed_obs, &spread_obs, &fixed_obs, &varied_obs];
        for (set, observed) in ["seed", "spread", "test", "varied test"].iter().zip(all) {
            for o in observed {
                if let Err(e) = &o.seen {
                    lost += 1;
                    // The observer's error names the station: `station 3: ...`.
                    why_lost.push(format!("{set} {e}"));
                }
            }
        }
        let errors: Vec<f64> = all
            .iter()
            .flat_map(|s| s.iter())
            .filter_map(|o| o.seen.as_ref().ok())
            .flat_map(|s| s.pixel_errors.iter().copied())
            .collect();
        let pixel_error_px = (!errors.is_empty()).then(|| {
            (errors.iter().map(|e| e * e).sum::<f64>() / (2 * errors.len()) as f64).sqrt()
        });
        let model_board = self.board.grid.model();
        let data_of = |obs: &[Observed], protocol| CalibrationData {
            rig: self.rig,
            board: model_board.clone(),
            stations: obs
                .iter()
                .filter_map(|o| {
                    o.seen.as_ref().ok().map(|s| StationObservation {
                        base_from_flange: o.robot.reported_base_from_flange,
                        points: s.points.clone(),
                    })
                })
                .collect(),
            protocol,
        };
        let seed_complete = seed_obs.iter().all(|o| o.seen.is_ok());
        let seed_data = data_of(&seed_obs, seed_complete.then(|| self.seed.protocol.clone()));
        let spread_data = data_of(&spread_obs, None);
        let mut tables = Vec::new();
        let methods = self
            .scenario
            .methods
            .iter()
            .map(|&method| {
                let name = self.method_name(method);
                let uses_seed = seeded(&method);
                let data = if uses_seed { &seed_data } else { &spread_data };
                let started = Instant::now();
                // The estimate and the seed method's rank flag, or why there is none.
                let outcome: Result<(HandEyeTransforms, bool), String> = match method {
                    MethodId::BuiltIn(m) => {
                        let mut options = SolveOptions::default();
                        if m == Method::XiePeng {
                            options.seed.allow_min_norm = true;
                        }
                        calibrate(m, data, &options)
                            .map(|s| (s.transforms(), s.rank_deficient()))
                            .map_err(|e| e.to_string())
                    }
                    MethodId::External(k) => {
                        let roles = (uses_seed && seed_complete).then_some(&self.seed.protocol);
                        match &self.replacements[k] {
                            Some(replacement) => replacement.calibrate(t, data, roles),
                            None => self.externals[k].calibrate(t, data, roles),
                        }
                        .map(|est| (est, false))
                    }
                    MethodId::Library(k) => {
                        let roles = (uses_seed && seed_complete).then_some(&self.seed.protocol);
                        self.library[k]
                            .1
                            .calibrate(t, data, roles)
                            .map(|est| (est, false))
                    }
                };
                let runtime_ms = started.elapsed().as_secs_f64() * 1e3;
                match outcome {
                    Ok((est, rank_deficient)) => {
                        let e = est.errors_against(&self.truth);
                        let measured = |obs: &[Observed]| {
                            positioning(&self.rig, &model_board, &est, obs, false)
                        };
                        let exact = |obs: &[Observed]| {
                            positioning(&self.rig, &model_board, &est, obs, true)
                        };
                        let (fixed, varied) = (measured(&fixed_obs), measured(&varied_obs));
                        let mean_of = |groups: &[Vec<f64>]| {
                            GroupStats::of(&groups.concat()).map(|g| g.mean_mm)
                        };
                        let metrics = Metric::ALL.map(|metric| match metric {
                            Metric::BaseCamRot => Some(e.base_cam_rot_deg),
                            Metric::BaseCamTrans => Some(e.base_cam_trans_mm),
                            Metric::FlangeTargetRot => Some(e.flange_target_rot_deg),
                            Metric::FlangeTargetTrans => Some(e.flange_target_trans_mm),
                            Metric::Positioning => mean_of(&fixed),
                            Metric::PositioningVaried => mean_of(&varied),
                            Metric::CalibrationPositioning => mean_of(&exact(&fixed_obs)),
                            Metric::CalibrationPositioningVaried => mean_of(&exact(&varied_obs)),
                        });
                        if t == 0 {
                            tables.push(table(name, &fixed, &varied));
                        }
                        MethodTrial {
                            method: name.into(),
                            metrics: Some(metrics),
                            error: None,
                            rank_deficient,
                            runtime_ms,
                        }
                    }
                    Err(error) => MethodTrial {
                        method: name.into(),
                        metrics: None,
                        error: Some(error),
                        rank_deficient: false,
                        runtime_ms,
                    },
                }
            })
            .collect();
        TrialResult {
            trial: t,
            stations_lost: lost,
            stations_lost_why: why_lost,
            pixel_error_px,
            methods,
            tables,
        }
    }

    /// Runs every trial on the current rayon pool, calling `progress` after each. The result
    /// does not depend on the number of threads.
    pub fn run(&self, progress: &(dyn Fn() + Sync)) -> RunResult {
        let streamed =
            self.run_streaming(progress, &mut |_| Ok::<(), std::convert::Infallible>(()));
        match streamed {
            Ok(result) => result,
            Err(never) => match never {},
        }
    }

    /// [`Experiment::run`], handing each trial to `on_trial` as it finishes, in trial order
    /// (for `trials.csv`), and keeping of it only what the summaries, plots and timings need:
    /// memory grows by a few hundred bytes per trial, not by the trial. Trials run in chunks of
    /// [`TRIAL_CHUNK`] per worker thread; an error from `on_trial` stops the run.
    pub fn run_streaming<E>(
        &self,
        progress: &(dyn Fn() + Sync),
        on_trial: &mut dyn FnMut(&TrialResult) -> Result<(), E>,
    ) -> Result<RunResult, E> {
        let renderers = RendererPool::new();
        let mut kept = KeptValues::new(self.scenario.methods.len(), self.trials);
        let mut table1 = Vec::new();
        let chunk = TRIAL_CHUNK * rayon::current_num_threads().max(1);
        let mut start = 0;
        while start < self.trials {
            let end = (start + chunk).min(self.trials);
            let trials: Vec<TrialResult> = (start..end)
                .into_par_iter()
                .map(|t| {
                    let r = self.trial(&renderers, t);
                    progress();
                    r
                })
                .collect();
            for mut trial in trials {
                on_trial(&trial)?;
                if trial.trial == 0 {
                    table1 = std::mem::take(&mut trial.tables);
                }
                kept.add(&trial);
            }
            start = end;
        }
        Ok(self.summarise(kept, table1))
    }

    fn summarise(&self, kept: KeptValues, table1: Vec<PositioningTable>) -> RunResult {
        let f = &self.scenario.file;
        let summaries: Vec<MethodSummary> = self
            .scenario
            .methods
            .iter()
            .zip(&kept.methods)
            .map(|(&m, k)| MethodSummary {
                method: self.method_name(m).into(),
                solved: k.solved,
                failed: k.failed,
                first_failure: k.first_failure.clone(),
                rank_deficient_trials: k.rank_deficient,
                metrics: Metric::ALL.map(|metric| Summary::of(&k.values[metric.index()])),
            })
            .collect();
        let mut thresholds = Vec::new();
        for (name, limits) in &f.thresholds {
            let Some(summary) = summaries.iter().find(|s| &s.method == name) else {
                continue;
            };
            for (metric, limit) in limits.checked().into_iter().flatten() {
                let found = summary.metric(metric);
                for (statistic, bound) in limit {
                    let value = found.map(|s| statistic.of(s));
                    thresholds.push(ThresholdCheck {
                        method: name.clone(),
                        metric: metric.name().into(),
                        statistic: statistic.name().into(),
                        limit: bound,
                        value,
                        passed: value.is_some_and(|v| v <= bound),
                    });
                }
            }
            let total = (summary.solved + summary.failed).max(1) as f64;
            let fraction = summary.failed as f64 / total;
            let allowed = limits.max_failure_fraction.unwrap_or(0.0);
            thresholds.push(ThresholdCheck {
                method: name.clone(),
                metric: "failure_fraction".into(),
                statistic: "fraction".into(),
                limit: allowed,
                value: Some(fraction),
                passed: fraction <= allowed,
            });
        }
        let measured_pixel_error_px = (kept.pixel_error_trials > 0)
            .then(|| (kept.pixel_error_square_sum / kept.pixel_error_trials as f64).sqrt());
        RunResult {
            name: f.name.clone(),
            description: f.description.clone(),
            observer: self.observer,
            seed: f.seed,
            trials: self.trials,
            pixel_sigma_px: self.pixel_sigma_px,
            measured_pixel_error_px,
            stations: (self.seed.joints.len(), self.spread_count),
            cramer_rao: self.bound.map(|b| b.0),
            cramer_rao_median: self.bound.map(|b| b.1),
            summaries,
            thresholds,
            table1,
            samples: kept.methods.iter().map(MethodValues::sample).collect(),
        }
    }
}

/// Trials per worker thread that [`Experiment::run_streaming`] runs before handing them on.
pub const TRIAL_CHUNK: usize = 64;

/// The most trials per method a [`MethodSample`] holds.
pub const SAMPLE_TRIALS: usize = 2000;

/// What a run result keeps of one method's trials.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSample {
    /// Per metric, the values of at most [`SAMPLE_TRIALS`] evenly spaced trials that produced
    /// it (every trial's where there are fewer), in trial order.
    pub values: PerMetric<Vec<f64>>,
    /// The median solve time over all trials, milliseconds (kept out of the results files).
    pub median_solve_ms: f64,
}

/// What a run keeps of one method's trials while it runs.
#[derive(Debug, Clone, PartialEq, Default)]
struct MethodValues {
    /// Per metric, the values of the trials that produced it, in trial order.
    values: PerMetric<Vec<f64>>,
    /// Solve time of every trial, milliseconds, in trial order (kept out of the results files).
    solve_ms: Vec<f64>,
    /// Trials solved.
    solved: usize,
    /// Trials failed.
    failed: usize,
    /// The first failure's message.
    first_failure: Option<String>,
    /// Trials flagged rank deficient.
    rank_deficient: usize,
}

impl MethodValues {
    fn sample(&self) -> MethodSample {
        let mut ms = self.solve_ms.clone();
        ms.sort_by(f64::total_cmp);
        MethodSample {
            values: std::array::from_fn(|k| {
                let values = &self.values[k];
                let step = values.len().div_ceil(SAMPLE_TRIALS).max(1);
                values.iter().step_by(step).copied().collect()
            }),
            median_solve_ms: ms.get(ms.len() / 2).copied().unwrap_or(0.0),
        }
    }
}

/// The running totals of [`Experiment::run_streaming`].
struct KeptValues {
    methods: Vec<MethodValues>,
    pixel_error_square_sum: f64,
    pixel_error_trials: usize,
}

impl KeptValues {
    /// Room for `trials` trials of `methods` methods, reserved up front (no growth slack).
    fn new(methods: usize, trials: usize) -> Self {
        let method = || MethodValues {
            values: std::array::from_fn(|_| Vec::with_capacity(trials)),
            solve_ms: Vec::with_capacity(trials),
            ..MethodValues::default()
        };
        Self {
            methods: (0..methods).map(|_| method()).collect(),
            pixel_error_square_sum: 0.0,
            pixel_error_trials: 0,
        }
    }

    fn add(&mut self, trial: &TrialResult) {
        if let Some(e) = trial.pixel_error_px {
            self.pixel_error_square_sum += e * e;
            self.pixel_error_trials += 1;
        }
        for (kept, m) in self.methods.iter_mut().zip(&trial.methods) {
            kept.solve_ms.push(m.runtime_ms);
            match &m.error {
                None => kept.solved += 1,
                Some(error) => {
                    kept.failed += 1;
                    kept.first_failure.get_or_insert_with(|| error.clone());
                }
            }
            kept.rank_deficient += usize::from(m.rank_deficient);
            if let Some(values) = &m.metrics {
                for (list, v) in kept.values.iter_mut().zip(values) {
                    list.extend(*v);
                }
            }
        }
    }
}

/// The seed's positioning test (eq. 12) at each observed test station: the camera's point
/// mapped into the base by the estimate (`A = T_base_cam p`), against where the robot says the
/// point is (`B = T_base_ee T_ee_target b`); distances in millimetres. `exact` uses the noise-free
/// observation and the true flange pose (the calibration's own error only).
fn positioning(
    rig: &StereoRig,
    board: &Board,
    estimate: &HandEyeTransforms,
    stations: &[Observed],
    exact: bool,
) -> Vec<Vec<f64>> {
    stations
        .iter()
        .filter_map(|o| {
            let (points, flange) = if exact {
                (&o.exact, o.robot.true_base_from_flange)
            } else {
                (
                    &o.seen.as_ref().ok()?.points,
                    o.robot.reported_base_from_flange,
                )
            };
            Some(
                points
                    .iter()
                    .filter_map(|p| {
                        let in_cam = rig.triangulate(&p.pixel).ok()?;
                        let a = estimate.base_from_cam * in_cam;
                        let b = flange * estimate.flange_from_target * board.points[p.id];
                        Some((a - b).norm() * 1e3)
                    })
                    .collect(),
            )
        })
        .collect()
}

fn table(method: &str, fixed: &[Vec<f64>], varied: &[Vec<f64>]) -> PositioningTable {
    let (fixed_mm, varied_mm) = (fixed.concat(), varied.concat());
    PositioningTable {
        method: method.into(),
        calibration_orientation: fixed.iter().filter_map(|g| GroupStats::of(g)).collect(),
        calibration_orientation_all: GroupStats::of(&fixed_mm),
        varied_orientation: varied.iter().filter_map(|g| GroupStats::of(g)).collect(),
        varied_orientation_all: GroupStats::of(&varied_mm),
        calibration_orientation_mm: fixed_mm,
        varied_orientation_mm: varied_mm,
    }
}
