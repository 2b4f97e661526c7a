//! An answer's uncertainty from the data's own scatter, for pose data without ground truth
//! (`handeye calibrate`). The stations' residual poses under the answer estimate the noise (a
//! 6 x 6 covariance of each station's mismatch in the target frame, corrected for the 12
//! fitted parameters); a parametric bootstrap then draws data sets from that model around the
//! answer, solves each with the method, and takes the mean squared error of their answers about
//! it (the spread plus any bias the method has under that noise) as the answer's covariance.
//! Its 95 % bound is a bootstrap-t: each draw's error size over the noise scale its own
//! residuals show, whose 95 % quantile the data's noise scale multiplies, so that a noise level
//! estimated from few stations widens the bound as much as it should (at 4 stations as at 20,
//! `scripts/bound-coverage`).
//! Which stream the scatter came from, the robot's or the camera's, the residuals cannot tell;
//! the draws put half of it on each (the methods respond to the two differently).
//!
//! Everything is in the eye-to-hand form: `pairs` obey `T_base_ee_i X = Y T_cam_target_i`.

use nalgebra::{Matrix6, SVector, SymmetricEigen, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::uncertainty::parameter_error;
use crate::{
    HandEyeError, HandEyeTransforms, Mat12, Method, Pose, PosePair, Result, SolutionSigma,
    SolveOptions, calibrate_from_poses,
};

/// Fewest bootstrap draws (as the scenarios' bootstrap): fewer give a covariance too noisy to
/// state.
pub const MIN_DRAWS: usize = 20;

/// A draw whose error in some block is over this many times the draws' median error there broke
/// down (a flipped or degenerate answer) and is counted apart.
pub const BREAKDOWN_FACTOR: f64 = 10.0;

/// The noise the stations' residuals show under an answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidualNoise {
    /// Covariance of a station's mismatch `(Y T_cam_target_i)^-1 T_base_ee_i X` as a rotation
    /// vector (radians) then a translation (metres), in the target frame, scaled by `6N /
    /// (6N - 12)` for the fitted parameters.
    pub covariance: Matrix6<f64>,
    /// Stations it was estimated from.
    pub stations: usize,
}

impl ResidualNoise {
    /// The per-axis 1-sigma of the mismatch's rotation, radians (the root of the mean of the
    /// rotation block's diagonal).
    pub fn rotation_sigma_rad(&self) -> f64 {
        (self.covariance.fixed_view::<3, 3>(0, 0).trace() / 3.0).sqrt()
    }

    /// The per-axis 1-sigma of the mismatch's translation, metres.
    pub fn translation_sigma_m(&self) -> f64 {
        (self.covariance.fixed_view::<3, 3>(3, 3).trace() / 3.0).sqrt()
    }

    /// The traces of the rotation (radians squared) and translation (metres squared) blocks of
    /// the covariance: the noise's size, which a bootstrap draw's error is studentized by.
    fn traces(&self) -> [f64; 2] {
        [
            self.covariance.fixed_view::<3, 3>(0, 0).trace(),
            self.covariance.fixed_view::<3, 3>(3, 3).trace(),
        ]
    }
}

/// A station's mismatch under `answer`: the pose `(Y T_cam_target)^-1 T_base_ee X` as
/// (rotation vector, translation), target frame.
fn mismatch(pair: &PosePair, answer: &HandEyeTransforms) -> SVector<f64, 6> {
    let m = (answer.base_from_cam * pair.cam_from_target).inverse()
        * pair.base_from_flange
        * answer.flange_from_target;
    let mut v = SVector::<f64, 6>::zeros();
    v.fixed_rows_mut::<3>(0)
        .copy_from(&m.rotation.scaled_axis());
    v.fixed_rows_mut::<3>(3).copy_from(&m.translation.vector);
    v
}

/// The noise of `pairs` as their mismatches under `answer` show it; fails with fewer than 3
/// stations (the 12 parameters leave no scatter to estimate) or non-finite data.
pub fn residual_noise(pairs: &[PosePair], answer: &HandEyeTransforms) -> Result<ResidualNoise> {
    let n = pairs.len();
    if n < 3 {
        return Err(HandEyeError::TooFewStations {
            what: "stations to estimate the noise from",
            got: n,
            need: 3,
        });
    }
    let sum: Matrix6<f64> = pairs
        .iter()
        .map(|p| {
            let v = mismatch(p, answer);
            v * v.transpose()
        })
        .sum();
    let dof = (6 * n) as f64 / (6 * n - 12) as f64;
    let covariance = sum / n as f64 * dof;
    if !covariance.iter().all(|x| x.is_finite()) {
        return Err(HandEyeError::NonFinite {
            what: "the stations' residuals under the answer".into(),
        });
    }
    Ok(ResidualNoise {
        covariance,
        stations: n,
    })
}

