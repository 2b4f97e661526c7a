//! Scenario files: one TOML file describes one experiment (see `scenarios/README.md` for every
//! key, its unit and default). Parsing and checking name the file, the line and column, the key
//! and what was expected.
//!
//! This file holds the schema (the sections and their defaults); `load` reads a file and
//! locates its keys, `check` checks every value.

mod check;
mod load;

pub(crate) use check::is_method_name;
pub use load::KeyValue;
pub(crate) use load::{locate, set_key};

use std::collections::BTreeMap;
use std::path::PathBuf;

use handeye_solver::Method;
use serde::{Deserialize, Serialize};

pub use crate::calibrator::StationSet;
use crate::metric::{Metric, Statistic};
pub use crate::sources::image_noise::ImageNoiseSection;
pub use crate::sources::outliers::OutliersSection;
pub use crate::sources::rig_error::RigErrorSection;

/// A scenario file that cannot be used, with where and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {key}: {message}", location(.file, .line, .column))]
pub struct ScenarioError {
    /// The file.
    pub file: String,
    /// 1-based line of the offending key or value (1 for whole-file problems, 0 for a
    /// command-line option).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// The key, dotted from the top (`robot.preset`); `-` where the file is not TOML.
    pub key: String,
    /// What is wrong and what was expected.
    pub message: String,
}

/// `file:line:column`, or the file (or `command line`) alone where there is no line (0).
fn location(file: &str, line: &usize, column: &usize) -> String {
    if *line == 0 {
        file.to_string()
    } else {
        format!("{file}:{line}:{column}")
    }
}

/// Which images the calibration sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Observer {
    /// wgpu renders, the detector, triangulation.
    Rendered,
    /// Exact projection plus Gaussian pixel noise; no GPU.
    Analytic,
}

impl Observer {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Observer::Rendered => "rendered",
            Observer::Analytic => "analytic",
        }
    }
}

/// Joints near which the home pose is looked for (elbow up, wrist towards the rig), radians;
/// `[robot.arm]` may give its own (`home_hint_deg`).
pub const HOME_HINT_RAD: [f64; 6] = [0.2, -0.3, 0.3, 0.0, 0.8, 0.0];

/// The robot and what it gets wrong.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSection {
    /// Arm preset: `kr6-r900`, `ur5e` or `puma560` (`[robot.arm]` replaces it).
    pub preset: String,
    /// A custom arm from its DH table; absent: `preset`.
    pub arm: Option<ArmSection>,
    /// Encoder noise per joint and station, 1 sigma, degrees.
    pub encoder_sigma_deg: f64,
    /// Constant joint zero offsets, drawn once per trial, 1 sigma, degrees.
    pub joint_offset_sigma_deg: f64,
    /// DH length errors (a, d) of the real arm, drawn once per trial, 1 sigma, millimetres.
    pub dh_length_sigma_mm: f64,
    /// DH angle errors (alpha, theta offset), drawn once per trial, 1 sigma, degrees.
    pub dh_angle_sigma_deg: f64,
    /// Noise on each reported flange pose, rotation per axis, 1 sigma, degrees.
    pub reported_rotation_sigma_deg: f64,
    /// Noise on each reported flange pose, translation per axis, 1 sigma, millimetres.
    pub reported_translation_sigma_mm: f64,
    /// The arm's dynamics; absent: kinematic (the real joints are where they are commanded,
    /// plus the joint errors).
    pub dynamics: Option<DynamicsSection>,
}

/// The arm of `[robot]` when no `preset` is named.
pub const DEFAULT_PRESET: &str = "kr6-r900";

/// Which Denavit-Hartenberg convention a `[robot.arm]` table follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DhTableConvention {
    /// Standard (distal) DH: `Rz(theta) Tz(d) Tx(a) Rx(alpha)` per link.
    Standard,
    /// Modified (proximal, Craig) DH: `Rx(alpha) Tx(a) Rz(theta) Tz(d)` per link, each link's
    /// row holding the `a` and `alpha` before its joint.
    Modified,
}

fn default_arm_name() -> String {
    "custom-arm".into()
}

fn standard() -> DhTableConvention {
    DhTableConvention::Standard
}

