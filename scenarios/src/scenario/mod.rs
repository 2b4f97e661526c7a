//! Scenario files: one TOML file describes one experiment (see `scenarios/README.md` for every
//! key, its unit and default). Parsing and checking name the file, the line and column, the key
//! and what was expected.
//!
//! This file holds the schema (the sections and their defaults); `load` reads a file and
//! locates its keys, `check` checks every value.

mod camera_spec;
mod cell;
mod check;
mod check_cell;
mod detector;
mod key_tables;
mod load;
mod protocol;
mod rig;
mod robot;
mod rules;

pub use camera_spec::{CameraSpec, InlineCamera, RigProblem};
pub use cell::{BoardKind, BoardSection, BoxSection, WorkcellSection};
pub use detector::{BUILT_IN_DETECTOR, ExternalDetectorSection};
pub use key_tables::key_tables;
pub use load::{KeyValue, read_board, read_rig};
pub(crate) use load::{locate, set_key};
pub use protocol::{
    EvaluationSection, PlanObjective, ProtocolSection, RobustSection, StationChoice,
};
pub use rig::RigSection;
pub use robot::{ArmSection, DEFAULT_PRESET, DhTableConvention, HOME_HINT_RAD, RobotSection};
pub(crate) use rules::is_method_name;

use std::collections::BTreeMap;
use std::path::PathBuf;

use handeye_solver::{Method, SetUp};
use serde::{Deserialize, Serialize};

pub use crate::calibrator::StationSet;
use crate::metric::{Metric, Statistic};
pub use crate::sources::dynamics::DynamicsSection;
pub use crate::sources::image_noise::ImageNoiseSection;
pub use crate::sources::outliers::OutliersSection;
pub use crate::sources::pixel_noise::AnalyticSection;
pub use crate::sources::rig_error::RigErrorSection;
pub use crate::sources::robot_noise::RobotNoiseSection;
use crate::sources::setup_variation::SetupVariationKeys;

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
    /// The limits by metric and statistic, both in their canonical order (metric names as
    /// `setup` spells them), or the first key that names neither.
    pub fn checked(&self, setup: SetUp) -> Result<CheckedLimits, UnknownLimit> {
        let mut out = Vec::new();
        for (key, limit) in &self.metrics {
            let metric = Metric::from_name(key, setup).ok_or_else(|| UnknownLimit {
                path: vec![key.clone()],
                message: format!(
                    "unknown metric `{key}`; expected one of {}{}",
                    Metric::names(setup),
                    match setup {
                        SetUp::EyeToHand => "",
                        SetUp::EyeInHand => " (eye-in-hand names the errors for its unknowns)",
                    }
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
    /// Where the camera is: `eye-to-hand` (beside the robot, the board on the flange; the
    /// default) or `eye-in-hand` (on the flange, the board in the cell).
    #[serde(default)]
    pub setup: SetUp,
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
    /// The rendered observer's detector: `built-in` (handeye's, the default) or the name of
    /// an `[[external_detector]]`.
    #[serde(default = "detector::built_in")]
    pub detector: String,
    /// Detectors outside handeye, run as processes over the detector protocol
    /// (`docs/external.md`); `detector` picks one.
    #[serde(default)]
    pub external_detector: Vec<ExternalDetectorSection>,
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
    /// The folder the command runs in (and a relative program path resolves against),
    /// relative to the scenario file's folder or absolute; absent: the scenario file's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<PathBuf>,
    /// Seconds one request may take before the process is killed and the trial fails.
    /// Default: 10.
    #[serde(default = "default_timeout_s")]
    pub timeout_s: f64,
    /// Which stations it gets. Default: `spread`.
    #[serde(default)]
    pub stations: StationSet,
    /// The set-ups it calibrates (`eye-to-hand`, `eye-in-hand`); a scenario of another set-up
    /// cannot run it. Default: `["eye-to-hand"]`.
    #[serde(default = "eye_to_hand_only")]
    pub setups: Vec<SetUp>,
    /// The camera counts it calibrates from: 2, the stereo pair's points; 1, the left camera's
    /// alone (requests with `"cameras": 1`); a scenario whose `[rig] cameras` it does not list
    /// cannot run it. Default: `[2]`.
    #[serde(default = "two_cameras_only")]
    pub cameras: Vec<u32>,
}

fn eye_to_hand_only() -> Vec<SetUp> {
    vec![SetUp::EyeToHand]
}

fn two_cameras_only() -> Vec<u32> {
    vec![2]
}

impl ScenarioFile {
    /// The set-up variation's keys, from `[rig]` and `[board]`: the rig's placement and the
    /// board's mount eye-to-hand, the rig's mount and the board's placement eye-in-hand (the
    /// other set-up's keys are refused by the check).
    pub fn setup_variation(&self) -> SetupVariationKeys {
        let (rig, board) = match self.setup {
            SetUp::EyeToHand => (
                [self.rig.placement_sigma_mm, self.rig.placement_sigma_deg],
                [self.board.mount_sigma_mm, self.board.mount_sigma_deg],
            ),
            SetUp::EyeInHand => (
                [self.rig.mount_sigma_mm, self.rig.mount_sigma_deg],
                [
                    self.board.placement_sigma_mm,
                    self.board.placement_sigma_deg,
                ],
            ),
        };
        let [rig_sigma_mm, rig_sigma_deg] = rig.map(|s| s.unwrap_or(0.0));
        let [board_sigma_mm, board_sigma_deg] = board.map(|s| s.unwrap_or(0.0));
        SetupVariationKeys {
            rig_sigma_mm,
            rig_sigma_deg,
            board_sigma_mm,
            board_sigma_deg,
        }
    }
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
    /// The rig the methods are told: `[rig]` with its camera files read
    /// ([`RigSection::told_rig`]).
    pub rig: handeye_solver::Rig,
    /// The file's text (for locating keys in later errors).
    source: String,
}
