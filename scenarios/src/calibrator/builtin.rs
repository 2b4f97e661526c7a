//! The solver's methods behind [`Calibrator`], as a run calls them.

use handeye_solver::{CalibrationData, Method, SeedProtocol, SolveOptions, calibrate};

use super::{Answer, Calibrator, MethodError, StationSet};

/// A method built into handeye, with the run's pixel noise for the methods that weigh it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuiltIn {
    /// The method.
    pub method: Method,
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

    fn description(&self) -> String {
        self.method.description().into()
    }

    fn calibrate(
        &self,
        _trial: usize,
        data: &CalibrationData,
        _seed_roles: Option<&SeedProtocol>,
    ) -> Result<Answer, MethodError> {
        let mut options = SolveOptions::default();
        if self.method == Method::XiePeng {
            options.seed.allow_min_norm = true;
        }
        // ML with the robot's noise in its model: each station whitened by its pose
        // covariance, weighed against the pixel noise.
        if data.stations.iter().any(|s| s.pose_covariance.is_some()) {
            options.refine.pixel_sigma_px = Some(self.pixel_sigma_px);
        }
        let solution = calibrate(self.method, data, &options)?;
        Ok(Answer {
            transforms: solution.transforms,
            rank_deficient: solution.diagnostics.rank_deficient(),
        })
    }
}
