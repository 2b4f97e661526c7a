//! Noise-free ground truth in, ground truth out: every method, random ground truths and station
//! sets, a fixed number of cases.

use handeye_solver::{Method, PairPolicy, SolveOptions, calibrate, calibrate_from_poses};
use proptest::prelude::*;
use proptest::test_runner::Config;

use super::common::*;

const TOL_RAD: f64 = 1e-9;
const TOL_M: f64 = 1e-9;

/// 48 cases from a fixed seed, so CI is reproducible; `HANDEYE_PROPTEST_CASES=N` and
/// `HANDEYE_PROPTEST_SEED=S` explore further.
fn config() -> Config {
    let env = |name: &str| std::env::var(name).ok().and_then(|v| v.parse::<u64>().ok());
    Config {
        cases: env("HANDEYE_PROPTEST_CASES").map_or(48, |n| n as u32),
        rng_seed: proptest::test_runner::RngSeed::Fixed(
            env("HANDEYE_PROPTEST_SEED").unwrap_or(2018),
        ),
        failure_persistence: None,
        ..Config::default()
    }
}

fn assert_exact(method: Method, errors: [f64; 4]) -> Result<(), TestCaseError> {
    prop_assert!(
        errors[0] < TOL_RAD && errors[2] < TOL_RAD && errors[1] < TOL_M && errors[3] < TOL_M,
        "{method}: errors (rad, m, rad, m) {errors:?}"
    );
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn pose_methods_recover_random_ground_truths(seed in any::<u64>(), n in 4usize..20, consecutive in any::<bool>()) {
        let mut r = rng(seed);
        let (truth, home) = random_setup(&mut r);
        let robot = random_stations(&mut r, &home, n);
        let pairs = exact_pairs(&truth, &robot);
        let options = SolveOptions {
            pair_policy: if consecutive { PairPolicy::Consecutive } else { PairPolicy::All },
            ..SolveOptions::default()
        };
        for method in Method::ALL.into_iter().filter(|m| m.uses_poses_only()) {
            let solution = calibrate_from_poses(method, &pairs, &options)
                .map_err(|e| TestCaseError::fail(format!("{method}: {e}")))?;
            assert_exact(method, errors_si(&solution, &truth))?;
        }
    }

    #[test]
    fn seed_methods_and_ml_recover_random_ground_truths(seed in any::<u64>(), k in 3usize..6, m in 2usize..5) {
        let mut r = rng(seed);
        let (truth, home) = random_setup(&mut r);
        let (robot, protocol) = random_protocol(&mut r, &home, k, m);
        let data = exact_data(&truth, &robot, Some(protocol));
        let options = SolveOptions::default();
        for method in [Method::XiePengLs, Method::MlRefine, Method::TsaiLenz, Method::Li] {
            let solution = calibrate(method, &data, &options)
                .map_err(|e| TestCaseError::fail(format!("{method}: {e}")))?;
            assert_exact(method, errors_si(&solution, &truth))?;
        }
    }

    #[test]
    fn ml_refine_converges_from_a_perturbed_start(seed in any::<u64>()) {
        let mut r = rng(seed);
        let (truth, home) = random_setup(&mut r);
        let robot = random_stations(&mut r, &home, 8);
        let data = exact_data(&truth, &robot, None);
        let nudge = |p: &handeye_solver::Pose, r: &mut rand_chacha::ChaCha8Rng| {
            nalgebra::Translation3::from(random_unit(r) * 0.01)
                * p
                * nalgebra::UnitQuaternion::from_scaled_axis(random_unit(r) * 0.02)
        };
        let start = handeye_solver::HandEyeTransforms {
            base_from_cam: nudge(&truth.base_from_cam, &mut r),
            flange_from_target: nudge(&truth.flange_from_target, &mut r),
        };
        let refined = handeye_solver::ml_refine(&data, &start, &Default::default())
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let e = refined.transforms.errors_against(&truth);
        prop_assert!(e.base_cam_rot_deg.to_radians() < TOL_RAD && e.base_cam_trans_mm * 1e-3 < TOL_M, "{e:?}");
        prop_assert!(refined.rms_px < 1e-8, "rms {}", refined.rms_px);
    }
}

