//! The board's pose from one view: noise-free to 1e-9 on random poses, typed errors on
//! degenerate input, covariance weighting, the planar ambiguity, and OpenCV's `solvePnP`
//! (IPPE, then ITERATIVE from it) on noisy points to 1e-6 (`fixtures/opencv-pnp`).

use handeye_solver::camera::{Camera, Equidistant, Intrinsics, Lens, RationalPolynomial};
use handeye_solver::pnp::{PlanarPose, board_pose};
use handeye_solver::{Board, HandEyeError, Pose, StereoRig};
use nalgebra::{Matrix2, Point2, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rand::Rng;
use rand_distr::{Distribution, Normal};

use super::common::*;

fn camera() -> Camera {
    StereoRig::reference().left_camera()
}

/// A board pose `distance_m` in front of the camera, tilted by `tilt_rad` about a random axis in
/// its plane, turned in its plane by a random angle, its centre off the optical axis by up to a
/// tenth of the distance.
fn random_pose(rng: &mut impl Rng, distance_m: f64, tilt_rad: f64) -> Pose {
    let spin = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    let axis = rng.random_range(0.0..std::f64::consts::TAU);
    let tilt =
        UnitQuaternion::from_scaled_axis(Vector3::new(axis.cos(), axis.sin(), 0.0) * tilt_rad);
    // Facing the camera: the board's z axis points away from it.
    let facing = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, spin);
    let off = 0.1 * distance_m;
    Pose::from_parts(
        Translation3::new(
            rng.random_range(-off..off),
            rng.random_range(-off..off),
            distance_m,
        ),
        tilt * facing,
    )
}

fn pixels(pose: &Pose, board: &[Point3<f64>]) -> Vec<Point2<f64>> {
    board
        .iter()
        .map(|p| camera().project(&(pose * p)).unwrap())
        .collect()
}

fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
    (
        (a.rotation.inverse() * b.rotation).angle(),
        (a.translation.vector - b.translation.vector).norm(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    /// Noise-free: the reference board and a 4-point corner of it, 0.3-2.5 m away, tilted up
    /// to 70 deg: the pose to 1e-9 rad and 1e-9 m, with a zero residual.
    #[test]
    fn exact_points_give_the_pose(seed in any::<u64>(), distance in 0.3f64..2.5, tilt_deg in 0.0f64..70.0, four in any::<bool>()) {
        let mut r = rng(seed);
        let truth = random_pose(&mut r, distance, tilt_deg.to_radians());
        let mut board = Board::reference().points;
        if four {
            board = vec![board[0], board[10], board[77], board[87]];
        }
        let pose = board_pose(&camera(), &board, &pixels(&truth, &board), None)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let (rot, trans) = pose_error(&pose.cam_from_target, &truth);
        prop_assert!(rot < 1e-9 && trans < 1e-9, "{rot:e} rad, {trans:e} m at {distance} m, {tilt_deg} deg");
        prop_assert!(pose.rms_px < 1e-7, "{}", pose.rms_px);
        prop_assert!(!pose.ambiguous());
    }

    /// Noise-free through a distorting lens (a calibrated rational lens, a fisheye): the
    /// pixels are undistorted for IPPE and refined through the lens, so the pose comes out to
    /// 1e-9 rad and 1e-9 m as through a pinhole.
    #[test]
    fn exact_points_through_a_lens_give_the_pose(seed in any::<u64>(), distance in 0.4f64..2.0, tilt_deg in 0.0f64..60.0, fisheye in any::<bool>()) {
        let mut r = rng(seed);
        let truth = random_pose(&mut r, distance, tilt_deg.to_radians());
        let lens = match fisheye {
            true => Lens::Equidistant(Equidistant::new([-0.012, 0.021, -0.0064, 0.0009])),
            false => Lens::RationalPolynomial(RationalPolynomial::new([
                2.5, 1.2, 0.0007, -0.0011, 0.05, 2.85, 1.9, 0.26,
            ])),
        };
        let camera = Camera { lens, ..camera() };
        let board = Board::reference().points;
        let image: Vec<_> = board.iter().map(|p| camera.project(&(truth * p)).unwrap()).collect();
        let pose = board_pose(&camera, &board, &image, None)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let (rot, trans) = pose_error(&pose.cam_from_target, &truth);
        prop_assert!(rot < 1e-9 && trans < 1e-9, "{rot:e} rad, {trans:e} m at {distance} m, {tilt_deg} deg");
        prop_assert!(pose.rms_px < 1e-7, "{}", pose.rms_px);
    }
}

/// Too few points, collinear points, a point off the plane, a NaN, counts that differ, a
/// covariance that is not positive definite: each a typed error, never a pose.
#[test]
fn degenerate_input_is_a_typed_error() {
    let board = Board::reference().points;
    let truth = random_pose(&mut rng(1), 0.8, 0.3);
    let image = pixels(&truth, &board);
    let err = board_pose(&camera(), &board[..3], &image[..3], None).unwrap_err();
    assert!(
        matches!(
            err,
            HandEyeError::TooFewStations {
                got: 3,
                need: 4,
                ..
            }
        ),
        "{err}"
    );
    let row: Vec<usize> = (0..11).collect();
    let line: Vec<_> = row.iter().map(|&i| board[i]).collect();
    let line_px: Vec<_> = row.iter().map(|&i| image[i]).collect();
    let err = board_pose(&camera(), &line, &line_px, None).unwrap_err();
    assert!(err.to_string().contains("one line"), "{err}");
    let mut lifted = board.clone();
    lifted[5].z = 0.01;
    let err = board_pose(&camera(), &lifted, &image, None).unwrap_err();
    assert!(err.to_string().contains("off the board's plane"), "{err}");
    let mut nan = image.clone();
    nan[2].x = f64::NAN;
    let err = board_pose(&camera(), &board, &nan, None).unwrap_err();
    assert!(matches!(err, HandEyeError::NonFinite { .. }), "{err}");
    let err = board_pose(&camera(), &board, &image[..50], None).unwrap_err();
    assert!(matches!(err, HandEyeError::Mismatch { .. }), "{err}");
    let mut covariances = vec![Matrix2::identity(); board.len()];
    covariances[7] = Matrix2::new(1.0, 2.0, 2.0, 1.0);
    let err = board_pose(&camera(), &board, &image, Some(&covariances)).unwrap_err();
    assert!(err.to_string().contains("not positive definite"), "{err}");
}

/// Equal covariances leave the pose where the unweighted fit puts it and express the residual
/// in sigmas; unequal ones move it towards the better points.
#[test]
fn covariances_weight_the_points() {
    let mut r = rng(7);
    let board = Board::reference().points;
    let truth = random_pose(&mut r, 0.9, 0.5);
    let noise = Normal::new(0.0, 0.5).unwrap();
    let image: Vec<_> = pixels(&truth, &board)
        .iter()
        .map(|p| Point2::new(p.x + noise.sample(&mut r), p.y + noise.sample(&mut r)))
        .collect();
    let plain = board_pose(&camera(), &board, &image, None).unwrap();
    let sigma = 0.5;
    let equal = vec![Matrix2::identity() * sigma * sigma; board.len()];
    let weighted = board_pose(&camera(), &board, &image, Some(&equal)).unwrap();
    let (rot, trans) = pose_error(&plain.cam_from_target, &weighted.cam_from_target);
    assert!(rot < 1e-10 && trans < 1e-10, "{rot:e} {trans:e}");
    assert!((weighted.rms_px * sigma - plain.rms_px).abs() < 1e-9 * plain.rms_px);
    println!("rms {:.4} px, {:.4} sigma", plain.rms_px, weighted.rms_px);
    assert!((weighted.rms_px - 1.0).abs() < 0.2, "{}", weighted.rms_px);
    // One point 40 px off: with its covariance saying so, the pose is the one without it.
    let mut bad = image.clone();
    bad[40].x += 40.0;
    let mut told = equal.clone();
    told[40] = Matrix2::identity() * 1e6;
    let blind = board_pose(&camera(), &board, &bad, None).unwrap();
    let aware = board_pose(&camera(), &board, &bad, Some(&told)).unwrap();
    let (rest, rest_px): (Vec<_>, Vec<_>) = board
        .iter()
        .zip(&image)
        .enumerate()
        .filter(|(i, _)| *i != 40)
        .map(|(_, (b, p))| (*b, *p))
        .unzip();
    let without = board_pose(&camera(), &rest, &rest_px, None).unwrap();
    let moved = |p: &PlanarPose| pose_error(&p.cam_from_target, &without.cam_from_target).1;
    assert!(
        moved(&aware) < 0.01 * moved(&blind),
        "{} vs {} m",
        moved(&aware),
        moved(&blind)
    );
}

/// The planar ambiguity: noise-free, the other solution explains the points worse (never
/// ambiguous); a small board far away and nearly facing the camera, with 0.5 px of noise, is
/// ambiguous in most views and sometimes flips (the chosen pose is the mirror one), while the
/// reference board at 0.8 m tilted 40 deg never is.
#[test]
fn the_planar_ambiguity_is_flagged() {
    let small = Board::grid(4, 3, 0.02).points;
    let reference = Board::reference().points;
    let mut r = rng(11);
    let noise = Normal::new(0.0, 0.5).unwrap();
    let mut tally = |board: &[Point3<f64>], distance: f64, tilt_deg: f64| {
        let (mut ambiguous, mut flipped) = (0, 0);
        for _ in 0..100 {
            let truth = random_pose(&mut r, distance, tilt_deg.to_radians());
            let image: Vec<_> = pixels(&truth, board)
                .iter()
                .map(|p| Point2::new(p.x + noise.sample(&mut r), p.y + noise.sample(&mut r)))
                .collect();
            let pose = board_pose(&camera(), board, &image, None).unwrap();
            ambiguous += usize::from(pose.ambiguous());
            // Flipped: the other solution is nearer the truth than the chosen one.
            flipped += usize::from(pose.flipped(&truth));
        }
        (ambiguous, flipped)
    };
    let far = tally(&small, 1.5, 10.0);
    let near = tally(&reference, 0.8, 40.0);
    println!(
        "ambiguous, flipped of 100: small board at 1.5 m {far:?}, reference at 0.8 m {near:?}"
    );
    assert!(far.0 > 50 && far.1 > 5, "{far:?}");
    assert_eq!(near, (0, 0));
    let truth = random_pose(&mut r, 1.5, 0.17);
    let exact = board_pose(&camera(), &small, &pixels(&truth, &small), None).unwrap();
    assert!(!exact.ambiguous() && exact.alternative_rms_px.unwrap() > 1e-4);
}

/// OpenCV's `solvePnP` on noisy points (0.3 px; SOLVEPNP_IPPE, then SOLVEPNP_ITERATIVE from it,
/// then `solvePnPRefineLM` run to convergence; `peers/make_pnp_fixtures.py`): in every one of the
/// 24 views handeye's pose equals OpenCV's converged one to 1e-6 rad and 1e-6 m, and its
/// residual is no larger than SOLVEPNP_ITERATIVE's (which stops short of the minimum in some
/// views).
#[test]
fn opencv_solve_pnp_agrees() {
    let path = fixture_dir().join("../opencv-pnp/pnp.json");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let c = &json["camera"];
    let focal = c["focal_px"].as_f64().unwrap();
    let camera = Camera {
        intrinsics: Intrinsics {
            fx_px: focal,
            fy_px: focal,
            cx_px: c["cx_px"].as_f64().unwrap(),
            cy_px: c["cy_px"].as_f64().unwrap(),
            ..camera().intrinsics
        },
        lens: Lens::None,
    };
    let list = |v: &serde_json::Value| -> Vec<Vec<f64>> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|p| {
                p.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect()
            })
            .collect()
    };
    let cases = json["cases"].as_array().unwrap();
    let mut worst = [0.0f64; 4];
    for (k, case) in cases.iter().enumerate() {
        let board: Vec<_> = list(&case["board_m"])
            .iter()
            .map(|p| Point3::new(p[0], p[1], p[2]))
            .collect();
        let image: Vec<_> = list(&case["pixels"])
            .iter()
            .map(|p| Point2::new(p[0], p[1]))
            .collect();
        let pose = board_pose(&camera, &board, &image, None).unwrap();
        let (rot, trans) = pose_error(&pose.cam_from_target, &json_pose(&case["refined"]));
        assert!(
            rot < 1e-6 && trans < 1e-6,
            "view {k}: {rot:e} rad, {trans:e} m; rms {:.15} px against OpenCV's {}",
            pose.rms_px,
            case["refined_rms_px"]
        );
        let iterative = case["iterative_rms_px"].as_f64().unwrap();
        assert!(
            pose.rms_px <= iterative + 1e-12,
            "view {k}: {} px against {iterative}",
            pose.rms_px
        );
        let (rot_it, trans_it) = pose_error(&pose.cam_from_target, &json_pose(&case["iterative"]));
        for (w, v) in worst.iter_mut().zip([rot, trans, rot_it, trans_it]) {
            *w = w.max(v);
        }
    }
    println!(
        "{} views: handeye against OpenCV {}'s converged solvePnP {:.2e} rad, {:.2e} m at most; \
         against SOLVEPNP_ITERATIVE {:.2e} rad, {:.2e} m",
        cases.len(),
        json["opencv"],
        worst[0],
        worst[1],
        worst[2],
        worst[3]
    );
}

