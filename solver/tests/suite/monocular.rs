//! One camera: every method noise-free to 1e-9 from the left camera's views alone (board poses
//! by PnP), the monocular Cramer-Rao bound against finite differences of the monocular
//! projection, ml-refine at that bound over 400 trials, and what a second camera buys; the same
//! eye-in-hand (the camera on the flange).

use handeye_solver::eye_in_hand::{EyeInHandBound, EyeInHandTransforms, calibrate_eye_in_hand};
use handeye_solver::monocular::MonoCalibrationData;
use handeye_solver::reference::exact_observations;
use handeye_solver::{
    Board, Cameras, HandEyeError, HandEyeTransforms, Method, Pose, PoseSigma, RobotPoseNoise,
    SetUp, SolveOptions, StereoRig, calibrate, seed_stations,
};
use nalgebra::{SVector, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rand_distr::{Distribution, Normal};

use super::common::*;
use super::eye_in_hand::random_cell;

/// Exact monocular observations of a set-up on the reference rig with an 11 x 8 board.
fn exact_mono(
    truth: &HandEyeTransforms,
    robot: &[Pose],
    protocol: Option<handeye_solver::SeedProtocol>,
) -> MonoCalibrationData {
    let rig = StereoRig::reference();
    let board = Board::reference();
    let stations = exact_observations(
        &handeye_solver::Rig::from(rig),
        &board,
        robot,
        &truth.base_from_cam,
        &truth.flange_from_target,
    )
    .expect("board in front of the camera");
    MonoCalibrationData {
        rig: rig.into(),
        board,
        stations,
        protocol,
    }
}

/// `data` with independent Gaussian noise of `sigma` pixels on every image coordinate.
fn with_noise(data: &MonoCalibrationData, sigma: f64, seed: u64) -> MonoCalibrationData {
    let normal = Normal::new(0.0, sigma).unwrap();
    let mut r = rng(seed);
    let mut noisy = data.clone();
    for p in noisy.stations.iter_mut().flat_map(|s| s.points.iter_mut()) {
        p.pixel.x += normal.sample(&mut r);
        p.pixel.y += normal.sample(&mut r);
    }
    noisy
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    /// Every method from one camera's exact views recovers random ground truths to 1e-9 (the
    /// literal seed method is rank deficient, as with two cameras).
    #[test]
    fn every_method_recovers_the_truth_with_one_camera(seed in any::<u64>(), n in 6usize..16) {
        let mut r = rng(seed);
        let (truth, home) = random_setup(&mut r);
        let spread = exact_mono(&truth, &random_stations(&mut r, &home, n), None);
        let (robot, protocol) = random_protocol(&mut r, &home, 3, 3);
        let seed_set = exact_mono(&truth, &robot, Some(protocol));
        for method in Method::ALL {
            let seed_method = matches!(method, Method::XiePeng | Method::XiePengLs);
            let data = if seed_method { &seed_set } else { &spread };
            match calibrate(method, data, &SolveOptions::default()) {
                Ok(solution) => {
                    let e = errors_si(&solution, &truth);
                    prop_assert!(
                        e[0] < 1e-9 && e[1] < 1e-9 && e[2] < 1e-9 && e[3] < 1e-9,
                        "{method}: errors (rad, m, rad, m) {e:?}"
                    );
                    prop_assert!(data.board_poses().unwrap().iter().all(|p| p.rms_px < 1e-7));
                }
                Err(HandEyeError::RankDeficient { .. }) if method == Method::XiePeng => {}
                Err(e) => return Err(TestCaseError::fail(format!("{method}: {e}"))),
            }
        }
    }
}

/// A station whose view has fewer than four board points is an error naming the station.
#[test]
fn a_view_without_a_board_pose_names_its_station() {
    let setup = reference();
    let mut data = setup.observe_exact_monocular().unwrap();
    data.stations[3].points.truncate(3);
    let err = calibrate(Method::TsaiLenz, &data, &SolveOptions::default()).unwrap_err();
    assert!(
        matches!(&err, HandEyeError::Protocol { station: 3, reason } if reason.contains("too few")),
        "{err}"
    );
}

/// The left camera's view of exact stereo data keeps every station and point with its left
/// image position, and calibrates alone to the truth.
#[test]
fn the_left_view_of_stereo_data_calibrates_alone() {
    let setup = reference();
    let stereo = setup.observe_exact().unwrap();
    let mono = MonoCalibrationData::left_view_of(&stereo);
    assert_eq!(mono.stations.len(), stereo.stations.len());
    for (m, s) in mono.stations.iter().zip(&stereo.stations) {
        assert_eq!(m.base_from_flange, s.base_from_flange);
        let left: Vec<_> = s.points.iter().map(|p| (p.id, p.pixel.left)).collect();
        let seen: Vec<_> = m.points.iter().map(|p| (p.id, p.pixel)).collect();
        assert_eq!(seen, left);
    }
    for method in [Method::TsaiLenz, Method::MlRefine] {
        let answer = calibrate(method, &mono, &SolveOptions::default()).unwrap();
        let e = errors_si(&answer, &setup.truth);
        assert!(e.iter().all(|v| *v < 1e-9), "{method}: {e:?}");
    }
}

/// The reference spread set of 15 stations, its exact monocular views and the monocular bound.
fn mono_cell(sigma_px: f64) -> (HandEyeTransforms, Vec<Pose>, MonoCalibrationData, [f64; 4]) {
    let setup = handeye_solver::reference::ReferenceSetup::spread(15);
    let data = exact_mono(&setup.truth, &setup.base_from_flange, None);
    let bound = bound_of(
        (SetUp::EyeToHand, Cameras::Left),
        &data.rig,
        &data.board,
        &setup.base_from_flange,
        &setup.truth,
        sigma_px,
        RobotPoseNoise::Exact,
    )
    .unwrap()
    .sigma;
    let b = [
        bound.base_cam_rot_deg,
        bound.base_cam_trans_mm,
        bound.flange_target_rot_deg,
        bound.flange_target_trans_mm,
    ];
    (setup.truth, setup.base_from_flange, data, b)
}

/// The monocular bound, independently: the Fisher information of the left camera's pixels of
/// every seen point, differentiated numerically in the bound's parameters (a left perturbation
/// of `cam_from_base`, a right one of `flange_from_target`), gives its four figures to 1e-5.
/// With two cameras the bound is smaller, most of all in translation.
#[test]
fn the_monocular_bound_matches_finite_differences_of_its_projection() {
    let sigma_px = 0.1;
    let (truth, flanges, exact, bound) = mono_cell(sigma_px);
    let cam_from_base = truth.base_from_cam.inverse();
    let pixels = |p: &SVector<f64, 12>| -> Vec<f64> {
        let left = Pose::from_parts(
            Translation3::new(p[3], p[4], p[5]),
            UnitQuaternion::from_scaled_axis(Vector3::new(p[0], p[1], p[2])),
        ) * cam_from_base;
        let right = truth.flange_from_target
            * Pose::from_parts(
                Translation3::new(p[9], p[10], p[11]),
                UnitQuaternion::from_scaled_axis(Vector3::new(p[6], p[7], p[8])),
            );
        let mut out = Vec::new();
        for (s, f) in exact.stations.iter().zip(&flanges) {
            for o in &s.points {
                let q = left * f * right * exact.board.points[o.id];
                let px = exact.rig.left.project(&q).unwrap();
                out.extend([px.x, px.y]);
            }
        }
        out
    };
    let ours = finite_difference_sigma(pixels, sigma_px);
    for (a, b) in ours.iter().zip(bound) {
        assert!(
            ((a - b) / b).abs() < 1e-5,
            "finite differences {ours:?}, bound {bound:?}"
        );
    }
    let stereo = bound_of(
        (SetUp::EyeToHand, Cameras::Stereo),
        &exact.rig,
        &exact.board,
        &flanges,
        &truth,
        sigma_px,
        RobotPoseNoise::Exact,
    )
    .unwrap()
    .sigma;
    let stereo = [
        stereo.base_cam_rot_deg,
        stereo.base_cam_trans_mm,
        stereo.flange_target_rot_deg,
        stereo.flange_target_trans_mm,
    ];
    let ratios: Vec<f64> = bound.iter().zip(stereo).map(|(m, s)| m / s).collect();
    println!("monocular bound {bound:?}, stereo {stereo:?}: ratios {ratios:.3?}");
    assert!(ratios.iter().all(|r| *r > 1.0), "{ratios:?}");
}

/// ml-refine is efficient with one camera: over 400 trials at 0.1 px its RMS error of each
/// figure is within 10 % of the monocular Cramer-Rao bound.
#[test]
fn ml_refine_reaches_the_monocular_bound() {
    let sigma_px = 0.1;
    let (truth, _, exact, bound) = mono_cell(sigma_px);
    let trials = 400;
    let mut sum_sq = [0.0f64; 4];
    for t in 0..trials {
        let noisy = with_noise(&exact, sigma_px, 9000 + t);
        let mono = calibrate(Method::MlRefine, &noisy, &SolveOptions::default())
            .unwrap_or_else(|e| panic!("trial {t}: {e}"));
        let e = errors_si(&mono, &truth);
        let values = [e[0].to_degrees(), e[1] * 1e3, e[2].to_degrees(), e[3] * 1e3];
        for (s, v) in sum_sq.iter_mut().zip(values) {
            *s += v * v;
        }
    }
    let ratios: Vec<f64> = sum_sq
        .iter()
        .zip(bound)
        .map(|(s, b)| (s / trials as f64).sqrt() / b)
        .collect();
    println!("{trials} trials at {sigma_px} px: ml-refine RMS / monocular bound {ratios:.3?}");
    assert!(ratios.iter().all(|r| (0.9..=1.1).contains(r)), "{ratios:?}");
}

/// What the second camera buys on the reference spread set at 0.1 px, 200 trials each: ml-refine is 1.4-1.6x better with two cameras (the bound's sqrt 2:
/// with the board's model known, the second view doubles the measurements), but the closed
/// forms are better with one: the PnP board pose fits the reprojection error, while the stereo
/// one (Kabsch on triangulated points) weighs the triangulation's depth noise, 5x its lateral
/// noise at 0.8 m and 150 mm baseline, like the lateral.
#[test]
fn what_a_second_camera_buys() {
    let sigma_px = 0.1;
    let setup = handeye_solver::reference::ReferenceSetup::spread(15);
    let mono = exact_mono(&setup.truth, &setup.base_from_flange, None);
    let stereo = handeye_solver::CalibrationData {
        rig: mono.rig,
        board: mono.board.clone(),
        stations: exact_observations(
            &mono.rig,
            &mono.board,
            &setup.base_from_flange,
            &setup.truth.base_from_cam,
            &setup.truth.flange_from_target,
        )
        .unwrap(),
        protocol: None,
    };
    let trials = 200;
    for (method, low, high) in [
        (Method::TsaiLenz, 0.5, 0.8),
        (Method::Shah, 0.5, 0.85),
        (Method::MlRefine, 1.3, 1.7),
    ] {
        let (mut one, mut two) = ([0.0f64; 2], [0.0f64; 2]);
        for t in 0..trials {
            let noisy = with_noise(&mono, sigma_px, 100 + t);
            let solution = calibrate(method, &noisy, &SolveOptions::default()).unwrap();
            let e = errors_si(&solution, &setup.truth);
            (one[0], one[1]) = (one[0] + e[0] * e[0], one[1] + e[1] * e[1]);
            let noisy = with_pixel_noise(&stereo, sigma_px, &mut rng(100 + t));
            let solution =
                handeye_solver::calibrate(method, &noisy, &SolveOptions::default()).unwrap();
            let e = errors_si(&solution, &setup.truth);
            (two[0], two[1]) = (two[0] + e[0] * e[0], two[1] + e[1] * e[1]);
        }
        let ratio = [0, 1].map(|k| (one[k] / two[k]).sqrt());
        println!(
            "{method}: RMS error with one camera / with two: rotation {:.2}, translation {:.2}",
            ratio[0], ratio[1]
        );
        assert!(
            ratio.iter().all(|r| (low..high).contains(r)),
            "{method}: {ratio:?}"
        );
    }
}

/// Exact one-camera eye-in-hand views of `truth` from the flange poses `flanges` (observed in
/// the eye-to-hand form, whose robot poses are the flanges' inverses).
fn exact_mono_eye_in_hand(
    truth: &EyeInHandTransforms,
    flanges: &[Pose],
    protocol: Option<handeye_solver::SeedProtocol>,
) -> MonoCalibrationData {
    let inverted: Vec<Pose> = flanges.iter().map(Pose::inverse).collect();
    let mut data = exact_mono(&truth.eye_to_hand_form(), &inverted, protocol);
    for (station, flange) in data.stations.iter_mut().zip(flanges) {
        station.base_from_flange = *flange;
    }
    data
}

/// The errors of a one-camera eye-in-hand answer in SI units (rad, m, rad, m).
fn eye_in_hand_errors_si(
    method: Method,
    data: &MonoCalibrationData,
    options: &SolveOptions,
    truth: &EyeInHandTransforms,
) -> Result<[f64; 4], HandEyeError> {
    let answer = calibrate_eye_in_hand(method, data, options)?;
    let e = answer.errors_against(truth);
    Ok([
        e.flange_cam_rot_deg.to_radians(),
        e.flange_cam_trans_mm * 1e-3,
        e.base_target_rot_deg.to_radians(),
        e.base_target_trans_mm * 1e-3,
    ])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    /// Eye-in-hand, every method from one camera's exact views recovers random ground truths
    /// to 1e-9: the pose methods and ml-refine on a spread set, the seed methods (and ml-refine
    /// from them) on the seed protocol about a flange pose; the literal seed method is rank
    /// deficient with its one rotation, as with two cameras.
    #[test]
    fn every_method_recovers_eye_in_hand_truths_with_one_camera(seed in any::<u64>(), n in 6usize..16) {
        let mut r = rng(seed);
        let (truth, flanges) = random_cell(&mut r, n);
        let spread = exact_mono_eye_in_hand(&truth, &flanges, None);
        let (seed_truth, home) = random_cell(&mut r, 1);
        let (seed_flanges, protocol) = seed_stations(&home[0], 0.05, 8f64.to_radians());
        let seed_set = exact_mono_eye_in_hand(&seed_truth, &seed_flanges, Some(protocol));
        let options = SolveOptions::default();
        for method in Method::ALL {
            let seed_method = matches!(method, Method::XiePeng | Method::XiePengLs);
            let (data, truth) = if seed_method { (&seed_set, &seed_truth) } else { (&spread, &truth) };
            match eye_in_hand_errors_si(method, data, &options, truth) {
                Ok(e) => prop_assert!(e.iter().all(|v| *v < 1e-9), "{method}: (rad, m, rad, m) {e:?}"),
                Err(HandEyeError::RankDeficient { .. }) if method == Method::XiePeng => {}
                Err(e) => return Err(TestCaseError::fail(format!("{method}: {e}"))),
            }
        }
        let e = eye_in_hand_errors_si(Method::MlRefine, &seed_set, &SolveOptions {
            refine_from: Some(Method::XiePengLs),
            ..options
        }, &seed_truth).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(e.iter().all(|v| *v < 1e-9), "ml-refine from xie-peng-ls: {e:?}");
    }
}

/// Eye-in-hand, a station whose view has fewer than four board points is an error naming the
/// station, for the seed methods and the pose methods alike.
#[test]
fn an_eye_in_hand_view_without_a_board_pose_names_its_station() {
    let (truth, flanges) = random_cell(&mut rng(3), 8);
    let mut data = exact_mono_eye_in_hand(&truth, &flanges, None);
    data.stations[2].points.truncate(3);
    for method in [Method::TsaiLenz, Method::XiePengLs, Method::MlRefine] {
        let err = calibrate_eye_in_hand(method, &data, &SolveOptions::default()).unwrap_err();
        assert!(
            matches!(&err, HandEyeError::Protocol { station: 2, reason } if reason.contains("too few")),
            "{method}: {err}"
        );
    }
}

/// A fixed eye-in-hand cell of 15 well-spread stations, its exact one-camera views and their
/// Cramer-Rao bound at `pixel_sigma_px`.
fn mono_eye_in_hand_cell(
    pixel_sigma_px: f64,
) -> (
    EyeInHandTransforms,
    Vec<Pose>,
    MonoCalibrationData,
    EyeInHandBound,
) {
    let (truth, flanges) = random_cell(&mut rng(2026), 15);
    let data = exact_mono_eye_in_hand(&truth, &flanges, None);
    let bound = eye_in_hand_bound(
        Cameras::Left,
        (&data.rig, &data.board),
        &flanges,
        &truth,
        pixel_sigma_px,
        RobotPoseNoise::Exact,
    )
    .expect("a well-spread cell has a bound");
    (truth, flanges, data, bound)
}

/// The one-camera eye-in-hand bound, checked independently of the eye-to-hand form it is
/// computed in: the Fisher information of the left camera's eye-in-hand projection
/// `(T_base_flange_i T_flange_cam)^-1 T_base_target b_j`, differentiated numerically, gives the
/// same four figures to 1e-5 (relative); robot pose noise grows it, per axis as per station.
#[test]
fn the_monocular_eye_in_hand_bound_matches_finite_differences_of_its_projection() {
    let sigma_px = 0.1;
    let (truth, flanges, exact, bound) = mono_eye_in_hand_cell(sigma_px);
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
        (sigma_px, true),
        &bound.sigma,
    );
    let robot = PoseSigma {
        rotation_rad: 2e-4,
        translation_m: 1e-4,
    };
    let with_noise = |noise| {
        eye_in_hand_bound(
            Cameras::Left,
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
    assert_eq!(
        per_axis,
        with_noise(RobotPoseNoise::PerStation(&covariances))
    );
    assert!(per_axis.sigma.flange_cam_trans_mm > bound.sigma.flange_cam_trans_mm);
}

/// Eye-in-hand, ml-refine from one camera is efficient: over 400 trials at 0.1 px its RMS error
/// of each of the four figures is within 10 % of the one-camera eye-in-hand bound.
#[test]
fn ml_refine_reaches_the_monocular_eye_in_hand_bound() {
    let sigma_px = 0.1;
    let (truth, _, exact, bound) = mono_eye_in_hand_cell(sigma_px);
    assert_eye_in_hand_rms_at_bound("0.1 px, one camera", 400, &bound.sigma, |t| {
        let noisy = with_noise(&exact, sigma_px, 7000 + t);
        calibrate_eye_in_hand(Method::MlRefine, &noisy, &SolveOptions::default())
            .unwrap_or_else(|e| panic!("trial {t}: {e}"))
            .errors_against(&truth)
    });
}