/// The literal method on its own protocol (three translations, one rotation) recovers the
/// rotation exactly but cannot determine the translation: a typed error by default, and with the
/// minimum-norm option a result that is far off although every equation holds.
#[test]
fn literal_xie_peng_is_rank_deficient_with_one_rotation() {
    let setup = reference();
    let data = setup.observe_exact().unwrap();
    let err = calibrate(Method::XiePeng, &data, &SolveOptions::default()).unwrap_err();
    let handeye_solver::HandEyeError::RankDeficient {
        singular_values, ..
    } = err
    else {
        panic!("expected RankDeficient, got {err}");
    };
    assert!(
        singular_values[2] < 1e-12 * singular_values[0],
        "{singular_values:?}"
    );

    let mut options = SolveOptions::default();
    options.seed.allow_min_norm = true;
    let solution = calibrate(Method::XiePeng, &data, &options).unwrap();
    assert!(
        solution.diagnostics.rank_deficient(),
        "{:?}",
        solution.diagnostics.conditions
    );
    let e = solution.errors_against(&setup.truth);
    assert!(e.base_cam_rot_deg < 1e-9, "rotation is observable: {e:?}");
    assert!(
        e.base_cam_trans_mm > 50.0,
        "minimum-norm translation should be far off: {e:?}"
    );
}

/// With a second rotation about a non-parallel axis the corrected method is exact on the same
/// data where the literal one is not.
#[test]
fn corrected_seed_method_is_exact_on_the_reference_protocol() {
    let setup = reference();
    let data = setup.observe_exact().unwrap();
    let solution = calibrate(Method::XiePengLs, &data, &SolveOptions::default()).unwrap();
    let e = errors_si(&solution, &setup.truth);
    assert!(e.iter().all(|v| *v < 1e-9), "{e:?}");
    assert!(
        solution
            .diagnostics
            .conditions
            .iter()
            .all(|c| c.relative_min_singular_value > 1e-3)
    );
    assert!(!solution.diagnostics.rank_deficient());
}

/// Station roles can be inferred from the robot poses.
#[test]
fn seed_protocol_is_classified_from_robot_poses() {
    let setup = reference();
    let mut data = setup.observe_exact().unwrap();
    data.protocol = None;
    assert_eq!(data.seed_protocol().unwrap(), setup.protocol);
}

#[test]
fn method_names_round_trip() {
    for m in Method::ALL {
        assert_eq!(m.name().parse::<Method>().unwrap(), m);
    }
    assert!("tsai".parse::<Method>().is_err());
}

/// The deterministic spread station set is well conditioned and fully visible on the reference
/// rig, so benches and demos can rely on it.
#[test]
fn spread_stations_are_visible_and_well_spread() {
    use handeye_solver::{Observability, PairPolicy};
    for n in [5, 20, 100] {
        let setup = handeye_solver::reference::ReferenceSetup::spread(n);
        let data = setup.observe_exact().unwrap();
        assert_eq!(data.stations.len(), n);
        assert!(
            data.stations.iter().all(|s| s.points.len() == 88),
            "board leaves the view at n={n}"
        );
        let o = Observability::of_pose_pairs(&setup.exact_pose_pairs(), PairPolicy::All, 0.01);
        assert!(o.rotation_axis_spread_deg > 40.0, "{o:?}");
        let s = calibrate(Method::MlRefine, &data, &SolveOptions::default()).unwrap();
        assert!(errors_si(&s, &setup.truth).iter().all(|e| *e < 1e-9));
    }
}

/// Regression: a 4-station consecutive set (3 motions) whose Park-Martin polar factor was
/// orthogonal only to ~1e-9 was rejected as "non-finite"; it is now projected onto SO(3).
#[test]
fn park_martin_with_three_motions_is_exact() {
    let mut r = rng(18332200652464311286);
    let (truth, home) = random_setup(&mut r);
    let pairs = exact_pairs(&truth, &random_stations(&mut r, &home, 4));
    let options = SolveOptions {
        pair_policy: PairPolicy::Consecutive,
        ..SolveOptions::default()
    };
    let solution = calibrate_from_poses(Method::ParkMartin, &pairs, &options).unwrap();
    assert!(errors_si(&solution, &truth).iter().all(|e| *e < 1e-9));
}

/// Where OpenCV's Tsai breaks: with `base_from_cam` a half turn its Gibbs vector diverges, and
/// handeye's quarter-turn substitution (applied only there) still recovers the truth; every other
/// pose method does too.
#[test]
fn a_half_turn_camera_is_recovered() {
    let mut r = rng(5);
    let (mut truth, home) = random_setup(&mut r);
    let robot = random_stations(&mut r, &home, 10);
    truth.base_from_cam.rotation = nalgebra::UnitQuaternion::from_axis_angle(
        &nalgebra::Vector3::y_axis(),
        std::f64::consts::PI,
    );
    let pairs = exact_pairs(&truth, &robot);
    for method in Method::ALL.into_iter().filter(|m| m.uses_poses_only()) {
        let solution = calibrate_from_poses(method, &pairs, &SolveOptions::default())
            .unwrap_or_else(|e| panic!("{method}: {e}"));
        let e = errors_si(&solution, &truth);
        assert!(e.iter().all(|v| *v < 1e-9), "{method}: {e:?}");
    }
}
