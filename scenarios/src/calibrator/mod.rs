//! Every method a run calibrates with, behind one trait: the built-in ones ([`BuiltIn`]), a Rust
//! crate's ([`Experiment::add_method`](crate::runner::Experiment::add_method)) and the scenario's
//! external programs ([`ExternalMethod`](crate::external::ExternalMethod)), each registered
//! under its name in the experiment's [`Registry`]. The runner, sweeps, reports and
//! `export`/`score` go through the registry only (`scenarios/examples/library_method.rs` adds a
//! method of its own).

mod builtin;
mod registry;

use std::sync::Arc;

pub use builtin::BuiltIn;
pub use registry::{Entry, Registry};

pub use handeye_solver::SetUp;

use handeye_solver::monocular::MonoCalibrationData;
use handeye_solver::{CalibrationData, HandEyeError, HandEyeTransforms, Mat12, SeedProtocol};
use serde::{Deserialize, Serialize};

/// What a method is given in one trial: the stations as the rig's cameras saw them.
#[derive(Debug, Clone, Copy)]
pub enum TrialData<'a> {
    /// Both cameras' points (`[rig] cameras = 2`).
    Pair(&'a CalibrationData),
    /// The left camera's alone (`[rig] cameras = 1`).
    Left(&'a MonoCalibrationData),
}

impl<'a> TrialData<'a> {
    /// Both cameras' points, for a method that takes only those; one camera's data is a failed
    /// trial saying so.
    pub fn pair(self) -> Result<&'a CalibrationData, MethodError> {
        match self {
            Self::Pair(data) => Ok(data),
            Self::Left(_) => Err(MethodError::Failed(
                "this method takes two cameras' points; it has no monocular form".into(),
            )),
        }
    }
}

/// The station set a method gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StationSet {
    /// The spread stations (what the AX=XB / AX=YB methods get).
    #[default]
    Spread,
    /// The seed protocol (home, translations, rotations), with their roles in the request.
    Seed,
}

impl StationSet {
    /// The name used in files and listings.
    pub fn name(self) -> &'static str {
        match self {
            StationSet::Spread => "spread",
            StationSet::Seed => "seed",
        }
    }
}

/// Where a method comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodKind {
    /// Built into handeye (`handeye_solver::Method`).
    BuiltIn,
    /// Added from Rust ([`Experiment::add_method`](crate::runner::Experiment::add_method)).
    Library,
    /// A program of the scenario's `[[external]]` (or answers scored in its place).
    External,
}

impl MethodKind {
    /// The name used in listings.
    pub fn name(self) -> &'static str {
        match self {
            MethodKind::BuiltIn => "built-in",
            MethodKind::Library => "library",
            MethodKind::External => "external",
        }
    }
}

/// A method's answer for one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answer {
    /// The two unknowns, in the set-up's eye-to-hand form (eye-in-hand: `base_from_cam` holds
    /// `flange_from_cam`, `flange_from_target` holds `base_from_target`; see
    /// `handeye_solver::eye_in_hand::EyeInHandTransforms::eye_to_hand_form`).
    pub transforms: HandEyeTransforms,
    /// Whether the method's equations were rank deficient (the literal `xie-peng`'s eq. 11).
    pub rank_deficient: bool,
    /// The covariance the method states for `transforms`, in `handeye_solver::ml_refine`'s
    /// parameters of the eye-to-hand form (`handeye_solver::uncertainty`); `None` where it
    /// states none.
    pub covariance: Option<Mat12>,
}

impl From<HandEyeTransforms> for Answer {
    fn from(transforms: HandEyeTransforms) -> Self {
        Self {
            transforms,
            rank_deficient: false,
            covariance: None,
        }
    }
}

/// Why a method has no answer for a trial; its text is the trial's failure message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MethodError {
    /// The solver refused the data (a built-in method, or a Rust one that calls the solver).
    #[error(transparent)]
    Solver(#[from] HandEyeError),
    /// The method's own account of why it has no answer.
    #[error("{0}")]
    Failed(String),
    /// An external process broke the protocol (a crash, a time-out, a malformed answer); it was
    /// killed and the next request starts a fresh one.
    #[error("{0}")]
    Fault(String),
}

/// A hand-eye method as a run uses it.
pub trait Calibrator: Send + Sync {
    /// Which station set it gets. Default: the spread stations.
    fn stations(&self) -> StationSet {
        StationSet::Spread
    }

    /// The set-ups it calibrates. Default: eye-to-hand.
    fn setups(&self) -> &[SetUp] {
        &[SetUp::EyeToHand]
    }

    /// The camera counts it calibrates from: 2, the stereo pair's points; 1, the left
    /// camera's alone ([`TrialData::Left`]). Default: two.
    fn cameras(&self) -> &[u32] {
        &[2]
    }

    /// This method as it joins a run in `setup` ([`Experiment::add_method`](crate::runner::Experiment::add_method)):
    /// a method whose requests or answers depend on the set-up (the Python package's, which
    /// names the unknowns of its answers) returns its form for it. Default: `None`, itself.
    fn for_setup(&self, _setup: SetUp) -> Option<Arc<dyn Calibrator>> {
        None
    }

    /// What it is, in one line (`handeye methods`).
    fn description(&self) -> String {
        "a method added from Rust".into()
    }

    /// Checks, before any trial, what it needs from this machine (an external program that
    /// starts); `Err` is a broken set-up (exit 2).
    fn preflight(&self) -> Result<(), String> {
        Ok(())
    }

    /// Sends what the method writes to stderr (an external program) to the file `path`.
    /// Default: nothing to send.
    fn log_to(&self, _path: &std::path::Path) -> std::io::Result<()> {
        Ok(())
    }

    /// Calibrates trial `trial` from `data` (the station set of [`Calibrator::stations`], robot
    /// poses as reported, image points as observed: both cameras' points, or the left camera's
    /// alone where `[rig] cameras = 1` and [`Calibrator::cameras`] lists 1); `seed_roles` says
    /// which station is which for the seed protocol. An `Err` fails this trial of the method
    /// with its text.
    fn calibrate(
        &self,
        trial: usize,
        data: TrialData<'_>,
        seed_roles: Option<&SeedProtocol>,
    ) -> Result<Answer, MethodError>;
}
