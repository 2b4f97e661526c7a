//! Sweeps: a base scenario and axes to vary (any scenario key, each with a list of values); the
//! grid of cells runs cell by cell, each finished cell appended as one JSON line, so an
//! interrupted sweep resumes without losing or repeating a cell, and a deterministic shard
//! (`I/N`: the cells whose index is `I` modulo `N`) runs a slice on its own machine.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use handeye_solver::{SetUp, SolutionSigma};
use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use crate::calibrator::Calibrator;
use crate::metric::{Metric, Statistic};
use crate::runner::{
    BoardPoseCounts, Experiment, MethodSummary, QualityRecord, RunResult, UncertaintyRecord,
};
use crate::scenario::{Scenario, ScenarioError, set_key};

/// One axis of a sweep: a dotted scenario key and its values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// The scenario key, dotted (`analytic.pixel_sigma_px`, `robot.encoder_sigma_deg`, ...).
    pub key: String,
    /// Its values, in order.
    pub values: Vec<toml::Value>,
}

/// A sweep file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Name; the output folder.
    pub name: String,
    /// The base scenario, relative to the sweep file.
    pub scenario: PathBuf,
    /// Trials per cell (default: the scenario's).
    pub trials: Option<usize>,
    /// The axes; the grid is their Cartesian product, the last axis varying fastest.
    #[serde(rename = "axis")]
    pub axes: Vec<Axis>,
    /// Run only these cells of the grid (indices in grid order); default: all.
    pub cells: Option<Vec<usize>>,
}

/// A loaded sweep: the file, the base scenario's text, and every cell's scenario.
pub struct Sweep {
    /// The file.
    pub file: SweepFile,
    /// Where it was read from.
    pub path: PathBuf,
    /// The cells in grid order: axis values and the checked scenario.
    pub cells: Vec<(Vec<toml::Value>, Scenario)>,
    /// SHA-256 of the base scenario file, hex.
    base_sha256: String,
    /// SHA-256 of the resolved definition (every cell's scenario text, the cells selected and
    /// the program version), hex.
    definition_sha256: String,
    /// The sweep file's text, the base scenario's path and text: where cell messages point.
    sources: Sources,
    /// Methods added from Rust, run in every cell.
    library: Vec<(String, Arc<dyn Calibrator>)>,
}

/// The texts a sweep was built from, for placing a cell's message in the file the user wrote.
struct Sources {
    sweep_text: String,
    base_path: PathBuf,
    base_text: String,
}

/// What a sweep's output folder records (`sweep.json`) about the definition that made its
/// cells, so that a resume or a merge refuses cells of another definition and a merge knows
/// which cells make the sweep complete.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Version of this layout: 1.
    pub schema_version: u32,
    /// The sweep's name.
    pub sweep: String,
    /// The handeye version that ran it.
    pub program_version: String,
    /// SHA-256 of the resolved definition: every cell's scenario (base scenario, axis values,
    /// trials), the cells selected and the program version.
    pub definition_sha256: String,
    /// SHA-256 of the base scenario file.
    pub base_scenario_sha256: String,
    /// The axes as resolved.
    pub axes: Vec<Axis>,
    /// Trials per cell set by the sweep file (`None`: the scenario's).
    pub trials: Option<usize>,
    /// The cells of the whole sweep (every shard), in grid order.
    pub cells: Vec<usize>,
    /// The shard this folder holds: `[index, count]`.
    pub shard: [usize; 2],
}

/// The layout version of [`Manifest`].
const MANIFEST_VERSION: u32 = 1;

