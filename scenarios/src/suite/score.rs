//! The leaderboard: every figure the suite reports per method and track, defined here and only
//! here (`docs/suite.md` states the same definitions in words), and the comparison
//! `handeye suite --verify` makes.
//!
//! Per method, track and cell: the median errors of both unknowns, the failed trials and, where
//! the cell has a Cramer-Rao bound, the efficiency `(bound RMS / method RMS)^2` of the camera
//! unknown's rotation and translation (tracks whose noise the methods are told of) or the bias
//! `sqrt(max(RMS^2 - bound^2, 0))` (tracks with a model error). Per track: the relative error,
//! the geometric mean over the cells and both blocks of the method's median error of the camera
//! unknown over the best method's in that cell and block, a failed fraction `f` of a cell's
//! trials dividing the ratio by `1 - f`, a cell failed in every trial counting
//! [`FAILED_CELL_RATIO`] and no ratio counting more (so that no one track decides the
//! overall score). The overall score is the geometric mean of the relative errors over
//! the tracks the method ran; 1 is the best method on every track. Where a method states a
//! covariance, each cell and track also carries the 95 % coverage of the camera's rotation and
//! translation (how often the true error lay inside its stated region); it does not enter the
//! score.

use std::collections::BTreeMap;

use handeye_solver::SetUp;
use serde::{Deserialize, Serialize};

use super::{Shows, Tier};
use crate::metric::Metric;
use crate::stats::median;
use crate::sweep::{AxisValue, CellBound, CellRecord};

/// The version of `leaderboard.json`'s layout (`docs/schemas/leaderboard.v1.schema.json`).
pub const LEADERBOARD_SCHEMA_VERSION: u32 = 1;

/// The relative error a cell counts where the method failed every trial, and the most any
/// cell counts.
pub const FAILED_CELL_RATIO: f64 = 100.0;

/// Median errors below this (degrees or millimetres: noise-free cells) count as this in the
/// relative error, so that a ratio of two exact answers is 1, not 0 / 0.
pub const ERROR_FLOOR: f64 = 1e-9;

/// `leaderboard.json`: the suite's results, and what makes them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Leaderboard {
    /// [`LEADERBOARD_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The suite version run.
    pub suite_version: u32,
    /// The tier run.
    pub tier: Tier,
    /// The handeye version that ran it.
    pub handeye_version: String,
    /// SHA-256 of the suite's `suite.toml`.
    pub suite_sha256: String,
    /// The methods the run was limited to (`--method`); empty: every method of the tracks.
    pub methods_filter: Vec<String>,
    /// The scenario files whose external methods joined the tracks.
    pub joined: Vec<JoinedFile>,
    /// The methods by overall score, best first.
    pub ranking: Vec<RankRow>,
    /// Per track, in the suite's order.
    pub tracks: Vec<TrackScores>,
}

/// A scenario file whose external methods joined.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JoinedFile {
    /// The path as given.
    pub path: String,
    /// SHA-256 of its text.
    pub sha256: String,
}

/// A method's place in the ranking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RankRow {
    /// 1 for the best.
    pub rank: usize,
    /// The method.
    pub method: String,
    /// The geometric mean over its tracks of its relative error (1: the best on every track).
    pub score: f64,
    /// The tracks it ran; methods that ran fewer tracks than the most rank after those that ran
    /// the most.
    pub tracks: usize,
    /// Failed trials over all its trials.
    pub failure_rate: f64,
}

/// A track's definition hashes: what `--verify` names when a figure differs because the
/// definition did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackDefinition {
    /// SHA-256 of the track's sweep file.
    pub sweep_sha256: String,
    /// SHA-256 of its base scenario file.
    pub base_scenario_sha256: String,
    /// SHA-256 of the resolved definition (every cell's scenario with the tier, the methods and
    /// the joining methods applied, and the handeye version; `sweep.json`'s).
    pub definition_sha256: String,
}

