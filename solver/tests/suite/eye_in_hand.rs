//! Eye-in-hand: the camera on the flange, the board in the cell. Every pose method and
//! `ml-refine` recover random ground truths exactly, the OpenCV baselines equal OpenCV's
//! eye-in-hand calls on noisy data, and degenerate or unsupported input is a typed error.

use handeye_solver::eye_in_hand::{
    EyeInHandTransforms, calibrate_eye_in_hand, calibrate_eye_in_hand_from_poses, eye_to_hand_form,
    eye_to_hand_form_of_data,
};
use handeye_solver::reference::exact_observations;
use handeye_solver::{
    Board, CalibrationData, HandEyeError, Method, Pose, PosePair, SolveOptions, StereoRig,
};
use nalgebra::{Translation3, UnitQuaternion};
use proptest::prelude::*;
use proptest::test_runner::Config;
use rand::Rng;

use super::common::{
    OPENCV_REFERENCES, fixture_dir, fixture_sets, json_matrix, json_pairs, random_rotation,
    random_unit, rng,
};

/// A random eye-in-hand cell and `n` flange poses from which the flange rig sees the board
/// 0.5-0.9 m ahead, turned 10-35 deg about random axes from facing it squarely.
fn random_cell(r: &mut impl Rng, n: usize) -> (EyeInHandTransforms, Vec<Pose>) {
    let flange_from_cam = Pose::from_parts(
        Translation3::new(
            r.random_range(-0.05..0.05),
            r.random_range(-0.05..0.05),
            r.random_range(0.05..0.12),
        ),
        random_rotation(r),
    );
    let base_from_target = Pose::from_parts(
        Translation3::new(
            r.random_range(0.4..0.8),
            r.random_range(-0.3..0.3),
            r.random_range(0.0..0.3),
        ),
        random_rotation(r),
    );
    let facing = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
    let flanges = (0..n)
        .map(|_| {
            let turn = UnitQuaternion::from_scaled_axis(
                random_unit(r) * r.random_range(10.0f64..35.0).to_radians(),
            );
            let cam_from_target = Pose::from_parts(
                Translation3::new(
                    r.random_range(-0.05..0.05),
                    r.random_range(-0.05..0.05),
                    r.random_range(0.5..0.9),
                ),
                turn * facing,
            );
            base_from_target * cam_from_target.inverse() * flange_from_cam.inverse()
        })
        .collect();
    (
        EyeInHandTransforms {
            flange_from_cam,
            base_from_target,
        },
        flanges,
    )
}

/// Exact eye-in-hand pose pairs.
fn exact_pairs(truth: &EyeInHandTransforms, flanges: &[Pose]) -> Vec<PosePair> {
    flanges
        .iter()
        .map(|a| PosePair {
            base_from_flange: *a,
            cam_from_target: (a * truth.flange_from_cam).inverse() * truth.base_from_target,
        })
        .collect()
}

/// Exact eye-in-hand stereo observations on the reference rig with a 7 x 5 board: observed in
/// the eye-to-hand form, whose form is the eye-in-hand data.
fn exact_data(truth: &EyeInHandTransforms, flanges: &[Pose]) -> CalibrationData {
    let form = truth.eye_to_hand_form();
    let inverted: Vec<Pose> = flanges.iter().map(|a| a.inverse()).collect();
    let rig = StereoRig::reference();
    let board = Board::grid(7, 5, 0.03);
    let stations = exact_observations(
        &rig,
        &board,
        &inverted,
        &form.base_from_cam,
        &form.flange_from_target,
    )
    .expect("the board in front of the flange rig");
    eye_to_hand_form_of_data(&CalibrationData {
        rig,
        board,
        stations,
        protocol: None,
    })
}

fn config() -> Config {
    Config {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2026),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// Noise-free eye-in-hand data in, the truth out to 1e-9 (rad, m): every pose method from
    /// poses, `tsai-lenz`, `li` and `ml-refine` from stereo observations.
    #[test]
    fn every_method_recovers_random_eye_in_hand_truths(seed in any::<u64>(), n in 5usize..16) {
        let mut r = rng(seed);
        let (truth, flanges) = random_cell(&mut r, n);
        let pairs = exact_pairs(&truth, &flanges);
        let data = exact_data(&truth, &flanges);
        let options = SolveOptions::default();
        let exact = |method: Method, e: handeye_solver::eye_in_hand::EyeInHandErrors| {
            let si = [
                e.flange_cam_rot_deg.to_radians(),
                e.flange_cam_trans_mm * 1e-3,
                e.base_target_rot_deg.to_radians(),
                e.base_target_trans_mm * 1e-3,
            ];
            prop_assert!(si.iter().all(|v| *v < 1e-9), "{method}: (rad, m, rad, m) {si:?}");
            Ok(())
        };
        for method in Method::ALL.into_iter().filter(|m| m.uses_poses_only()) {
            let s = calibrate_eye_in_hand_from_poses(method, &pairs, &options)
                .map_err(|e| TestCaseError::fail(format!("{method}: {e}")))?;
            exact(method, s.errors_against(&truth))?;
        }
        for method in [Method::TsaiLenz, Method::Li, Method::MlRefine] {
            let s = calibrate_eye_in_hand(method, &data, &options)
                .map_err(|e| TestCaseError::fail(format!("{method}: {e}")))?;
            exact(method, s.errors_against(&truth))?;
        }
    }
}

