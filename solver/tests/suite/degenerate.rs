//! Degenerate motion sets and bad input: typed errors, never NaN, identity or a reflection; the
//! rotation still comes back where it is observable.

use handeye_solver::SeedProtocol;
use handeye_solver::{
    HandEyeError, HandEyeTransforms, Method, Pose, SolveOptions, calibrate, calibrate_from_poses,
};
use nalgebra::{Translation3, UnitQuaternion, Vector3};

use super::common::*;

fn solve_all(
    truth: &HandEyeTransforms,
    robot: &[Pose],
    protocol: SeedProtocol,
) -> Vec<(
    Method,
    Result<handeye_solver::HandEyeSolution, HandEyeError>,
)> {
    let data = exact_data(truth, robot, Some(protocol));
    let options = SolveOptions::default();
    Method::ALL
        .into_iter()
        .map(|m| (m, calibrate(m, &data, &options)))
        .collect()
}

fn assert_rotation(err: &HandEyeError, truth: &HandEyeTransforms, method: Method) {
    let HandEyeError::TranslationUnobservable {
        base_from_cam_rotation,
        ..
    } = err
    else {
        panic!("{method}: expected TranslationUnobservable with the rotation, got {err}");
    };
    let angle = UnitQuaternion::from_rotation_matrix(base_from_cam_rotation)
        .angle_to(&truth.base_from_cam.rotation);
    assert!(
        angle < 1e-9,
        "{method}: returned rotation is off by {angle} rad"
    );
}

fn pure_translations(home: &Pose) -> (Vec<Pose>, SeedProtocol) {
    let mut robot = vec![*home];
    for d in [
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
        Vector3::new(1.0, 1.0, 0.0),
    ] {
        robot.push(Translation3::from(d * 0.05) * home);
    }
    (
        robot,
        SeedProtocol {
            home: 0,
            translations: vec![1, 2, 3, 4],
            rotations: vec![],
        },
    )
}

#[test]
fn pure_translations_fail_except_for_the_observable_rotation() {
    let (truth, home) = random_setup(&mut rng(7));
    let (robot, protocol) = pure_translations(&home);
    for (method, result) in solve_all(&truth, &robot, protocol) {
        let err = result.expect_err(&format!("{method} must not solve pure translations"));
        match method {
            Method::XiePengLs | Method::Andreff | Method::AndreffRefit | Method::MlRefine => {
                assert_rotation(&err, &truth, method)
            }
            _ => assert!(
                matches!(
                    err,
                    HandEyeError::Degenerate { .. } | HandEyeError::TooFewStations { .. }
                ),
                "{method}: {err}"
            ),
        }
    }
}

#[test]
fn rotations_about_one_axis_fail_except_for_the_observable_rotation() {
    let (truth, home) = random_setup(&mut rng(8));
    let (mut robot, mut protocol) = pure_translations(&home);
    for angle in [-20.0f64, -10.0, 15.0, 25.0] {
        protocol.rotations.push(robot.len());
        robot.push(home * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle.to_radians()));
    }
    for (method, result) in solve_all(&truth, &robot, protocol) {
        let err = result.expect_err(&format!("{method} must not solve one-axis rotations"));
        match method {
            Method::XiePengLs | Method::Andreff | Method::AndreffRefit | Method::MlRefine => {
                assert_rotation(&err, &truth, method)
            }
            Method::XiePeng => assert!(matches!(err, HandEyeError::RankDeficient { .. }), "{err}"),
            _ => assert!(
                matches!(err, HandEyeError::Degenerate { .. }),
                "{method}: {err}"
            ),
        }
    }
}

#[test]
fn rotations_only_about_one_axis_without_translations() {
    let (truth, home) = random_setup(&mut rng(9));
    let robot: Vec<Pose> = [0.0f64, 10.0, 20.0, -15.0, 30.0]
        .iter()
        .map(|a| home * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), a.to_radians()))
        .collect();
    let protocol = SeedProtocol {
        home: 0,
        translations: vec![],
        rotations: vec![1, 2, 3, 4],
    };
    for (method, result) in solve_all(&truth, &robot, protocol) {
        let err = result.expect_err(&format!("{method} must fail"));
        assert!(
            matches!(
                err,
                HandEyeError::Degenerate { .. } | HandEyeError::TooFewStations { .. }
            ),
            "{method}: {err}"
        );
    }
}