/// The data's noise: [`residual_noise`] under whichever of `answers` fits `pairs` best (the
/// smallest mismatch variance, the rotation's taken at [`crate::quality::CONSISTENCY_LEVER_M`]).
/// A poor answer's own residuals hold its error besides the noise, so every method's
/// uncertainty is drawn from the best fit's noise. Fails without an answer.
pub fn data_noise(pairs: &[PosePair], answers: &[HandEyeTransforms]) -> Result<ResidualNoise> {
    let lever = crate::quality::CONSISTENCY_LEVER_M;
    let size = |n: &ResidualNoise| {
        n.covariance.fixed_view::<3, 3>(3, 3).trace()
            + lever * lever * n.covariance.fixed_view::<3, 3>(0, 0).trace()
    };
    let mut best: Option<ResidualNoise> = None;
    for answer in answers {
        let noise = residual_noise(pairs, answer)?;
        if best.as_ref().is_none_or(|b| size(&noise) < size(b)) {
            best = Some(noise);
        }
    }
    best.ok_or(HandEyeError::MissingInput {
        method: "data_noise",
        needs: "an answer to measure the residuals under",
    })
}

/// An answer's uncertainty from the data's scatter.
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterUncertainty {
    /// The noise model the draws came from.
    pub noise: ResidualNoise,
    /// The mean squared error of the draws' answers about the answer, in
    /// [`crate::ml_refine`]'s 12 parameters.
    pub covariance: Mat12,
    /// Its 1-sigma per block (degrees, millimetres).
    pub sigma: SolutionSigma,
    /// The 95 % quantile of each block's error size (rotation angle, degrees; translation
    /// distance, millimetres), a bootstrap-t: the draws' error sizes, each divided by the noise
    /// scale its own residuals show, give the quantile that the data's own noise scale
    /// multiplies. So the bound carries the uncertainty of a noise level estimated from few
    /// residuals, and it is the error's quantile, not the radius of a ball around its
    /// ellipsoid.
    pub bound_95: SolutionSigma,
    /// Draws the method solved and that went into the covariance (of those asked).
    pub solved: usize,
    /// Draws whose answer broke down (an error over [`BREAKDOWN_FACTOR`] times the draws'
    /// median in some block), left out of the covariance: where there are any, the method is
    /// unstable on data like these.
    pub broke_down: usize,
}

/// Stations' worth of weight the noise model gives the diagonal of the residuals' covariance
/// against the full matrix estimated from `N - 2` stations' worth: a covariance of few
/// stations' residuals lacks the directions the fitted answer absorbed, which are the
/// directions that move the answer, and a bootstrap drawn from it understates the error (86 %
/// of true errors inside the 95 % bound at 4 stations without it, `scripts/bound-coverage`).
const NOISE_SHRINK_STATIONS: f64 = 6.0;

/// The residuals' covariance as the bootstrap draws from it: shrunk towards its diagonal by
/// [`NOISE_SHRINK_STATIONS`].
fn drawing_covariance(noise: &ResidualNoise) -> Matrix6<f64> {
    let dof = noise.stations.saturating_sub(2) as f64;
    let diagonal = Matrix6::from_diagonal(&noise.covariance.diagonal());
    (noise.covariance * dof + diagonal * NOISE_SHRINK_STATIONS) / (dof + NOISE_SHRINK_STATIONS)
}

/// One solved bootstrap draw: its answer's error about the answer drawn around, in the 12
/// parameters, and the traces of the rotation and translation blocks of the noise its own
/// residuals show.
type Draw = (SVector<f64, 12>, [f64; 2]);

/// `draws` data sets around `answer` (draw `k` from ChaCha8 stream `first_stream + k` of
/// `seed`): the stations exact under it, the robot and camera poses each carrying half of a
/// mismatch drawn from `covariance`, each solved by `method`; the draws it solved with a finite
/// answer.
fn bootstrap(
    method: Method,
    (pairs, answer): (&[PosePair], &HandEyeTransforms),
    covariance: &Matrix6<f64>,
    options: &SolveOptions,
    (draws, seed, first_stream): (usize, u64, u64),
) -> Vec<Draw> {
    // A square root of half the mismatch's covariance: half goes to each stream.
    let eig = SymmetricEigen::new(covariance * 0.5);
    let half_root =
        eig.eigenvectors * Matrix6::from_diagonal(&eig.eigenvalues.map(|l| l.max(0.0).sqrt()));
    let (x, y) = (answer.flange_from_target, answer.base_from_cam);
    let mut solved = Vec::with_capacity(draws);
    for k in 0..draws {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(first_stream + k as u64);
        let mut draw = || {
            let z = SVector::<f64, 6>::from_fn(|_, _| StandardNormal.sample(&mut rng));
            let d = half_root * z;
            Pose::from_parts(
                Translation3::from(Vector3::new(d[3], d[4], d[5])),
                UnitQuaternion::from_scaled_axis(Vector3::new(d[0], d[1], d[2])),
            )
        };
        let drawn: Vec<PosePair> = pairs
            .iter()
            .map(|p| {
                // Half the mismatch on the robot (`T_base_ee X d_r X^-1`), half on the camera
                // (`Y^-1 T_base_ee X d_c^-1`): the mismatch is then `d_c d_r`.
                let (robot, camera) = (draw(), draw());
                PosePair {
                    base_from_flange: p.base_from_flange * x * robot * x.inverse(),
                    cam_from_target: y.inverse() * p.base_from_flange * x * camera.inverse(),
                }
            })
            .collect();
        let Ok(s) = calibrate_from_poses(method, &drawn, options) else {
            continue;
        };
        let e = parameter_error(&s.transforms, answer);
        // The draw's own noise estimate, made as the data's is: its residuals under its answer.
        if let (true, Ok(own)) = (
            e.iter().all(|x| x.is_finite()),
            residual_noise(&drawn, &s.transforms),
        ) {
            solved.push((e, own.traces()));
        }
    }
    solved
}

