//! Rigs beyond the rectified pair: a pair verged by 10 deg, and cameras with a calibrated
//! rational lens. Exact data calibrates to the truth, and ml-refine reaches the Cramer-Rao bound
//! of each rig over 400 analytic trials, as it does on the seed's rectified pair.

use handeye_solver::camera::{Camera, Lens};
use handeye_solver::monocular::{MonoCalibrationData, MonoPoint};
use handeye_solver::reference::{ReferenceSetup, exact_observations};
use handeye_solver::{
    BoundProblem, CalibrationData, Cameras, Method, Pose, RobotPoseNoise, SetUp, SolveOptions,
    StereoRig, View, calibrate, cramer_rao_bound,
};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand_distr::{Distribution, Normal};

use handeye_solver::Rig;

use super::common::*;

/// The reference pair with each camera toed in by 5 deg about its y axis, 10 deg between them;
/// the right camera's centre stays 150 mm along the left camera's +x axis.
fn verged_pair() -> Rig {
    let stereo = StereoRig::reference();
    let toe_in = 5f64.to_radians();
    let left_from_right = Pose::from_parts(
        Translation3::new(stereo.baseline_m, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -2.0 * toe_in),
    );
    Rig::pair(
        stereo.left_camera(),
        stereo.right_camera(),
        left_from_right.inverse(),
    )
}

/// The reference pair, both cameras through a rational lens as calibrated wide lenses are
/// (k1 = -0.28 at the corners about 8 % of barrel), in OpenCV's order k1, k2, p1, p2, k3, k4,
/// k5, k6.
fn rational_pair() -> Rig {
    let stereo = StereoRig::reference();
    let lens = |k1: f64| {
        Lens::from_coefficients(
            "rational_polynomial",
            &[k1, 0.07, 2e-4, -3e-4, -0.01, 0.12, -0.02, 0.005],
        )
        .unwrap()
    };
    let with = |camera: Camera, k1| Camera {
        lens: lens(k1),
        ..camera
    };
    let mut rig = Rig::from(stereo);
    rig.left = with(stereo.left_camera(), -0.28);
    let right = rig.right.as_mut().unwrap();
    right.camera = with(stereo.right_camera(), -0.25);
    rig
}

/// The reference set-up at 12 spread stations, observed exactly by `rig` as `P` sees.
fn exact_on<const K: usize, P: View<K>>(rig: &Rig) -> (ReferenceSetup, CalibrationData<P>) {
    let setup = ReferenceSetup::spread(12);
    let stations = exact_observations(
        rig,
        &setup.board,
        &setup.base_from_flange,
        &setup.truth.base_from_cam,
        &setup.truth.flange_from_target,
    )
    .unwrap();
    let data = CalibrationData {
        rig: *rig,
        board: setup.board.clone(),
        stations,
        protocol: None,
    };
    (setup, data)
}

#[test]
fn exact_data_through_any_rig_calibrates_to_the_truth() {
    for (name, rig) in [("verged", verged_pair()), ("rational", rational_pair())] {
        assert!(rig.rectified().is_none(), "{name}");
        let (setup, data): (_, CalibrationData) = exact_on::<4, _>(&rig);
        let seen: usize = data.stations.iter().map(|s| s.points.len()).sum();
        assert!(seen > 12 * 60, "{name}: {seen} points seen");
        let (_, mono): (_, MonoCalibrationData) = exact_on::<2, MonoPoint>(&rig);
        for method in [Method::TsaiLenz, Method::ParkMartin, Method::MlRefine] {
            for e in [
                calibrate(method, &data, &SolveOptions::default())
                    .unwrap()
                    .errors_against(&setup.truth),
                calibrate(method, &mono, &SolveOptions::default())
                    .unwrap()
                    .errors_against(&setup.truth),
            ] {
                assert!(
                    e.base_cam_rot_deg < 1e-9 && e.base_cam_trans_mm < 1e-9,
                    "{name} {method:?}: {e:?}"
                );
            }
        }
    }
}

/// ml-refine's RMS error over 400 trials at 0.3 px against the bound of the same rig: within
/// 0.9-1.1 in both unknowns' rotation and translation, for the verged pair, the rational pair
/// and the rational lens's left camera alone.
#[test]
fn ml_refine_reaches_the_bound_through_any_lens_and_pair() {
    let sigma_px = 0.3;
    let trials = 400;
    let normal = Normal::new(0.0, sigma_px).unwrap();
    for (k, (name, rig, cameras)) in [
        ("verged pair", verged_pair(), Cameras::Stereo),
        ("rational pair", rational_pair(), Cameras::Stereo),
        ("rational left camera", rational_pair(), Cameras::Left),
    ]
    .into_iter()
    .enumerate()
    {
        let (setup, pair): (_, CalibrationData) = exact_on::<4, _>(&rig);
        let (_, left): (_, MonoCalibrationData) = exact_on::<2, MonoPoint>(&rig);
        let bound = cramer_rao_bound(&BoundProblem {
            setup: SetUp::EyeToHand,
            cameras,
            rig,
            board: &setup.board,
            true_base_from_flange: &setup.base_from_flange,
            truth: setup.truth,
            pixel_sigma_px: sigma_px,
            robot: RobotPoseNoise::Exact,
        })
        .unwrap()
        .sigma;
        let mut r = rng(700 + k as u64);
        let bounds = [
            ("base_cam_rot_deg", bound.base_cam_rot_deg),
            ("base_cam_trans_mm", bound.base_cam_trans_mm),
            ("flange_target_rot_deg", bound.flange_target_rot_deg),
            ("flange_target_trans_mm", bound.flange_target_trans_mm),
        ];
        assert_rms_at_bound(name, trials, bounds, |_| {
            let solved = match cameras {
                Cameras::Stereo => {
                    let noisy = with_pixel_noise(&pair, sigma_px, &mut r);
                    calibrate(Method::MlRefine, &noisy, &SolveOptions::default())
                }
                Cameras::Left => {
                    let mut noisy = left.clone();
                    for p in noisy.stations.iter_mut().flat_map(|s| &mut s.points) {
                        p.pixel.x += normal.sample(&mut r);
                        p.pixel.y += normal.sample(&mut r);
                    }
                    calibrate(Method::MlRefine, &noisy, &SolveOptions::default())
                }
            };
            let e = solved.unwrap().errors_against(&setup.truth);
            [
                e.base_cam_rot_deg,
                e.base_cam_trans_mm,
                e.flange_target_rot_deg,
                e.flange_target_trans_mm,
            ]
        });
    }
}