#[test]
fn too_few_stations_is_a_typed_error() {
    let (truth, home) = random_setup(&mut rng(10));
    let robot = random_stations(&mut rng(11), &home, 2);
    let pairs = exact_pairs(&truth, &robot);
    for method in Method::ALL.into_iter().filter(|m| m.uses_poses_only()) {
        let err = calibrate_from_poses(method, &pairs, &SolveOptions::default()).unwrap_err();
        assert!(
            matches!(
                err,
                HandEyeError::TooFewStations {
                    got: 2,
                    need: 3,
                    ..
                }
            ),
            "{method}: {err}"
        );
    }
    let protocol = SeedProtocol {
        home: 0,
        translations: vec![1],
        rotations: vec![],
    };
    for (method, result) in solve_all(&truth, &robot, protocol) {
        assert!(result.is_err(), "{method} solved two stations");
    }
}

#[test]
fn non_finite_and_non_unit_inputs_are_rejected() {
    let (truth, home) = random_setup(&mut rng(12));
    let robot = random_stations(&mut rng(13), &home, 6);
    let mut pairs = exact_pairs(&truth, &robot);
    pairs[3].base_from_flange.translation.vector.x = f64::NAN;
    let err = calibrate_from_poses(Method::TsaiLenz, &pairs, &SolveOptions::default()).unwrap_err();
    assert!(matches!(err, HandEyeError::NonFinite { .. }), "{err}");

    let mut pairs = exact_pairs(&truth, &robot);
    pairs[2].cam_from_target.rotation =
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.5, 0.0, 0.0));
    let err =
        calibrate_from_poses(Method::ParkMartin, &pairs, &SolveOptions::default()).unwrap_err();
    assert!(matches!(err, HandEyeError::NotARotation { .. }), "{err}");

    let mut data = exact_data(&truth, &robot, None);
    data.stations[1].points[0].pixel.right.x = f64::INFINITY;
    let err = calibrate(Method::MlRefine, &data, &SolveOptions::default()).unwrap_err();
    assert!(matches!(err, HandEyeError::NonFinite { .. }), "{err}");
}

/// A station labelled a translation that also rotates violates the seed protocol.
#[test]
fn protocol_violation_names_the_station() {
    let setup = reference();
    let mut data = setup.observe_exact().unwrap();
    let mut protocol = setup.protocol.clone();
    protocol.translations.push(protocol.rotations[0]);
    data.protocol = Some(protocol);
    let err = calibrate(Method::XiePengLs, &data, &SolveOptions::default()).unwrap_err();
    assert!(
        matches!(err, HandEyeError::Protocol { station: 7, .. }),
        "{err}"
    );
}

#[test]
fn observability_descriptors_tell_good_from_degenerate() {
    use handeye_solver::{Observability, PairPolicy};
    let (truth, home) = random_setup(&mut rng(14));
    let good = exact_pairs(&truth, &random_stations(&mut rng(15), &home, 10));
    let o = Observability::of_pose_pairs(&good, PairPolicy::All, 0.01);
    assert!(
        o.rotation_axis_spread_deg > 30.0 && o.translation_condition > 0.1,
        "{o:?}"
    );
    let one_axis: Vec<Pose> = [0.0f64, 10.0, 20.0]
        .iter()
        .map(|a| home * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a.to_radians()))
        .collect();
    let bad = exact_pairs(&truth, &one_axis);
    let o = Observability::of_pose_pairs(&bad, PairPolicy::All, 0.01);
    assert!(
        o.rotation_axis_spread_deg < 1e-3 && o.translation_condition < 1e-6,
        "{o:?}"
    );
}

