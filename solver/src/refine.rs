//! Maximum-likelihood refinement on the stereo reprojection error, its covariance, and the
//! Cramer-Rao bound of the eye-to-hand problem.
//!
//! # Model
//! Board point `b_j` (target frame) at station `i` is seen at
//! `P_ij = cam_from_base * base_from_flange_i * flange_from_target * b_j` and projected into both
//! images; the four coordinates `(x_l, y_l, x_r, y_r)` carry independent Gaussian noise of
//! `pixel_sigma_px`. The 12 parameters are a left perturbation `(omega, v)` of `cam_from_base`
//! (`P -> P + omega x P + v`) and a right perturbation `(omega2, v2)` of `flange_from_target`
//! (`b -> b + omega2 x b + v2`), radians and metres. Updates use the SO(3) exponential map for
//! rotations with additive translation increments.
//!
//! With robot pose noise (a right perturbation of each reported flange pose with covariance
//! `S_a,i`: the station's own [`crate::Station::pose_covariance`], or [`PoseSigma`] per axis)
//! the residuals of one station are correlated; each station is whitened by
//! `C_i = sigma^2 I + J_a,i S_a,i J_a,i^T` (errors-in-variables), using the Woodbury identity on
//! a square-root factor of `S_a,i` so the cost stays linear in the number of points and a
//! singular `S_a,i` (a joint without encoder noise) is fine.

use nalgebra::{Cholesky, Matrix3, Matrix6, SMatrix, SVector, SymmetricEigen, UnitQuaternion};

use crate::View;
use crate::camera::Projection;
use crate::data::{BoardPoint, CalibrationData, Station};
use crate::geometry::skew;
use crate::{Board, HandEyeError, HandEyeTransforms, Pose, Result};

/// A 12 x 12 covariance of the calibration's parameters, in [`ml_refine`]'s order: the
/// rotation (rad) and translation (m) of `base_from_cam`, then those of `flange_from_target`.
pub type Mat12 = SMatrix<f64, 12, 12>;
type Vec12 = SVector<f64, 12>;

/// Per-axis 1-sigma noise of a reported flange pose, as a right perturbation in the flange frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSigma {
    /// Rotation noise per axis, radians.
    pub rotation_rad: f64,
    /// Translation noise per axis, metres.
    pub translation_m: f64,
}

impl PoseSigma {
    /// The covariance of the perturbation (rotation, radians, then translation, metres):
    /// diagonal, the same on every axis.
    pub fn covariance(&self) -> Matrix6<f64> {
        let rot = self.rotation_rad * self.rotation_rad;
        let tr = self.translation_m * self.translation_m;
        Matrix6::from_diagonal(&SVector::<f64, 6>::new(rot, rot, rot, tr, tr, tr))
    }
}

/// Settings of [`ml_refine`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineOptions {
    /// The pixel noise (1 sigma per coordinate, pixels) used to scale the covariance; `None`
    /// estimates it from the final residuals. Required when `robot_pose_sigma` is set or a
    /// station has a pose covariance.
    /// Default: `None`.
    pub pixel_sigma_px: Option<f64>,
    /// Robot pose noise to whiten each station by (errors-in-variables), where the station has
    /// no [`crate::Station::pose_covariance`] of its own. Default: `None` (exact robot).
    pub robot_pose_sigma: Option<PoseSigma>,
    /// Levenberg-Marquardt iteration limit. Default: 50.
    pub max_iterations: usize,
}

impl Default for RefineOptions {
    fn default() -> Self {
        Self {
            pixel_sigma_px: None,
            robot_pose_sigma: None,
            max_iterations: 50,
        }
    }
}

/// 1-sigma uncertainty of a calibration: the square root of the trace of each 3x3 block of the
/// covariance (the RMS of the rotation angle error and of the translation error norm).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SolutionSigma {
    /// Rotation of `base_from_cam`, degrees.
    pub base_cam_rot_deg: f64,
    /// Translation of `base_from_cam` (the camera position in the base), millimetres.
    pub base_cam_trans_mm: f64,
    /// Rotation of `flange_from_target`, degrees.
    pub flange_target_rot_deg: f64,
    /// Translation of `flange_from_target`, millimetres.
    pub flange_target_trans_mm: f64,
}

impl SolutionSigma {
    /// The summary of a covariance of the 12 parameters (in [`ml_refine`]'s order).
    pub fn from_covariance(c: &SMatrix<f64, 12, 12>) -> Self {
        let block = |k: usize| {
            (c[(k, k)] + c[(k + 1, k + 1)] + c[(k + 2, k + 2)])
                .max(0.0)
                .sqrt()
        };
        Self {
            base_cam_rot_deg: block(0).to_degrees(),
            base_cam_trans_mm: block(3) * 1e3,
            flange_target_rot_deg: block(6).to_degrees(),
            flange_target_trans_mm: block(9) * 1e3,
        }
    }
}

