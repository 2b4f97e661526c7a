//! What a run keeps of its trials while it runs, and the summaries, thresholds and plot
//! samples made of it at the end.

use crate::metric::{Metric, PerMetric};
use crate::stats::{Summary, median};
use handeye_solver::{Mat12, SolutionSigma};

use super::*;

impl Experiment {
    pub(super) fn summarise(&self, kept: KeptValues, table1: Vec<PositioningTable>) -> RunResult {
        let f = &self.scenario.file;
        let summaries: Vec<MethodSummary> = self
            .scenario
            .methods
            .iter()
            .zip(&kept.methods)
            .map(|(&m, k)| MethodSummary {
                method: self.method_name(m),
                solved: k.solved,
                failed: k.failed,
                first_failure: k.first_failure.clone(),
                station_loss: kept
                    .calibration_loss
                    .of(self.entry(m.method).method.stations())
                    .clone(),
                warned: k.warned,
                first_warning: k.first_warning.clone(),
                rank_deficient_trials: k.rank_deficient,
                rejection: m.robust.then_some(k.rejection),
                metrics: Metric::ALL.map(|metric| Summary::of(&k.values[metric.index()])),
                coverage: k.coverage(),
                quality: k.quality_trust(),
            })
            .collect();
        let mut thresholds = Vec::new();
        for (name, limits) in &f.thresholds {
            let Some(summary) = summaries.iter().find(|s| &s.method == name) else {
                continue;
            };
            for (metric, limit) in limits.checked(f.setup).into_iter().flatten() {
                let found = summary.metric(metric);
                for (statistic, bound) in limit {
                    let value = found.map(|s| statistic.of(s));
                    thresholds.push(ThresholdCheck {
                        method: name.clone(),
                        metric: metric.name(f.setup).into(),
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
        // The bound of the trials' station sets together: the mean of their covariances, whose
        // RMS is the RMS over trials an efficient estimator reaches.
        let bound = (kept.bound_trials > 0).then(|| kept.bound_sum / kept.bound_trials as f64);
        let measured_pixel_error_px = (kept.pixel_error_trials > 0)
            .then(|| (kept.pixel_error_square_sum / kept.pixel_error_trials as f64).sqrt());
        RunResult {
            name: f.name.clone(),
            description: f.description.clone(),
            observer: self.plan.observer,
            detector: self.plan.detector.as_ref().map(|d| d.spec.name.clone()),
            setup: f.setup,
            seed: f.seed,
            cameras: f.rig.cameras(),
            board_poses: kept.board_poses,
            trials: self.trials,
            pixel_sigma_px: self.plan.pixel_sigma_px,
            measured_pixel_error_px,
            stations: (self.plan.seed.joints.len(), self.plan.spread_count),
            planned: self.plan.planned.is_some(),
            collision_redraws: kept.collision_redraws,
            dynamics: self.setup.dynamics.is_some(),
            flange_error_mm: (kept.flange_error_trials > 0)
                .then(|| kept.flange_error_sum_mm / kept.flange_error_trials as f64),
            cramer_rao: bound.as_ref().map(SolutionSigma::from_covariance),
            cramer_rao_median: bound.as_ref().map(crate::bound::implied_median),
            summaries,
            thresholds,
            table1,
            samples: kept.methods.iter().map(MethodValues::sample).collect(),
            adapter: None,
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
    /// Trials whose answer carried a warning.
    warned: usize,
    /// The first of those warnings.
    first_warning: Option<String>,
    /// Trials flagged rank deficient.
    rank_deficient: usize,
    /// The station rejection's counts (`-robust` methods).
    rejection: RejectionSummary,
    /// Per uncertainty block, the stated region's probability at the true error
    /// ([`StatedUncertainty::region_probability`]) and the stated 1-sigma of the trials that
    /// stated one.
    region: [Vec<f64>; 4],
    sigma: [Vec<f64>; 4],
    /// Whether those covariances were the bootstrap's.
    bootstrap: bool,
    /// Per quality figure ([`QualityFigure::ALL`]), each trial's (figure, camera rotation
    /// error, camera translation error).
    quality: [Vec<[f64; 3]>; 4],
}

impl MethodValues {
    /// The coverage of the stated covariances; `None` where no trial stated one.
    fn coverage(&self) -> Option<Coverage> {
        if self.sigma.iter().all(Vec::is_empty) {
            return None;
        }
        let fraction = |p: &[f64], level: f64| {
            p.iter().filter(|&&p| p <= level).count() as f64 / p.len().max(1) as f64
        };
        Some(Coverage {
            trials: self.region.each_ref().map(Vec::len),
            within: self
                .region
                .each_ref()
                .map(|p| [fraction(p, 0.68), fraction(p, 0.95)]),
            median_sigma: self.sigma.each_ref().map(|s| median(s).unwrap_or(0.0)),
            calibration: self
                .region
                .each_ref()
                .map(|p| CALIBRATION_LEVELS.map(|level| fraction(p, level))),
            bootstrap: self.bootstrap,
        })
    }

    /// How well each quality figure ordered and scaled the true errors of the camera.
    fn quality_trust(&self) -> Vec<QualityTrust> {
        QualityFigure::ALL
            .iter()
            .zip(&self.quality)
            .filter(|(_, values)| !values.is_empty())
            .map(|(&figure, values)| {
                let block = |k: usize| {
                    let pairs: Vec<(f64, f64)> = values.iter().map(|v| (v[0], v[k])).collect();
                    let ratios: Vec<f64> = values
                        .iter()
                        .filter(|v| v[0] > 0.0)
                        .map(|v| v[k] / v[0])
                        .collect();
                    (crate::stats::spearman(&pairs), median(&ratios))
                };
                let (rot, trans) = (block(1), block(2));
                QualityTrust {
                    figure,
                    trials: values.len(),
                    rank_correlation: [rot.0, trans.0],
                    factor: [rot.1, trans.1],
                }
            })
            .collect()
    }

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
pub(super) struct KeptValues {
    methods: Vec<MethodValues>,
    /// Sum of the trials' Cramer-Rao covariances, and how many trials had one.
    bound_sum: Mat12,
    bound_trials: usize,
    collision_redraws: usize,
    flange_error_sum_mm: f64,
    flange_error_trials: usize,
    pixel_error_square_sum: f64,
    pixel_error_trials: usize,
    board_poses: Option<BoardPoseCounts>,
    calibration_loss: CalibrationLoss,
}

impl KeptValues {
    /// Room for `trials` trials of `methods` methods, reserved up front (no growth slack).
    pub(super) fn new(methods: usize, trials: usize) -> Self {
        let method = || MethodValues {
            values: std::array::from_fn(|_| Vec::with_capacity(trials)),
            solve_ms: Vec::with_capacity(trials),
            ..MethodValues::default()
        };
        Self {
            methods: (0..methods).map(|_| method()).collect(),
            bound_sum: Mat12::zeros(),
            bound_trials: 0,
            collision_redraws: 0,
            flange_error_sum_mm: 0.0,
            flange_error_trials: 0,
            pixel_error_square_sum: 0.0,
            pixel_error_trials: 0,
            board_poses: None,
            calibration_loss: CalibrationLoss::default(),
        }
    }

    pub(super) fn add(&mut self, trial: &TrialResult) {
        self.collision_redraws += trial.collision_redraws;
        self.calibration_loss.seed.add(&trial.calibration_loss.seed);
        self.calibration_loss
            .spread
            .add(&trial.calibration_loss.spread);
        if let Some(counts) = trial.board_poses {
            *self
                .board_poses
                .get_or_insert_with(BoardPoseCounts::default) += counts;
        }
        if let Some(e) = trial.flange_error_mm {
            self.flange_error_sum_mm += e;
            self.flange_error_trials += 1;
        }
        if let Some(c) = &trial.cramer_rao_covariance {
            self.bound_sum += **c;
            self.bound_trials += 1;
        }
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
            if let Some(warning) = &m.warning {
                kept.warned += 1;
                kept.first_warning.get_or_insert_with(|| warning.clone());
            }
            kept.rank_deficient += usize::from(m.rank_deficient);
            if let Some(rejected) = &m.rejected_stations {
                kept.rejection.add(&m.planted_stations, rejected);
            }
            if let Some(values) = &m.metrics {
                for (list, v) in kept.values.iter_mut().zip(values) {
                    list.extend(*v);
                }
            }
            if let Some(errors) = &m.metrics {
                let camera = [Metric::BaseCamRot, Metric::BaseCamTrans].map(|x| errors[x.index()]);
                if let [Some(rot), Some(trans)] = camera {
                    for (kept, figure) in kept.quality.iter_mut().zip(QualityFigure::ALL) {
                        kept.extend(figure.of(m).map(|f| [f, rot, trans]));
                    }
                }
            }
            if let Some(u) = &m.uncertainty {
                kept.bootstrap |= u.draws.is_some();
                for (b, sigma) in u.sigmas().into_iter().enumerate() {
                    kept.sigma[b].push(sigma);
                    kept.region[b].extend(u.region_probability(b));
                }
            }
        }
    }
}
