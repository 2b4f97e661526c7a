//! Eye-in-hand: the camera on the flange, the board in the cell. Every method recovers random
//! ground truths exactly (the seed methods from the seed protocol: the literal one up to its
//! unobservable direction), the OpenCV baselines equal OpenCV's eye-in-hand calls on noisy data,
//! and degenerate input is a typed error.

use handeye_solver::eye_in_hand::{
    EyeInHandTransforms, calibrate_eye_in_hand, calibrate_eye_in_hand_from_poses, eye_to_hand_form,
    eye_to_hand_form_of_data,
};
use handeye_solver::reference::exact_observations;
use handeye_solver::{
    Board, CalibrationData, Cameras, HandEyeError, Method, Pose, PosePair, PoseSigma,
    RobotPoseNoise, SeedOptions, SeedProtocol, SolveOptions, StereoRig, seed_stations,
};
use nalgebra::{Translation3, UnitQuaternion};
use proptest::prelude::*;
use proptest::test_runner::Config;
use rand::Rng;

use super::common::{
    OPENCV_REFERENCES, assert_eye_in_hand_bound_is_the_projections,
    assert_eye_in_hand_rms_at_bound, eye_in_hand_bound, fixture_dir, fixture_sets, json_matrix,
    json_pairs, random_rotation, random_unit, rng, with_pixel_noise,
};

