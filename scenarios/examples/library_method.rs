//! A method of your own, written in Rust, run by handeye as a library next to the built-in
//! methods: `cargo run --release -p handeye-scenarios --example library_method`.
//!
//! The method here is "tsai-then-ml": Tsai-Lenz's closed form, then maximum-likelihood
//! refinement on the stereo reprojection error started from it. It implements
//! [`Calibrator`], is added to the experiment of a shipped scenario next to `tsai-lenz`, and the
//! example asserts what the run shows: starting from Tsai-Lenz, the refinement beats Tsai-Lenz.
#![allow(clippy::unwrap_used, clippy::expect_used)] // an example fails by panicking

use std::path::Path;
use std::sync::Arc;

use handeye_scenarios::calibrator::{Answer, Calibrator, MethodError, TrialData};
use handeye_scenarios::metric::Metric;
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::Scenario;
use handeye_solver::{Method, SeedProtocol, SolveOptions};

/// Tsai-Lenz, refined by maximum likelihood.
struct TsaiThenMl;

impl Calibrator for TsaiThenMl {
    fn calibrate(
        &self,
        _trial: usize,
        data: TrialData<'_>,
        _seed_roles: Option<&SeedProtocol>,
    ) -> Result<Answer, MethodError> {
        let options = SolveOptions {
            refine_from: Some(Method::TsaiLenz),
            ..SolveOptions::default()
        };
        // Both cameras' points (a method for one camera too matches on TrialData::Left).
        let solution = handeye_solver::calibrate(Method::MlRefine, data.pair()?, &options)?;
        Ok(solution.transforms.into())
    }

    fn description(&self) -> String {
        "Tsai-Lenz, refined by maximum likelihood".into()
    }
}

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("ci/analytic-exact-robot.toml");
    let scenario = Scenario::load(&path).expect("the shipped scenario loads");
    let mut experiment = Experiment::new(scenario, None, Some(8)).expect("a valid set-up");
    experiment
        .add_method("tsai-then-ml", Arc::new(TsaiThenMl))
        .expect("a free method name");
    let result = experiment.run(&|| {});
    let median_rot = |name: &str| {
        let s = result.summaries.iter().find(|s| s.method == name).unwrap();
        s.metric(Metric::BaseCamRot).unwrap().median
    };
    let (tsai, ours) = (median_rot("tsai-lenz"), median_rot("tsai-then-ml"));
    println!(
        "median rotation error of T_base_cam over {} trials: tsai-lenz {tsai:.5} deg, \
         tsai-then-ml {ours:.5} deg",
        result.trials
    );
    assert!(ours < tsai, "the refinement must beat its start");
}
