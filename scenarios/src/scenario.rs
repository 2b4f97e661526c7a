//! Scenario files: one TOML file describes one experiment (see `scenarios/README.md` for every
//! key, its unit and default). Parsing and checking name the file, the line and column, the key
//! and what was expected.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use handeye_sim::arm::presets;
use handeye_solver::Method;
use serde::{Deserialize, Serialize};

use crate::metric::{Metric, Statistic};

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

/// The robot and what it gets wrong.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSection {
    /// Arm preset: `kr6-r900`, `ur5e` or `puma560`.
    pub preset: String,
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
}

impl Default for RobotSection {
    fn default() -> Self {
        Self {
            preset: "kr6-r900".into(),
            encoder_sigma_deg: 0.0,
            joint_offset_sigma_deg: 0.0,
            dh_length_sigma_mm: 0.0,
            dh_angle_sigma_deg: 0.0,
            reported_rotation_sigma_deg: 0.0,
            reported_translation_sigma_mm: 0.0,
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
        }
    }
}

/// The sensor model of the rendered observer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImageNoiseSection {
    /// Gaussian read noise, DN of the output depth, 1 sigma.
    pub read_noise_dn: f64,
    /// Gaussian blur, pixels, 1 sigma; 0: none.
    pub blur_sigma_px: f64,
    /// Full-well capacity for photon shot noise, electrons; 0: none.
    pub full_well_e: f64,
    /// Exposure factor.
    pub exposure: f64,
    /// Light lost at the image corners, 0-1.
    pub vignetting: f64,
    /// Bits per sample: 8 or 16.
    pub bit_depth: u32,
}