impl Manifest {
    /// What differs between the definition of `self` and of `other`, in words (empty when the
    /// definitions are the same).
    pub fn differences(&self, other: &Manifest) -> Vec<String> {
        let mut out = Vec::new();
        if self.sweep != other.sweep {
            out.push(format!("the sweep name ({} / {})", self.sweep, other.sweep));
        }
        if self.program_version != other.program_version {
            out.push(format!(
                "the handeye version ({} / {})",
                self.program_version, other.program_version
            ));
        }
        if self.base_scenario_sha256 != other.base_scenario_sha256 {
            out.push("the base scenario file".into());
        }
        for (a, b) in self.axes.iter().zip(&other.axes) {
            if a != b {
                let show = |x: &Axis| {
                    let values: Vec<String> = x.values.iter().map(ToString::to_string).collect();
                    format!("{} = [{}]", x.key, values.join(", "))
                };
                out.push(format!("the axis {} / {}", show(a), show(b)));
            }
        }
        if self.axes.len() != other.axes.len() {
            out.push(format!(
                "the number of axes ({} / {})",
                self.axes.len(),
                other.axes.len()
            ));
        }
        if self.trials != other.trials {
            let show = |t: Option<usize>| t.map_or("the scenario's".into(), |n| n.to_string());
            out.push(format!(
                "the trials ({} / {})",
                show(self.trials),
                show(other.trials)
            ));
        }
        if self.cells != other.cells {
            out.push("the cells selected".into());
        }
        if out.is_empty() && self.definition_sha256 != other.definition_sha256 {
            out.push("the resolved definition".into());
        }
        out
    }

    /// Reads `dir/sweep.json`; `Ok(None)` where there is none.
    pub fn read(dir: &Path) -> Result<Option<Self>, std::io::Error> {
        let path = dir.join("sweep.json");
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text).map(Some).map_err(|e| {
                std::io::Error::other(format!("{}: not a sweep manifest: {e}", path.display()))
            }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e),
        }
    }
}

/// A cell scenario's error placed where the user can fix it: an axis's or the sweep's own
/// `trials` key at its line in the sweep file, any other key in the base scenario file (the
/// generated cell text has lines of its own that neither file has).
fn relocate(
    e: ScenarioError,
    sweep_path: &Path,
    sources: &Sources,
    file: &SweepFile,
) -> ScenarioError {
    let Sources {
        sweep_text,
        base_path,
        base_text,
    } = sources;
    // The cell's label is its scenario's path: `SWEEP (cell K: key = value, ...)`.
    let cell = e
        .file
        .split_once(" (")
        .map_or(e.file.as_str(), |(_, rest)| rest.trim_end_matches(')'));
    let message = format!("{} ({cell})", e.message);
    let from_sweep =
        file.axes.iter().any(|a| a.key == e.key) || (e.key == "trials" && file.trials.is_some());
    if from_sweep {
        // The axis is named by its `key = "..."` line; `trials` is a key of its own.
        let quoted = format!("\"{}\"", e.key);
        let line = sweep_text
            .lines()
            .position(|l| {
                let l = l.trim_start();
                if e.key == "trials" {
                    l.starts_with("trials")
                } else {
                    l.starts_with("key") && l.contains(&quoted)
                }
            })
            .map_or(1, |i| i + 1);
        ScenarioError {
            file: sweep_path.display().to_string(),
            line,
            column: 1,
            key: e.key,
            message,
        }
    } else {
        let key: Vec<&str> = e.key.split('.').collect();
        crate::scenario::locate(base_text, &base_path.display().to_string(), &key, message)
    }
}

fn sources_of(sweep_text: &str, base_path: &Path, base_text: &str) -> Sources {
    Sources {
        sweep_text: sweep_text.into(),
        base_path: base_path.into(),
        base_text: base_text.into(),
    }
}

/// SHA-256 of `bytes` as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    format!("{:x}", sha2::Sha256::digest(bytes))
}

/// The version of a `cells.jsonl` line's layout (`docs/schemas/sweep-cell.v1.schema.json`).
pub const CELL_SCHEMA_VERSION: u32 = 1;

/// One finished cell, as appended to `cells.jsonl` (one JSON object per line,
/// `docs/schemas/sweep-cell.v1.schema.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellRecord {
    /// The layout's version, [`CELL_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Index in the grid.
    pub cell: usize,
    /// The cell's value of each axis, in axis order.
    pub values: Vec<AxisValue>,
    /// The set-up (written only eye-in-hand: a record without it is eye-to-hand); it names the
    /// metrics and the bound.
    #[serde(default, skip_serializing_if = "is_eye_to_hand")]
    pub setup: SetUp,
    /// Trials run.
    pub trials: usize,
    /// Pixel sigma of the cell's observer, pixels.
    pub pixel_sigma_px: f64,
    /// Cramer-Rao bound of the camera's unknown (`T_base_cam`, eye-in-hand `T_ee_cam`) as RMS
    /// errors, where computable.
    pub cramer_rao: Option<CellBound>,
    /// The median errors of the camera's unknown that bound implies.
    pub cramer_rao_median: Option<CellBound>,
    /// Per method, in the scenario's order.
    pub methods: Vec<CellMethod>,
    /// Per method that failed in some trial.
    pub failures: Vec<CellFailure>,
    /// With one camera (`[rig] cameras = 1`), how the calibration stations' board poses fared
    /// over the cell's trials; absent with two.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub board_poses: Option<BoardPoseCounts>,
}