/// One track's scores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackScores {
    /// The track's name.
    pub name: String,
    /// What it measures.
    pub measures: String,
    /// Efficiency or bias.
    pub shows: Shows,
    /// Its set-up (names its metrics).
    pub setup: SetUp,
    /// Its definition.
    pub definition: TrackDefinition,
    /// The cells run: axis values, trials and the bound.
    pub cells: Vec<TrackCell>,
    /// Per method, in the track's order.
    pub methods: Vec<MethodScores>,
    /// External methods of the joining files that did not run here, each with why.
    pub not_joined: Vec<NotJoined>,
}

/// An external method that did not join a track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NotJoined {
    /// The method.
    pub method: String,
    /// Why.
    pub reason: String,
}

/// A cell of a track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackCell {
    /// Its index in the track's grid.
    pub cell: usize,
    /// Its axis values.
    pub values: Vec<AxisValue>,
    /// Trials run.
    pub trials: usize,
    /// The Cramer-Rao bound of the camera unknown (RMS), where computable.
    pub cramer_rao: Option<CellBound>,
}

/// Rotation and translation figures of the camera unknown.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Blocks {
    /// Of the rotation (efficiency: none; bias: degrees).
    pub rotation: f64,
    /// Of the translation (efficiency: none; bias: millimetres).
    pub translation: f64,
}

/// A method's scores in a track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodScores {
    /// The method.
    pub method: String,
    /// The geometric mean over cells and blocks of its median error over the best method's.
    pub relative_error: f64,
    /// Failed trials over the track's trials.
    pub failure_rate: f64,
    /// Why it failed: the first failure's reason in the first cell where it failed (`cell N:
    /// reason`); absent where it failed no trial.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_failure: Option<String>,
    /// The geometric mean over cells of its efficiency, where the track shows efficiency and
    /// every cell has a bound and an answer.
    pub efficiency: Option<Blocks>,
    /// The efficiency's 95 % interval `[low, high]`: the geometric means over cells of the
    /// cells' interval ends (exact where the cells are the same trials at other noise levels,
    /// as most tracks' are; wider than the truth where they are independent), where every cell
    /// has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub efficiency_ci95: Option<[Blocks; 2]>,
    /// The mean over cells of its bias (degrees, millimetres), where the track shows bias and
    /// every cell has a bound and an answer.
    pub bias: Option<Blocks>,
    /// The median over cells of its median solve time, milliseconds: a fact of the machine,
    /// the one figure `--verify` does not compare; absent for cells run by an earlier process.
    pub median_solve_ms: Option<f64>,
    /// The fraction of the track's trials whose camera rotation / translation error lay inside
    /// the method's stated 95 % region (the mean over cells, which have equal trials), where it
    /// stated a covariance in every cell; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage_95: Option<Blocks>,
    /// Per cell.
    pub cells: Vec<MethodCell>,
}

impl MethodScores {
    /// Trials it failed, over the track's cells.
    pub fn failed_trials(&self) -> usize {
        self.cells.iter().map(|c| c.failed_trials).sum()
    }
}

/// A method's figures in one cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodCell {
    /// The cell's index.
    pub cell: usize,
    /// Trials it failed.
    pub failed_trials: usize,
    /// The first failed trial's reason, where it failed one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_failure: Option<String>,
    /// Median errors of both unknowns by metric name (`base_cam_rot_deg`, ...; eye-in-hand
    /// `flange_cam_rot_deg`, ...), `null` where no trial solved.
    pub medians: BTreeMap<String, Option<f64>>,
    /// RMS errors of the camera unknown (degrees, millimetres), where some trial solved.
    pub rms: Option<Blocks>,
    /// Efficiency, where the track shows it and the cell has a bound.
    pub efficiency: Option<Blocks>,
    /// The efficiency's 95 % interval `[low, high]`, from the RMS's (the trials' percentile
    /// bootstrap, `stats::Summary::rms_ci95`), where the efficiency is finite and positive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub efficiency_ci95: Option<[Blocks; 2]>,
    /// Bias (degrees, millimetres), where the track shows it and the cell has a bound.
    pub bias: Option<Blocks>,
    /// Its relative error in this cell (the geometric mean of both blocks').
    pub relative_error: f64,
    /// The 95 % coverage of its stated covariance for the camera's rotation / translation over
    /// the cell's trials (the cell record's `uncertainty`), where it stated one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage_95: Option<Blocks>,
}