/// A random eye-in-hand cell and `n` flange poses from which the flange rig sees the board
/// 0.5-0.9 m ahead, turned 10-35 deg about random axes from facing it squarely.
pub(super) fn random_cell(r: &mut impl Rng, n: usize) -> (EyeInHandTransforms, Vec<Pose>) {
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
pub(super) fn exact_pairs(truth: &EyeInHandTransforms, flanges: &[Pose]) -> Vec<PosePair> {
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
pub(super) fn exact_data(truth: &EyeInHandTransforms, flanges: &[Pose]) -> CalibrationData {
    let form = truth.eye_to_hand_form();
    let inverted: Vec<Pose> = flanges.iter().map(|a| a.inverse()).collect();
    let rig = StereoRig::reference();
    let board = Board::grid(7, 5, 0.03);
    let stations = exact_observations(
        &handeye_solver::Rig::from(rig),
        &board,
        &inverted,
        &form.base_from_cam,
        &form.flange_from_target,
    )
    .expect("the board in front of the flange rig");
    eye_to_hand_form_of_data(&CalibrationData {
        rig: rig.into(),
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

/// The form of the form is the data; flange turns about one axis are degenerate (a typed error,
/// never an answer).
#[test]
fn degenerate_eye_in_hand_input_is_a_typed_error() {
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

/// A random eye-in-hand cell observed at the seed protocol around one of its flange poses
/// (home, +-50 mm along the base axes, +-8 deg about the tool axes), with its protocol roles.
fn seed_cell(r: &mut impl Rng) -> (EyeInHandTransforms, CalibrationData) {
    let (truth, home) = random_cell(r, 1);
    let (flanges, protocol) = seed_stations(&home[0], 0.05, 8f64.to_radians());
    let data = CalibrationData {
        protocol: Some(protocol),
        ..exact_data(&truth, &flanges)
    };
    (truth, data)
}

/// The errors of `method`'s eye-in-hand answer in SI units (rad, m, rad, m).
fn errors_si(
    method: Method,
    data: &CalibrationData,
    options: &SolveOptions,
    truth: &EyeInHandTransforms,
) -> [f64; 4] {
    let s =
        calibrate_eye_in_hand(method, data, options).unwrap_or_else(|e| panic!("{method}: {e}"));
    let e = s.errors_against(truth);
    [
        e.flange_cam_rot_deg.to_radians(),
        e.flange_cam_trans_mm * 1e-3,
        e.base_target_rot_deg.to_radians(),
        e.base_target_trans_mm * 1e-3,
    ]
}

proptest! {
    #![proptest_config(config())]

    /// The seed methods eye-in-hand on the noise-free seed protocol: `xie-peng-ls` and
    /// `ml-refine` (which starts from it) recover the truth to 1e-9; the literal `xie-peng` is
    /// rank deficient with its one rotation, and with the minimum-norm option its rotation is
    /// exact and its translation wrong only along the rotation's axis (the flange x axis).
    #[test]
    fn the_seed_methods_recover_random_eye_in_hand_truths(seed in any::<u64>()) {
        let mut r = rng(seed);
        let (truth, data) = seed_cell(&mut r);
        let options = SolveOptions::default();
        for method in [Method::XiePengLs, Method::MlRefine] {
            let si = errors_si(method, &data, &options, &truth);
            prop_assert!(si.iter().all(|v| *v < 1e-9), "{method}: (rad, m, rad, m) {si:?}");
        }
        let literal = calibrate_eye_in_hand(Method::XiePeng, &data, &options);
        prop_assert!(
            matches!(literal, Err(HandEyeError::RankDeficient { .. })),
            "{literal:?}"
        );
        let min_norm = SolveOptions {
            seed: SeedOptions { allow_min_norm: true, ..SeedOptions::default() },
            ..options
        };
        let s = calibrate_eye_in_hand(Method::XiePeng, &data, &min_norm)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(s.diagnostics.rank_deficient());
        let e = s.errors_against(&truth);
        prop_assert!(e.flange_cam_rot_deg.to_radians() < 1e-9, "{e:?}");
        let gap = s.transforms.flange_from_cam.translation.vector
            - truth.flange_from_cam.translation.vector;
        prop_assert!(gap.y.abs() < 1e-9 && gap.z.abs() < 1e-9, "{gap:?}");
    }
}

/// The seed methods eye-in-hand on protocols that cannot determine the answer: every one a
/// typed error, the rotation handed back where only the translation is unobservable.
#[test]
fn degenerate_eye_in_hand_seed_protocols_are_typed_errors() {
    let mut r = rng(11);
    let (truth, data) = seed_cell(&mut r);
    let full = data.protocol.clone().expect("the seed protocol");
    let with = |protocol: SeedProtocol| CalibrationData {
        protocol: Some(protocol),
        ..data.clone()
    };
    let solve = |method, data: &CalibrationData| {
        calibrate_eye_in_hand(method, data, &SolveOptions::default())
    };
    // Rotations about the tool z axis only (stations 11 and 12 kept, the other rotations
    // dropped): the rotation, not the translation.
    let one_axis = CalibrationData {
        stations: [&data.stations[..7], &data.stations[11..]].concat(),
        protocol: Some(SeedProtocol {
            rotations: vec![7, 8],
            ..full.clone()
        }),
        ..data.clone()
    };
    match solve(Method::XiePengLs, &one_axis) {
        Err(HandEyeError::TranslationUnobservable {
            base_from_cam_rotation,
            ..
        }) => {
            let gap = (base_from_cam_rotation.matrix()
                - truth.flange_from_cam.rotation.to_rotation_matrix().matrix())
            .amax();
            assert!(gap < 1e-9, "{gap:e}");
        }
        other => panic!("expected TranslationUnobservable, got {other:?}"),
    }
    // Translations along x only (stations 1 and 2): the rotation about x is unobservable.
    let collinear = with(SeedProtocol {
        translations: vec![1, 2],
        ..full.clone()
    });
    for method in [Method::XiePengLs, Method::XiePeng] {
        match solve(method, &collinear) {
            Err(HandEyeError::Degenerate { .. } | HandEyeError::TooFewStations { .. }) => {}
            other => panic!("{method}: expected a degenerate-input error, got {other:?}"),
        }
    }
    // A rotation station named a translation, a translation named the literal rotation.
    let rotated = with(SeedProtocol {
        translations: vec![1, 3, 5, 7],
        ..full.clone()
    });
    let moved = with(SeedProtocol {
        rotations: vec![1],
        ..full.clone()
    });
    for (method, data) in [
        (Method::XiePengLs, &rotated),
        (Method::XiePeng, &rotated),
        (Method::XiePeng, &moved),
    ] {
        match solve(method, data) {
            Err(HandEyeError::Protocol { station, .. }) => assert!([1, 7].contains(&station)),
            other => panic!("{method}: expected a protocol error, got {other:?}"),
        }
    }
    // Stations with no seed roles (random flange poses).
    let (truth, flanges) = random_cell(&mut r, 8);
    let spread = exact_data(&truth, &flanges);
    for method in [Method::XiePengLs, Method::XiePeng] {
        match solve(method, &spread) {
            Err(HandEyeError::TooFewStations { .. }) => {}
            other => panic!("{method}: expected too few stations, got {other:?}"),
        }
    }
}

/// A fixed eye-in-hand cell of 15 well-spread stations, its exact stereo observations and its
/// Cramer-Rao bound at `pixel_sigma_px`.
fn bound_cell(
    pixel_sigma_px: f64,
) -> (
    EyeInHandTransforms,
    Vec<Pose>,
    CalibrationData,
    handeye_solver::eye_in_hand::EyeInHandBound,
) {
    let (truth, flanges) = random_cell(&mut rng(2026), 15);
    let data = exact_data(&truth, &flanges);
    let bound = eye_in_hand_bound(
        Cameras::Stereo,
        (&data.rig, &data.board),
        &flanges,
        &truth,
        pixel_sigma_px,
        RobotPoseNoise::Exact,
    )
    .expect("a well-spread cell has a bound");
    (truth, flanges, data, bound)
}

/// ml-refine is efficient eye-in-hand: over 400 trials at 0.1 px its RMS error of each of the
/// four figures is within 10 % of the eye-in-hand Cramer-Rao bound.
#[test]
fn ml_refine_reaches_the_eye_in_hand_bound() {
    let sigma_px = 0.1;
    let (truth, _, exact, bound) = bound_cell(sigma_px);
    assert_eye_in_hand_rms_at_bound("0.1 px", 400, &bound.sigma, |t| {
        let noisy = with_pixel_noise(&exact, sigma_px, &mut rng(5000 + t));
        calibrate_eye_in_hand(Method::MlRefine, &noisy, &SolveOptions::default())
            .unwrap_or_else(|e| panic!("trial {t}: {e}"))
            .errors_against(&truth)
    });
}

/// The eye-in-hand bound, checked independently of the eye-to-hand form it is computed in: the
/// Fisher information of the eye-in-hand projection `(T_base_flange_i T_flange_cam)^-1
/// T_base_target b_j`, differentiated numerically in right perturbations of both unknowns, gives
/// the same four figures to 1e-5 (relative), with and without robot pose noise carried by
/// the adjoint.
#[test]
fn the_eye_in_hand_bound_matches_finite_differences_of_its_own_projection() {
    let sigma_px = 0.1;
    let (truth, flanges, exact, bound) = bound_cell(sigma_px);
    let stations: Vec<(Pose, Vec<usize>)> = exact
        .stations
        .iter()
        .zip(&flanges)
        .map(|(s, f)| (*f, s.points.iter().map(|o| o.id).collect()))
        .collect();
    assert_eye_in_hand_bound_is_the_projections(
        (&exact.rig, &exact.board),
        &truth,
        &stations,
        (sigma_px, false),
        &bound.sigma,
    );
    // Robot noise: per-axis in the flange frame equals the same covariance given per station,
    // grows the bound, and ml-refine whitens by it alike (per-axis option or per-station).
    let robot = PoseSigma {
        rotation_rad: 2e-4,
        translation_m: 1e-4,
    };
    let with_noise = |noise| {
        eye_in_hand_bound(
            Cameras::Stereo,
            (&exact.rig, &exact.board),
            &flanges,
            &truth,
            sigma_px,
            noise,
        )
        .unwrap()
    };
    let per_axis = with_noise(RobotPoseNoise::PerAxis(robot));
    let covariances = vec![robot.covariance(); flanges.len()];
    let per_station = with_noise(RobotPoseNoise::PerStation(&covariances));
    assert_eq!(per_axis, per_station);
    assert!(per_axis.sigma.flange_cam_trans_mm > bound.sigma.flange_cam_trans_mm);
    let noisy = with_pixel_noise(&exact, sigma_px, &mut rng(9));
    let mut options = SolveOptions::default();
    options.refine.pixel_sigma_px = Some(sigma_px);
    options.refine.robot_pose_sigma = Some(robot);
    let by_option = calibrate_eye_in_hand(Method::MlRefine, &noisy, &options).unwrap();
    let mut given = noisy.clone();
    for s in &mut given.stations {
        s.pose_covariance = Some(robot.covariance());
    }
    options.refine.robot_pose_sigma = None;
    let by_station = calibrate_eye_in_hand(Method::MlRefine, &given, &options).unwrap();
    assert_eq!(by_option.transforms, by_station.transforms);
    let short = eye_in_hand_bound(
        Cameras::Stereo,
        (&exact.rig, &exact.board),
        &flanges,
        &truth,
        sigma_px,
        RobotPoseNoise::PerStation(&covariances[1..]),
    );
    assert!(
        matches!(short, Err(HandEyeError::Mismatch { .. })),
        "{short:?}"
    );
}