/// One axis's value in a cell: the scenario key and the value as the sweep file gives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisValue {
    /// The dotted scenario key (`analytic.pixel_sigma_px`).
    pub key: String,
    /// Its value (a number, string, boolean or array, as in the sweep file).
    pub value: serde_json::Value,
}

impl AxisValue {
    /// The value as the sweep file writes it (`0.5`, `"seed"`, `[0.1, 0, 0]`).
    pub fn text(&self) -> String {
        match &self.value {
            serde_json::Value::Array(items) => {
                let items: Vec<String> = items.iter().map(ToString::to_string).collect();
                format!("[{}]", items.join(", "))
            }
            other => other.to_string(),
        }
    }

    /// The value as a number, where it is one.
    pub fn number(&self) -> Option<f64> {
        self.value.as_f64()
    }

    /// The Euclidean length of a vector value, where it is an array of numbers.
    pub fn vector_length(&self) -> Option<f64> {
        let items = self.value.as_array()?;
        let squares: Option<f64> = items.iter().map(|v| v.as_f64().map(|x| x * x)).sum();
        squares.map(f64::sqrt)
    }
}

/// Whether `setup` is eye-to-hand (what a cell record leaves unwritten).
fn is_eye_to_hand(setup: &SetUp) -> bool {
    *setup == SetUp::EyeToHand
}

/// A bound on the errors of a cell's camera unknown, its fields named for the set-up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged, deny_unknown_fields)]
pub enum CellBound {
    /// Of `T_base_cam`.
    EyeToHand {
        /// Rotation, degrees.
        base_cam_rot_deg: f64,
        /// Translation, millimetres.
        base_cam_trans_mm: f64,
    },
    /// Of `T_ee_cam` (`flange_from_cam`).
    EyeInHand {
        /// Rotation, degrees.
        flange_cam_rot_deg: f64,
        /// Translation, millimetres.
        flange_cam_trans_mm: f64,
    },
}

impl CellBound {
    /// The bound on the camera unknown of `sigma` (in the eye-to-hand form) in `setup`.
    fn of(sigma: &SolutionSigma, setup: SetUp) -> Self {
        let (rot, trans) = (sigma.base_cam_rot_deg, sigma.base_cam_trans_mm);
        match setup {
            SetUp::EyeToHand => Self::EyeToHand {
                base_cam_rot_deg: rot,
                base_cam_trans_mm: trans,
            },
            SetUp::EyeInHand => Self::EyeInHand {
                flange_cam_rot_deg: rot,
                flange_cam_trans_mm: trans,
            },
        }
    }

    /// Rotation and translation, degrees and millimetres.
    pub fn values(&self) -> [f64; 2] {
        match *self {
            Self::EyeToHand {
                base_cam_rot_deg,
                base_cam_trans_mm,
            } => [base_cam_rot_deg, base_cam_trans_mm],
            Self::EyeInHand {
                flange_cam_rot_deg,
                flange_cam_trans_mm,
            } => [flange_cam_rot_deg, flange_cam_trans_mm],
        }
    }

    /// The bound on `metric`, where the record holds one (the camera unknown's errors).
    pub fn get(&self, metric: Metric) -> Option<f64> {
        let [rot, trans] = self.values();
        match metric {
            Metric::BaseCamRot => Some(rot),
            Metric::BaseCamTrans => Some(trans),
            _ => None,
        }
    }
}