impl Default for ImageNoiseSection {
    fn default() -> Self {
        Self {
            read_noise_dn: 0.0,
            blur_sigma_px: 0.0,
            full_well_e: 0.0,
            exposure: 1.0,
            vignetting: 0.0,
            bit_depth: 8,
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
    pub stations: ExternalStations,
}

/// The station set an external method gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExternalStations {
    /// The spread stations (what the AX=XB / AX=YB methods get).
    #[default]
    Spread,
    /// The seed protocol (home, translations, rotations), with their roles in the request.
    Seed,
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
    pub methods: Vec<MethodId>,
    /// The file's text (for locating keys in later errors).
    source: String,
}

/// The bare key at the start of the line holding `offset` (`key = ...`), for text that is not
/// valid TOML and so has no parsed keys.
fn key_on_line(source: &str, offset: usize) -> Option<String> {
    let start = source[..offset.min(source.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let line = source[start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    let key = key.trim();
    (!key.is_empty() && !key.starts_with('[')).then(|| key.to_string())
}

/// Byte offset to 1-based (line, column).
fn line_column(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let before = &source[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(offset, |i| offset - i - 1) + 1;
    (line, column)
}

/// The span of the value at `path` (dotted keys from the top) in a TOML document, and the
/// path of the innermost key whose value contains `offset`.
mod spans {
    use std::ops::Range;

    use toml::de::{DeTable, DeValue};

    /// Span of the value at `path`, or of the deepest table on the way that exists.
    pub fn find(source: &str, path: &[&str]) -> Option<Range<usize>> {
        let root = DeTable::parse(source).ok()?;
        let mut table = root.get_ref();
        let mut span = None;
        for (i, key) in path.iter().enumerate() {
            let Some(value) = table.get(*key) else {
                return span;
            };
            span = Some(value.span());
            match value.get_ref() {
                DeValue::Table(t) if i + 1 < path.len() => table = t,
                _ => return span,
            }
        }
        span
    }

    /// The dotted key whose key or value holds `offset` (innermost), if any.
    pub fn key_at(source: &str, offset: usize) -> Option<String> {
        let root = DeTable::parse(source).ok()?;
        search(root.get_ref(), offset).map(|path| path.join("."))
    }

    fn search(table: &DeTable<'_>, offset: usize) -> Option<Vec<String>> {
        for (key, value) in table.iter() {
            let here = key.span().contains(&offset) || value.span().contains(&offset);
            let deeper = match value.get_ref() {
                DeValue::Table(t) => search(t, offset),
                _ => None,
            };
            if deeper.is_some() || here {
                let mut path = vec![key.get_ref().to_string()];
                path.extend(deeper.unwrap_or_default());
                return Some(path);
            }
        }
        None
    }
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let source = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: path.display().to_string(),
            line: 1,
            column: 1,
            key: "-".into(),
            message: format!("cannot read the file: {e}"),
        })?;
        Self::parse(&source, path)
    }

    /// The built-in reference scenario: every key at its default (the seed's rig and board, the
    /// KR 6 R900, the seed protocol), named `reference`.
    pub fn reference() -> Self {
        Self {
            file: ScenarioFile {
                name: "reference".into(),
                description: String::new(),
                seed: default_seed(),
                trials: default_trials(),
                observer: default_observer(),
                methods: Vec::new(),
                robot: RobotSection::default(),
                rig: RigSection::default(),
                board: BoardSection::default(),
                protocol: ProtocolSection::default(),
                image_noise: ImageNoiseSection::default(),
                analytic: AnalyticSection::default(),
                evaluation: EvaluationSection::default(),
                thresholds: BTreeMap::new(),
                external: Vec::new(),
            },
            path: PathBuf::from("<built-in reference scenario>"),
            methods: Method::ALL.map(MethodId::BuiltIn).to_vec(),
            source: String::new(),
        }
    }

    /// Parses and checks scenario text; `path` names it in errors.
    pub fn parse(source: &str, path: &Path) -> Result<Self, ScenarioError> {
        let file_name = path.display().to_string();
        let file: ScenarioFile = toml::from_str(source).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            let (line, column) = line_column(source, offset);
            ScenarioError {
                file: file_name.clone(),
                line,
                column,
                key: spans::key_at(source, offset)
                    .or_else(|| key_on_line(source, offset))
                    .unwrap_or_else(|| "-".into()),
                message: e.message().trim().to_string(),
            }
        })?;
        let fail = |path: &[&str], message: String| {
            let span: Range<usize> = spans::find(source, path).unwrap_or(0..0);
            let (line, column) = line_column(source, span.start);
            ScenarioError {
                file: file_name.clone(),
                line,
                column,
                key: path.join("."),
                message,
            }
        };
        let methods = check(&file, &fail)?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            methods,
            source: source.to_string(),
        })
    }

    /// An error about the value at `key` (dotted path from the top), located in the file; a key
    /// the file does not set is said to be at its default.
    pub fn error_at(&self, key: &[&str], message: String) -> ScenarioError {
        locate(&self.source, &self.path.display().to_string(), key, message)
    }

    /// Values that pass the range checks but are implausible in their key's unit (a length in
    /// metres where the key is in millimetres, ...), located like errors, for a command to print
    /// as warnings before it runs.
    pub fn unit_warnings(&self) -> Vec<ScenarioError> {
        let f = &self.file;
        let norm = |v: &[f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let checks: [(&[&str], bool, String); 5] = [
            (
                &["rig", "baseline_mm"],
                f.rig.baseline_mm < 10.0,
                format!(
                    "a {} mm baseline is implausibly short for a stereo rig: the key is in \
                     millimetres (150 for 0.15 m)",
                    f.rig.baseline_mm
                ),
            ),
            (
                &["rig", "position_mm"],
                norm(&f.rig.position_mm) < 100.0,
                format!(
                    "the rig is {:.3} mm from the robot base's origin: the key is in millimetres \
                     (1200 for 1.2 m)",
                    norm(&f.rig.position_mm)
                ),
            ),
            (
                &["board", "pitch_mm"],
                f.board.pitch_mm < 1.0,
                format!(
                    "a dot pitch of {} mm is implausibly small: the key is in millimetres",
                    f.board.pitch_mm
                ),
            ),
            (
                &["protocol", "home_in_camera_mm"],
                f.protocol.home_in_camera_mm[2] < 50.0,
                format!(
                    "the board is {} mm in front of the camera at home: the key is in millimetres",
                    f.protocol.home_in_camera_mm[2]
                ),
            ),
            (
                &["protocol", "seed_translation_mm"],
                f.protocol.seed_translation_mm < 1.0,
                format!(
                    "seed translations of {} mm are implausibly short: the key is in millimetres",
                    f.protocol.seed_translation_mm
                ),
            ),
        ];
        checks
            .into_iter()
            .filter(|(_, implausible, _)| *implausible)
            .map(|(key, _, message)| self.error_at(key, message))
            .collect()
    }
}

