//! The results of a run: per trial and method, per method over trials, thresholds, Table 1.

use handeye_solver::{Mat12, SetUp, SolutionSigma};
use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use crate::metric::{Metric, PerMetric};
use crate::scenario::Observer;
use crate::stats::Summary;

use super::summary::MethodSample;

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
    pub(super) fn of(d: &[f64]) -> Option<Self> {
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
    /// What looks wrong with its answer, when it solved but an inverted or swapped answer
    /// fits the stations' data far better (methods from outside handeye only; see
    /// `handeye_solver::diagnose::suspect_answer`).
    pub warning: Option<String>,
    /// Whether its equations were rank deficient (the literal `xie-peng`'s eq. 11).
    pub rank_deficient: bool,
    /// What its stated covariance says of its answer, where it stated one.
    pub uncertainty: Option<StatedUncertainty>,
    /// Solve time, milliseconds (kept out of the results files).
    pub runtime_ms: f64,
    /// The stations of its calibration set (indices into the stations it was given, lost ones
    /// left out) that carry a planted gross error (`[outliers]`), ascending.
    pub planted_stations: Vec<usize>,
    /// For a `-robust` method, the stations its station rejection left out (same indices),
    /// ascending; `None` for the others and where the rejection failed.
    pub rejected_stations: Option<Vec<usize>>,
    /// How well its calibration set determines the calibration.
    pub geometry: Option<SetGeometry>,
    /// What a user without ground truth would see of its answer; `None` when it failed.
    pub quality: Option<QualityFigures>,
}

/// The quality figures a user can compute without ground truth (`handeye_solver::quality`)
/// of one answer on its calibration set.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QualityFigures {
    /// The consistency residual: the median over the stations of the robot's and the camera's
    /// disagreement about the board (rotation at 0.5 m plus translation), millimetres.
    pub consistency_mm: Option<f64>,
    /// The RMS reprojection error of the board points, pixels per coordinate.
    pub reprojection_px: Option<f64>,
    /// The leave-one-station-out prediction error: the median over the stations of the
    /// consistency residual at each under the answer from the others, millimetres
    /// (`[evaluation] leave_one_out`).
    pub leave_one_out_mm: Option<f64>,
}

/// A quality figure a user can compute without ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QualityFigure {
    /// [`QualityFigures::consistency_mm`].
    Consistency,
    /// [`QualityFigures::reprojection_px`].
    Reprojection,
    /// [`QualityFigures::leave_one_out_mm`].
    LeaveOneOut,
    /// The positioning test on held-out stations (the metric `positioning_mm`): the robot's
    /// reported board points against the camera's, at the test stations.
    Positioning,
}

impl QualityFigure {
    /// Every figure, in the files' order.
    pub const ALL: [QualityFigure; 4] = [
        QualityFigure::Consistency,
        QualityFigure::Reprojection,
        QualityFigure::LeaveOneOut,
        QualityFigure::Positioning,
    ];

    /// The name files use (with its unit).
    pub fn name(self) -> &'static str {
        match self {
            QualityFigure::Consistency => "consistency_mm",
            QualityFigure::Reprojection => "reprojection_px",
            QualityFigure::LeaveOneOut => "leave_one_out_mm",
            QualityFigure::Positioning => "positioning_mm",
        }
    }

    /// What it is, in words.
    pub fn label(self) -> &'static str {
        match self {
            QualityFigure::Consistency => "consistency residual",
            QualityFigure::Reprojection => "reprojection RMS",
            QualityFigure::LeaveOneOut => "leave-one-station-out",
            QualityFigure::Positioning => "positioning on held-out stations",
        }
    }

    /// Its value in one trial of a method.
    pub fn of(self, trial: &MethodTrial) -> Option<f64> {
        let q = trial.quality.as_ref();
        match self {
            QualityFigure::Consistency => q?.consistency_mm,
            QualityFigure::Reprojection => q?.reprojection_px,
            QualityFigure::LeaveOneOut => q?.leave_one_out_mm,
            QualityFigure::Positioning => trial.metrics.as_ref()?[Metric::Positioning.index()],
        }
    }
}