fn zeros6() -> [f64; 6] {
    [0.0; 6]
}

fn min_limits() -> [f64; 6] {
    [-360.0; 6]
}

fn max_limits() -> [f64; 6] {
    [360.0; 6]
}

/// `[robot.arm]`: a six-axis arm from its DH table, one entry per joint from the base out
/// (`a_mm`, `d_mm` and `alpha_deg` required).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSection {
    /// The arm's name in reports and messages. Default: `custom-arm`.
    #[serde(default = "default_arm_name")]
    pub name: String,
    /// `standard` or `modified`. Default: `standard`.
    #[serde(default = "standard")]
    pub convention: DhTableConvention,
    /// Link lengths `a`, millimetres.
    pub a_mm: [f64; 6],
    /// Link offsets `d`, millimetres.
    pub d_mm: [f64; 6],
    /// Link twists `alpha`, degrees.
    pub alpha_deg: [f64; 6],
    /// Joint zero offsets (`theta = q + offset`), degrees. Default: 0.
    #[serde(default = "zeros6")]
    pub theta_offset_deg: [f64; 6],
    /// Lower joint limits on `q`, degrees. Default: -360.
    #[serde(default = "min_limits")]
    pub min_deg: [f64; 6],
    /// Upper joint limits on `q`, degrees. Default: 360.
    #[serde(default = "max_limits")]
    pub max_deg: [f64; 6],
    /// The flange in the last DH frame: translation, millimetres. Default: 0.
    #[serde(default)]
    pub flange_mm: [f64; 3],
    /// The same, rotation as roll, pitch, yaw about the last frame's x, y, z, degrees.
    /// Default: 0.
    #[serde(default)]
    pub flange_rpy_deg: [f64; 3],
    /// Joints the home station's inverse kinematics starts from, degrees; absent: the presets'
    /// elbow-up, wrist-to-the-rig guess (`[11.5, -17.2, 17.2, 0, 45.8, 0]`).
    #[serde(default)]
    pub home_hint_deg: Option<[f64; 6]>,
}

impl ArmSection {
    /// The arm of the table, in metres and radians.
    pub fn arm(&self) -> handeye_sim::arm::Arm {
        use handeye_sim::arm::{Arm, DhConvention, DhLink};
        let [roll, pitch, yaw] = self.flange_rpy_deg.map(f64::to_radians);
        Arm {
            name: self.name.clone(),
            convention: match self.convention {
                DhTableConvention::Standard => DhConvention::Standard,
                DhTableConvention::Modified => DhConvention::Modified,
            },
            links: std::array::from_fn(|i| DhLink {
                a_m: self.a_mm[i] * 1e-3,
                alpha_rad: self.alpha_deg[i].to_radians(),
                d_m: self.d_mm[i] * 1e-3,
                theta_offset_rad: self.theta_offset_deg[i].to_radians(),
                min_rad: self.min_deg[i].to_radians(),
                max_rad: self.max_deg[i].to_radians(),
            }),
            last_from_flange: handeye_solver::Pose::from_parts(
                nalgebra::Translation3::from(nalgebra::Vector3::from(self.flange_mm) * 1e-3),
                nalgebra::UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            ),
        }
    }
}

impl RobotSection {
    /// The arm: `[robot.arm]`'s table, else the preset (`None` for an unknown preset name).
    pub fn arm(&self) -> Option<handeye_sim::arm::Arm> {
        match &self.arm {
            Some(table) => Some(table.arm()),
            None => handeye_sim::arm::presets::by_name(&self.preset),
        }
    }

    /// The joints, radians, that the home station's inverse kinematics starts from.
    pub fn home_hint_rad(&self) -> [f64; 6] {
        self.arm
            .as_ref()
            .and_then(|a| a.home_hint_deg)
            .map_or(HOME_HINT_RAD, |q| q.map(f64::to_radians))
    }
}