/// One method's results in a cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellMethod {
    /// The method's name.
    pub method: String,
    /// Per metric by name (every [`Metric`], in [`Metric::ALL`] order): its statistics over
    /// the cell's trials, `null` where no trial produced it.
    pub metrics: IndexMap<String, Option<CellStatistics>>,
    /// How honest its stated covariances were over the cell's trials, where it stated one
    /// (ml-refine's own; any method's with `[evaluation] bootstrap`); absent otherwise and from
    /// records written before handeye recorded it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<UncertaintyRecord>,
    /// How well each quality figure without ground truth predicted its camera errors over the
    /// cell's trials (the figures some trial had); absent where none did.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub quality: Vec<QualityRecord>,
}

impl CellMethod {
    /// The statistics of `metric` in a cell of `setup`, where some trial produced it.
    pub fn metric(&self, metric: Metric, setup: SetUp) -> Option<&CellStatistics> {
        self.metrics
            .get(metric.name(setup))
            .and_then(Option::as_ref)
    }
}

/// A metric's statistics over a cell's trials, in the metric's unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellStatistics {
    /// Median.
    pub median: f64,
    /// The median's 95 % confidence interval `[low, high]` (a seeded percentile bootstrap
    /// over the trials, `stats::Summary::median_ci95`); absent from records written before
    /// handeye gave intervals.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub median_ci95: Option<[f64; 2]>,
    /// Arithmetic mean.
    pub mean: f64,
    /// Root mean square: what the Cramer-Rao bound (an RMS) compares with; absent from records
    /// written before handeye recorded it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms: Option<f64>,
    /// The RMS's 95 % confidence interval `[low, high]` (`stats::Summary::rms_ci95`); absent
    /// from records written before handeye gave it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms_ci95: Option<[f64; 2]>,
    /// 90th percentile.
    pub p90: f64,
}

/// A method that failed in some of a cell's trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellFailure {
    /// The method's name.
    pub method: String,
    /// Trials it failed.
    pub failed_trials: usize,
    /// The first failure's message.
    pub first_error: String,
}

/// An error of a file the sweep or suite reads (its first line: the file as a whole, or a key
/// without a place of its own).
pub(crate) fn sweep_error(path: &Path, key: &str, message: String) -> ScenarioError {
    ScenarioError {
        file: path.display().to_string(),
        line: 1,
        column: 1,
        key: key.into(),
        message,
    }
}

