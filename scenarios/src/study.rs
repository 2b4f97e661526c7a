//! The pixel-noise study: every method on the same stations of the seed's reference rig, at a
//! list of pixel noise levels, with the analytic observer (exact robot), against the
//! Cramer-Rao bound.

use handeye_sim::analytic::PixelNoise;
use handeye_solver::reference::ReferenceSetup;
use handeye_solver::refine::SolutionSigma;
use handeye_solver::{HandEyeError, Method, PoseErrors, SolveOptions, calibrate};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::stats::Summary;

/// A study that cannot run as configured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// A setting is out of range.
    #[error("invalid study setting `{key}`: {reason}")]
    Invalid {
        /// The setting.
        key: &'static str,
        /// What was expected.
        reason: String,
    },
    /// The set-up itself cannot be observed or bounded.
    #[error("the set-up is unusable: {0}")]
    Setup(#[from] HandEyeError),
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct PixelNoiseStudy {
    /// Name used in reports and output folders.
    pub name: String,
    /// Master seed; trial `t` at noise level `k` draws from stream `k * 2^32 + t` of a ChaCha8
    /// generator seeded with it.
    pub seed: u64,
    /// Trials per noise level.
    pub trials: usize,
    /// Pixel noise levels, 1 sigma per image coordinate, pixels.
    pub pixel_sigmas_px: Vec<f64>,
    /// Methods to compare, all on the same stations and observations.
    pub methods: Vec<Method>,
    /// The set-up (rig, board, truth, stations).
    pub setup: ReferenceSetup,
    /// Solver settings; the literal `xie-peng` always runs with its minimum-norm option so the
    /// report can show what it does (its rank-deficiency flag is recorded).
    pub options: SolveOptions,
}

impl PixelNoiseStudy {
    /// The demo: the seed's 13-station reference protocol, 0.05 to 1 px, every method.
    pub fn demo(trials: usize) -> Self {
        Self {
            name: "reference-rig-pixel-noise".into(),
            seed: 2018,
            trials,
            pixel_sigmas_px: vec![0.05, 0.1, 0.2, 0.5, 1.0],
            methods: Method::ALL.to_vec(),
            setup: ReferenceSetup::seed_protocol(),
            options: SolveOptions::default(),
        }
    }
}

/// One method's outcome in one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialOutcome {
    /// Index into the study's noise levels.
    pub sigma_index: usize,
    /// Trial number within the noise level.
    pub trial: usize,
    /// The method.
    pub method: Method,
    /// Errors against the truth, or the method's error message.
    pub result: Result<PoseErrors, String>,
    /// Whether the method's equations were rank deficient (the literal `xie-peng`'s eq. 11).
    pub rank_deficient: bool,
}

/// Summary of one method at one noise level.
#[derive(Debug, Clone, PartialEq)]
pub struct CellSummary {
    /// The method.
    pub method: Method,
    /// Pixel noise, pixels.
    pub pixel_sigma_px: f64,
    /// Trials the method solved.
    pub solved: usize,
    /// Trials it failed, with the first failure's message.
    pub failed: usize,
    /// First failure message, if any.
    pub first_failure: Option<String>,
    /// Whether any trial was rank deficient.
    pub rank_deficient: bool,
    /// Rotation error of `base_from_cam`, degrees.
    pub base_cam_rot_deg: Option<Summary>,
    /// Translation error of `base_from_cam`, millimetres.
    pub base_cam_trans_mm: Option<Summary>,
}

/// Everything a study produced.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyResult {
    /// The study that ran.
    pub study: PixelNoiseStudy,
    /// Every trial outcome, ordered by noise level, trial, then method.
    pub outcomes: Vec<TrialOutcome>,
    /// Summaries ordered by noise level, then method.
    pub cells: Vec<CellSummary>,
    /// The Cramer-Rao bound at each noise level.
    pub bounds: Vec<SolutionSigma>,
}

fn trial(
    study: &PixelNoiseStudy,
    exact: &handeye_solver::CalibrationData,
    k: usize,
    t: usize,
) -> Vec<TrialOutcome> {
    let mut rng = ChaCha8Rng::seed_from_u64(study.seed);
    rng.set_stream(((k as u64) << 32) | t as u64);
    let noise = PixelNoise::new(study.pixel_sigmas_px[k]).expect("validated before running");
    let data = noise.apply(exact, &mut rng);
    study
        .methods
        .iter()
        .map(|&method| {
            let mut options = study.options;
            if method == Method::XiePeng {
                options.seed.allow_min_norm = true;
            }
            let solution = calibrate(method, &data, &options);
            // The literal method's eq. (11) condition says whether it ran rank deficient.
            let rank_deficient = solution.as_ref().is_ok_and(|s| {
                s.conditions.iter().any(|c| {
                    c.step == handeye_solver::seed::EQ11_STEP
                        && c.relative_min_singular_value < options.seed.rank_tol
                })
            });
            let result = solution
                .map(|s| s.errors_against(&study.setup.truth))
                .map_err(|e| e.to_string());
            TrialOutcome {
                sigma_index: k,
                trial: t,
                method,
                result,
                rank_deficient,
            }
        })
        .collect()
}