/// What one track ran, for [`track_scores`].
pub struct TrackRun<'a> {
    /// The track's name.
    pub name: &'a str,
    /// What it measures.
    pub measures: &'a str,
    /// Efficiency or bias.
    pub shows: Shows,
    /// Its definition.
    pub definition: TrackDefinition,
    /// Its finished cells.
    pub records: &'a [CellRecord],
    /// Per method, the median solve times (ms) of the cells this process ran.
    pub solve_ms: &'a BTreeMap<String, Vec<f64>>,
    /// External methods that did not join, with why.
    pub not_joined: &'a [(String, String)],
}

/// The camera unknown's two metrics.
const CAMERA: [Metric; 2] = [Metric::BaseCamRot, Metric::BaseCamTrans];

/// Both unknowns' four error metrics.
const UNKNOWNS: [Metric; 4] = [
    Metric::BaseCamRot,
    Metric::BaseCamTrans,
    Metric::FlangeTargetRot,
    Metric::FlangeTargetTrans,
];

fn geometric_mean(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values
        .into_iter()
        .fold((0.0, 0usize), |(s, n), v| (s + v.ln(), n + 1));
    (n > 0).then(|| (sum / n as f64).exp())
}

/// One track's scores from its cells.
pub fn track_scores(run: &TrackRun) -> TrackScores {
    let setup = run.records.first().map_or(SetUp::EyeToHand, |r| r.setup);
    let mut names: Vec<&str> = Vec::new();
    for r in run.records {
        for m in &r.methods {
            if !names.contains(&m.method.as_str()) {
                names.push(&m.method);
            }
        }
    }
    // The best median of each camera block per cell.
    let best: Vec<[Option<f64>; 2]> = run
        .records
        .iter()
        .map(|r| {
            CAMERA.map(|metric| {
                r.methods
                    .iter()
                    .filter_map(|m| m.metric(metric, setup).map(|s| s.median.max(ERROR_FLOOR)))
                    .min_by(f64::total_cmp)
            })
        })
        .collect();
    let methods = names
        .iter()
        .map(|&name| {
            let cells: Vec<MethodCell> = run
                .records
                .iter()
                .zip(&best)
                .map(|(r, best)| method_cell(r, name, best, run.shows))
                .collect();
            let trials: usize = run.records.iter().map(|r| r.trials).sum();
            let failed: usize = cells.iter().map(|c| c.failed_trials).sum();
            let blocks = |pick: fn(&MethodCell) -> Option<Blocks>, mean: fn(&[f64]) -> f64| {
                let all: Option<Vec<Blocks>> = cells.iter().map(pick).collect();
                all.filter(|a| !a.is_empty()).map(|a| {
                    let r: Vec<f64> = a.iter().map(|b| b.rotation).collect();
                    let t: Vec<f64> = a.iter().map(|b| b.translation).collect();
                    Blocks {
                        rotation: mean(&r),
                        translation: mean(&t),
                    }
                })
            };
            let geometric = |v: &[f64]| geometric_mean(v.iter().copied()).unwrap_or(f64::NAN);
            let arithmetic = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            MethodScores {
                method: name.into(),
                relative_error: geometric_mean(cells.iter().map(|c| c.relative_error))
                    .unwrap_or(FAILED_CELL_RATIO),
                failure_rate: failed as f64 / trials.max(1) as f64,
                first_failure: cells.iter().find_map(|c| {
                    c.first_failure
                        .as_ref()
                        .map(|reason| format!("cell {}: {reason}", c.cell))
                }),
                efficiency: blocks(|c| c.efficiency, geometric),
                efficiency_ci95: blocks(|c| c.efficiency_ci95.map(|i| i[0]), geometric)
                    .zip(blocks(|c| c.efficiency_ci95.map(|i| i[1]), geometric))
                    .map(<[Blocks; 2]>::from),
                bias: blocks(|c| c.bias, arithmetic),
                median_solve_ms: run.solve_ms.get(name).and_then(|ms| median(ms)),
                coverage_95: blocks(|c| c.coverage_95, arithmetic),
                cells,
            }
        })
        .collect();
    TrackScores {
        name: run.name.into(),
        measures: run.measures.into(),
        shows: run.shows,
        setup,
        definition: run.definition.clone(),
        cells: run
            .records
            .iter()
            .map(|r| TrackCell {
                cell: r.cell,
                values: r.values.clone(),
                trials: r.trials,
                cramer_rao: r.cramer_rao,
            })
            .collect(),
        methods,
        not_joined: run
            .not_joined
            .iter()
            .map(|(method, reason)| NotJoined {
                method: method.clone(),
                reason: reason.clone(),
            })
            .collect(),
    }
}