impl Sweep {
    /// Reads a sweep file and builds (and checks) every cell's scenario.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::load_edited(path, &|_, _| Ok(()))
    }

    /// Reads a sweep file, lets `edit` change the file as read and the base scenario's table
    /// before the axes are applied (how the suite sets a tier's trials and cells, limits the
    /// methods and adds external ones; an error of `edit` is placed at the sweep file), and
    /// builds (and checks) every cell's scenario. The edits are part of the definition.
    pub fn load_edited(
        path: &Path,
        edit: &dyn Fn(&mut SweepFile, &mut toml::Table) -> Result<(), String>,
    ) -> Result<Self, ScenarioError> {
        let text_of_sweep = std::fs::read_to_string(path)
            .map_err(|e| sweep_error(path, "-", format!("cannot read the file: {e}")))?;
        let text = &text_of_sweep;
        let mut file: SweepFile = toml::from_str(text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            let line = text[..offset.min(text.len())].matches('\n').count() + 1;
            ScenarioError {
                line,
                ..sweep_error(path, "-", e.message().trim().to_string())
            }
        })?;
        if file.axes.is_empty() || file.axes.iter().any(|a| a.values.is_empty()) {
            return Err(sweep_error(
                path,
                "axis",
                "name at least one axis, each with values".into(),
            ));
        }
        let base_path = path.parent().unwrap_or(Path::new(".")).join(&file.scenario);
        let base_text = std::fs::read_to_string(&base_path).map_err(|e| {
            sweep_error(
                path,
                "scenario",
                format!("cannot read {}: {e}", base_path.display()),
            )
        })?;
        let mut base: toml::Table = toml::from_str(&base_text)
            .map_err(|e| sweep_error(&base_path, "-", e.message().trim().to_string()))?;
        edit(&mut file, &mut base).map_err(|e| sweep_error(path, "-", e))?;
        let count: usize = file.axes.iter().map(|a| a.values.len()).product();
        if let Some(bad) = file.cells.iter().flatten().find(|&&i| i >= count) {
            return Err(sweep_error(
                path,
                "cells",
                format!("cell {bad} is not in the grid (cells 0 to {})", count - 1),
            ));
        }
        let mut cells: Vec<(Vec<toml::Value>, Scenario)> = Vec::with_capacity(count);
        let mut definition = env!("CARGO_PKG_VERSION").as_bytes().to_vec();
        for index in 0..count {
            let mut rest = index;
            let mut values = vec![toml::Value::Boolean(false); file.axes.len()];
            for (k, axis) in file.axes.iter().enumerate().rev() {
                values[k] = axis.values[rest % axis.values.len()].clone();
                rest /= axis.values.len();
            }
            let mut table = base.clone();
            for (axis, value) in file.axes.iter().zip(&values) {
                set_key(&mut table, &axis.key, value.clone())
                    .map_err(|e| sweep_error(path, &axis.key, e))?;
            }
            if let Some(trials) = file.trials {
                table.insert("trials".into(), toml::Value::Integer(trials as i64));
            }
            let text = toml::to_string(&table)
                .map_err(|e| sweep_error(path, "-", format!("cannot build cell {index}: {e}")))?;
            // A cell's errors name the sweep file and the axis values that made it.
            let label = format!(
                "{} (cell {index}: {})",
                path.display(),
                file.axes
                    .iter()
                    .zip(&values)
                    .map(|(a, v)| format!("{} = {v}", a.key))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            definition.extend_from_slice(text.as_bytes());
            let scenario = Scenario::parse(&text, Path::new(&label)).map_err(|e| {
                relocate(
                    e,
                    path,
                    &sources_of(&text_of_sweep, &base_path, &base_text),
                    &file,
                )
            })?;
            if let Some((_, first)) = cells.first() {
                let (this, first) = (scenario.file.setup, first.file.setup);
                if this != first {
                    return Err(sweep_error(
                        path,
                        "axis",
                        format!(
                            "cell {index} is {this} but cell 0 is {first}: a sweep runs one \
                             set-up (its metrics are named for that set-up's unknowns); sweep \
                             each set-up in a file of its own"
                        ),
                    ));
                }
            }
            cells.push((values, scenario));
        }
        definition.extend_from_slice(format!("{:?}", file.cells).as_bytes());
        Ok(Self {
            file,
            path: path.to_path_buf(),
            cells,
            base_sha256: sha256_hex(base_text.as_bytes()),
            definition_sha256: sha256_hex(&definition),
            sources: sources_of(&text_of_sweep, &base_path, &base_text),
            library: Vec::new(),
        })
    }

    /// Adds a method implemented in Rust to every cell (see
    /// [`Experiment::add_method`]); its name becomes part of the sweep's definition, so a resume
    /// or merge with other methods is refused.
    pub fn add_method(&mut self, name: &str, method: Arc<dyn Calibrator>) {
        self.definition_sha256 =
            sha256_hex(format!("{}+{name}", self.definition_sha256).as_bytes());
        self.library.push((name.into(), method));
    }

    /// The cells' implausible values (see [`Scenario::unit_warnings`]), placed in the sweep file
    /// or the base scenario, each once.
    pub fn unit_warnings(&self) -> Vec<ScenarioError> {
        let mut out: Vec<ScenarioError> = Vec::new();
        for (_, scenario) in &self.cells {
            for w in scenario.unit_warnings() {
                let w = relocate(w, &self.path, &self.sources, &self.file);
                if !out
                    .iter()
                    .any(|o| o.file == w.file && o.line == w.line && o.key == w.key)
                {
                    out.push(w);
                }
            }
        }
        out
    }

    /// The cells this sweep runs (over every shard), in grid order.
    pub fn selected_cells(&self) -> Vec<usize> {
        (0..self.cells.len())
            .filter(|i| self.file.cells.as_ref().is_none_or(|only| only.contains(i)))
            .collect()
    }

    /// The manifest of shard `shard` of this sweep.
    pub fn manifest(&self, shard: (usize, usize)) -> Manifest {
        Manifest {
            schema_version: MANIFEST_VERSION,
            sweep: self.file.name.clone(),
            program_version: env!("CARGO_PKG_VERSION").into(),
            definition_sha256: self.definition_sha256.clone(),
            base_scenario_sha256: self.base_sha256.clone(),
            axes: self.file.axes.clone(),
            trials: self.file.trials,
            cells: self.selected_cells(),
            shard: [shard.0, shard.1],
        }
    }

    /// Makes sure `dir` holds this sweep's cells only: writes its manifest where there is none,
    /// and refuses a folder whose manifest records another definition (naming what differs) or
    /// whose journal has no manifest.
    fn claim(&self, dir: &Path, shard: (usize, usize)) -> Result<(), std::io::Error> {
        let mine = self.manifest(shard);
        match Manifest::read(dir)? {
            Some(theirs) => {
                let differences = theirs.differences(&mine);
                if !differences.is_empty() {
                    return Err(std::io::Error::other(format!(
                        "{} holds cells of another definition of this sweep (different: {}); \
                         run it into another --out",
                        dir.display(),
                        differences.join("; ")
                    )));
                }
                if theirs.shard != mine.shard {
                    return Err(std::io::Error::other(format!(
                        "{} holds shard {}/{}, not {}/{}",
                        dir.display(),
                        theirs.shard[0],
                        theirs.shard[1],
                        shard.0,
                        shard.1
                    )));
                }
                Ok(())
            }
            None if dir.join("cells.jsonl").exists() => Err(std::io::Error::other(format!(
                "{} has cells but no sweep.json (an older handeye wrote it): its definition is \
                 unknown, so run the sweep into another --out",
                dir.display()
            ))),
            None => {
                let text = serde_json::to_string_pretty(&mine).map_err(std::io::Error::other)?;
                std::fs::write(dir.join("sweep.json"), text + "\n")
            }
        }
    }

    /// Runs the cells of shard `shard` of `shards` not yet in `dir/cells.jsonl`, appending each
    /// as it finishes; returns how many it ran. `dir/sweep.json` records the definition; a
    /// folder of another definition is refused. A torn last line (a run killed mid-write) is
    /// dropped first. `on_cell` sees each cell's experiment and full result before the cell is
    /// journaled (for per-cell plots), so a journaled cell has had it. External methods' stderr
    /// goes to `dir/cell-<index>/external/<method>.log`.
    pub fn run(
        &self,
        dir: &Path,
        (shard, shards): (usize, usize),
        progress: &dyn Fn(usize, usize),
        on_cell: &dyn Fn(usize, &Experiment, &RunResult) -> Result<(), std::io::Error>,
    ) -> Result<usize, std::io::Error> {
        std::fs::create_dir_all(dir)?;
        self.claim(dir, (shard, shards))?;
        let journal = dir.join("cells.jsonl");
        let done = read_journal(&journal, true)?;
        let todo: Vec<usize> = self
            .selected_cells()
            .into_iter()
            .filter(|i| i % shards == shard && !done.iter().any(|c| c.cell == *i))
            .collect();
        for (n, &index) in todo.iter().enumerate() {
            let (values, scenario) = &self.cells[index];
            let mut experiment = Experiment::new(scenario.clone(), None, None)
                .map_err(|e| std::io::Error::other(e.to_string()))?;
            for (name, method) in &self.library {
                experiment
                    .add_method(name, method.clone())
                    .map_err(|e| std::io::Error::other(e.to_string()))?;
            }
            experiment.log_externals_to(&dir.join(format!("cell-{index}/external")))?;
            let result = experiment.run(&|| {});
            on_cell(index, &experiment, &result)?;
            let record = CellRecord {
                schema_version: CELL_SCHEMA_VERSION,
                cell: index,
                values: self
                    .file
                    .axes
                    .iter()
                    .zip(values)
                    .map(|(a, v)| {
                        Ok(AxisValue {
                            key: a.key.clone(),
                            value: serde_json::to_value(v)?,
                        })
                    })
                    .collect::<Result<_, serde_json::Error>>()
                    .map_err(std::io::Error::other)?,
                setup: result.setup,
                trials: result.trials,
                board_poses: result.board_poses,
                pixel_sigma_px: result.pixel_sigma_px,
                cramer_rao: result
                    .cramer_rao
                    .as_ref()
                    .map(|b| CellBound::of(b, result.setup)),
                cramer_rao_median: result
                    .cramer_rao_median
                    .as_ref()
                    .map(|b| CellBound::of(b, result.setup)),
                methods: result
                    .summaries
                    .iter()
                    .map(|s| summarise(s, result.setup))
                    .collect(),
                failures: result
                    .summaries
                    .iter()
                    .filter(|s| s.failed > 0)
                    .map(|s| CellFailure {
                        method: s.method.clone(),
                        failed_trials: s.failed,
                        first_error: s.first_failure.clone().unwrap_or_default(),
                    })
                    .collect(),
            };
            let mut line = serde_json::to_string(&record).map_err(std::io::Error::other)?;
            line.push('\n');
            let mut f = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&journal)?;
            f.write_all(line.as_bytes())?;
            f.sync_all()?;
            progress(n + 1, todo.len());
        }
        Ok(todo.len())
    }
}

