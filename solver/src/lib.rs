//! Hand-eye calibration of a six-axis robot and a camera rig (a rectified stereo pair, or one
//! camera), eye-to-hand (the rig in the cell) or eye-in-hand (the rig on the flange).
//!
//! Eye-to-hand, the robot holds a planar calibration board (the *target*) at its flange and the
//! rig is fixed in the robot's world: the crate estimates `base_from_cam` (the pose of the left
//! camera in the robot base frame) and `flange_from_target` (the board's mounting on the
//! flange) from robot poses and observations of the board (eye-in-hand, below, the camera on the
//! flange and the board in the cell), with:
//!
//! * the seed method of Xie & Peng (2018), literally ([`Method::XiePeng`]) and corrected
//!   ([`Method::XiePengLs`]);
//! * the AX=XB classics Tsai-Lenz, Shiu-Ahmad, Park-Martin, Horaud-Dornaika, Daniilidis and
//!   Andreff, and the AX=YB methods of Shah and Li: each one that OpenCV 5.1 implements is
//!   OpenCV's algorithm, answer for answer wherever OpenCV's answer is sound, and the variants
//!   that improve on it have names of their own (`andreff-refit`, `li-refit`);
//! * maximum-likelihood refinement on the reprojection error, the pair's or one camera's
//!   ([`Method::MlRefine`], [`ml_refine`], through the camera models' [`camera::Projection`]) and the Cramer-Rao bound of the whole problem ([`cramer_rao_bound`]);
//! * robust estimation by least median of squares ([`calibrate_robust`]) and a diagnosis of
//!   the usual set-up mistakes ([`diagnose`]);
//! * the camera model ([`camera`]: intrinsics and a lens model, none or OpenCV's `plumb_bob`,
//!   `rational_polynomial` and fisheye `equidistant`, projecting with its Jacobians and
//!   undistorting as OpenCV does, to 1e-9 px);
//! * the dot-grid detector and stereo matcher that turn a pair of rectified images into board
//!   points ([`detect`]);
//! * poses on two clocks ([`time`]: a stream's pose between its samples, the camera clock's
//!   offset from the robot's by angular-speed cross-correlation, keyframes of a dense stream);
//! * the board's pose from one camera's view ([`pnp`]: IPPE's two solutions refined by
//!   Levenberg-Marquardt, the planar ambiguity flagged; OpenCV's `solvePnP` to 1e-6), and
//!   calibration with the left camera alone ([`monocular`]: every method, `ml-refine` on the
//!   monocular reprojection error and its Cramer-Rao bound).
//!
//! Eye-in-hand data (the camera on the flange, the board in the cell) is calibrated by
//! [`eye_in_hand`], with every method: the seed methods in their own eye-in-hand form, the pose
//! methods and `ml-refine` in the data's eye-to-hand form (the robot poses inverted); the
//! [`SetUp`] names which is which.
//!
//! Every method answers with a [`HandEyeSolution`]: the two unknowns as [`HandEyeTransforms`]
//! and the method's [`Diagnostics`]. Start from [`calibrate`] (stereo observations of the board,
//! [`CalibrationData`]) or [`calibrate_from_poses`] (robot and board poses, [`PosePair`]);
//! `examples/` shows both on data of your own, read by the `poses` module (feature `files`:
//! KinHEC, merged and TUM pose files and the truth JSON, with the checks `handeye calibrate`
//! makes). [`reference`](mod@reference) builds the seed paper's synthetic set-up, the fixture
//! of tests, benches and examples; nothing in the library depends on it.
//!
//! It depends on nalgebra and nothing that renders or simulates, so it runs on a real robot's
//! data.
//!
//! # Conventions
//! * **Poses** are [`Pose`] (`nalgebra::Isometry3<f64>`) named `a_from_b`: the pose of frame `b`
//!   in frame `a`, mapping `b`-coordinates into `a`-coordinates (`p_a = a_from_b * p_b`). File
//!   formats spell the same thing `T_a_b`. Frames: `base` (robot base), `flange` (robot end
//!   flange, also called `ee`), `target` (calibration board), `cam` (the *left* rectified camera).
//! * **Camera optical frame**: x right, y down, z forward (along the optical axis).
//! * **Units**: metres and radians inside the library; pixels for image coordinates, with (0, 0)
//!   at the centre of the top-left pixel. Reports may convert to millimetres and degrees; every
//!   such field says so in its name (`_mm`, `_deg`).
//! * **Quaternions** are nalgebra's `UnitQuaternion`, whose coordinates are stored (i, j, k, w);
//!   wherever this crate reads or writes a quaternion as four numbers the order is named.
//! * **Unknowns**: every station obeys `base_from_flange_i * flange_from_target =
//!   base_from_cam * cam_from_target_i` (the AX=YB form with A = robot pose, X =
//!   `flange_from_target`, Y = `base_from_cam`, B = board pose in the camera).
//!
//! # Example
//! ```
//! use handeye_solver::{Method, SolveOptions, reference::ReferenceSetup};
//!
//! // The seed's reference rig and 13-station protocol, observed without noise.
//! let setup = ReferenceSetup::seed_protocol();
//! let data = setup.observe_exact().unwrap();
//! let options = SolveOptions::default();
//! for method in [Method::XiePengLs, Method::TsaiLenz, Method::MlRefine] {
//!     let solution = handeye_solver::calibrate(method, &data, &options).unwrap();
//!     let err = solution.errors_against(&setup.truth);
//!     assert!(err.base_cam_rot_deg < 1e-7 && err.base_cam_trans_mm < 1e-6, "{method}: {err:?}");
//! }
//! ```
#![deny(missing_docs)]

