//! Statistical checks on the reference rig with analytic pixel noise (exact robot): the
//! triangulation covariance, the efficiency of ml-refine against the Cramer-Rao bound, and the
//! ranking of the seed method against the baselines.

use handeye_solver::{
    CalibrationData, HandEyeTransforms, Method, SolutionSigma, SolveOptions, calibrate,
};
use nalgebra::Point3;
use rand_distr::{Distribution, Normal};

use super::common::*;

/// The normalised triangulation error `e^T S^-1 e` is chi-square with 3 degrees of freedom.
#[test]
fn triangulation_error_follows_its_covariance() {
    let rig = handeye_solver::StereoRig::reference();
    let mut r = rng(21);
    let sigma = 0.5;
    let normal = Normal::new(0.0, sigma).unwrap();
    let n = 20_000;
    let (mut sum, mut above) = (0.0, 0usize);
    for k in 0..n {
        let p = Point3::new(
            -0.2 + 0.4 * (k % 97) as f64 / 97.0,
            -0.15 + 0.3 * (k % 89) as f64 / 89.0,
            0.6 + 0.5 * (k % 83) as f64 / 83.0,
        );
        let exact = rig.project(&p).unwrap();
        let mut px = exact;
        px.left.x += normal.sample(&mut r);
        px.left.y += normal.sample(&mut r);
        px.right.x += normal.sample(&mut r);
        px.right.y += normal.sample(&mut r);
        let e = rig.triangulate(&px).unwrap() - p;
        let cov = rig.triangulation_covariance(&exact, sigma).unwrap();
        let d2 = (e.transpose() * cov.try_inverse().unwrap() * e)[0];
        sum += d2;
        above += usize::from(d2 > 7.815);
    }
    let mean = sum / n as f64;
    let tail = above as f64 / n as f64;
    // Mean 3 (std of the mean sqrt(6/n) = 0.017); 5 % above the 95 % quantile (std 0.15 %).
    assert!((mean - 3.0).abs() < 0.06, "mean {mean}");
    assert!((tail - 0.05).abs() < 0.006, "tail {tail}");
}

struct Stats {
    rms: [f64; 2],
}

fn rms_errors(method: Method, sigma: f64, trials: usize, seed: u64) -> Stats {
    let setup = reference();
    let exact = setup.observe_exact().unwrap();
    let mut r = rng(seed);
    let options = SolveOptions::default();
    let (mut rot, mut trans) = (0.0, 0.0);
    for _ in 0..trials {
        let data = with_pixel_noise(&exact, sigma, &mut r);
        let e = calibrate(method, &data, &options)
            .unwrap()
            .errors_against(&setup.truth);
        rot += e.base_cam_rot_deg.powi(2);
        trans += e.base_cam_trans_mm.powi(2);
    }
    Stats {
        rms: [(rot / trials as f64).sqrt(), (trans / trials as f64).sqrt()],
    }
}

/// ml-refine is efficient: its RMS error over 120 trials is within 15 % of the Cramer-Rao bound
/// at every pixel sigma from 0.05 to 1 px.
#[test]
fn ml_refine_reaches_the_cramer_rao_bound() {
    let setup = reference();
    let mut report = String::new();
    for (k, sigma) in [0.05, 0.2, 0.5, 1.0].into_iter().enumerate() {
        let bound = setup.cramer_rao_bound(sigma, None).unwrap().sigma;
        let ml = rms_errors(Method::MlRefine, sigma, 120, 100 + k as u64);
        let ratios = [
            ml.rms[0] / bound.base_cam_rot_deg,
            ml.rms[1] / bound.base_cam_trans_mm,
        ];
        report.push_str(&format!(
            "sigma {sigma:4.2} px: rot rms {:.5} deg (crb {:.5}), trans rms {:.4} mm (crb {:.4}), ratios {ratios:.3?}\n",
            ml.rms[0], bound.base_cam_rot_deg, ml.rms[1], bound.base_cam_trans_mm
        ));
        for ratio in ratios {
            assert!((0.85..=1.15).contains(&ratio), "{report}");
        }
    }
    println!("{report}");
}