/// A method's statistics of every metric, named for `setup`.
fn summarise(s: &MethodSummary, setup: SetUp) -> CellMethod {
    CellMethod {
        method: s.method.clone(),
        metrics: Metric::ALL
            .into_iter()
            .map(|metric| {
                let statistics = s.metric(metric).map(|m| CellStatistics {
                    median: m.median,
                    median_ci95: Some(m.median_ci95),
                    mean: m.mean,
                    rms: Some(m.rms),
                    rms_ci95: Some(m.rms_ci95),
                    p90: m.p90,
                });
                (metric.name(setup).to_string(), statistics)
            })
            .collect(),
        uncertainty: s.coverage.as_ref().map(|c| c.record(setup)),
        quality: s.quality.iter().map(|q| q.record(setup)).collect(),
    }
}

/// One journal line as a cell record of this version, or why it is not one.
fn parse_cell(line: &str) -> Result<CellRecord, String> {
    let value: serde_json::Value =
        serde_json::from_str(line).map_err(|e| format!("not a cell record: {e}"))?;
    match value.get("schema_version").map(serde_json::Value::as_u64) {
        None => Err(format!(
            "a cell record of an older handeye (no schema_version); this handeye writes \
             version {CELL_SCHEMA_VERSION}"
        )),
        Some(Some(v)) if v != u64::from(CELL_SCHEMA_VERSION) => Err(format!(
            "a cell record of schema version {v}; this handeye writes version \
             {CELL_SCHEMA_VERSION}"
        )),
        _ => serde_json::from_value(value).map_err(|e| format!("not a cell record: {e}")),
    }
}

