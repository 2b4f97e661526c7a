//! Outlier-robust calibration from poses: least median of squares over random minimal station
//! sets, then the method on the inliers. Real data has bad detections and mis-paired frames; one
//! gross outlier must not wreck the result.
//!
//! A station `i` is consistent with a hypothesis `(X = flange_from_target, Y = base_from_cam)`
//! when `base_from_flange_i X = Y cam_from_target_i`; its residual is the rotation angle between
//! the two sides times a lever (`RobustOptions::lever_m`) plus the distance between their
//! origins, metres. The hypothesis with the smallest median residual wins (robust to just under
//! half the stations being outliers); stations whose residual exceeds
//! `RobustOptions::cutoff` robust standard deviations are rejected and the method is rerun on
//! the rest.

use crate::{
    HandEyeError, HandEyeSolution, HandEyeTransforms, Method, PosePair, Result, SolveOptions,
};

/// Settings of [`calibrate_robust`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustOptions {
    /// Random minimal sets tried. Default: 300.
    pub samples: usize,
    /// Stations per minimal set. Default: 4.
    pub subset: usize,
    /// Length that converts a rotation residual to metres. Default: 0.5 m.
    pub lever_m: f64,
    /// Rejection threshold in robust standard deviations of the winning hypothesis. Default: 3.
    pub cutoff: f64,
    /// Seed of the subset sampler (results are deterministic). Default: 1.
    pub seed: u64,
}

impl Default for RobustOptions {
    fn default() -> Self {
        Self {
            samples: 300,
            subset: 4,
            lever_m: 0.5,
            cutoff: 3.0,
            seed: 1,
        }
    }
}

/// A robust solution and the stations it left out.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSolution {
    /// The method's solution on the inliers.
    pub solution: HandEyeSolution,
    /// Indices of the rejected stations, ascending.
    pub rejected: Vec<usize>,
    /// Every station's residual under the final solution, metres (see the module docs).
    pub residuals_m: Vec<f64>,
}

/// The stations a least-median-of-squares fit rejects ([`reject_outliers`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    /// Indices of the rejected stations, ascending.
    pub rejected: Vec<usize>,
    /// The winning fit of a minimal set.
    pub hypothesis: HandEyeTransforms,
    /// Every station's residual under `hypothesis`, metres (see the module docs).
    pub residuals_m: Vec<f64>,
}

/// SplitMix64: a small, well-mixed generator for choosing subsets deterministically.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// `k` distinct indices below `n` (partial Fisher-Yates).
    fn subset(&mut self, n: usize, k: usize) -> Vec<usize> {
        let mut all: Vec<usize> = (0..n).collect();
        for i in 0..k.min(n) {
            let j = i + (self.next() % (n - i) as u64) as usize;
            all.swap(i, j);
        }
        all.truncate(k.min(n));
        all.sort_unstable();
        all
    }
}

/// Residual of each station under `t`, metres.
pub fn station_residuals(pairs: &[PosePair], t: &HandEyeTransforms, lever_m: f64) -> Vec<f64> {
    pairs
        .iter()
        .map(|p| {
            let a = p.base_from_flange * t.flange_from_target;
            let b = t.base_from_cam * p.cam_from_target;
            a.rotation.angle_to(&b.rotation) * lever_m
                + (a.translation.vector - b.translation.vector).norm()
        })
        .collect()
}

/// The median of `values` (the upper one of an even count); `None` when empty.
pub(crate) fn median(values: &[f64]) -> Option<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied()
}

/// The stations a least-median-of-squares fit of `method` (one that works on poses) rejects:
/// the fit over `options.samples` random sets of `options.subset` stations with the smallest
/// median residual, and every station beyond `options.cutoff` robust sigmas of it. The method
/// that is then run on the rest need not be `method`: the harness rejects this way for methods
/// that need board points or run outside this crate.
pub fn reject_outliers(
    method: Method,
    pairs: &[PosePair],
    solve: &SolveOptions,
    options: &RobustOptions,
) -> Result<Rejection> {
    let n = pairs.len();
    let need = options.subset.max(3);
    if n < need + 1 {
        return Err(HandEyeError::TooFewStations {
            what: "stations for robust estimation",
            got: n,
            need: need + 1,
        });
    }
    let mut rng = SplitMix(options.seed);
    let mut best: Option<(f64, HandEyeTransforms)> = None;
    for _ in 0..options.samples {
        let subset: Vec<PosePair> = rng.subset(n, need).into_iter().map(|i| pairs[i]).collect();
        let Ok(hypothesis) = crate::calibrate_from_poses(method, &subset, solve) else {
            continue;
        };
        let t = hypothesis.transforms;
        // `pairs` is not empty (checked above): every score is a number.
        let score = median(&station_residuals(pairs, &t, options.lever_m)).unwrap_or(f64::INFINITY);
        if best.as_ref().is_none_or(|(s, _)| score < *s) {
            best = Some((score, t));
        }
    }
    let Some((_, hypothesis)) = best else {
        return Err(HandEyeError::Degenerate {
            reason: format!(
                "{method}: no minimal set of {need} stations out of {} could be solved",
                options.samples
            ),
        });
    };
    // Rousseeuw's robust scale of the least-median-of-squares fit.
    let residuals_m = station_residuals(pairs, &hypothesis, options.lever_m);
    let scale =
        1.4826 * (1.0 + 5.0 / (n - need).max(1) as f64) * median(&residuals_m).unwrap_or(0.0);
    let rejected = residuals_m
        .iter()
        .enumerate()
        .filter_map(|(i, r)| (!(*r <= options.cutoff * scale.max(1e-12))).then_some(i))
        .collect();
    Ok(Rejection {
        rejected,
        hypothesis,
        residuals_m,
    })
}

/// Calibrates with `method` (one that works on poses) robustly: the stations
/// [`reject_outliers`] rejects left out, and the method on the rest.
///
/// # Example
/// ```
/// use handeye_solver::{Method, RobustOptions, SolveOptions, calibrate_robust};
/// use handeye_solver::reference::ReferenceSetup;
/// use nalgebra::{Translation3, Vector3};
///
/// // Twelve exact stations, one of which the robot reports 5 cm off.
/// let setup = ReferenceSetup::spread(12);
/// let mut pairs = setup.exact_pose_pairs();
/// pairs[3].base_from_flange = Translation3::from(Vector3::new(0.05, 0.0, 0.0))
///     * pairs[3].base_from_flange;
/// let robust = calibrate_robust(
///     Method::TsaiLenz,
///     &pairs,
///     &SolveOptions::default(),
///     &RobustOptions::default(),
/// )?;
/// assert_eq!(robust.rejected, vec![3]);
/// let err = robust.solution.errors_against(&setup.truth);
/// assert!(err.base_cam_rot_deg < 1e-9 && err.base_cam_trans_mm < 1e-6, "{err:?}");
/// # Ok::<(), handeye_solver::HandEyeError>(())
/// ```
pub fn calibrate_robust(
    method: Method,
    pairs: &[PosePair],
    solve: &SolveOptions,
    options: &RobustOptions,
) -> Result<RobustSolution> {
    let rejected = reject_outliers(method, pairs, solve, options)?.rejected;
    let inliers: Vec<PosePair> = pairs
        .iter()
        .enumerate()
        .filter_map(|(i, p)| rejected.binary_search(&i).is_err().then_some(*p))
        .collect();
    let solution = crate::calibrate_from_poses(method, &inliers, solve)?;
    let residuals_m = station_residuals(pairs, &solution.transforms, options.lever_m);
    Ok(RobustSolution {
        solution,
        rejected,
        residuals_m,
    })
}