/// `name`'s figures in cell `r`, whose best camera medians are `best`.
fn method_cell(r: &CellRecord, name: &str, best: &[Option<f64>; 2], shows: Shows) -> MethodCell {
    let setup = r.setup;
    let found = r.methods.iter().find(|m| m.method == name);
    let failure = r.failures.iter().find(|f| f.method == name);
    let failed_trials = failure.map_or(if found.is_some() { 0 } else { r.trials }, |f| {
        f.failed_trials
    });
    let first_failure = match failure {
        Some(f) => Some(f.first_error.clone()),
        None if found.is_none() => Some("the method did not run in this cell".into()),
        None => None,
    };
    let stat = |metric: Metric| found.and_then(|m| m.metric(metric, setup));
    let medians = UNKNOWNS
        .iter()
        .map(|&metric| {
            (
                metric.name(setup).to_string(),
                stat(metric).map(|s| s.median),
            )
        })
        .collect();
    let rms: Option<[f64; 2]> = CAMERA
        .map(|metric| stat(metric).and_then(|s| s.rms))
        .into_iter()
        .collect::<Option<Vec<f64>>>()
        .map(|v| [v[0], v[1]]);
    let bound = r.cramer_rao.map(|b| b.values());
    let coverage_95 = found.and_then(|m| m.uncertainty.as_ref()).and_then(|u| {
        let [rotation, translation] =
            CAMERA.map(|metric| u.blocks.get(metric.name(setup)).map(|b| b.coverage_95));
        Some(Blocks {
            rotation: rotation?,
            translation: translation?,
        })
    });
    let blocks = |f: fn(f64, f64) -> f64| {
        rms.zip(bound).map(|(rms, bound)| Blocks {
            rotation: f(rms[0], bound[0]),
            translation: f(rms[1], bound[1]),
        })
    };
    // The efficiency at each end of the RMS's interval: the high RMS gives the low efficiency.
    let efficiency_ci95 = match (shows, bound) {
        (Shows::Efficiency, Some(bound)) => {
            let [rotation, translation] =
                CAMERA.map(|metric| stat(metric).and_then(|s| s.rms_ci95));
            rotation.zip(translation).and_then(|(r, t)| {
                let at = |end: usize| Blocks {
                    rotation: (bound[0] / r[end]).powi(2),
                    translation: (bound[1] / t[end]).powi(2),
                };
                let [low, high] = [at(1), at(0)];
                let sound = |b: &Blocks| {
                    [b.rotation, b.translation]
                        .iter()
                        .all(|v| v.is_finite() && *v > 0.0)
                };
                (sound(&low) && sound(&high)).then_some([low, high])
            })
        }
        _ => None,
    };
    let (efficiency, bias) = match shows {
        Shows::Efficiency => (blocks(|rms, bound| (bound / rms).powi(2)), None),
        Shows::Bias => (
            None,
            blocks(|rms, bound| (rms * rms - bound * bound).max(0.0).sqrt()),
        ),
    };
    let failed_fraction = failed_trials as f64 / r.trials.max(1) as f64;
    let ratios: Vec<f64> = CAMERA
        .iter()
        .zip(best)
        .map(|(&metric, best)| match (stat(metric), best) {
            (Some(s), Some(best)) if failed_fraction < 1.0 => {
                (s.median.max(ERROR_FLOOR) / best / (1.0 - failed_fraction)).min(FAILED_CELL_RATIO)
            }
            _ => FAILED_CELL_RATIO,
        })
        .collect();
    MethodCell {
        cell: r.cell,
        failed_trials,
        first_failure,
        medians,
        rms: rms.map(|[rotation, translation]| Blocks {
            rotation,
            translation,
        }),
        efficiency,
        efficiency_ci95,
        bias,
        relative_error: geometric_mean(ratios).unwrap_or(FAILED_CELL_RATIO),
        coverage_95,
    }
}

