//! The solver's methods behind [`Calibrator`], as a run calls them.

use handeye_solver::eye_in_hand::calibrate_eye_in_hand;
use handeye_solver::{CalibrationData, Method, SeedProtocol, SolveOptions, View, calibrate};

use super::{Answer, Calibrator, MethodError, SetUp, StationSet, TrialData};

/// A method built into handeye, in the run's set-up, with the run's pixel noise for the methods
/// that weigh it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuiltIn {
    /// The method.
    pub method: Method,
    /// The set-up it calibrates: eye-in-hand data is solved by
    /// `handeye_solver::eye_in_hand::calibrate_eye_in_hand`, its answer in the eye-to-hand form.
    pub setup: SetUp,
    /// The scenario's pixel sigma, pixels: what `ml-refine` weighs the robot's pose noise
    /// against where the stations carry pose covariances.
    pub pixel_sigma_px: f64,
}

impl Calibrator for BuiltIn {
    /// The seed protocol for the seed methods, the spread stations for the rest.
    fn stations(&self) -> StationSet {
        if matches!(self.method, Method::XiePeng | Method::XiePengLs) {
            StationSet::Seed
        } else {
            StationSet::Spread
        }
    }

    fn setups(&self) -> &[SetUp] {
        &SetUp::ALL
    }

    fn cameras(&self) -> &[u32] {
        &[1, 2]
    }

    fn description(&self) -> String {
        self.method.description().into()
    }

    fn calibrate(
        &self,
        _trial: usize,
        data: TrialData<'_>,
        _seed_roles: Option<&SeedProtocol>,
    ) -> Result<Answer, MethodError> {
        match data {
            TrialData::Pair(data) => self.solve(data),
            TrialData::Left(data) => self.solve(data),
        }
    }
}

impl BuiltIn {
    /// The method on `data` (the pair's points or one camera's) in the run's set-up; an
    /// eye-in-hand answer in its eye-to-hand form.
    fn solve<const K: usize, P: View<K>>(
        &self,
        data: &CalibrationData<P>,
    ) -> Result<Answer, MethodError> {
        let options = self.options(data.stations.iter().any(|s| s.pose_covariance.is_some()));
        let (transforms, diagnostics) = match self.setup {
            SetUp::EyeToHand => {
                let solution = calibrate(self.method, data, &options)?;
                (solution.transforms, solution.diagnostics)
            }
            SetUp::EyeInHand => {
                let solution = calibrate_eye_in_hand(self.method, data, &options)?;
                (solution.transforms.eye_to_hand_form(), solution.diagnostics)
            }
        };
        Ok(Answer {
            transforms,
            rank_deficient: diagnostics.rank_deficient(),
            covariance: diagnostics.covariance,
        })
    }

    /// The solver's options for this method: the literal seed method's minimum-norm solution
    /// allowed, and, where the stations carry pose covariances (`robot_whitened`), ML with the
    /// robot's noise in its model (each station whitened by its pose covariance, weighed
    /// against the pixel noise).
    fn options(&self, robot_whitened: bool) -> SolveOptions {
        let mut options = SolveOptions::default();
        if self.method == Method::XiePeng {
            options.seed.allow_min_norm = true;
        }
        if robot_whitened {
            options.refine.pixel_sigma_px = Some(self.pixel_sigma_px);
        }
        options
    }
}