/// An error about the value at `key` in `source` (the text of `file`); a key the text does not
/// set is placed at the start with a note that its default applies.
pub(crate) fn locate(source: &str, file: &str, key: &[&str], message: String) -> ScenarioError {
    let (line, column, message) = match spans::find(source, key) {
        Some(span) => {
            let (line, column) = line_column(source, span.start);
            (line, column, message)
        }
        None => (
            1,
            1,
            format!("{message} (the key is not in the file: its default applies)"),
        ),
    };
    ScenarioError {
        file: file.into(),
        line,
        column,
        key: key.join("."),
        message,
    }
}

/// Sets the dotted `key` in a TOML table, making the tables on its way.
pub(crate) fn set_key(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
) -> Result<(), String> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().ok_or("an empty key")?;
    let mut t = table;
    for p in parts {
        t = t
            .entry(p)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` is not a table"))?;
    }
    t.insert(last.into(), value);
    Ok(())
}

/// A value given on the command line for a scenario key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KeyValue {
    /// A real number.
    Float(f64),
    /// A whole number.
    Integer(i64),
}

impl From<KeyValue> for toml::Value {
    fn from(v: KeyValue) -> Self {
        match v {
            KeyValue::Float(x) => toml::Value::Float(x),
            KeyValue::Integer(n) => toml::Value::Integer(n),
        }
    }
}

impl Scenario {
    /// The scenario with command-line values in place of its keys (`(option, dotted key,
    /// value)`), checked as the file's keys are: an out-of-range value is an error that names
    /// the option and the key it overrides.
    pub fn with_overrides(
        self,
        overrides: &[(&str, &str, KeyValue)],
    ) -> Result<Self, ScenarioError> {
        let on_command_line = |option: &str, message: String| ScenarioError {
            file: "command line".into(),
            line: 0,
            column: 0,
            key: option.into(),
            message,
        };
        let mut table = toml::Table::try_from(&self.file)
            .map_err(|e| on_command_line("-", format!("cannot apply the options: {e}")))?;
        for (option, key, value) in overrides {
            set_key(&mut table, key, (*value).into()).map_err(|e| on_command_line(option, e))?;
        }
        let file: ScenarioFile = table
            .try_into()
            .map_err(|e: toml::de::Error| on_command_line("-", e.message().to_string()))?;
        let fail = |path: &[&str], message: String| {
            let key = path.join(".");
            match overrides.iter().find(|(_, k, _)| *k == key) {
                Some((option, _, _)) => on_command_line(
                    option,
                    format!("{message} (overriding `{key}` of {})", self.path.display()),
                ),
                None => self.error_at(path, message),
            }
        };
        let methods = check(&file, &fail)?;
        Ok(Self {
            file,
            methods,
            ..self
        })
    }
}

/// A range check: `Ok` when `ok`, else the key and what was expected.
fn expect(
    ok: bool,
    path: &[&str],
    expected: &str,
    got: impl std::fmt::Display,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    if ok {
        Ok(())
    } else {
        Err(fail(path, format!("expected {expected}, got {got}")))
    }
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Whether `name` can name a method: 1-64 lowercase letters, digits or '-'.
pub(crate) fn is_method_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
}

/// The `[[external]]` entries: names, commands, time-outs.
fn check_externals(
    f: &ScenarioFile,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    for (k, e) in f.external.iter().enumerate() {
        let key = |field: &str| format!("external.{k}.{field}");
        let at = |field: &str, message: String| {
            let key = key(field);
            let path: Vec<&str> = key.split('.').collect();
            fail(&path, message)
        };
        if !is_method_name(&e.name) {
            return Err(at(
                "name",
                format!(
                    "expected 1-64 lowercase letters, digits or '-', got {:?}",
                    e.name
                ),
            ));
        }
        if e.name.parse::<Method>().is_ok() {
            return Err(at(
                "name",
                format!(
                    "{:?} is a built-in method; give the external one another name",
                    e.name
                ),
            ));
        }
        if f.external[..k].iter().any(|other| other.name == e.name) {
            return Err(at("name", format!("{:?} is declared twice", e.name)));
        }
        if e.command.is_empty() || e.command[0].is_empty() {
            return Err(at(
                "command",
                "expected the program and its arguments, e.g. [\"python3\", \"my_method.py\"]"
                    .into(),
            ));
        }
        if !(e.timeout_s > 0.0 && e.timeout_s <= 3600.0) {
            return Err(at(
                "timeout_s",
                format!("expected seconds in (0, 3600], got {}", e.timeout_s),
            ));
        }
    }
    Ok(())
}

/// Every range and cross-key check; the methods by name.
fn check(
    f: &ScenarioFile,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<Vec<MethodId>, ScenarioError> {
    let name_ok = !f.name.is_empty()
        && f.name.len() <= 64
        && f.name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    expect(
        name_ok,
        &["name"],
        "1-64 letters, digits, '-' or '_' (it names the output folder)",
        format!("{:?}", f.name),
        fail,
    )?;
    expect(
        (1..=100_000).contains(&f.trials),
        &["trials"],
        "a number of trials from 1 to 100000",
        f.trials,
        fail,
    )?;
    check_externals(f, fail)?;
    let known = || {
        Method::ALL
            .iter()
            .map(|m| m.name().to_string())
            .chain(f.external.iter().map(|e| e.name.clone()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let resolve = |name: &str| -> Option<MethodId> {
        name.parse::<Method>()
            .ok()
            .map(MethodId::BuiltIn)
            .or_else(|| {
                f.external
                    .iter()
                    .position(|e| e.name == name)
                    .map(MethodId::External)
            })
    };
    let methods = if f.methods.is_empty() {
        Method::ALL
            .map(MethodId::BuiltIn)
            .into_iter()
            .chain((0..f.external.len()).map(MethodId::External))
            .collect()
    } else {
        let mut out = Vec::new();
        for name in &f.methods {
            let method = resolve(name).ok_or_else(|| {
                fail(
                    &["methods"],
                    format!("unknown method {name:?}; expected one of {}", known()),
                )
            })?;
            if out.contains(&method) {
                return Err(fail(&["methods"], format!("{name:?} is listed twice")));
            }
            out.push(method);
        }
        out
    };
    let r = &f.robot;
    expect(
        presets::by_name(&r.preset).is_some(),
        &["robot", "preset"],
        &format!("one of {}", presets::NAMES.join(", ")),
        format!("{:?}", r.preset),
        fail,
    )?;
    for (key, value, max) in [
        ("encoder_sigma_deg", r.encoder_sigma_deg, 1.0),
        ("joint_offset_sigma_deg", r.joint_offset_sigma_deg, 1.0),
        ("dh_length_sigma_mm", r.dh_length_sigma_mm, 5.0),
        ("dh_angle_sigma_deg", r.dh_angle_sigma_deg, 1.0),
        (
            "reported_rotation_sigma_deg",
            r.reported_rotation_sigma_deg,
            1.0,
        ),
        (
            "reported_translation_sigma_mm",
            r.reported_translation_sigma_mm,
            5.0,
        ),
    ] {
        expect(
            (0.0..=max).contains(&value),
            &["robot", key],
            &format!("a sigma from 0 to {max}"),
            value,
            fail,
        )?;
    }
    let g = &f.rig;
    for (key, value) in [
        ("focal_px", g.focal_px),
        ("baseline_mm", g.baseline_mm),
        ("left_cx_px", g.left_cx_px),
        ("right_cx_px", g.right_cx_px),
        ("cy_px", g.cy_px),
    ] {
        expect(
            value > 0.0 && value.is_finite(),
            &["rig", key],
            "a positive number",
            value,
            fail,
        )?;
    }
    for (key, value) in [("width_px", g.width_px), ("height_px", g.height_px)] {
        expect(
            (16..=8192).contains(&value),
            &["rig", key],
            "an image size from 16 to 8192 pixels",
            value,
            fail,
        )?;
    }
    expect(
        finite3(&g.position_mm),
        &["rig", "position_mm"],
        "three finite millimetre values",
        format!("{:?}", g.position_mm),
        fail,
    )?;
    let view: Vec<f64> = (0..3)
        .map(|i| g.looks_at_mm[i] - g.position_mm[i])
        .collect();
    let horizontal = view[0].hypot(view[1]);
    expect(
        finite3(&g.looks_at_mm) && horizontal > 1e-3 * view[2].abs().max(1.0),
        &["rig", "looks_at_mm"],
        "a point away from the camera and not straight above or below it",
        format!("{:?}", g.looks_at_mm),
        fail,
    )?;
    let b = &f.board;
    expect(
        (3..=100).contains(&b.cols),
        &["board", "cols"],
        "3 to 100 dots per row",
        b.cols,
        fail,
    )?;
    expect(
        (3..=100).contains(&b.rows),
        &["board", "rows"],
        "3 to 100 rows",
        b.rows,
        fail,
    )?;
    expect(
        b.pitch_mm > 0.0 && b.pitch_mm < 1000.0,
        &["board", "pitch_mm"],
        "a pitch in (0, 1000) mm",
        b.pitch_mm,
        fail,
    )?;
    expect(
        b.dot_radius_mm > 0.0 && b.dot_radius_mm < 0.35 * b.pitch_mm,
        &["board", "dot_radius_mm"],
        &format!(
            "a radius in (0, {:.2}) mm (0.35 x pitch)",
            0.35 * b.pitch_mm
        ),
        b.dot_radius_mm,
        fail,
    )?;
    expect(
        b.marker_radius_mm > 1.2 * b.dot_radius_mm && b.marker_radius_mm < 0.45 * b.pitch_mm,
        &["board", "marker_radius_mm"],
        &format!(
            "a radius in ({:.2}, {:.2}) mm (over 1.2 x the dot radius, under 0.45 x pitch)",
            1.2 * b.dot_radius_mm,
            0.45 * b.pitch_mm
        ),
        b.marker_radius_mm,
        fail,
    )?;
    for (key, v) in [
        ("mount_mm", &b.mount_mm),
        ("mount_rpy_deg", &b.mount_rpy_deg),
    ] {
        expect(
            finite3(v),
            &["board", key],
            "three finite numbers",
            format!("{v:?}"),
            fail,
        )?;
    }
    let p = &f.protocol;
    expect(
        finite3(&p.home_in_camera_mm) && p.home_in_camera_mm[2] > 100.0,
        &["protocol", "home_in_camera_mm"],
        "a point in front of the camera (z over 100 mm)",
        format!("{:?}", p.home_in_camera_mm),
        fail,
    )?;
    expect(
        p.seed_translation_mm > 1.0 && p.seed_translation_mm <= 500.0,
        &["protocol", "seed_translation_mm"],
        "a translation in (1, 500] mm",
        p.seed_translation_mm,
        fail,
    )?;
    expect(
        p.seed_rotation_deg > 1.0 && p.seed_rotation_deg <= 90.0,
        &["protocol", "seed_rotation_deg"],
        "an angle in (1, 90] degrees",
        p.seed_rotation_deg,
        fail,
    )?;
    expect(
        p.spread_stations == 0 || (3..=1000).contains(&p.spread_stations),
        &["protocol", "spread_stations"],
        "0 (as many as the seed protocol) or 3 to 1000 stations",
        p.spread_stations,
        fail,
    )?;
    expect(
        p.spread_min_angle_deg > 0.0 && p.spread_min_angle_deg <= p.spread_max_angle_deg,
        &["protocol", "spread_min_angle_deg"],
        "a positive angle no larger than spread_max_angle_deg",
        p.spread_min_angle_deg,
        fail,
    )?;
    expect(
        p.spread_max_angle_deg <= 90.0,
        &["protocol", "spread_max_angle_deg"],
        "an angle up to 90 degrees",
        p.spread_max_angle_deg,
        fail,
    )?;
    expect(
        (0.0..=500.0).contains(&p.spread_shift_mm),
        &["protocol", "spread_shift_mm"],
        "a shift from 0 to 500 mm",
        p.spread_shift_mm,
        fail,
    )?;
    let n = &f.image_noise;
    for (key, value, max) in [
        ("read_noise_dn", n.read_noise_dn, 1e4),
        ("blur_sigma_px", n.blur_sigma_px, 20.0),
        ("full_well_e", n.full_well_e, 1e9),
    ] {
        expect(
            (0.0..=max).contains(&value),
            &["image_noise", key],
            &format!("a value from 0 to {max}"),
            value,
            fail,
        )?;
    }
    expect(
        n.exposure > 0.0 && n.exposure <= 10.0,
        &["image_noise", "exposure"],
        "a factor in (0, 10]",
        n.exposure,
        fail,
    )?;
    expect(
        (0.0..1.0).contains(&n.vignetting),
        &["image_noise", "vignetting"],
        "a fraction in [0, 1)",
        n.vignetting,
        fail,
    )?;
    expect(
        n.bit_depth == 8 || n.bit_depth == 16,
        &["image_noise", "bit_depth"],
        "8 or 16",
        n.bit_depth,
        fail,
    )?;
    if let Some(s) = f.analytic.pixel_sigma_px {
        expect(
            s > 0.0 && s <= 20.0,
            &["analytic", "pixel_sigma_px"],
            "a sigma in (0, 20] pixels",
            s,
            fail,
        )?;
    }
    let e = &f.evaluation;
    expect(
        e.groups <= 100,
        &["evaluation", "groups"],
        "0 to 100 test stations",
        e.groups,
        fail,
    )?;
    expect(
        (0.0..=500.0).contains(&e.shift_mm),
        &["evaluation", "shift_mm"],
        "a shift from 0 to 500 mm",
        e.shift_mm,
        fail,
    )?;
    expect(
        e.rotation_deg > 0.0 && e.rotation_deg <= 90.0,
        &["evaluation", "rotation_deg"],
        "an angle in (0, 90] degrees",
        e.rotation_deg,
        fail,
    )?;
    for (name, limits) in &f.thresholds {
        let method = resolve(name).ok_or_else(|| {
            fail(
                &["thresholds", name],
                format!("unknown method {name:?}; expected one of {}", known()),
            )
        })?;
        if !methods.contains(&method) {
            return Err(fail(
                &["thresholds", name],
                format!("{name} has thresholds but is not in `methods`"),
            ));
        }
        let checked = limits.checked().map_err(|unknown| {
            let mut path = vec!["thresholds", name.as_str()];
            path.extend(unknown.path.iter().map(String::as_str));
            fail(&path, unknown.message)
        })?;
        for (metric, limit) in checked {
            for (statistic, value) in limit {
                expect(
                    value >= 0.0 && value.is_finite(),
                    &["thresholds", name, metric.name(), statistic.name()],
                    "a non-negative limit",
                    value,
                    fail,
                )?;
            }
        }
        if let Some(v) = limits.max_failure_fraction {
            expect(
                (0.0..=1.0).contains(&v),
                &["thresholds", name, "max_failure_fraction"],
                "a fraction from 0 to 1",
                v,
                fail,
            )?;
        }
    }
    Ok(methods)
}