/// The finished cells of a journal, by cell index; with `repair`, a torn last line (one
/// without its newline: a run killed mid-write) is cut off the file. A whole line that is not a
/// cell record of this version is an error naming the file and the line, and nothing is cut.
pub fn read_journal(path: &Path, repair: bool) -> Result<Vec<CellRecord>, std::io::Error> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(Vec::new());
    };
    let mut records = Vec::new();
    let mut good_bytes = 0;
    for (number, line) in text.split_inclusive('\n').enumerate() {
        if !line.ends_with('\n') {
            break;
        }
        let record = parse_cell(line.trim_end()).map_err(|why| {
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "{}:{}: {why}; sweep into a new folder",
                    path.display(),
                    number + 1
                ),
            )
        })?;
        good_bytes += line.len();
        records.push(record);
    }
    if repair && good_bytes < text.len() {
        let f = std::fs::OpenOptions::new().write(true).open(path)?;
        f.set_len(good_bytes as u64)?;
    }
    records.sort_by_key(|r| r.cell);
    records.dedup_by_key(|r| r.cell);
    Ok(records)
}

/// The quality figures some method of `records` had, by name, in the order first met.
pub fn quality_figures(records: &[CellRecord]) -> Vec<&str> {
    let mut figures: Vec<&str> = Vec::new();
    for q in records
        .iter()
        .flat_map(|r| &r.methods)
        .flat_map(|m| &m.quality)
    {
        if !figures.contains(&q.figure.as_str()) {
            figures.push(&q.figure);
        }
    }
    figures
}

