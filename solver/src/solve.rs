//! The method catalogue and the one entry point, [`calibrate`].

use std::fmt;
use std::str::FromStr;

use crate::data::{CalibrationData, PosePair};
use crate::geometry::validate_pose;
use crate::methods;
use crate::motion::{PairPolicy, eye_to_hand_motions};
use crate::observability::Observability;
use crate::refine::{RefineOptions, SolutionSigma, ml_refine};
use crate::seed::{SeedOptions, xie_peng, xie_peng_ls};
use crate::{HandEyeError, Pose, Result};

/// Every hand-eye method of the crate, named as on the command line and in files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// `xie-peng`: the literal seed method (eqs. 9 and 11).
    XiePeng,
    /// `xie-peng-ls`: the corrected seed method (Kabsch rotation, joint linear translation).
    XiePengLs,
    /// `tsai-lenz`: Tsai & Lenz 1989, AX=XB (OpenCV's `CALIB_HAND_EYE_TSAI`).
    TsaiLenz,
    /// `shiu-ahmad`: Shiu & Ahmad 1989, AX=XB.
    ShiuAhmad,
    /// `park-martin`: Park & Martin 1994, AX=XB (OpenCV's `CALIB_HAND_EYE_PARK`).
    ParkMartin,
    /// `horaud-dornaika`: Horaud & Dornaika 1995, AX=XB (OpenCV's `CALIB_HAND_EYE_HORAUD`).
    HoraudDornaika,
    /// `daniilidis`: Daniilidis 1999, AX=XB by dual quaternions (OpenCV's
    /// `CALIB_HAND_EYE_DANIILIDIS`).
    Daniilidis,
    /// `andreff`: Andreff et al. 2001, AX=XB by Kronecker products (OpenCV's
    /// `CALIB_HAND_EYE_ANDREFF`).
    Andreff,
    /// `andreff-refit`: Andreff's rotation, the translation solved again with it.
    AndreffRefit,
    /// `shah`: Shah 2013, AX=YB (OpenCV's `CALIB_ROBOT_WORLD_HAND_EYE_SHAH`).
    Shah,
    /// `li`: Li et al. 2010, AX=YB (OpenCV's `CALIB_ROBOT_WORLD_HAND_EYE_LI`).
    Li,
    /// `li-refit`: Li's rotations, the translations solved again with them.
    LiRefit,
    /// `ml-refine`: maximum likelihood on the stereo reprojection error.
    MlRefine,
}

impl Method {
    /// All methods, in report order.
    pub const ALL: [Method; 13] = [
        Method::XiePeng,
        Method::XiePengLs,
        Method::TsaiLenz,
        Method::ShiuAhmad,
        Method::ParkMartin,
        Method::HoraudDornaika,
        Method::Daniilidis,
        Method::Andreff,
        Method::AndreffRefit,
        Method::Shah,
        Method::Li,
        Method::LiRefit,
        Method::MlRefine,
    ];