/// Where both IPPE starts refine to one minimum, the two stopping points differ by up to 1e-6
/// (rad, m) and are one pose, never an alternative (which would count the view ambiguous, and
/// flipped by a coin's toss): over 2000 noisy views of a small board far away and of the
/// reference board, every alternative differs from the chosen pose by more than 1e-3, while
/// the genuine mirror solutions are kept.
#[test]
fn one_minimum_reached_twice_is_one_pose() {
    let small = Board::grid(4, 3, 0.02).points;
    let reference = Board::reference().points;
    let mut r = rng(11);
    let mut kept = 0;
    for (board, distance, tilt_deg, sigma) in
        [(&small, 1.5, 10.0, 0.5), (&reference, 1.2, 20.0, 0.1)]
    {
        let noise = Normal::new(0.0, sigma).unwrap();
        for _ in 0..1000 {
            let truth = random_pose(&mut r, distance, f64::to_radians(tilt_deg));
            let image: Vec<_> = pixels(&truth, board)
                .iter()
                .map(|p| Point2::new(p.x + noise.sample(&mut r), p.y + noise.sample(&mut r)))
                .collect();
            let pose = board_pose(&camera(), board, &image, None).unwrap();
            if let Some(alternative) = pose.alternative {
                let (rot, trans) = pose_error(&alternative, &pose.cam_from_target);
                assert!(
                    rot.max(trans) > 1e-3,
                    "a duplicate kept: {rot:e} rad, {trans:e} m"
                );
                kept += 1;
            }
        }
    }
    assert!(kept > 1000, "{kept} mirror solutions kept");
}