/// `cells.csv` of finished cells (from one or many shard folders): one row per cell and
/// method, the axis values, median (with its 95 % interval, `_median_ci95_low`/`_high`), mean
/// and p90 of every metric, the Cramer-Rao bound (RMS)
/// and the median it implies; where methods stated covariances, each block's 68 % and 95 %
/// coverage (`<block>_coverage_68`/`_95`), and where trials had quality figures, each figure's
/// rank correlation with the camera's errors (`<figure>_rho_<metric>`); in
/// cell then method order with fixed precision.
pub fn cells_csv(records: &[CellRecord]) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let Some(first) = records.first() else {
        return out;
    };
    let setup = first.setup;
    let mut header: Vec<String> = vec!["cell".into()];
    header.extend(first.values.iter().map(|v| v.key.clone()));
    header.extend(["method".into(), "trials".into(), "pixel_sigma_px".into()]);
    for m in Metric::ALL {
        let name = m.name(setup);
        header.push(format!("{name}_median"));
        header.push(format!("{name}_median_ci95_low"));
        header.push(format!("{name}_median_ci95_high"));
        for s in [Statistic::Mean, Statistic::P90] {
            header.push(format!("{name}_{}", s.name()));
        }
    }
    for prefix in ["crb", "crb_median"] {
        for m in [Metric::BaseCamRot, Metric::BaseCamTrans] {
            header.push(format!("{prefix}_{}", m.name(setup)));
        }
    }
    // One-camera sweeps add the cells' board-pose counts.
    let board_poses = records.iter().any(|r| r.board_poses.is_some());
    if board_poses {
        header.extend(
            [
                "board_poses",
                "flipped_board_poses",
                "ambiguous_board_poses",
            ]
            .map(String::from),
        );
    }
    // Cells whose methods stated covariances or had quality figures add their coverage and
    // rank correlations, by the names `summary.json` gives them.
    let uncertainty: Vec<String> = records
        .iter()
        .flat_map(|r| &r.methods)
        .find_map(|m| m.uncertainty.as_ref())
        .map(|u| u.blocks.keys().cloned().collect())
        .unwrap_or_default();
    for block in &uncertainty {
        header.push(format!("{block}_coverage_68"));
        header.push(format!("{block}_coverage_95"));
    }
    let figures = quality_figures(records);
    let camera = [Metric::BaseCamRot, Metric::BaseCamTrans].map(|m| m.name(setup));
    for figure in &figures {
        header.extend(camera.map(|c| format!("{figure}_rho_{c}")));
    }
    let _ = writeln!(out, "{}", header.join(","));
    for r in records {
        for CellMethod {
            method,
            metrics,
            uncertainty: stated,
            quality,
        } in &r.methods
        {
            let mut row: Vec<String> = vec![r.cell.to_string()];
            row.extend(r.values.iter().map(AxisValue::text));
            row.extend([
                method.clone(),
                r.trials.to_string(),
                format!("{:.6}", r.pixel_sigma_px),
            ]);
            for m in metrics.values() {
                let [low, high] = match m.and_then(|v| v.median_ci95) {
                    Some(ci) => ci.map(|x| format!("{x:.9}")),
                    None => [String::new(), String::new()],
                };
                match m {
                    Some(v) => {
                        row.push(format!("{:.9}", v.median));
                        row.extend([low, high]);
                        row.extend([v.mean, v.p90].map(|x| format!("{x:.9}")));
                    }
                    None => row.extend(std::iter::repeat_n(String::new(), 5)),
                }
            }
            for bound in [r.cramer_rao, r.cramer_rao_median] {
                match bound {
                    Some(b) => row.extend(b.values().map(|x| format!("{x:.9}"))),
                    None => row.extend(["".into(), "".into()]),
                }
            }
            if board_poses {
                let c = r.board_poses;
                row.extend(
                    [
                        c.map(|c| c.stations),
                        c.map(|c| c.flipped),
                        c.map(|c| c.ambiguous),
                    ]
                    .map(|v| v.map_or(String::new(), |v| v.to_string())),
                );
            }
            for block in &uncertainty {
                let coverage = stated.as_ref().and_then(|u| u.blocks.get(block));
                row.extend(match coverage {
                    Some(c) => [c.coverage_68, c.coverage_95].map(|x| format!("{x:.4}")),
                    None => [String::new(), String::new()],
                });
            }
            for figure in &figures {
                let q = quality.iter().find(|q| q.figure == *figure);
                row.extend(camera.map(|c| {
                    q.and_then(|q| q.rank_correlation.get(c).copied().flatten())
                        .map_or(String::new(), |rho| format!("{rho:.4}"))
                }));
            }
            let _ = writeln!(out, "{}", row.join(","));
        }
    }
    out
}