pub mod camera;
mod cramer_rao;
mod data;
pub mod design;
pub mod detect;
pub mod diagnose;
mod error;
pub mod error_size;
pub mod eye_in_hand;
mod geometry;
mod method;
mod methods;
pub mod monocular;
mod motion;
mod observability;
pub mod pnp;
#[cfg(feature = "files")]
pub mod poses;
pub mod quality;
pub mod reference;
mod refine;
pub mod rig;
mod robust;
pub mod scatter;
mod seed;
mod seed_protocol;
mod setup;
mod solution;
mod solve;
pub mod target;
pub mod time;
pub mod uncertainty;

pub use cramer_rao::{
    BoundProblem, Cameras, CramerRaoBound, RobotPoseNoise, bound_from_information, cramer_rao_bound,
};
pub use data::{
    Board, BoardPoint, CalibrationData, ObservedPoint, PointStation, PosePair, SeedProtocol,
    Station, StationObservation, View, fit_board_pose,
};
pub use error::HandEyeError;
pub use geometry::{Matrix4RowMajor, pose_from_matrix, pose_rows};
pub use method::{Method, SolveOptions, UnknownMethod};
pub use motion::PairPolicy;
pub use observability::Observability;
pub use refine::{Mat12, PoseSigma, RefineOptions, Refined, SolutionSigma, ml_refine};
pub use rig::{Rig, StereoPixel, StereoPixelCovariance, StereoRig};
pub use robust::{
    Rejection, RobustOptions, RobustSolution, calibrate_robust, reject_outliers, station_residuals,
};
pub use seed::SeedOptions;
pub use seed_protocol::{SEED_ROTATION_RAD, SEED_TRANSLATION_M, seed_stations};
pub use setup::{SetUp, UnknownSetUp};
pub use solution::{
    Diagnostics, EyeInHandErrors, EyeInHandTransforms, HandEyeSolution, HandEyeTransforms,
    PoseErrors, StepCondition,
};
pub use solve::{calibrate, calibrate_from_poses};

/// A rigid transform in metres; named `a_from_b` wherever it is stored (see the crate docs).
pub type Pose = nalgebra::Isometry3<f64>;

/// Result of every fallible function in this crate.
pub type Result<T, E = HandEyeError> = std::result::Result<T, E>;
