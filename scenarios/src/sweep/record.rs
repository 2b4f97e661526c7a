//! One finished cell as `cells.jsonl` records it (`docs/schemas/sweep-cell.v1.schema.json`):
//! its axis values, each method's statistics, bound, coverage and quality figures.

use handeye_solver::{SetUp, SolutionSigma};
use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use crate::metric::Metric;
use crate::runner::{BoardPoseCounts, MethodSummary, QualityRecord, UncertaintyRecord};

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
    /// Observed minus true image positions over the cell's trials, RMS per coordinate, pixels:
    /// the rendered observer's detector's own error (an external detector's included), the
    /// analytic observer's drawn noise; absent where no trial observed a point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured_pixel_error_px: Option<f64>,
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
    /// The value as the sweep file writes it (`0.5`, `"seed"`, `[0.1, 0, 0]`, a table as
    /// `{kind = "chessboard", cols = 9}`).
    pub fn text(&self) -> String {
        toml_text(&self.value)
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

/// `value` as TOML writes it inline: arrays `[a, b]`, tables `{key = value, ...}` in their
/// order, strings quoted, numbers as JSON writes them.
fn toml_text(value: &serde_json::Value) -> String {
    match value {
        serde_json::Value::Array(items) => {
            let items: Vec<String> = items.iter().map(toml_text).collect();
            format!("[{}]", items.join(", "))
        }
        serde_json::Value::Object(table) => {
            let entries: Vec<String> = table
                .iter()
                .map(|(k, v)| format!("{k} = {}", toml_text(v)))
                .collect();
            format!("{{{}}}", entries.join(", "))
        }
        other => other.to_string(),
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
    pub(super) fn of(sigma: &SolutionSigma, setup: SetUp) -> Self {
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

/// A method's statistics of every metric, named for `setup`.
pub(super) fn summarise(s: &MethodSummary, setup: SetUp) -> CellMethod {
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