/// The ranking of `tracks`' methods: by the number of tracks run (most first), then by score.
pub fn ranking(tracks: &[TrackScores]) -> Vec<RankRow> {
    let mut rows: Vec<RankRow> = Vec::new();
    let mut relative: Vec<Vec<f64>> = Vec::new();
    let mut counts: Vec<[usize; 2]> = Vec::new();
    for track in tracks {
        let trials: usize = track.cells.iter().map(|c| c.trials).sum();
        for m in &track.methods {
            let k = match rows.iter().position(|r| r.method == m.method) {
                Some(k) => k,
                None => {
                    rows.push(RankRow {
                        rank: 0,
                        method: m.method.clone(),
                        score: 0.0,
                        tracks: 0,
                        failure_rate: 0.0,
                    });
                    relative.push(Vec::new());
                    counts.push([0, 0]);
                    rows.len() - 1
                }
            };
            relative[k].push(m.relative_error);
            rows[k].tracks += 1;
            counts[k][0] += m.failed_trials();
            counts[k][1] += trials;
        }
    }
    for ((row, relative), [failed, trials]) in rows.iter_mut().zip(&relative).zip(&counts) {
        row.score = geometric_mean(relative.iter().copied()).unwrap_or(FAILED_CELL_RATIO);
        row.failure_rate = *failed as f64 / (*trials).max(1) as f64;
    }
    rows.sort_by(|a, b| {
        b.tracks
            .cmp(&a.tracks)
            .then(a.score.total_cmp(&b.score))
            .then(a.method.cmp(&b.method))
    });
    for (k, row) in rows.iter_mut().enumerate() {
        row.rank = k + 1;
    }
    rows
}

/// Every figure of the leaderboard `expected` that `actual` does not reproduce, each as
/// `path: expected in the leaderboard, actual rerun` (the path names tracks, methods and cells
/// by name where they have one); timings and the handeye version are not compared. Both are
/// compared as JSON read from text, so that a number goes through the same parse on each side.
pub fn differences(expected: &serde_json::Value, actual: &serde_json::Value) -> Vec<String> {
    let mut out = Vec::new();
    compare(expected, actual, "", &mut out);
    out
}

/// Keys `--verify` leaves out: facts of the machine or of the program, not results.
const NOT_COMPARED: [&str; 2] = ["median_solve_ms", "handeye_version"];

fn compare(a: &serde_json::Value, b: &serde_json::Value, path: &str, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (key, value) in x {
                if NOT_COMPARED.contains(&key.as_str()) {
                    continue;
                }
                let here = if path.is_empty() {
                    key.clone()
                } else {
                    format!("{path}.{key}")
                };
                match y.get(key) {
                    Some(other) => compare(value, other, &here, out),
                    None => out.push(format!("{here}: {value} in the leaderboard, absent rerun")),
                }
            }
            for key in y.keys().filter(|k| !x.contains_key(*k)) {
                out.push(format!(
                    "{path}.{key}: absent in the leaderboard, present rerun"
                ));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                out.push(format!(
                    "{path}: {} entries in the leaderboard, {} rerun",
                    x.len(),
                    y.len()
                ));
            }
            for (k, (u, v)) in x.iter().zip(y).enumerate() {
                compare(u, v, &format!("{path}[{}]", label(u, k)), out);
            }
        }
        _ if a != b => out.push(format!("{path}: {a} in the leaderboard, {b} rerun")),
        _ => {}
    }
}

/// An array entry's name in a difference's path: its `name`, `method` or `cell`, else its index.
fn label(value: &serde_json::Value, index: usize) -> String {
    for key in ["name", "method", "cell"] {
        if let Some(v) = value.get(key) {
            return match v.as_str() {
                Some(s) => s.to_string(),
                None => format!("{key} {v}"),
            };
        }
    }
    index.to_string()
}

#[cfg(test)]
mod tests {
    use indexmap::IndexMap;