/// The corrected seed method beats Tsai-Lenz and Shiu-Ahmad in rotation error on the seed's own
/// reference protocol.
#[test]
fn corrected_seed_method_beats_the_baselines_in_rotation() {
    let mut line = String::new();
    for (k, sigma) in [0.05, 0.5, 1.0].into_iter().enumerate() {
        let seed_rms = rms_errors(Method::XiePengLs, sigma, 100, 200 + k as u64).rms[0];
        let tsai = rms_errors(Method::TsaiLenz, sigma, 100, 200 + k as u64).rms[0];
        let shiu = rms_errors(Method::ShiuAhmad, sigma, 100, 200 + k as u64).rms[0];
        line.push_str(&format!("sigma {sigma}: xie-peng-ls {seed_rms:.5} deg, tsai-lenz {tsai:.5}, shiu-ahmad {shiu:.5}\n"));
        assert!(seed_rms < tsai && seed_rms < shiu, "{line}");
    }
    println!("{line}");
}

/// The covariance ml-refine reports agrees with the bound at the truth (same Fisher information).
#[test]
fn ml_refine_reports_its_uncertainty() {
    let setup = reference();
    let exact = setup.observe_exact().unwrap();
    let data = with_pixel_noise(&exact, 0.3, &mut rng(5));
    let mut options = SolveOptions::default();
    options.refine.pixel_sigma_px = Some(0.3);
    let sigma = calibrate(Method::MlRefine, &data, &options)
        .unwrap()
        .diagnostics
        .sigma
        .unwrap();
    let bound = setup.cramer_rao_bound(0.3, None).unwrap().sigma;
    let r = sigma.base_cam_rot_deg / bound.base_cam_rot_deg;
    assert!(
        (r - 1.0).abs() < 0.02,
        "reported {sigma:?} vs bound {bound:?}"
    );
    // Without a given sigma it is estimated from the residuals, within sampling error.
    let estimated = calibrate(Method::MlRefine, &data, &SolveOptions::default())
        .unwrap()
        .diagnostics
        .sigma
        .unwrap();
    let r = estimated.base_cam_trans_mm / bound.base_cam_trans_mm;
    assert!(
        (r - 1.0).abs() < 0.05,
        "estimated {estimated:?} vs bound {bound:?}"
    );
}

/// With noisy reported robot poses, whitening each station by the robot pose covariance
/// (errors-in-variables) brings ml-refine to the bound that includes the robot noise, and does
/// better than ignoring it.
#[test]
fn whitened_ml_refine_reaches_the_bound_with_robot_noise() {
    use handeye_solver::PoseSigma;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    let setup = reference();
    let exact = setup.observe_exact().unwrap();
    let robot = PoseSigma {
        rotation_rad: 3e-4,
        translation_m: 2e-4,
    };
    let pixel = 0.2;
    let bound = setup.cramer_rao_bound(pixel, Some(robot)).unwrap().sigma;
    let mut whitened = SolveOptions::default();
    whitened.refine.pixel_sigma_px = Some(pixel);
    whitened.refine.robot_pose_sigma = Some(robot);
    let mut r = rng(77);
    let rot_noise = Normal::new(0.0, robot.rotation_rad).unwrap();
    let trans_noise = Normal::new(0.0, robot.translation_m).unwrap();
    assert_whitening_reaches_the_bound(&bound, &setup.truth, &whitened, 120, || {
        let mut data = with_pixel_noise(&exact, pixel, &mut r);
        for s in &mut data.stations {
            let v = Vector3::from_fn(|_, _| trans_noise.sample(&mut r));
            let w = Vector3::from_fn(|_, _| rot_noise.sample(&mut r));
            s.base_from_flange =
                s.base_from_flange * Translation3::from(v) * UnitQuaternion::from_scaled_axis(w);
        }
        (data.clone(), data)
    });
}

/// Over `trials` draws of (data whose robot noise is modelled, by `whitened` or by the data's
/// pose covariances; the same data without them), ml-refine with the model reaches `bound`
/// (RMS within 20 %) and does no worse than without it.
fn assert_whitening_reaches_the_bound(
    bound: &SolutionSigma,
    truth: &HandEyeTransforms,
    whitened: &SolveOptions,
    trials: usize,
    mut draw: impl FnMut() -> (CalibrationData, CalibrationData),
) {
    let (mut w_rot, mut w_trans, mut p_rot, mut p_trans) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..trials {
        let (modelled, plain) = draw();
        let ew = calibrate(Method::MlRefine, &modelled, whitened)
            .unwrap()
            .errors_against(truth);
        let ep = calibrate(Method::MlRefine, &plain, &SolveOptions::default())
            .unwrap()
            .errors_against(truth);
        w_rot += ew.base_cam_rot_deg.powi(2);
        w_trans += ew.base_cam_trans_mm.powi(2);
        p_rot += ep.base_cam_rot_deg.powi(2);
        p_trans += ep.base_cam_trans_mm.powi(2);
    }
    let rms = |s: f64| (s / trials as f64).sqrt();
    let report = format!(
        "bound {bound:?}\nwhitened rot {:.5} deg trans {:.4} mm; plain rot {:.5} trans {:.4}",
        rms(w_rot),
        rms(w_trans),
        rms(p_rot),
        rms(p_trans)
    );
    println!("{report}");
    for ratio in [
        rms(w_rot) / bound.base_cam_rot_deg,
        rms(w_trans) / bound.base_cam_trans_mm,
    ] {
        assert!((0.8..=1.2).contains(&ratio), "{report}");
    }
    assert!(
        rms(w_rot) <= rms(p_rot) * 1.02 && rms(w_trans) <= rms(p_trans) * 1.02,
        "{report}"
    );
}