    /// The kebab-case name.
    pub fn name(self) -> &'static str {
        match self {
            Method::XiePeng => "xie-peng",
            Method::XiePengLs => "xie-peng-ls",
            Method::TsaiLenz => "tsai-lenz",
            Method::ShiuAhmad => "shiu-ahmad",
            Method::ParkMartin => "park-martin",
            Method::HoraudDornaika => "horaud-dornaika",
            Method::Daniilidis => "daniilidis",
            Method::Andreff => "andreff",
            Method::AndreffRefit => "andreff-refit",
            Method::Shah => "shah",
            Method::Li => "li",
            Method::LiRefit => "li-refit",
            Method::MlRefine => "ml-refine",
        }
    }

    /// Whether the method works on robot and board poses alone (AX=XB, AX=YB), as opposed to
    /// needing the board points themselves (the seed methods, ML refinement).
    pub fn uses_poses_only(self) -> bool {
        !matches!(self, Method::XiePeng | Method::XiePengLs | Method::MlRefine)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A method name that is not in [`Method::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown method '{0}' (expected one of: xie-peng, xie-peng-ls, tsai-lenz, shiu-ahmad, park-martin, horaud-dornaika, daniilidis, andreff, andreff-refit, shah, li, li-refit, ml-refine)"
)]
pub struct UnknownMethod(pub String);

impl FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMethod(s.to_owned()))
    }
}

/// Settings shared by all methods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOptions {
    /// Which station pairs form motions for the AX=XB methods. Default: [`PairPolicy::All`].
    pub pair_policy: PairPolicy,
    /// A motion rotating by less than this counts as a translation, degrees. Default: 0.5.
    pub min_rotation_deg: f64,
    /// The rotation axes must spread by at least this for AX=XB / AX=YB, degrees. Default: 2.
    pub min_axis_spread_deg: f64,
    /// Settings of the seed methods.
    pub seed: SeedOptions,
    /// Settings of `ml-refine`.
    pub refine: RefineOptions,
    /// The closed form `ml-refine` starts from; `None` takes the first of `xie-peng-ls`,
    /// `tsai-lenz` and `li` that solves the data. Default: `None`.
    pub refine_from: Option<Method>,
}

impl Default for SolveOptions {
    fn default() -> Self {
        Self {
            pair_policy: PairPolicy::All,
            min_rotation_deg: 0.5,
            min_axis_spread_deg: 2.0,
            seed: SeedOptions::default(),
            refine: RefineOptions::default(),
            refine_from: None,
        }
    }
}

/// The two unknowns of eye-to-hand calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandEyeTransforms {
    /// Pose of the left camera in the robot base frame (`T_base_cam`).
    pub base_from_cam: Pose,
    /// Pose of the board on the flange (`T_ee_target`).
    pub flange_from_target: Pose,
}

/// How well one linear step of a method was conditioned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCondition {
    /// Which step.
    pub step: &'static str,
    /// Smallest singular value of its system matrix (in that matrix's units).
    pub min_singular_value: f64,
    /// Smallest singular value divided by the largest (0 = rank deficient).
    pub relative_min_singular_value: f64,
    /// Whether the step was rank deficient under the method's tolerance (`rank_tol`): where
    /// the method went on (`allow_min_norm`), its unknowns along the null space are the
    /// minimum-norm guess, not measured.
    pub rank_deficient: bool,
}

/// What a method reports about its own answer, beside the transforms.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Diagnostics {
    /// Conditions of the method's linear steps (the seed methods; empty for the others).
    pub conditions: Vec<StepCondition>,
    /// Observability of the motion set (AX=XB and AX=YB methods, and `ml-refine` started from
    /// one of them).
    pub observability: Option<Observability>,
    /// 1-sigma uncertainty where the method knows it (`ml-refine`).
    pub sigma: Option<SolutionSigma>,
}

impl Diagnostics {
    /// Whether a linear step was rank deficient (the literal `xie-peng` with one rotation axis,
    /// run with `allow_min_norm`): part of the answer is a minimum-norm guess.
    pub fn rank_deficient(&self) -> bool {
        self.conditions.iter().any(|c| c.rank_deficient)
    }
}

/// A method's answer: the two unknowns and what the method knows about them.
#[derive(Debug, Clone, PartialEq)]
pub struct HandEyeSolution {
    /// The method that produced it.
    pub method: Method,
    /// The estimated `base_from_cam` and `flange_from_target`.
    pub transforms: HandEyeTransforms,
    /// The method's conditions, observability and uncertainty.
    pub diagnostics: Diagnostics,
}

/// Errors of an estimate against the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseErrors {
    /// Rotation error of `base_from_cam`, degrees.
    pub base_cam_rot_deg: f64,
    /// Translation error of `base_from_cam` (camera position in the base), millimetres.
    pub base_cam_trans_mm: f64,
    /// Rotation error of `flange_from_target`, degrees.
    pub flange_target_rot_deg: f64,
    /// Translation error of `flange_from_target`, millimetres.
    pub flange_target_trans_mm: f64,
}

impl HandEyeSolution {
    /// Errors of this estimate against `truth`.
    pub fn errors_against(&self, truth: &HandEyeTransforms) -> PoseErrors {
        self.transforms.errors_against(truth)
    }
}

impl HandEyeTransforms {
    /// Errors of these transforms against `truth`: geodesic rotation angle and translation
    /// distance of each.
    pub fn errors_against(&self, truth: &HandEyeTransforms) -> PoseErrors {
        let rot = |a: &Pose, b: &Pose| a.rotation.angle_to(&b.rotation).to_degrees();
        let trans = |a: &Pose, b: &Pose| (a.translation.vector - b.translation.vector).norm() * 1e3;
        PoseErrors {
            base_cam_rot_deg: rot(&self.base_from_cam, &truth.base_from_cam),
            base_cam_trans_mm: trans(&self.base_from_cam, &truth.base_from_cam),
            flange_target_rot_deg: rot(&self.flange_from_target, &truth.flange_from_target),
            flange_target_trans_mm: trans(&self.flange_from_target, &truth.flange_from_target),
        }
    }
}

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
fn finished(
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

/// Calibrates with `method` from stereo observations: triangulates the board points, fits board
/// poses where the method needs them, and solves.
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
pub fn calibrate(
    method: Method,
    data: &CalibrationData,
    options: &SolveOptions,
) -> Result<HandEyeSolution> {
    match method {
        Method::XiePeng | Method::XiePengLs => {
            let stations = data.point_stations()?;
            let protocol = data.seed_protocol()?;
            let solve = if method == Method::XiePeng {
                xie_peng
            } else {
                xie_peng_ls
            };
            let (transforms, conditions) = solve(&stations, &protocol, &data.board, &options.seed)?;
            finished(
                method,
                transforms,
                Diagnostics {
                    conditions,
                    ..Diagnostics::default()
                },
            )
        }
        Method::MlRefine => {
            let start = match options.refine_from {
                Some(Method::MlRefine) => {
                    return Err(HandEyeError::MissingInput {
                        method: "ml-refine",
                        needs: "a closed-form method to start from, not itself",
                    });
                }
                Some(m) => calibrate(m, data, options)?,
                None => {
                    // The first that solves; if none does, the first one's error.
                    let mut start = calibrate(Method::XiePengLs, data, options);
                    for m in [Method::TsaiLenz, Method::Li] {
                        if start.is_ok() {
                            break;
                        }
                        if let Ok(s) = calibrate(m, data, options) {
                            start = Ok(s);
                        }
                    }
                    start?
                }
            };
            let refined = ml_refine(data, &start.transforms, &options.refine)?;
            finished(
                method,
                refined.transforms,
                Diagnostics {
                    sigma: Some(refined.sigma),
                    ..start.diagnostics
                },
            )
        }
        _ => calibrate_from_poses(method, &data.pose_pairs()?, options),
    }
}