/// `[robot.dynamics]`: every station settles under gravity with rapier3d (PD position motors,
/// link masses, the board as payload); the settled pose is the truth, the controller still
/// reports the commanded one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsSection {
    /// Motor stiffness per joint, N m / rad.
    pub stiffness_nm_per_rad: [f64; 6],
    /// Factor on every joint's stiffness (for sweeps). Default: 1.
    pub stiffness_scale: f64,
    /// Motor damping per joint, N m s / rad; absent: near-critical per joint.
    pub damping_nms_per_rad: Option<[f64; 6]>,
    /// Mass of each moving link, kg.
    pub link_masses_kg: [f64; 6],
    /// Payload on the flange (board and mount), kg; absent: the board as a 3 mm aluminium
    /// plate (8.1 kg/m^2) plus a 0.2 kg mount, centred at the board.
    pub payload_kg: Option<f64>,
    /// Simulated time before the joints are read, seconds. Default: 0.3 (the default arm's
    /// joints are then within 1e-8 rad of where they are after 1 s).
    pub settle_time_s: f64,
}

impl Default for DynamicsSection {
    fn default() -> Self {
        let d = handeye_sim::physics::settling::Dynamics::default();
        Self {
            stiffness_nm_per_rad: d.stiffness_nm_per_rad,
            stiffness_scale: 1.0,
            damping_nms_per_rad: None,
            link_masses_kg: d.link_masses_kg,
            payload_kg: None,
            settle_time_s: DEFAULT_SETTLE_TIME_S,
        }
    }
}

/// Default of [`DynamicsSection::settle_time_s`], seconds.
const DEFAULT_SETTLE_TIME_S: f64 = 0.3;

/// `[workcell]`: what the arm must not touch. Every station (seed, spread, test) is checked
/// for collisions of the links and the board with the table, the camera and its stand, the
/// boxes and each other; absent: no checks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorkcellSection {
    /// Height of the table top in the base frame (the robot stands on it), millimetres.
    /// Default: 0.
    pub table_top_mm: f64,
    /// Radius of the links' collision capsules, millimetres. Default: 40.
    pub link_radius_mm: f64,
    /// Further obstacles.
    pub boxes: Vec<BoxSection>,
}

impl Default for WorkcellSection {
    fn default() -> Self {
        Self {
            table_top_mm: 0.0,
            link_radius_mm: 40.0,
            boxes: Vec::new(),
        }
    }
}

/// One `[[workcell.boxes]]` obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSection {
    /// Its name in messages.
    pub name: String,
    /// Centre in the base frame, millimetres.
    pub center_mm: [f64; 3],
    /// Half extents along its axes, millimetres.
    pub half_extents_mm: [f64; 3],
    /// Orientation as roll, pitch, yaw about base x, y, z, degrees. Default: 0.
    #[serde(default)]
    pub rpy_deg: [f64; 3],
}

impl Default for RobotSection {
    fn default() -> Self {
        Self {
            preset: DEFAULT_PRESET.into(),
            arm: None,
            encoder_sigma_deg: 0.0,
            joint_offset_sigma_deg: 0.0,
            dh_length_sigma_mm: 0.0,
            dh_angle_sigma_deg: 0.0,
            reported_rotation_sigma_deg: 0.0,
            reported_translation_sigma_mm: 0.0,
            dynamics: None,
        }
    }
}

/// The rectified stereo rig and where it stands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RigSection {
    /// Focal length of both cameras, pixels.
    pub focal_px: f64,
    /// Principal column of the left camera, pixels.
    pub left_cx_px: f64,
    /// Principal column of the right camera, pixels.
    pub right_cx_px: f64,
    /// Principal row of both, pixels.
    pub cy_px: f64,
    /// Baseline, millimetres.
    pub baseline_mm: f64,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Left camera centre in the robot base frame, millimetres.
    pub position_mm: [f64; 3],
    /// A base-frame point on the left camera's optical axis, millimetres (image rows point as
    /// nearly as they can along the base's -z).
    pub looks_at_mm: [f64; 3],
    /// Per-trial variation of the rig's placement (`T_base_cam`), translation per axis, 1
    /// sigma, millimetres; each trial's truth differs, the robot program does not. Default: 0.
    pub placement_sigma_mm: f64,
    /// The same, rotation per axis (camera frame), 1 sigma, degrees. Default: 0.
    pub placement_sigma_deg: f64,
}

