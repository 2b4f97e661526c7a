//! The dispatcher: the one entry point, [`calibrate`], and [`calibrate_from_poses`], which call
//! each method and settle its answer. The types they share live below it ([`crate::Method`],
//! [`crate::HandEyeSolution`]).

use crate::data::{CalibrationData, PosePair, View};
use crate::geometry::validate_pose;
use crate::methods;
use crate::motion::{PairPolicy, eye_to_hand_motions};
use crate::observability::Observability;
use crate::refine::ml_refine;
use crate::seed::{SeedMethod, xie_peng, xie_peng_ls};
use crate::{
    Diagnostics, HandEyeError, HandEyeSolution, HandEyeTransforms, Method, Pose, Result,
    SolveOptions,
};

/// Renormalises a method's result (rounding leaves quaternions within ~1e-15 of unit norm) and
/// turns a non-finite one into an error.
fn settled_pose(method: Method, pose: Pose, what: &str) -> Result<Pose> {
    let q = *pose.rotation.quaternion();
    let values = [
        q.w,
        q.i,
        q.j,
        q.k,
        pose.translation.x,
        pose.translation.y,
        pose.translation.z,
    ];
    if values.iter().any(|v| !v.is_finite()) || q.norm() < 0.5 {
        return Err(HandEyeError::Degenerate {
            reason: format!("{method} produced a non-finite {what}"),
        });
    }
    Ok(Pose::from_parts(
        pose.translation,
        nalgebra::UnitQuaternion::new_normalize(q),
    ))
}

/// The solution of `method`, its transforms settled by [`settled_pose`].
pub(crate) fn finished(
    method: Method,
    transforms: HandEyeTransforms,
    diagnostics: Diagnostics,
) -> Result<HandEyeSolution> {
    Ok(HandEyeSolution {
        method,
        transforms: HandEyeTransforms {
            base_from_cam: settled_pose(method, transforms.base_from_cam, "base_from_cam")?,
            flange_from_target: settled_pose(
                method,
                transforms.flange_from_target,
                "flange_from_target",
            )?,
        },
        diagnostics,
    })
}

/// Calibrates with `method` from robot poses and board poses alone (AX=XB and AX=YB methods).
/// The seed methods and `ml-refine` need board points: they return
/// [`HandEyeError::MissingInput`] here (use [`calibrate`]).
///
/// # Example
/// ```
/// use handeye_solver::{Method, SolveOptions, calibrate_from_poses, reference::ReferenceSetup};
///
/// // Ten well-spread stations of the reference set-up, as exact robot and board poses.
/// let setup = ReferenceSetup::spread(10);
/// let pairs = setup.exact_pose_pairs();
/// let solution = calibrate_from_poses(Method::TsaiLenz, &pairs, &SolveOptions::default())?;
/// let err = solution.errors_against(&setup.truth);
/// assert!(err.base_cam_rot_deg < 1e-9 && err.base_cam_trans_mm < 1e-6, "{err:?}");
/// // The AX=XB methods report how well the motions determine the answer.
/// let observability = solution.diagnostics.observability.expect("a pose method reports it");
/// assert!(observability.rotation_axis_spread_deg > 40.0);
/// # Ok::<(), handeye_solver::HandEyeError>(())
/// ```
pub fn calibrate_from_poses(
    method: Method,
    pairs: &[PosePair],
    options: &SolveOptions,
) -> Result<HandEyeSolution> {
    for (i, p) in pairs.iter().enumerate() {
        validate_pose(&p.base_from_flange, &format_args!("robot pose {i}"))?;
        validate_pose(&p.cam_from_target, &format_args!("board pose {i}"))?;
    }
    if !method.uses_poses_only() {
        return Err(HandEyeError::MissingInput {
            method: method.name(),
            needs: "the triangulated board points of every station (use calibrate)",
        });
    }
    if pairs.len() < 3 {
        return Err(HandEyeError::TooFewStations {
            what: "stations",
            got: pairs.len(),
            need: 3,
        });
    }
    let min_rotation = options.min_rotation_deg.to_radians();
    // Shah and Li solve on the absolute poses: their rotation check runs on the N-1 consecutive
    // motions (rotations about one axis are caught by them as by all pairs), so that they stay
    // O(N) where all N(N-1)/2 pairs would cost more than the solve.
    let (motions, observability) = match method {
        Method::Shah | Method::Li | Method::LiRefit => (
            Vec::new(),
            Observability::of_pose_pairs(pairs, PairPolicy::Consecutive, min_rotation),
        ),
        _ => {
            let motions = eye_to_hand_motions(pairs, options.pair_policy);
            let observability = Observability::of(&motions, min_rotation);
            (motions, observability)
        }
    };
    if let Err(unobservable) = observability.require_rotations(options.min_axis_spread_deg) {
        return Err(match method {
            // Andreff's translation rows determine the rotation from translations alone: hand
            // it back with the typed error, never as a solution.
            Method::Andreff | Method::AndreffRefit => match methods::andreff::andreff(&motions) {
                Ok(x) => HandEyeError::TranslationUnobservable {
                    base_from_cam_rotation: x.rotation.to_rotation_matrix(),
                    reason: unobservable.to_string(),
                },
                Err(e @ HandEyeError::TranslationUnobservable { .. }) => e,
                Err(_) => unobservable,
            },
            _ => unobservable,
        });
    }
    let transforms = methods::solve_from_poses(method, pairs, &motions, min_rotation)?;
    finished(
        method,
        transforms,
        Diagnostics {
            observability: Some(observability),
            ..Diagnostics::default()
        },
    )
}