/// The size of block `b` (rotation and translation of `base_from_cam`, then of
/// `flange_from_target`) of a 12-parameter error.
fn block_norm(e: &SVector<f64, 12>, b: usize) -> f64 {
    e.fixed_rows::<3>(3 * b).norm()
}

/// The uncertainty of `method`'s `answer` on `pairs` under the data's `noise` (from
/// [`data_noise`]): `draws` data sets (at least [`MIN_DRAWS`]; draw `k` from ChaCha8 stream `k`
/// of `seed`) of exact stations under the answer (the reported robot poses kept) whose robot and
/// camera poses each carry half of a mismatch drawn from `noise` (shrunk towards its diagonal,
/// [`NOISE_SHRINK_STATIONS`]), each solved by the method with `options`. The 95 % bound
/// studentizes each draw's error by its own noise estimate's scale for the block (the rotation
/// noise's RMS; for a translation, the translation noise's with the rotation's at
/// [`crate::quality::CONSISTENCY_LEVER_M`]). Fails where fewer than [`MIN_DRAWS`] draws solve
/// without breaking down.
pub fn scatter_uncertainty(
    method: Method,
    (pairs, noise): (&[PosePair], &ResidualNoise),
    answer: &HandEyeTransforms,
    options: &SolveOptions,
    (draws, seed): (usize, u64),
) -> Result<ScatterUncertainty> {
    if draws < MIN_DRAWS {
        return Err(HandEyeError::TooFewStations {
            what: "bootstrap draws",
            got: draws,
            need: MIN_DRAWS,
        });
    }
    let noise = *noise;
    let covariance = drawing_covariance(&noise);
    let errors = bootstrap(
        method,
        (pairs, answer),
        &covariance,
        options,
        (draws, seed, 0),
    );
    // A draw whose answer broke down (a block's error over BREAKDOWN_FACTOR times the draws'
    // median) says the method is unstable there; it is counted, not averaged in.
    let medians: [f64; 4] = std::array::from_fn(|b| {
        let norms: Vec<f64> = errors.iter().map(|(e, _)| block_norm(e, b)).collect();
        crate::robust::median(&norms).unwrap_or(0.0)
    });
    let kept: Vec<&Draw> = errors
        .iter()
        .filter(|(e, _)| (0..4).all(|b| block_norm(e, b) <= BREAKDOWN_FACTOR * medians[b]))
        .collect();
    let solved = kept.len();
    let broke_down = errors.len() - solved;
    if solved < MIN_DRAWS {
        return Err(HandEyeError::Degenerate {
            reason: format!(
                "{method} solved only {solved} of {draws} data sets drawn around its answer \
                 ({broke_down} broke down)"
            ),
        });
    }
    let mse: Mat12 = kept.iter().map(|(e, _)| e * e.transpose()).sum::<Mat12>() / solved as f64;
    // A block's noise scale: the rotation noise's RMS for a rotation, for a translation the
    // translation noise's with the rotation noise's at the consistency lever.
    let lever = crate::quality::CONSISTENCY_LEVER_M;
    let scale = |[rotation, translation]: &[f64; 2], b: usize| match b % 2 {
        0 => rotation.max(0.0).sqrt(),
        _ => (translation + lever * lever * rotation).max(0.0).sqrt(),
    };
    let data_traces = residual_noise(pairs, answer)?.traces();
    let bound: [f64; 4] = std::array::from_fn(|b| {
        // The draws' errors studentized by their own scale, where every scale is positive;
        // else (noise-free data) the errors as they are.
        let data_scale = scale(&data_traces, b);
        let studentized = data_scale > 0.0 && kept.iter().all(|(_, t)| scale(t, b) > 0.0);
        let mut sizes: Vec<f64> = kept
            .iter()
            .map(|(e, t)| match studentized {
                true => block_norm(e, b) / scale(t, b),
                false => block_norm(e, b),
            })
            .collect();
        sizes.sort_by(f64::total_cmp);
        let rank = ((0.95 * (solved + 1) as f64).ceil() as usize).clamp(1, solved);
        sizes[rank - 1] * if studentized { data_scale } else { 1.0 }
    });
    Ok(ScatterUncertainty {
        noise,
        sigma: SolutionSigma::from_covariance(&mse),
        bound_95: SolutionSigma {
            base_cam_rot_deg: bound[0].to_degrees(),
            base_cam_trans_mm: bound[1] * 1e3,
            flange_target_rot_deg: bound[2].to_degrees(),
            flange_target_trans_mm: bound[3] * 1e3,
        },
        covariance: mse,
        solved,
        broke_down,
    })
}