    use super::*;
    use crate::sweep::{CellFailure, CellMethod, CellStatistics};

    /// A method's cell entry with camera medians `rot`, `trans` and RMS 1.2 times those.
    fn entry(method: &str, [rot, trans]: [f64; 2]) -> CellMethod {
        let stats = |median: f64| CellStatistics {
            median,
            median_ci95: None,
            mean: median,
            rms: Some(1.2 * median),
            rms_ci95: Some([1.1 * median, 1.3 * median]),
            p90: median,
        };
        let mut metrics = IndexMap::new();
        for metric in Metric::ALL {
            let value = match metric {
                Metric::BaseCamRot => Some(stats(rot)),
                Metric::BaseCamTrans => Some(stats(trans)),
                _ => None,
            };
            metrics.insert(metric.name(SetUp::EyeToHand).to_string(), value);
        }
        CellMethod {
            method: method.into(),
            metrics,
            uncertainty: None,
            quality: Vec::new(),
        }
    }

    fn record(methods: Vec<CellMethod>, failures: Vec<CellFailure>) -> CellRecord {
        CellRecord {
            schema_version: 1,
            cell: 0,
            values: Vec::new(),
            setup: SetUp::EyeToHand,
            trials: 10,
            pixel_sigma_px: 0.1,
            measured_pixel_error_px: None,
            cramer_rao: Some(CellBound::EyeToHand {
                base_cam_rot_deg: 1.2,
                base_cam_trans_mm: 2.4,
            }),
            cramer_rao_median: None,
            methods,
            failures,
            board_poses: None,
        }
    }

    fn scores(records: &[CellRecord], shows: Shows) -> TrackScores {
        track_scores(&TrackRun {
            name: "t",
            measures: "",
            shows,
            definition: TrackDefinition {
                sweep_sha256: String::new(),
                base_scenario_sha256: String::new(),
                definition_sha256: String::new(),
            },
            records,
            solve_ms: &BTreeMap::new(),
            not_joined: &[],
        })
    }

    /// A method that states a covariance carries its camera blocks' 95 % coverage per cell
    /// and, per track, their mean over the cells; one that states none carries none.
    #[test]
    fn the_coverage_of_a_stated_covariance_is_carried() {
        use crate::runner::{BlockCoverage, CovarianceSource, UncertaintyRecord};
        let stating = |rot: f64, trans: f64| {
            let mut e = entry("a", [1.0, 2.0]);
            let block = |coverage_95: f64| BlockCoverage {
                trials: 10,
                median_sigma: 1.0,
                coverage_68: 0.7,
                coverage_95,
                honesty: None,
            };
            e.uncertainty = Some(UncertaintyRecord {
                covariance: CovarianceSource::Stated,
                blocks: [("base_cam_rot_deg", rot), ("base_cam_trans_mm", trans)]
                    .into_iter()
                    .map(|(name, c)| (name.to_string(), block(c)))
                    .collect(),
            });
            e
        };
        let records = [
            record(vec![stating(0.9, 0.6), entry("b", [1.0, 2.0])], Vec::new()),
            record(vec![stating(1.0, 0.8), entry("b", [1.0, 2.0])], Vec::new()),
        ];
        let t = scores(&records, Shows::Efficiency);
        let a = &t.methods[0];
        let cell = a.cells[1].coverage_95.unwrap();
        assert_eq!((cell.rotation, cell.translation), (1.0, 0.8));
        let track = a.coverage_95.unwrap();
        assert!((track.rotation - 0.95).abs() < 1e-12 && (track.translation - 0.7).abs() < 1e-12);
        assert!(t.methods[1].coverage_95.is_none());
        assert!(t.methods[1].cells.iter().all(|c| c.coverage_95.is_none()));
    }