/// How well one quality figure predicted a method's true errors over a run's trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualityTrust {
    /// The figure.
    pub figure: QualityFigure,
    /// Trials with the figure and the true errors.
    pub trials: usize,
    /// Spearman's rank correlation of the figure with the true error of the camera's rotation
    /// and of its position (1: it orders the trials as their errors do; 0: not at all).
    pub rank_correlation: [Option<f64>; 2],
    /// The median over the trials of the true error over the figure, for the camera's rotation
    /// (degrees per unit of the figure) and position (millimetres per unit): what turns the
    /// figure into an expected true error.
    pub factor: [Option<f64>; 2],
}

/// A method's stated covariance in one trial against the truth
/// (`handeye_solver::uncertainty`), per block: the four transform metrics' rotations and
/// translations ([`UNCERTAINTY_BLOCKS`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatedUncertainty {
    /// Its 1-sigma per block (the square root of each 3x3 block's trace: the RMS error it
    /// states), degrees and millimetres.
    pub sigma: SolutionSigma,
    /// The normalised estimation error squared of each block (chi-square with 3 degrees of
    /// freedom where the covariance is honest); `None` where the block is not positive definite.
    pub nees: [Option<f64>; 4],
    /// Where the covariance is the parametric bootstrap's (`[evaluation] bootstrap`) rather
    /// than the method's own, the draws it was estimated from.
    pub draws: Option<usize>,
}

impl StatedUncertainty {
    /// The probability of the smallest stated region of block `b` that holds the true error
    /// (`handeye_solver::uncertainty::region_probability` of its NEES: chi-square(3)'s for the
    /// method's own covariance, Hotelling's T-squared of its draws for a bootstrap's). Uniform
    /// on 0-1 where the covariance is honest; `None` where the block has no NEES.
    pub fn region_probability(&self, b: usize) -> Option<f64> {
        let nees = self.nees[b]?;
        Some(handeye_solver::uncertainty::region_probability(
            nees, self.draws,
        ))
    }

    /// The 1-sigma of each block, in [`UNCERTAINTY_BLOCKS`] order.
    pub fn sigmas(&self) -> [f64; 4] {
        let s = &self.sigma;
        [
            s.base_cam_rot_deg,
            s.base_cam_trans_mm,
            s.flange_target_rot_deg,
            s.flange_target_trans_mm,
        ]
    }
}

/// The blocks a stated uncertainty is reported by: the metrics of the two unknowns' rotations
/// and translations, in the order of `handeye_solver::ml_refine`'s parameters.
pub const UNCERTAINTY_BLOCKS: [Metric; 4] = [
    Metric::BaseCamRot,
    Metric::BaseCamTrans,
    Metric::FlangeTargetRot,
    Metric::FlangeTargetTrans,
];

/// How honest a method's stated covariances were over a run's trials: per block
/// ([`UNCERTAINTY_BLOCKS`]), the fraction of trials whose true error lies inside the stated
/// 68 % and 95 % regions ([`StatedUncertainty::region_probability`] at most 0.68, 0.95: the NEES
/// below the chi-square(3) quantile, or for a bootstrap's covariance Hotelling's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coverage {
    /// Per block, the trials with a NEES.
    pub trials: [usize; 4],
    /// Per block, the fractions inside the 68 % and the 95 % region.
    pub within: [[f64; 2]; 4],
    /// Per block, the median stated 1-sigma, degrees or millimetres.
    pub median_sigma: [f64; 4],
    /// Per block, the calibration curve: at each of [`CALIBRATION_LEVELS`] the fraction of
    /// trials inside the stated region of that probability (on the diagonal where honest).
    pub calibration: [[f64; CALIBRATION_LEVELS.len()]; 4],
    /// Whether the covariances were the parametric bootstrap's (`[evaluation] bootstrap`)
    /// rather than the method's own.
    pub bootstrap: bool,
}

/// The probabilities of the stated regions a calibration curve ([`Coverage::calibration`]) is
/// taken at.
pub const CALIBRATION_LEVELS: [f64; 11] = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95];

/// What a coverage says of the covariances that made it (in files: `honest`, `optimistic`,
/// `pessimistic`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Honesty {
    /// The 95 % coverage is within three binomial standard deviations of 0.95.
    Honest,
    /// Below that: the covariance is smaller than the errors (trust the answer less).
    Optimistic,
    /// Above: the covariance is larger than the errors.
    Pessimistic,
}