/// `pose` with Gaussian noise of 0.1 deg per rotation axis and 0.5 mm per translation axis.
fn noisy_pose(pose: &Pose, rng: &mut impl rand::Rng) -> Pose {
    use rand_distr::{Distribution, Normal};
    let rot = Normal::new(0.0, 0.1f64.to_radians()).expect("valid sigma");
    let trans = Normal::new(0.0, 0.5e-3).expect("valid sigma");
    let mut draw = |d: &Normal<f64>| Vector3::new(d.sample(rng), d.sample(rng), d.sample(rng));
    let turn = UnitQuaternion::from_scaled_axis(draw(&rot));
    Pose::from_parts(
        Translation3::from(pose.translation.vector + draw(&trans)),
        pose.rotation * turn,
    )
}

/// The degenerate sets with noise on every input (0.1 deg / 0.5 mm on the robot poses and the
/// board poses, 0.2 px on the image points): rotations about axes within 0.6 deg of each other,
/// pure translations, and two stations. No method returns `Ok`; each gives the typed error, and
/// those that can estimate the rotation return it with `TranslationUnobservable`.
#[test]
fn noisy_degenerate_sets_give_typed_errors_for_every_method() {
    let mut r = rng(21);
    let (truth, home) = random_setup(&mut r);
    let (translations, translation_protocol) = pure_translations(&home);
    // Rotations of 15-40 deg about axes within 0.6 deg of each other, with translations.
    let (mut one_axis, mut one_axis_protocol) = pure_translations(&home);
    for (angle, tilt) in [(15.0f64, 0.0f64), (-25.0, 0.3), (30.0, -0.3), (40.0, 0.2)] {
        let axis = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt.to_radians())
            * Vector3::z_axis();
        one_axis_protocol.rotations.push(one_axis.len());
        one_axis.push(home * UnitQuaternion::from_axis_angle(&axis, angle.to_radians()));
    }
    let two = random_stations(&mut r, &home, 2);
    let two_protocol = SeedProtocol {
        home: 0,
        translations: vec![1],
        rotations: vec![],
    };
    let cases = [
        (
            "one axis (axes within 0.6 deg)",
            one_axis,
            one_axis_protocol,
        ),
        ("pure translations", translations, translation_protocol),
        ("two stations", two, two_protocol),
    ];
    for (case, robot, protocol) in cases {
        // Pose methods on noisy robot and board poses.
        let pairs: Vec<_> = exact_pairs(&truth, &robot)
            .into_iter()
            .map(|p| handeye_solver::PosePair {
                base_from_flange: noisy_pose(&p.base_from_flange, &mut r),
                cam_from_target: noisy_pose(&p.cam_from_target, &mut r),
            })
            .collect();
        for method in Method::ALL.into_iter().filter(|m| m.uses_poses_only()) {
            let result = calibrate_from_poses(method, &pairs, &SolveOptions::default());
            assert_typed(case, method, result);
        }
        // Every method on noisy images and noisy robot poses.
        let mut data = with_pixel_noise(&exact_data(&truth, &robot, Some(protocol)), 0.2, &mut r);
        for s in &mut data.stations {
            s.base_from_flange = noisy_pose(&s.base_from_flange, &mut r);
        }
        for method in Method::ALL {
            assert_typed(
                case,
                method,
                calibrate(method, &data, &SolveOptions::default()),
            );
        }
    }
}

fn assert_typed(
    case: &str,
    method: Method,
    result: Result<handeye_solver::HandEyeSolution, HandEyeError>,
) {
    match result {
        Ok(s) => panic!(
            "{case}: {method} returned a solution ({:?}) for a degenerate set",
            s.transforms.base_from_cam
        ),
        Err(
            HandEyeError::Degenerate { .. }
            | HandEyeError::TooFewStations { .. }
            | HandEyeError::TranslationUnobservable { .. }
            | HandEyeError::RankDeficient { .. }
            | HandEyeError::Protocol { .. },
        ) => {}
        Err(other) => panic!("{case}: {method}: unexpected error {other}"),
    }
}