/// The result of [`ml_refine`].
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    /// The refined `base_from_cam` and `flange_from_target`.
    pub transforms: HandEyeTransforms,
    /// Covariance of the 12 parameters (see the module docs for their order and frames).
    pub covariance: Mat12,
    /// 1-sigma summary of `covariance`.
    pub sigma: SolutionSigma,
    /// Levenberg-Marquardt iterations run.
    pub iterations: usize,
    /// RMS reprojection residual per coordinate at the solution, pixels.
    pub rms_px: f64,
}

/// Normal equations accumulated over all stations, in units of the noise.
pub(crate) struct Normal {
    pub(crate) h: Mat12,
    g: Vec12,
    cost: f64,
    residuals: usize,
}

impl Normal {
    /// The RMS of the residuals per coordinate, in units of the noise (pixels at a sigma of
    /// 1); 0 without residuals.
    pub(crate) fn rms(&self) -> f64 {
        if self.residuals == 0 {
            0.0
        } else {
            (self.cost / self.residuals as f64).sqrt()
        }
    }
}

fn retract(cam_from_base: &Pose, flange_from_target: &Pose, d: &Vec12) -> (Pose, Pose) {
    let left = Pose::from_parts(
        nalgebra::Vector3::new(d[3], d[4], d[5]).into(),
        UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(d[0], d[1], d[2])),
    );
    let right = Pose::from_parts(
        nalgebra::Vector3::new(d[9], d[10], d[11]).into(),
        UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(d[6], d[7], d[8])),
    );
    (left * cam_from_base, flange_from_target * right)
}

/// Per station, a square-root factor `L` of its pose covariance (`L L^T`; the station's own
/// from `covariances`, else `robot` per axis), or `None` for an exact robot pose: what
/// [`accumulate`] whitens by. Computed once per problem, not per iteration.
pub(crate) fn pose_factors(
    covariances: impl Iterator<Item = Option<Matrix6<f64>>>,
    robot: Option<&PoseSigma>,
) -> Result<Vec<Option<Matrix6<f64>>>> {
    let per_axis = robot.map(PoseSigma::covariance);
    covariances
        .enumerate()
        .map(|(i, own)| own.or(per_axis).map(|c| square_root(&c, i)).transpose())
        .collect()
}

/// One station as the refinement fits it: the reported flange pose and the points seen there.
pub(crate) struct FitStation<'a, P> {
    /// Flange pose reported by the robot, in the base frame.
    pub base_from_flange: Pose,
    /// The board points seen there.
    pub points: &'a [P],
}

/// Stations (of the pair or of one camera) as the refinement fits them.
pub(crate) fn fit_stations<P>(stations: &[Station<P>]) -> Vec<FitStation<'_, P>> {
    stations
        .iter()
        .map(|s| FitStation {
            base_from_flange: s.base_from_flange,
            points: &s.points,
        })
        .collect()
}