impl Honesty {
    /// Its name in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Honesty::Honest => "honest",
            Honesty::Optimistic => "optimistic",
            Honesty::Pessimistic => "pessimistic",
        }
    }
}

impl Coverage {
    /// The verdict on block `b`: its 95 % coverage against 0.95 within three binomial standard
    /// deviations at its trial count; `None` without trials.
    pub fn honesty(&self, b: usize) -> Option<Honesty> {
        let n = self.trials[b];
        if n == 0 {
            return None;
        }
        let band = 3.0 * (0.95 * 0.05 / n as f64).sqrt();
        let covered = self.within[b][1];
        Some(if covered < 0.95 - band {
            Honesty::Optimistic
        } else if covered > 0.95 + band {
            Honesty::Pessimistic
        } else {
            Honesty::Honest
        })
    }
}

/// Whose covariance a coverage was measured on (in files: `stated`, `bootstrap`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CovarianceSource {
    /// The method's own.
    Stated,
    /// The parametric bootstrap's (`[evaluation] bootstrap`).
    Bootstrap,
}

/// One block's coverage as `summary.json` and a sweep's cells write it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockCoverage {
    /// Trials with a NEES of the block.
    pub trials: usize,
    /// The median stated 1-sigma, degrees or millimetres (the block's unit).
    pub median_sigma: f64,
    /// Fraction of trials inside the stated 68 % region.
    pub coverage_68: f64,
    /// Fraction inside the stated 95 % region.
    pub coverage_95: f64,
    /// The verdict ([`Coverage::honesty`]); `null` without trials.
    pub honesty: Option<Honesty>,
}

/// A method's stated uncertainty over trials as files write it: whose covariance it is, and
/// per block ([`UNCERTAINTY_BLOCKS`]) by metric name its coverage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertaintyRecord {
    /// The method's own covariance or the bootstrap's.
    pub covariance: CovarianceSource,
    /// Per block, by the metric's name in the set-up (`base_cam_rot_deg`, ...).
    pub blocks: IndexMap<String, BlockCoverage>,
}

impl Coverage {
    /// The coverage as files write it, blocks named for `setup`.
    pub fn record(&self, setup: SetUp) -> UncertaintyRecord {
        UncertaintyRecord {
            covariance: if self.bootstrap {
                CovarianceSource::Bootstrap
            } else {
                CovarianceSource::Stated
            },
            blocks: UNCERTAINTY_BLOCKS
                .iter()
                .enumerate()
                .map(|(b, &m)| {
                    let block = BlockCoverage {
                        trials: self.trials[b],
                        median_sigma: self.median_sigma[b],
                        coverage_68: self.within[b][0],
                        coverage_95: self.within[b][1],
                        honesty: self.honesty(b),
                    };
                    (m.name(setup).to_string(), block)
                })
                .collect(),
        }
    }
}

/// How well a quality figure predicted a method's true camera errors, as files write it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QualityRecord {
    /// The figure's name ([`QualityFigure::name`]).
    pub figure: String,
    /// Trials with the figure and the true errors.
    pub trials: usize,
    /// Spearman's rank correlation with the camera's rotation and position errors, by metric
    /// name.
    pub rank_correlation: IndexMap<String, Option<f64>>,
    /// The median true error over the figure, by metric name.
    pub factor: IndexMap<String, Option<f64>>,
}

impl QualityTrust {
    /// The figure's trust as files write it, the camera's metrics named for `setup`.
    pub fn record(&self, setup: SetUp) -> QualityRecord {
        let camera = [Metric::BaseCamRot, Metric::BaseCamTrans].map(|m| m.name(setup).to_string());
        let by_metric = |values: [Option<f64>; 2]| {
            camera
                .iter()
                .cloned()
                .zip(values)
                .collect::<IndexMap<_, _>>()
        };
        QualityRecord {
            figure: self.figure.name().into(),
            trials: self.trials,
            rank_correlation: by_metric(self.rank_correlation),
            factor: by_metric(self.factor),
        }
    }
}

/// Observability descriptors of a calibration set (see `handeye_solver::Observability`), to
/// plot errors against degeneracy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetGeometry {
    /// Spread of the flange motions' rotation axes, degrees (0: one axis, 70.5: three
    /// orthogonal ones).
    pub rotation_axis_spread_deg: f64,
    /// Condition of the stacked translation system, 0 (unobservable) to 1 (ideal).
    pub translation_condition: f64,
}