    /// At the bound, efficiency 1 and bias 0; at twice its errors, efficiency 1/4, relative
    /// error 2, and half its trials failed doubles that; a method failing every trial counts
    /// [`FAILED_CELL_RATIO`]; the ranking puts the best first.
    #[test]
    fn scores_follow_their_definitions() {
        let fail = |method: &str, failed_trials| CellFailure {
            method: method.into(),
            failed_trials,
            first_error: "x".into(),
        };
        let records = [record(
            vec![entry("a", [1.0, 2.0]), entry("b", [2.0, 4.0])],
            Vec::new(),
        )];
        let t = scores(&records, Shows::Efficiency);
        let (a, b) = (&t.methods[0], &t.methods[1]);
        let e = a.efficiency.unwrap();
        assert!((e.rotation - 1.0).abs() < 1e-12 && (e.translation - 1.0).abs() < 1e-12);
        // The RMS's interval 1.1-1.3 times the median about an RMS of 1.2: the efficiency
        // between (1.2 / 1.3)^2 and (1.2 / 1.1)^2.
        let [low, high] = a.efficiency_ci95.unwrap();
        assert!(
            (low.rotation - (1.2f64 / 1.3).powi(2)).abs() < 1e-12,
            "{low:?}"
        );
        assert!(
            (high.translation - (1.2f64 / 1.1).powi(2)).abs() < 1e-12,
            "{high:?}"
        );
        assert!(
            scores(&records, Shows::Bias).methods[0]
                .efficiency_ci95
                .is_none()
        );
        assert!((b.efficiency.unwrap().rotation - 0.25).abs() < 1e-12);
        assert!((a.relative_error - 1.0).abs() < 1e-12);
        assert!((b.relative_error - 2.0).abs() < 1e-12);
        assert!(a.bias.is_none());
        let bias = scores(&records, Shows::Bias).methods[1].bias.unwrap();
        assert!((bias.translation - (4.8f64.powi(2) - 2.4f64.powi(2)).sqrt()).abs() < 1e-12);
        assert_eq!(
            scores(&records, Shows::Bias).methods[0]
                .bias
                .unwrap()
                .rotation,
            0.0
        );

        let records = [record(
            vec![entry("a", [1.0, 2.0]), entry("b", [2.0, 4.0])],
            vec![fail("b", 5)],
        )];
        let t = scores(&records, Shows::Efficiency);
        assert!((t.methods[1].relative_error - 4.0).abs() < 1e-12);
        assert!((t.methods[1].failure_rate - 0.5).abs() < 1e-12);

        let mut none = entry("c", [1.0, 1.0]);
        for v in none.metrics.values_mut() {
            *v = None;
        }
        let records = [record(
            vec![entry("a", [1.0, 2.0]), none],
            vec![fail("c", 10)],
        )];
        let t = scores(&records, Shows::Efficiency);
        assert!((t.methods[1].relative_error - FAILED_CELL_RATIO).abs() < 1e-9);
        assert!(t.methods[1].efficiency.is_none());
        let ranked = ranking(&[t]);
        assert_eq!((ranked[0].method.as_str(), ranked[0].rank), ("a", 1));
        assert_eq!(ranked[1].failure_rate, 1.0);
    }

    /// Identical leaderboards have no differences; a changed figure is named by its path, the
    /// solve times are not compared.
    #[test]
    fn differences_name_the_figure() {
        let records = [record(
            vec![entry("a", [1.0, 2.0]), entry("b", [2.0, 4.0])],
            Vec::new(),
        )];
        let t = scores(&records, Shows::Efficiency);
        let board = Leaderboard {
            schema_version: LEADERBOARD_SCHEMA_VERSION,
            suite_version: 1,
            tier: Tier::Smoke,
            handeye_version: "0".into(),
            suite_sha256: String::new(),
            methods_filter: Vec::new(),
            joined: Vec::new(),
            ranking: ranking(std::slice::from_ref(&t)),
            tracks: vec![t],
        };
        let json = |b: &Leaderboard| serde_json::to_value(b).unwrap();
        assert!(differences(&json(&board), &json(&board)).is_empty());
        let mut other = board.clone();
        other.tracks[0].methods[1].median_solve_ms = Some(3.0);
        other.handeye_version = "1".into();
        assert!(differences(&json(&board), &json(&other)).is_empty());
        other.tracks[0].methods[1].cells[0].relative_error = 2.5;
        assert_eq!(
            differences(&json(&board), &json(&other)),
            [
                "tracks[t].methods[b].cells[cell 0].relative_error: 2.0 in the leaderboard, 2.5 rerun"
            ]
        );
    }
}