impl RigSection {
    /// The rig the methods are told, in metres.
    pub fn stereo_rig(&self) -> handeye_solver::StereoRig {
        handeye_solver::StereoRig {
            focal_px: self.focal_px,
            left_cx_px: self.left_cx_px,
            right_cx_px: self.right_cx_px,
            cy_px: self.cy_px,
            baseline_m: self.baseline_mm * 1e-3,
            width_px: self.width_px,
            height_px: self.height_px,
        }
    }
}

impl Default for RigSection {
    fn default() -> Self {
        let rig = handeye_solver::StereoRig::reference();
        Self {
            focal_px: rig.focal_px,
            left_cx_px: rig.left_cx_px,
            right_cx_px: rig.right_cx_px,
            cy_px: rig.cy_px,
            baseline_mm: rig.baseline_m * 1e3,
            width_px: rig.width_px,
            height_px: rig.height_px,
            // The reference set-up: 1.4 m out along base x, looking back and down.
            position_mm: [1400.0, 50.0, 750.0],
            looks_at_mm: [400.0, 50.0, 400.0],
            placement_sigma_mm: 0.0,
            placement_sigma_deg: 0.0,
        }
    }
}

/// The dot board and its mounting on the flange.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoardSection {
    /// Dots per row.
    pub cols: usize,
    /// Rows of dots.
    pub rows: usize,
    /// Dot spacing, millimetres.
    pub pitch_mm: f64,
    /// Dot radius, millimetres.
    pub dot_radius_mm: f64,
    /// Marker dot radius, millimetres.
    pub marker_radius_mm: f64,
    /// `T_ee_target` translation, millimetres.
    pub mount_mm: [f64; 3],
    /// `T_ee_target` rotation as roll, pitch, yaw (about x, then y, then z of the flange),
    /// degrees.
    pub mount_rpy_deg: [f64; 3],
    /// Per-trial variation of the mount (`T_ee_target`), translation per axis, 1 sigma,
    /// millimetres. Default: 0.
    pub mount_sigma_mm: f64,
    /// The same, rotation per axis (target frame), 1 sigma, degrees. Default: 0.
    pub mount_sigma_deg: f64,
}

impl Default for BoardSection {
    fn default() -> Self {
        Self {
            cols: 11,
            rows: 8,
            pitch_mm: 30.0,
            dot_radius_mm: 7.5,
            marker_radius_mm: 10.5,
            mount_mm: [10.0, -5.0, 60.0],
            // 0.03 and -0.02 rad, as in the solver's reference set-up.
            mount_rpy_deg: [1.718_873_385_393_1, -1.145_915_590_261_6, 90.0],
            mount_sigma_mm: 0.0,
            mount_sigma_deg: 0.0,
        }
    }
}

/// Where the stations are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProtocolSection {
    /// The board centre at home, in the left camera frame, millimetres.
    pub home_in_camera_mm: [f64; 3],
    /// Seed protocol: translation of each pure move, millimetres.
    pub seed_translation_mm: f64,
    /// Seed protocol: angle of each rotation about the flange origin, degrees.
    pub seed_rotation_deg: f64,
    /// Stations of the AX=XB / AX=YB methods and `ml-refine` (home included); 0: as many as the
    /// seed protocol (13), so every method gets the same number.
    pub spread_stations: usize,
    /// Smallest rotation of a spread station from home, degrees.
    pub spread_min_angle_deg: f64,
    /// Largest rotation of a spread station from home, degrees.
    pub spread_max_angle_deg: f64,
    /// Largest shift of a spread station from home, millimetres.
    pub spread_shift_mm: f64,
    /// The spread stations' rotation axes are uniform within this angle of the tool z axis,
    /// degrees: 180 spreads them over the sphere, a few degrees makes them nearly parallel (a
    /// degenerate set).
    pub spread_axis_cone_deg: f64,
}

impl Default for ProtocolSection {
    fn default() -> Self {
        Self {
            home_in_camera_mm: [75.0, 0.0, 800.0],
            seed_translation_mm: 80.0,
            seed_rotation_deg: 20.0,
            spread_stations: 0,
            spread_min_angle_deg: 10.0,
            spread_max_angle_deg: 30.0,
            spread_shift_mm: 50.0,
            spread_axis_cone_deg: 180.0,
        }
    }
}