/// The form of the form is the data; the seed methods, which have no eye-in-hand form yet, say
/// so; flange turns about one axis are degenerate (a typed error, never an answer).
#[test]
fn unsupported_and_degenerate_eye_in_hand_input_is_a_typed_error() {
    let mut r = rng(7);
    let (truth, flanges) = random_cell(&mut r, 8);
    let pairs = exact_pairs(&truth, &flanges);
    assert_eq!(
        eye_to_hand_form(&eye_to_hand_form(&pairs)).len(),
        pairs.len()
    );
    for (a, b) in eye_to_hand_form(&eye_to_hand_form(&pairs))
        .iter()
        .zip(&pairs)
    {
        let gap =
            (a.base_from_flange.to_homogeneous() - b.base_from_flange.to_homogeneous()).amax();
        assert!(gap < 1e-14, "{gap:e}");
    }
    let data = exact_data(&truth, &flanges);
    for method in [Method::XiePeng, Method::XiePengLs] {
        let err = calibrate_eye_in_hand(method, &data, &SolveOptions::default()).unwrap_err();
        assert!(
            matches!(
                err,
                HandEyeError::NotInSetUp {
                    set_up: "eye-in-hand",
                    ..
                }
            ),
            "{method}: {err}"
        );
    }
    // Every station turned about the flange's own z axis from the first.
    let one_axis: Vec<Pose> = (0..8)
        .map(|i| flanges[0] * UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1 * i as f64))
        .collect();
    let pairs = exact_pairs(&truth, &one_axis);
    for method in Method::ALL.into_iter().filter(|m| m.uses_poses_only()) {
        match calibrate_eye_in_hand_from_poses(method, &pairs, &SolveOptions::default()) {
            Err(HandEyeError::Degenerate { .. } | HandEyeError::TranslationUnobservable { .. }) => {
            }
            other => panic!("{method}: expected a degenerate-input error, got {other:?}"),
        }
    }
}

/// Every OpenCV method of handeye, called eye-in-hand, equals OpenCV 5.1's own eye-in-hand
/// call to 1e-9 (entries, metres) on the 9 noisy sets of `fixtures/opencv-eye-in-hand`:
/// `T_ee_cam` for all, `T_base_target` for the AX=YB ones; Shiu-Ahmad equals
/// `peers/shiu_ahmad.py` on the same data.
#[test]
fn eye_in_hand_methods_equal_opencv_in_its_eye_in_hand_form() {
    let methods = OPENCV_REFERENCES
        .into_iter()
        .chain([(Method::ShiuAhmad, "py_SHIU_AHMAD")]);
    let sets = fixture_sets(&fixture_dir().join("../opencv-eye-in-hand"));
    assert_eq!(sets.len(), 9, "fixtures in opencv-eye-in-hand");
    let (mut compared, mut worst) = (0usize, 0.0f64);
    for (stem, json) in sets {
        assert_eq!(json["setup"], "eye-in-hand", "{stem}");
        let pairs = json_pairs(&json);
        for (method, name) in methods.clone() {
            let theirs = &json["methods"][name];
            assert_eq!(theirs["sound"], true, "{stem} {name}");
            let ours = calibrate_eye_in_hand_from_poses(method, &pairs, &SolveOptions::default())
                .unwrap_or_else(|e| panic!("{stem} {method}: {e}"));
            for (key, pose) in [
                ("T_ee_cam", ours.transforms.flange_from_cam),
                ("T_base_target", ours.transforms.base_from_target),
            ] {
                if let Some(m) = theirs.get(key) {
                    let diff = (pose.to_homogeneous() - json_matrix(m)).amax();
                    worst = worst.max(diff);
                    assert!(diff < 1e-9, "{stem} {method} {key}: {diff:e}");
                }
            }
            compared += 1;
        }
    }
    println!("{compared} eye-in-hand answers equal to the reference, largest gap {worst:.2e}");
    assert_eq!(compared, 72);
}