/// Calibrates with `method` from observations of the board: the pair's (the points
/// triangulated, board poses fitted to them where the method needs them) or one camera's (the
/// board's pose in each view by PnP, and the points it puts in the camera frame), and solves.
/// A station whose view gives no board pose fails the calibration.
///
/// # Example
/// ```
/// use handeye_solver::{Method, SolveOptions, calibrate, reference::ReferenceSetup};
///
/// // The seed paper's 13 stations, observed by the reference rig without noise.
/// let setup = ReferenceSetup::seed_protocol();
/// let data = setup.observe_exact()?;
/// let solution = calibrate(Method::MlRefine, &data, &SolveOptions::default())?;
/// let err = solution.errors_against(&setup.truth);
/// assert!(err.base_cam_rot_deg < 1e-9 && err.base_cam_trans_mm < 1e-6, "{err:?}");
/// // ml-refine knows its own uncertainty (here from the residuals, which are zero).
/// assert!(solution.diagnostics.sigma.is_some());
/// # Ok::<(), handeye_solver::HandEyeError>(())
/// ```
pub fn calibrate<const K: usize, P: View<K>>(
    method: Method,
    data: &CalibrationData<P>,
    options: &SolveOptions,
) -> Result<HandEyeSolution> {
    match method {
        Method::XiePeng | Method::XiePengLs => {
            seed_solution(method, data, options, [xie_peng, xie_peng_ls], |t| t)
        }
        Method::MlRefine => refine(data, options, |m| calibrate(m, data, options)),
        _ => calibrate_from_poses(method, &P::pose_pairs(data)?, options),
    }
}

/// `method`, `xie-peng` (`literal`) or `xie-peng-ls` (`corrected`) of one set-up, on `data`'s
/// stations of points in the camera frame and seed roles; its answer turned into the
/// eye-to-hand form by `form` and settled.
pub(crate) fn seed_solution<const K: usize, P: View<K>, T>(
    method: Method,
    data: &CalibrationData<P>,
    options: &SolveOptions,
    [literal, corrected]: [SeedMethod<T>; 2],
    form: impl Fn(T) -> HandEyeTransforms,
) -> Result<HandEyeSolution> {
    let stations = P::point_stations(data)?;
    let protocol = data.seed_protocol()?;
    let solve = if method == Method::XiePeng {
        literal
    } else {
        corrected
    };
    let (transforms, conditions) = solve(&stations, &protocol, &data.board, &options.seed)?;
    finished(
        method,
        form(transforms),
        Diagnostics {
            conditions,
            ..Diagnostics::default()
        },
    )
}

/// `ml-refine` on `data` (eye-to-hand or an eye-to-hand form) from the answer `start` gives for
/// the start [`refine_start`] picks.
pub(crate) fn refine<const K: usize, P: View<K>>(
    data: &CalibrationData<P>,
    options: &SolveOptions,
    start: impl Fn(Method) -> Result<HandEyeSolution>,
) -> Result<HandEyeSolution> {
    let start = refine_start(options, start)?;
    let refined = ml_refine(data, &start.transforms, &options.refine)?;
    refined_solution(refined, start)
}

/// Where `ml-refine` starts: the answer `start` gives for `options.refine_from`, or, unset, for
/// the first of `xie-peng-ls`, `tsai-lenz` and `li` that solves the data (if none does, the
/// first one's error).
pub(crate) fn refine_start(
    options: &SolveOptions,
    start: impl Fn(Method) -> Result<HandEyeSolution>,
) -> Result<HandEyeSolution> {
    match options.refine_from {
        Some(Method::MlRefine) => Err(HandEyeError::MissingInput {
            method: "ml-refine",
            needs: "a closed-form method to start from, not itself",
        }),
        Some(m) => start(m),
        None => {
            let mut first = start(Method::XiePengLs);
            for m in [Method::TsaiLenz, Method::Li] {
                if first.is_ok() {
                    break;
                }
                if let Ok(s) = start(m) {
                    first = Ok(s);
                }
            }
            first
        }
    }
}

/// `ml-refine`'s solution: the refined transforms with their uncertainty and the start's other
/// diagnostics.
pub(crate) fn refined_solution(
    refined: crate::Refined,
    start: HandEyeSolution,
) -> Result<HandEyeSolution> {
    finished(
        Method::MlRefine,
        refined.transforms,
        Diagnostics {
            sigma: Some(refined.sigma),
            covariance: Some(refined.covariance),
            ..start.diagnostics
        },
    )
}
