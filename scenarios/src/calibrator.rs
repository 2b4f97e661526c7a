//! Methods a Rust crate brings: implement [`Calibrator`] and add it to an
//! [`Experiment`](crate::runner::Experiment) or a [`Sweep`](crate::sweep::Sweep), and it runs next
//! to the built-in methods with the same data, metrics, positioning test, bound and reports
//! (`scenarios/examples/library_method.rs`).

use handeye_solver::{CalibrationData, HandEyeTransforms, SeedProtocol};

use crate::scenario::ExternalStations;

/// A hand-eye method that is not built into handeye.
pub trait Calibrator: Send + Sync {
    /// Which station set it gets. Default: the spread stations.
    fn stations(&self) -> ExternalStations {
        ExternalStations::Spread
    }

    /// Calibrates trial `trial` from `data` (the station set of [`Calibrator::stations`], robot
    /// poses as reported, image points as observed); `seed_roles` says which station is which
    /// for the seed protocol. An `Err` fails this trial of the method with its text.
    fn calibrate(
        &self,
        trial: usize,
        data: &CalibrationData,
        seed_roles: Option<&SeedProtocol>,
    ) -> Result<HandEyeTransforms, String>;
}