/// The normal equations at (`cam_from_base`, `flange_from_target`) of the points `camera` sees,
/// each station whitened by its pose factor from [`pose_factors`] (one per station): the sum of
/// each station's [`station_normal`].
pub(crate) fn accumulate<const K: usize, C: Projection<K>>(
    camera: &C,
    board: &Board,
    stations: &[FitStation<'_, C::Point>],
    factors: &[Option<Matrix6<f64>>],
    cam_from_base: &Pose,
    flange_from_target: &Pose,
    sigma_px: f64,
) -> Result<Normal> {
    let mut out = Normal {
        h: Mat12::zeros(),
        g: Vec12::zeros(),
        cost: 0.0,
        residuals: 0,
    };
    for (i, (s, factor)) in stations.iter().zip(factors).enumerate() {
        let one = station_normal(
            camera,
            board,
            (i, s),
            factor,
            cam_from_base,
            flange_from_target,
            sigma_px,
        )?;
        out.h += one.h;
        out.g += one.g;
        out.cost += one.cost;
        out.residuals += one.residuals;
    }
    Ok(out)
}

/// The normal equations of station `i` alone (`s`, whitened by its pose `factor`): stations
/// are independent, so a set's information is the sum of its stations'.
pub(crate) fn station_normal<const K: usize, C: Projection<K>>(
    camera: &C,
    board: &Board,
    (i, s): (usize, &FitStation<'_, C::Point>),
    factor: &Option<Matrix6<f64>>,
    cam_from_base: &Pose,
    flange_from_target: &Pose,
    sigma_px: f64,
) -> Result<Normal> {
    let w = 1.0 / (sigma_px * sigma_px);
    let r_cb = cam_from_base.rotation.to_rotation_matrix().into_inner();
    let r_ft = flange_from_target
        .rotation
        .to_rotation_matrix()
        .into_inner();
    let r_a = s
        .base_from_flange
        .rotation
        .to_rotation_matrix()
        .into_inner();
    let r_ca = r_cb * r_a;
    let r_total = r_ca * r_ft;
    let mut jtj = Mat12::zeros();
    let mut jtr = Vec12::zeros();
    let mut ata = Matrix6::zeros();
    let mut atj = SMatrix::<f64, 6, 12>::zeros();
    let mut atr = SVector::<f64, 6>::zeros();
    let mut rtr = 0.0;
    for obs in s.points {
        let b = board.points[obs.id()];
        let q_f = flange_from_target * b;
        let p = cam_from_base * (s.base_from_flange * q_f);
        let r = camera.residual(&p, obs)?;
        let jp = camera.jacobian(&p);
        let mut dp = SMatrix::<f64, 3, 12>::zeros();
        dp.fixed_view_mut::<3, 3>(0, 0).copy_from(&-skew(&p.coords));
        dp.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        dp.fixed_view_mut::<3, 3>(0, 6)
            .copy_from(&(-r_total * skew(&b.coords)));
        dp.fixed_view_mut::<3, 3>(0, 9).copy_from(&r_total);
        let j = jp * dp;
        jtj += j.transpose() * j;
        jtr += j.transpose() * r;
        rtr += r.norm_squared();
        if factor.is_some() {
            let mut da = SMatrix::<f64, 3, 6>::zeros();
            da.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(-r_ca * skew(&q_f.coords)));
            da.fixed_view_mut::<3, 3>(0, 3).copy_from(&r_ca);
            let ja = jp * da;
            ata += ja.transpose() * ja;
            atj += ja.transpose() * j;
            atr += ja.transpose() * r;
        }
    }
    if let Some(l) = &factor {
        // Woodbury with S_a = L L^T: C^-1 = w (I - B M^-1 B^T), B = J_a L,
        // M = sigma^2 I + B^T B.
        let m = Matrix6::identity() * (sigma_px * sigma_px) + l.transpose() * ata * l;
        let Some(chol) = Cholesky::new(m) else {
            return Err(HandEyeError::Degenerate {
                reason: format!("station {i}: the robot pose whitening matrix is singular"),
            });
        };
        let (btj, btr) = (l.transpose() * atj, l.transpose() * atr);
        let (m_btj, m_btr) = (chol.solve(&btj), chol.solve(&btr));
        jtj -= btj.transpose() * m_btj;
        jtr -= btj.transpose() * m_btr;
        rtr -= btr.dot(&m_btr);
    }
    Ok(Normal {
        h: jtj * w,
        g: jtr * w,
        cost: rtr * w,
        residuals: K * s.points.len(),
    })
}

/// A square-root factor `L` of station `i`'s pose covariance (`L L^T = covariance`), which
/// must be symmetric positive semi-definite and finite.
fn square_root(covariance: &Matrix6<f64>, i: usize) -> Result<Matrix6<f64>> {
    let symmetric = (covariance - covariance.transpose()).norm() <= 1e-9 * covariance.norm();
    let eig = SymmetricEigen::new(*covariance);
    let scale = eig.eigenvalues.amax();
    let finite = covariance.iter().all(|x| x.is_finite());
    if !finite || !symmetric || eig.eigenvalues.min() < -1e-9 * scale {
        return Err(HandEyeError::NonFinite {
            what: format!(
                "station {i}: pose covariance (must be finite, symmetric and positive \
                 semi-definite)"
            ),
        });
    }
    let roots = eig.eigenvalues.map(|v| v.max(0.0).sqrt());
    Ok(eig.eigenvectors * Matrix6::from_diagonal(&roots))
}

pub(crate) fn check_information(h: &Mat12) -> Result<Mat12> {
    let eig = SymmetricEigen::new(*h);
    let max = eig.eigenvalues.max();
    let min = eig.eigenvalues.min();
    if !(max > 0.0) || !(min > 1e-12 * max) {
        return Err(HandEyeError::Degenerate {
            reason: format!(
                "the Fisher information of the 12 parameters is singular (eigenvalue ratio \
                 {:.1e}): the station set does not determine base_from_cam and \
                 flange_from_target (rotate about two non-parallel axes)",
                if max > 0.0 { min / max } else { 0.0 }
            ),
        });
    }
    let mut inv = Mat12::zeros();
    for k in 0..12 {
        let v = eig.eigenvectors.column(k);
        inv += v * v.transpose() / eig.eigenvalues[k];
    }
    Ok(inv)
}

/// Refines `base_from_cam` and `flange_from_target` by Levenberg-Marquardt on the reprojection
/// error of every observed board point at every station (in both images of the pair, or in one
/// camera's: whichever `P` the data holds), starting from the given estimate (any closed form).
/// Returns the refined transforms and their covariance from the Fisher information at the
/// solution.
pub fn ml_refine<const K: usize, P: View<K>>(
    data: &CalibrationData<P>,
    start: &HandEyeTransforms,
    options: &RefineOptions,
) -> Result<Refined> {
    data.validate()?;
    refine_stations(
        &P::projection(&data.rig)?,
        &data.board,
        &fit_stations(&data.stations),
        data.stations.iter().map(|s| s.pose_covariance),
        start,
        options,
    )
}

/// [`refine_fit`] of `stations` with their own pose `covariances` (one per station, `None`
/// where it has none), after the options' checks.
pub(crate) fn refine_stations<const K: usize, C: Projection<K>>(
    camera: &C,
    board: &Board,
    stations: &[FitStation<'_, C::Point>],
    covariances: impl Iterator<Item = Option<Matrix6<f64>>> + Clone,
    start: &HandEyeTransforms,
    options: &RefineOptions,
) -> Result<Refined> {
    let robot_noise =
        options.robot_pose_sigma.is_some() || covariances.clone().any(|c| c.is_some());
    check_refine_options(options, robot_noise)?;
    let factors = pose_factors(covariances, options.robot_pose_sigma.as_ref())?;
    refine_fit(camera, board, stations, &factors, start, options)
}

/// Checks the pixel sigma a refinement is told, and that it has one where robot pose noise
/// (`robot_noise`) is whitened.
fn check_refine_options(options: &RefineOptions, robot_noise: bool) -> Result<()> {
    if robot_noise && options.pixel_sigma_px.is_none() {
        return Err(HandEyeError::MissingInput {
            method: "ml-refine with robot pose whitening",
            needs: "the pixel sigma (RefineOptions::pixel_sigma_px)",
        });
    }
    if let Some(s) = options.pixel_sigma_px
        && !(s > 0.0 && s.is_finite())
    {
        return Err(HandEyeError::NonFinite {
            what: format!("pixel sigma {s} (must be positive)"),
        });
    }
    Ok(())
}

/// Levenberg-Marquardt on the reprojection error of the points `camera` sees at `stations`
/// (whitened by `factors`), from `start`; the covariance from the Fisher information.
fn refine_fit<const K: usize, C: Projection<K>>(
    camera: &C,
    board: &Board,
    stations: &[FitStation<'_, C::Point>],
    factors: &[Option<Matrix6<f64>>],
    start: &HandEyeTransforms,
    options: &RefineOptions,
) -> Result<Refined> {
    let total: usize = stations.iter().map(|s| s.points.len()).sum();
    if total * K <= 12 {
        return Err(HandEyeError::TooFewStations {
            what: "observed points",
            got: total,
            need: 12 / K + 1,
        });
    }
    let sigma = options.pixel_sigma_px.unwrap_or(1.0);
    let eval = |c: &Pose, f: &Pose| accumulate(camera, board, stations, factors, c, f, sigma);
    let mut cam_from_base = start.base_from_cam.inverse();
    let mut mounting = start.flange_from_target;
    let mut normal = eval(&cam_from_base, &mounting)?;
    let mut lambda = 1e-6;
    let mut iterations = 0;
    while iterations < options.max_iterations {
        iterations += 1;
        let mut damped = normal.h;
        for k in 0..12 {
            damped[(k, k)] += lambda * normal.h[(k, k)].max(1e-12);
        }
        let Some(chol) = Cholesky::new(damped) else {
            lambda *= 10.0;
            continue;
        };
        let step = -chol.solve(&normal.g);
        let (c, f) = retract(&cam_from_base, &mounting, &step);
        match eval(&c, &f) {
            Ok(candidate) if candidate.cost <= normal.cost => {
                let decrease = normal.cost - candidate.cost;
                cam_from_base = c;
                mounting = f;
                normal = candidate;
                lambda = (lambda * 0.1).max(1e-12);
                if decrease <= 1e-14 * normal.cost.max(1e-300) || step.norm() < 1e-13 {
                    break;
                }
            }
            _ => {
                lambda *= 10.0;
                if lambda > 1e12 {
                    break;
                }
            }
        }
    }
    if !normal.cost.is_finite() {
        return Err(HandEyeError::NoConvergence {
            iterations,
            rms_px: f64::INFINITY,
        });
    }
    let rms_px = sigma * normal.rms();
    let mut covariance = check_information(&normal.h)?;
    if options.pixel_sigma_px.is_none() {
        // Residual-based variance estimate in place of the unit sigma used so far.
        let dof = (normal.residuals - 12) as f64;
        covariance *= normal.cost / dof;
    }
    Ok(Refined {
        transforms: HandEyeTransforms {
            base_from_cam: cam_from_base.inverse(),
            flange_from_target: mounting,
        },
        sigma: SolutionSigma::from_covariance(&covariance),
        covariance,
        iterations,
        rms_px,
    })
}