/// The analytic observer.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalyticSection {
    /// Pixel noise per image coordinate, 1 sigma, pixels; absent: the detector's noise table's
    /// value for `[image_noise]`.
    pub pixel_sigma_px: Option<f64>,
}

/// The least-median-of-squares station rejection of the `-robust` methods (`tsai-lenz-robust`
/// in `methods` is `tsai-lenz` on the stations that survive it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobustSection {
    /// Random minimal sets of 4 stations tried. Default: 300.
    pub samples: usize,
    /// Rejection threshold, robust standard deviations of the best fit. Default: 3.
    pub cutoff: f64,
    /// Length that turns a station's rotation residual into a distance, millimetres. Default:
    /// 500.
    pub lever_mm: f64,
}

impl Default for RobustSection {
    fn default() -> Self {
        let solver = handeye_solver::RobustOptions::default();
        Self {
            samples: solver.samples,
            cutoff: solver.cutoff,
            lever_mm: solver.lever_m * 1e3,
        }
    }
}

/// The positioning test of the seed paper (eq. 12).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluationSection {
    /// Test stations (groups of board points) at the calibration orientation, and as many at
    /// varied orientations.
    pub groups: usize,
    /// Largest shift of a test station from home, millimetres.
    pub shift_mm: f64,
    /// Rotation of a varied-orientation test station from home, degrees.
    pub rotation_deg: f64,
}

impl Default for EvaluationSection {
    fn default() -> Self {
        Self {
            groups: 5,
            shift_mm: 60.0,
            rotation_deg: 20.0,
        }
    }
}

/// Pass/fail limits on one metric's summary over trials: statistic name (`median`, `mean`,
/// `p90`, `max`; see [`Statistic`]) to the largest allowed value, in the metric's unit.
pub type Limit = BTreeMap<String, f64>;

/// One method's limits: per metric name (see [`Metric`]) its [`Limit`], and the fraction of
/// trials it may fail. Names are checked by [`Scenario::check`] (through
/// [`MethodLimits::checked`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MethodLimits {
    /// Fraction of trials the method may fail (0-1). Default: 0.
    pub max_failure_fraction: Option<f64>,
    /// Per metric name, its limits.
    #[serde(flatten)]
    pub metrics: BTreeMap<String, Limit>,
}

/// A method's limits after the names are checked: per metric (in [`Metric::ALL`] order) the
/// largest allowed value of each limited statistic (in [`Statistic::ALL`] order).
pub type CheckedLimits = Vec<(Metric, Vec<(Statistic, f64)>)>;

/// A threshold key that names no metric or statistic: its path below the method's table, and
/// what was expected there.
#[derive(Debug, Clone, PartialEq)]
pub struct UnknownLimit {
    /// `[metric]` or `[metric, statistic]`.
    pub path: Vec<String>,
    /// The message.
    pub message: String,
}

impl MethodLimits {
    /// The limits by metric and statistic, both in their canonical order, or the first key
    /// that names neither.
    pub fn checked(&self) -> Result<CheckedLimits, UnknownLimit> {
        let mut out = Vec::new();
        for (key, limit) in &self.metrics {
            let metric = Metric::from_name(key).ok_or_else(|| UnknownLimit {
                path: vec![key.clone()],
                message: format!(
                    "unknown metric `{key}`; expected one of {}",
                    Metric::names()
                ),
            })?;
            let mut statistics = Vec::new();
            for (name, &value) in limit {
                let statistic = Statistic::from_name(name).ok_or_else(|| UnknownLimit {
                    path: vec![key.clone(), name.clone()],
                    message: format!(
                        "unknown statistic `{name}`; expected one of {}",
                        Statistic::names()
                    ),
                })?;
                statistics.push((statistic, value));
            }
            statistics.sort_by_key(|(s, _)| *s);
            out.push((metric, statistics));
        }
        out.sort_by_key(|(m, _)| *m);
        Ok(out)
    }
}