/// With a different, correlated and singular pose covariance at every station (what encoder
/// noise through an arm's Jacobian gives), whitening each station by its own covariance brings
/// ml-refine to the bound under that noise and beats ignoring it; a covariance that is not
/// positive semi-definite is a typed error.
#[test]
fn ml_refine_whitens_each_station_by_its_own_pose_covariance() {
    use handeye_solver::{Cameras, HandEyeError, RobotPoseNoise, cramer_rao_bound};
    use nalgebra::{Matrix6, SMatrix, Translation3, UnitQuaternion, Vector3};
    let setup = reference();
    let exact = setup.observe_exact().unwrap();
    let pixel = 0.2;
    let mut r = rng(78);
    let unit = Normal::new(0.0, 1.0).unwrap();
    // Rank 4 square roots: rotations about 3e-4 rad, translations about 2e-4 m.
    let roots: Vec<SMatrix<f64, 6, 4>> = (0..exact.stations.len())
        .map(|_| {
            let mut a = SMatrix::<f64, 6, 4>::from_fn(|_, _| unit.sample(&mut r));
            for row in 0..6 {
                let scale = if row < 3 { 3e-4 } else { 2e-4 };
                a.row_mut(row).scale_mut(scale / 2.0);
            }
            a
        })
        .collect();
    let covariances: Vec<Matrix6<f64>> = roots.iter().map(|a| a * a.transpose()).collect();
    let bound = cramer_rao_bound(&setup.bound_problem(
        Cameras::Stereo,
        pixel,
        RobotPoseNoise::PerStation(&covariances),
    ))
    .unwrap()
    .sigma;
    let mut whitened = SolveOptions::default();
    whitened.refine.pixel_sigma_px = Some(pixel);
    assert_whitening_reaches_the_bound(&bound, &setup.truth, &whitened, 100, || {
        let mut data = with_pixel_noise(&exact, pixel, &mut r);
        for (s, (a, c)) in data.stations.iter_mut().zip(roots.iter().zip(&covariances)) {
            let xi = a * nalgebra::Vector4::from_fn(|_, _| unit.sample(&mut r));
            let w = Vector3::new(xi[0], xi[1], xi[2]);
            let v = Vector3::new(xi[3], xi[4], xi[5]);
            s.base_from_flange =
                s.base_from_flange * Translation3::from(v) * UnitQuaternion::from_scaled_axis(w);
            s.pose_covariance = Some(*c);
        }
        let mut plain = data.clone();
        for s in &mut plain.stations {
            s.pose_covariance = None;
        }
        (data, plain)
    });
    // Not positive semi-definite: refused with the station named, never a NaN.
    let mut bad = exact.clone();
    bad.stations[2].pose_covariance = Some(-Matrix6::identity() * 1e-6);
    match calibrate(Method::MlRefine, &bad, &whitened) {
        Err(HandEyeError::NonFinite { what }) => assert!(what.contains("station 2"), "{what}"),
        other => panic!("{other:?}"),
    }
    // Without the pixel sigma the relative weight of the two noises is unknown.
    assert!(matches!(
        calibrate(Method::MlRefine, &bad, &SolveOptions::default()),
        Err(HandEyeError::MissingInput { .. })
    ));
    // One covariance per flange pose, or a typed error.
    assert!(matches!(
        cramer_rao_bound(&setup.bound_problem(
            Cameras::Stereo,
            pixel,
            RobotPoseNoise::PerStation(&covariances[1..]),
        )),
        Err(HandEyeError::Mismatch { .. })
    ));
}
