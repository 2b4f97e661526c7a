//! The quality figures without ground truth: zero at the truth on exact data in both set-ups
//! and with one camera, the size of a known error away from it, and the leave-one-out figure
//! through any solver.

use handeye_solver::eye_in_hand::{EyeInHandTransforms, eye_to_hand_form};
use handeye_solver::quality::{consistency_residual_m, leave_one_out_m, reprojection_rms_px};
use handeye_solver::{HandEyeTransforms, Method, Pose, SetUp, SolveOptions, calibrate_from_poses};
use nalgebra::Translation3;

use super::common::{reference, rng};
use super::eye_in_hand::{exact_data, exact_pairs, random_cell};

/// `truth` with the camera moved 1 mm along the base y axis (across the reference view).
fn moved(truth: &HandEyeTransforms) -> HandEyeTransforms {
    HandEyeTransforms {
        base_from_cam: Translation3::new(0.0, 1e-3, 0.0) * truth.base_from_cam,
        ..*truth
    }
}

#[test]
fn quality_figures_vanish_at_the_truth_and_see_a_known_error() {
    let setup = reference();
    let data = setup.observe_exact().unwrap();
    let mono = setup.observe_exact_monocular().unwrap();
    let pairs = setup.exact_pose_pairs();
    let truth = setup.truth;
    let e2h = SetUp::EyeToHand;
    assert!(reprojection_rms_px(e2h, &data, &truth).unwrap() < 1e-9);
    assert!(reprojection_rms_px(e2h, &mono, &truth).unwrap() < 1e-9);
    assert!(consistency_residual_m(&pairs, &truth).unwrap() < 1e-12);
    // A camera 1 mm off: every station's board 1 mm off, some pixels off.
    let off = moved(&truth);
    let c = consistency_residual_m(&pairs, &off).unwrap();
    assert!((c - 1e-3).abs() < 1e-9, "{c}");
    assert!(reprojection_rms_px(e2h, &data, &off).unwrap() > 0.5);
    // Leave one out through a solver: exact data give the truth without any station.
    let solve = |i: usize| {
        let rest: Vec<_> = pairs
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != i)
            .map(|p| *p.1)
            .collect();
        calibrate_from_poses(Method::ParkMartin, &rest, &SolveOptions::default())
            .ok()
            .map(|s| s.transforms)
    };
    assert!(leave_one_out_m(&pairs, solve).unwrap() < 1e-9);
    assert_eq!(leave_one_out_m(&pairs, |_| None), None);
}

#[test]
fn eye_in_hand_quality_figures_take_the_data_as_it_comes() {
    let (cell, flanges): (EyeInHandTransforms, Vec<Pose>) = random_cell(&mut rng(41), 10);
    let data = exact_data(&cell, &flanges);
    let pairs = exact_pairs(&cell, &flanges);
    let form = cell.eye_to_hand_form();
    let e = SetUp::EyeInHand;
    assert!(reprojection_rms_px(e, &data, &form).unwrap() < 1e-9);
    assert!(consistency_residual_m(&eye_to_hand_form(&pairs), &form).unwrap() < 1e-12);
    assert!(reprojection_rms_px(e, &data, &moved(&form)).unwrap() > 0.5);
}