/// With one camera, how the calibration stations' board poses from their views (PnP) fared:
/// how many were found, how many are the flipped one of the two planar solutions (the other is
/// nearer the truth: the answer's error then comes from the pose, not from the noise), and how
/// many were ambiguous (the other solution explained the view nearly as well).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardPoseCounts {
    /// Calibration stations with a board pose.
    pub stations: usize,
    /// Of them, those whose pose is the flipped solution.
    pub flipped: usize,
    /// Of them, those flagged ambiguous (`handeye_solver::pnp::PlanarPose::ambiguous`).
    pub ambiguous: usize,
}

impl std::ops::AddAssign for BoardPoseCounts {
    fn add_assign(&mut self, other: Self) {
        self.stations += other.stations;
        self.flipped += other.flipped;
        self.ambiguous += other.ambiguous;
    }
}

/// How well a `-robust` method's station rejection found the planted gross errors, over the
/// trials in which it ran.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct RejectionSummary {
    /// Trials in which the rejection ran.
    pub trials: usize,
    /// Stations with a planted gross error, over those trials.
    pub planted: usize,
    /// Stations rejected.
    pub rejected: usize,
    /// Stations rejected that were planted.
    pub rejected_planted: usize,
}

impl RejectionSummary {
    /// Counts one trial.
    pub fn add(&mut self, planted: &[usize], rejected: &[usize]) {
        self.trials += 1;
        self.planted += planted.len();
        self.rejected += rejected.len();
        self.rejected_planted += rejected
            .iter()
            .filter(|r| planted.binary_search(r).is_ok())
            .count();
    }

    /// Rejected stations that were planted, as a fraction of the rejected (`None`: none was
    /// rejected).
    pub fn precision(&self) -> Option<f64> {
        (self.rejected > 0).then(|| self.rejected_planted as f64 / self.rejected as f64)
    }

    /// Planted stations that were rejected, as a fraction of the planted (`None`: none was
    /// planted).
    pub fn recall(&self) -> Option<f64> {
        (self.planted > 0).then(|| self.rejected_planted as f64 / self.planted as f64)
    }
}

/// A calibration station set's stations and those lost: of one trial, or summed over a run's
/// trials.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StationLoss {
    /// Stations the set was to have.
    pub stations: usize,
    /// Those lost (not placed, or not observed).
    pub lost: usize,
    /// Why the first was lost (`seed station 7: no marker L found`).
    pub first: Option<String>,
}

impl StationLoss {
    /// Adds `other`'s stations and losses, keeping the first reason.
    pub fn add(&mut self, other: &StationLoss) {
        self.stations += other.stations;
        self.lost += other.lost;
        if self.first.is_none() {
            self.first.clone_from(&other.first);
        }
    }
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
    /// The calibration station sets' losses: the seed protocol's and the spread stations'
    /// (each zero where no method used the set).
    pub calibration_loss: CalibrationLoss,
    /// RMS of the observed minus true image positions per coordinate, pixels.
    pub pixel_error_px: Option<f64>,
    /// Every method.
    pub methods: Vec<MethodTrial>,
    /// The Cramer-Rao bound of this trial's spread stations (inverse Fisher information of
    /// the 12 parameters under its pixel and per-station robot noise), where they were placed.
    pub cramer_rao_covariance: Option<Box<Mat12>>,
    /// Spread and test station draws turned down because the arm or board would touch the
    /// workcell (each was drawn again).
    pub collision_redraws: usize,
    /// Mean distance of the true flange position from the reported one over the calibration
    /// stations, millimetres (with dynamics alone: the sag).
    pub flange_error_mm: Option<f64>,
    /// With one camera, how this trial's calibration stations' board poses fared; `None` with
    /// two.
    pub board_poses: Option<BoardPoseCounts>,
    /// Table 1 (kept for trial 0 only).
    pub tables: Vec<PositioningTable>,
}

/// The losses of both calibration station sets.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CalibrationLoss {
    /// The seed protocol's stations (`xie-peng`, `xie-peng-ls`).
    pub seed: StationLoss,
    /// The spread stations (every other method).
    pub spread: StationLoss,
}