/// Runs the study on the current rayon pool, calling `progress` once per finished trial.
/// The result does not depend on the number of threads.
pub fn run(
    study: &PixelNoiseStudy,
    progress: &(dyn Fn() + Sync),
) -> Result<StudyResult, StudyError> {
    if study.trials == 0 {
        return Err(StudyError::Invalid {
            key: "trials",
            reason: "must be at least 1".into(),
        });
    }
    if study.methods.is_empty() {
        return Err(StudyError::Invalid {
            key: "methods",
            reason: "name at least one method".into(),
        });
    }
    for &s in &study.pixel_sigmas_px {
        if !(s > 0.0 && s.is_finite()) {
            return Err(StudyError::Invalid {
                key: "pixel_sigmas_px",
                reason: format!("each sigma must be a positive number of pixels, got {s}"),
            });
        }
    }
    let exact = study.setup.observe_exact()?;
    let bounds = study
        .pixel_sigmas_px
        .iter()
        .map(|&s| study.setup.cramer_rao_bound(s, None).map(|b| b.sigma))
        .collect::<Result<Vec<_>, _>>()?;
    let jobs: Vec<(usize, usize)> = (0..study.pixel_sigmas_px.len())
        .flat_map(|k| (0..study.trials).map(move |t| (k, t)))
        .collect();
    let outcomes: Vec<TrialOutcome> = jobs
        .par_iter()
        .map(|&(k, t)| {
            let out = trial(study, &exact, k, t);
            progress();
            out
        })
        .collect::<Vec<_>>()
        .into_iter()
        .flatten()
        .collect();
    let mut cells = Vec::new();
    for (k, &sigma) in study.pixel_sigmas_px.iter().enumerate() {
        for &method in &study.methods {
            let mine: Vec<&TrialOutcome> = outcomes
                .iter()
                .filter(|o| o.sigma_index == k && o.method == method)
                .collect();
            let ok: Vec<&PoseErrors> = mine.iter().filter_map(|o| o.result.as_ref().ok()).collect();
            let rot: Vec<f64> = ok.iter().map(|e| e.base_cam_rot_deg).collect();
            let trans: Vec<f64> = ok.iter().map(|e| e.base_cam_trans_mm).collect();
            cells.push(CellSummary {
                method,
                pixel_sigma_px: sigma,
                solved: ok.len(),
                failed: mine.len() - ok.len(),
                first_failure: mine.iter().find_map(|o| o.result.as_ref().err().cloned()),
                rank_deficient: mine.iter().any(|o| o.rank_deficient),
                base_cam_rot_deg: Summary::of(&rot),
                base_cam_trans_mm: Summary::of(&trans),
            });
        }
    }
    Ok(StudyResult {
        study: study.clone(),
        outcomes,
        cells,
        bounds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> PixelNoiseStudy {
        PixelNoiseStudy {
            pixel_sigmas_px: vec![0.1, 0.5],
            methods: vec![
                Method::XiePeng,
                Method::XiePengLs,
                Method::TsaiLenz,
                Method::MlRefine,
            ],
            ..PixelNoiseStudy::demo(6)
        }
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let study = small();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| run(&study, &|| {})).unwrap();
        let b = two.install(|| run(&study, &|| {})).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn literal_method_is_flagged_and_ml_is_best() {
        let result = run(&small(), &|| {}).unwrap();
        let cell = |m: Method, k: usize| {
            result
                .cells
                .iter()
                .filter(|c| c.method == m)
                .nth(k)
                .unwrap()
                .clone()
        };
        assert!(cell(Method::XiePeng, 0).rank_deficient);
        let ml = cell(Method::MlRefine, 1).base_cam_rot_deg.unwrap().median;
        let tsai = cell(Method::TsaiLenz, 1).base_cam_rot_deg.unwrap().median;
        assert!(ml < tsai, "ml {ml} tsai {tsai}");
        assert_eq!(cell(Method::MlRefine, 1).solved, 6);
    }

    #[test]
    fn bad_settings_are_named() {
        let mut s = small();
        s.pixel_sigmas_px.push(-1.0);
        let err = run(&s, &|| {}).unwrap_err();
        assert!(
            matches!(
                err,
                StudyError::Invalid {
                    key: "pixel_sigmas_px",
                    ..
                }
            ),
            "{err}"
        );
    }
}