/// A scenario file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Name of the experiment (letters, digits, `-`, `_`); names the output folder.
    pub name: String,
    /// A sentence on what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Master seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Trials.
    #[serde(default = "default_trials")]
    pub trials: usize,
    /// Observer: `rendered` or `analytic`.
    #[serde(default = "default_observer")]
    pub observer: Observer,
    /// Methods to run (kebab-case names); default: all.
    #[serde(default)]
    pub methods: Vec<String>,
    /// The robot.
    #[serde(default)]
    pub robot: RobotSection,
    /// The rig.
    #[serde(default)]
    pub rig: RigSection,
    /// How the rig as built differs from `rig`.
    #[serde(default)]
    pub rig_error: RigErrorSection,
    /// The board.
    #[serde(default)]
    pub board: BoardSection,
    /// The calibration protocols.
    #[serde(default)]
    pub protocol: ProtocolSection,
    /// Image noise (rendered observer).
    #[serde(default)]
    pub image_noise: ImageNoiseSection,
    /// Pixel noise (analytic observer).
    #[serde(default)]
    pub analytic: AnalyticSection,
    /// The positioning test.
    #[serde(default)]
    pub evaluation: EvaluationSection,
    /// Obstacles the stations are checked against; absent: none.
    #[serde(default)]
    pub workcell: Option<WorkcellSection>,
    /// Gross errors and heavy-tailed pixel noise.
    #[serde(default)]
    pub outliers: OutliersSection,
    /// Station rejection of the `-robust` methods.
    #[serde(default)]
    pub robust: RobustSection,
    /// Pass/fail limits by method name.
    #[serde(default)]
    pub thresholds: BTreeMap<String, MethodLimits>,
    /// Methods outside handeye, run as processes over the JSON-lines protocol
    /// (`docs/external.md`); their names go into `methods` like built-in ones.
    #[serde(default)]
    pub external: Vec<ExternalSection>,
}

/// One `[[external]]` method: a program that answers calibration requests, one JSON object per
/// line on stdin and stdout (protocol version 1, `docs/external.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalSection {
    /// The method's name in `methods`, thresholds and reports: 1-64 lowercase letters, digits
    /// or '-', not a built-in method's.
    pub name: String,
    /// The program and its arguments, run in the scenario file's folder; a relative program
    /// path (one with a `/`) resolves against that folder, a bare name against `PATH`.
    pub command: Vec<String>,
    /// Seconds one request may take before the process is killed and the trial fails.
    /// Default: 10.
    #[serde(default = "default_timeout_s")]
    pub timeout_s: f64,
    /// Which stations it gets. Default: `spread`.
    #[serde(default)]
    pub stations: StationSet,
}

fn default_timeout_s() -> f64 {
    10.0
}

/// A method of a scenario: built into handeye, or the scenario's `[[external]]` entry `k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodId {
    /// A built-in method.
    BuiltIn(Method),
    /// The `k`-th `[[external]]` method of the file.
    External(usize),
    /// The `k`-th method added from Rust ([`crate::runner::Experiment::add_method`]).
    Library(usize),
}

/// The suffix that runs a method through station rejection: `tsai-lenz-robust`.
pub const ROBUST_SUFFIX: &str = "-robust";

/// A method as the scenario runs it: which one, and whether on the stations that survive the
/// least-median-of-squares rejection (`[robust]`) or on all of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MethodRun {
    /// The method.
    pub method: MethodId,
    /// Whether it runs after station rejection (its name ends in [`ROBUST_SUFFIX`]).
    pub robust: bool,
}

impl MethodRun {
    /// The method on every station.
    pub fn plain(method: MethodId) -> Self {
        Self {
            method,
            robust: false,
        }
    }
}

fn default_seed() -> u64 {
    1
}

fn default_trials() -> usize {
    20
}

fn default_observer() -> Observer {
    Observer::Analytic
}

/// A checked scenario: the file, where it came from, and the methods it names.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file's contents.
    pub file: ScenarioFile,
    /// Where it was read from.
    pub path: PathBuf,
    /// The methods, in the file's order.
    pub methods: Vec<MethodRun>,
    /// The file's text (for locating keys in later errors).
    source: String,
}
