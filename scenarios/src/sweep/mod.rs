//! Sweeps: a base scenario and axes to vary (any scenario key, each with a list of values); the
//! grid of cells runs cell by cell, each finished cell appended as one JSON line, so an
//! interrupted sweep resumes without losing or repeating a cell, and a deterministic shard
//! (`I/N`: the cells whose index is `I` modulo `N`) runs a slice on its own machine.

mod journal;
mod manifest;
mod record;

pub use journal::read_journal;
use manifest::MANIFEST_VERSION;
pub use manifest::{Manifest, sha256_hex};
use record::summarise;
pub use record::{
    AxisValue, CELL_SCHEMA_VERSION, CellBound, CellFailure, CellMethod, CellRecord, CellStatistics,
};

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::calibrator::Calibrator;
use crate::runner::{Experiment, RunResult};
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
    // An axis sets its key, and every key under it where its values are tables.
    let axis = file
        .axes
        .iter()
        .find(|a| a.key == e.key || e.key.starts_with(&format!("{}.", a.key)));
    let from_sweep = axis.is_some() || (e.key == "trials" && file.trials.is_some());
    if from_sweep {
        // The axis is named by its `key = "..."` line; `trials` is a key of its own.
        let quoted = format!("\"{}\"", axis.map_or(e.key.as_str(), |a| a.key.as_str()));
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
                measured_pixel_error_px: result.measured_pixel_error_px,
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