impl CalibrationLoss {
    /// The loss of the set `set`.
    pub fn of(&self, set: crate::calibrator::StationSet) -> &StationLoss {
        match set {
            crate::calibrator::StationSet::Seed => &self.seed,
            crate::calibrator::StationSet::Spread => &self.spread,
        }
    }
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
    /// Its calibration stations over the trials, and those lost before it was given them.
    pub station_loss: StationLoss,
    /// Trials whose answer carried a warning ([`MethodTrial::warning`]).
    pub warned: usize,
    /// The first of those warnings.
    pub first_warning: Option<String>,
    /// Trials in which it was rank deficient.
    pub rank_deficient_trials: usize,
    /// For a `-robust` method, how its station rejection did.
    pub rejection: Option<RejectionSummary>,
    /// Per metric: the summary over the trials that have it.
    pub metrics: PerMetric<Option<Summary>>,
    /// How honest its stated covariances were, where it stated one.
    pub coverage: Option<Coverage>,
    /// How well each quality figure predicted its true errors ([`QualityFigure::ALL`] order,
    /// those some trial had).
    pub quality: Vec<QualityTrust>,
}

impl MethodSummary {
    /// `NAME: k of n trials failed: <the first reason>`, where some trial failed; `warning:
    /// NAME failed every trial (n of n): <the first reason>` where no trial solved.
    pub fn failure_line(&self) -> Option<String> {
        self.first_failure.as_ref().map(|f| {
            let trials = self.solved + self.failed;
            if self.failed_every_trial() {
                format!(
                    "warning: {} failed every trial ({trials} of {trials}): {f}",
                    self.method
                )
            } else {
                format!(
                    "{}: {} of {trials} trials failed: {f}",
                    self.method, self.failed
                )
            }
        })
    }

    /// Whether the method ran trials and solved none of them.
    pub fn failed_every_trial(&self) -> bool {
        self.solved == 0 && self.failed > 0
    }

    /// `warning: NAME: the answer looks wrong in k of n trials: <the first warning>`, where
    /// some answer carried one.
    pub fn warning_line(&self) -> Option<String> {
        self.first_warning.as_ref().map(|w| {
            format!(
                "warning: {}: the answer looks wrong in {} of {} trials: {w}",
                self.method,
                self.warned,
                self.solved + self.failed
            )
        })
    }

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
    /// The rendered observer's external detector (`detector`), by name; `None`: handeye's own
    /// detectors, or the analytic observer.
    pub detector: Option<String>,
    /// Where the camera is: the metrics and the bound are named for this set-up's unknowns
    /// ([`crate::metric::Metric::name`]).
    pub setup: SetUp,
    /// Master seed.
    pub seed: u64,
    /// Cameras that saw the board (`[rig] cameras`): 2, or 1 for the rig's left camera alone.
    pub cameras: u32,
    /// With one camera, [`TrialResult::board_poses`] summed over the trials; `None` with two.
    pub board_poses: Option<BoardPoseCounts>,
    /// Trials run.
    pub trials: usize,
    /// Pixel sigma of the analytic observer, or the noise table's prediction for the rendered
    /// one, pixels.
    pub pixel_sigma_px: f64,
    /// Observed minus true image positions over all trials, per coordinate RMS, pixels.
    pub measured_pixel_error_px: Option<f64>,
    /// Stations of the seed protocol, and of the spread set.
    pub stations: (usize, usize),
    /// Whether the spread set is planned (`[protocol] stations = "planned"`: the same stations
    /// in every trial) rather than drawn at random in each trial.
    pub planned: bool,
    /// Spread and test station draws turned down for collisions with the workcell, over all
    /// trials.
    pub collision_redraws: usize,
    /// Mean over trials of [`TrialResult::flange_error_mm`], millimetres.
    pub flange_error_mm: Option<f64>,
    /// Whether the stations settled under gravity (`[robot.dynamics]`).
    pub dynamics: bool,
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
    /// The graphics adapter that rendered the trials, in words (`None` when nothing was
    /// rendered): a fact of the machine, like the timings, since another driver rasterises
    /// slightly different pixels.
    pub adapter: Option<String>,
}

impl RunResult {
    /// Whether every threshold held.
    pub fn passed(&self) -> bool {
        self.thresholds.iter().all(|t| t.passed)
    }
}
