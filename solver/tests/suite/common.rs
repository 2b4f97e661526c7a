//! Shared generators: random ground truths and station sets, pixel noise, fixture loading.

use handeye_solver::SeedProtocol;
use handeye_solver::reference::ReferenceSetup;
use handeye_solver::reference::exact_observations;
use handeye_solver::{
    Board, CalibrationData, HandEyeSolution, HandEyeTransforms, Pose, PosePair, StereoRig,
};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Uniformly distributed random rotation.
pub fn random_rotation(rng: &mut impl Rng) -> UnitQuaternion<f64> {
    let v: [f64; 4] = std::array::from_fn(|_| StandardNormal.sample(rng));
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(v[0], v[1], v[2], v[3]))
}

pub fn random_unit(rng: &mut impl Rng) -> Vector3<f64> {
    let v: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(rng));
    Vector3::from(v).normalize()
}

fn uniform(rng: &mut impl Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

/// A random eye-to-hand set-up: random camera pose in the base, random board mounting, and a
/// home flange pose that puts the board 0.6-1.0 m in front of the rig, facing it.
pub fn random_setup(rng: &mut impl Rng) -> (HandEyeTransforms, Pose) {
    let base_from_cam = Pose::from_parts(
        Translation3::new(
            uniform(rng, -1.0, 1.0),
            uniform(rng, -1.0, 1.0),
            uniform(rng, 0.0, 1.5),
        ),
        random_rotation(rng),
    );
    let tilt = UnitQuaternion::from_scaled_axis(random_unit(rng) * uniform(rng, 0.0, 0.25));
    let cam_from_target = Pose::from_parts(
        Translation3::new(
            uniform(rng, -0.05, 0.15),
            uniform(rng, -0.08, 0.08),
            uniform(rng, 0.6, 1.0),
        ),
        tilt * UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
    );
    let flange_from_target = Pose::from_parts(
        Translation3::new(
            uniform(rng, -0.05, 0.05),
            uniform(rng, -0.05, 0.05),
            uniform(rng, 0.02, 0.15),
        ),
        random_rotation(rng),
    );
    let home = base_from_cam * cam_from_target * flange_from_target.inverse();
    (
        HandEyeTransforms {
            base_from_cam,
            flange_from_target,
        },
        home,
    )
}

/// `n` well-spread stations around `home`: rotations of 10-35 deg about random tool axes and
/// translations up to 60 mm.
pub fn random_stations(rng: &mut impl Rng, home: &Pose, n: usize) -> Vec<Pose> {
    (0..n)
        .map(|_| {
            let r = UnitQuaternion::from_scaled_axis(
                random_unit(rng) * uniform(rng, 10.0, 35.0).to_radians(),
            );
            let t = random_unit(rng) * uniform(rng, 0.0, 0.06);
            Translation3::from(t) * home * r
        })
        .collect()
}

/// Exact board poses for the given flange poses.
pub fn exact_pairs(truth: &HandEyeTransforms, robot: &[Pose]) -> Vec<PosePair> {
    let cam_from_base = truth.base_from_cam.inverse();
    robot
        .iter()
        .map(|a| PosePair {
            base_from_flange: *a,
            cam_from_target: cam_from_base * a * truth.flange_from_target,
        })
        .collect()
}

/// A random seed-style protocol: home, `k` translations of 30-80 mm in random directions, and
/// `m` rotations of 8-20 deg about random tool axes at least 30 deg apart.
pub fn random_protocol(
    rng: &mut impl Rng,
    home: &Pose,
    k: usize,
    m: usize,
) -> (Vec<Pose>, SeedProtocol) {
    let mut poses = vec![*home];
    let mut protocol = SeedProtocol::default();
    for _ in 0..k {
        protocol.translations.push(poses.len());
        let t = random_unit(rng) * uniform(rng, 0.03, 0.08);
        poses.push(Translation3::from(t) * home);
    }
    // Rotation axes at least 30 deg apart, so the set is never nearly degenerate.
    let mut axes: Vec<Vector3<f64>> = Vec::new();
    while axes.len() < m {
        let a = random_unit(rng);
        if axes
            .iter()
            .all(|b| a.dot(b).abs() < 30f64.to_radians().cos())
        {
            axes.push(a);
        }
    }
    for axis in axes {
        protocol.rotations.push(poses.len());
        let r = UnitQuaternion::from_scaled_axis(axis * uniform(rng, 8.0, 20.0).to_radians());
        poses.push(home * r);
    }
    (poses, protocol)
}

/// Exact stereo observations of a set-up on the reference rig with a 7 x 5 board.
pub fn exact_data(
    truth: &HandEyeTransforms,
    robot: &[Pose],
    protocol: Option<SeedProtocol>,
) -> CalibrationData {
    let rig = StereoRig::reference();
    let board = Board::grid(7, 5, 0.03);
    let stations = exact_observations(
        &handeye_solver::Rig::from(rig),
        &board,
        robot,
        &truth.base_from_cam,
        &truth.flange_from_target,
    )
    .expect("board in front of the rig");
    CalibrationData {
        rig: rig.into(),
        board,
        stations,
        protocol,
    }
}

/// Adds independent Gaussian noise of `sigma` pixels to every image coordinate.
pub fn with_pixel_noise(data: &CalibrationData, sigma: f64, rng: &mut impl Rng) -> CalibrationData {
    let normal = Normal::new(0.0, sigma).expect("valid sigma");
    let mut noisy = data.clone();
    for s in &mut noisy.stations {
        for p in &mut s.points {
            p.pixel.left.x += normal.sample(rng);
            p.pixel.left.y += normal.sample(rng);
            p.pixel.right.x += normal.sample(rng);
            p.pixel.right.y += normal.sample(rng);
        }
    }
    noisy
}

/// Rotation error (rad) and translation error (m) of `base_from_cam` and `flange_from_target`.
pub fn errors_si(solution: &HandEyeSolution, truth: &HandEyeTransforms) -> [f64; 4] {
    let e = solution.errors_against(truth);
    [
        e.base_cam_rot_deg.to_radians(),
        e.base_cam_trans_mm * 1e-3,
        e.flange_target_rot_deg.to_radians(),
        e.flange_target_trans_mm * 1e-3,
    ]
}

pub fn reference() -> ReferenceSetup {
    ReferenceSetup::seed_protocol()
}

pub fn fixture_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/opencv")
}

/// The reference sets of a fixture folder (`fixtures/opencv-noisy`, ...): each JSON file but the
/// truth files, sorted, with its stem.
pub fn fixture_sets(dir: &std::path::Path) -> Vec<(String, serde_json::Value)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .filter(|p| !p.to_string_lossy().ends_with("_groundtruth.json"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|path| {
            let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
            let text = std::fs::read_to_string(&path).unwrap();
            (stem, serde_json::from_str(&text).unwrap())
        })
        .collect()
}

/// A 4x4 row-major matrix of a fixture.
pub fn json_matrix(v: &serde_json::Value) -> nalgebra::Matrix4<f64> {
    nalgebra::Matrix4::from_fn(|r, c| v[r][c].as_f64().unwrap())
}

/// A pose of a fixture.
pub fn json_pose(v: &serde_json::Value) -> Pose {
    handeye_solver::pose_from_matrix(&json_matrix(v), 1e-6, "fixture pose").unwrap()
}

/// The measured pose pairs of a reference set (`T_base_ee`, `T_cam_target`).
pub fn json_pairs(json: &serde_json::Value) -> Vec<PosePair> {
    let poses = |key: &str| -> Vec<Pose> {
        json[key]
            .as_array()
            .unwrap()
            .iter()
            .map(json_pose)
            .collect()
    };
    poses("T_base_ee")
        .into_iter()
        .zip(poses("T_cam_target"))
        .map(|(base_from_flange, cam_from_target)| PosePair {
            base_from_flange,
            cam_from_target,
        })
        .collect()
}

/// handeye's OpenCV baselines and their names in the fixtures.
pub const OPENCV_REFERENCES: [(handeye_solver::Method, &str); 7] = {
    use handeye_solver::Method;
    [
        (Method::TsaiLenz, "cv_TSAI"),
        (Method::ParkMartin, "cv_PARK"),
        (Method::HoraudDornaika, "cv_HORAUD"),
        (Method::Andreff, "cv_ANDREFF"),
        (Method::Daniilidis, "cv_DANIILIDIS"),
        (Method::Shah, "cv_RW_SHAH"),
        (Method::Li, "cv_RW_LI"),
    ]
};

/// The 1-sigma figures (rotation deg and translation mm of each unknown, in the solver's
/// parameter order) of the inverse Fisher information of `pixels` (every observed coordinate
/// at 12 parameters), differentiated by central differences with a step of 1e-7, at
/// `sigma_px` per coordinate: an independent check of a Cramer-Rao bound.
pub fn finite_difference_sigma(
    pixels: impl Fn(&nalgebra::SVector<f64, 12>) -> Vec<f64>,
    sigma_px: f64,
) -> [f64; 4] {
    use nalgebra::{SMatrix, SVector};
    let h = 1e-7;
    let columns: Vec<Vec<f64>> = (0..12)
        .map(|k| {
            let mut step = SVector::<f64, 12>::zeros();
            step[k] = h;
            let (plus, minus) = (pixels(&step), pixels(&-step));
            plus.iter()
                .zip(&minus)
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect()
        })
        .collect();
    let information = SMatrix::<f64, 12, 12>::from_fn(|i, j| {
        columns[i]
            .iter()
            .zip(&columns[j])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / (sigma_px * sigma_px)
    });
    let covariance = information
        .try_inverse()
        .expect("the parameters are determined");
    let rms = |k: usize| {
        (covariance[(k, k)] + covariance[(k + 1, k + 1)] + covariance[(k + 2, k + 2)]).sqrt()
    };
    [
        rms(0).to_degrees(),
        rms(3) * 1e3,
        rms(6).to_degrees(),
        rms(9) * 1e3,
    ]
}

/// Asserts that over `trials` the RMS of each eye-in-hand figure of `errors(t)` (`T_flange_cam`
/// rotation deg and translation mm, `T_base_target` rotation and translation) is within 10 % of
/// `bound`'s, printing the ratios under `label`.
pub fn assert_eye_in_hand_rms_at_bound(
    label: &str,
    trials: u64,
    bound: &handeye_solver::eye_in_hand::EyeInHandSigma,
    errors: impl Fn(u64) -> handeye_solver::eye_in_hand::EyeInHandErrors,
) {
    assert_rms_at_bound(
        label,
        trials,
        [
            ("flange_cam_rot_deg", bound.flange_cam_rot_deg),
            ("flange_cam_trans_mm", bound.flange_cam_trans_mm),
            ("base_target_rot_deg", bound.base_target_rot_deg),
            ("base_target_trans_mm", bound.base_target_trans_mm),
        ],
        |t| {
            let e = errors(t);
            [
                e.flange_cam_rot_deg,
                e.flange_cam_trans_mm,
                e.base_target_rot_deg,
                e.base_target_trans_mm,
            ]
        },
    );
}

/// Asserts that the RMS over `trials` of each of four errors (`errors(t)`, in the order of
/// `bounds`: each one's name and bound) is within 0.9-1.1 of its bound, printing the ratios
/// under `label`; the report of every quantity is in the failure message.
pub fn assert_rms_at_bound(
    label: &str,
    trials: u64,
    bounds: [(&str, f64); 4],
    mut errors: impl FnMut(u64) -> [f64; 4],
) {
    let mut sum_sq = [0.0f64; 4];
    for t in 0..trials {
        for (s, v) in sum_sq.iter_mut().zip(errors(t)) {
            *s += v * v;
        }
    }
    let ratios: Vec<f64> = sum_sq
        .iter()
        .zip(bounds)
        .map(|(s, (_, b))| (s / trials as f64).sqrt() / b)
        .collect();
    let mut report = String::new();
    for ((name, b), ratio) in bounds.iter().zip(&ratios) {
        report.push_str(&format!(
            "{name}: rms {:.5}, bound {b:.5}, ratio {ratio:.3}\n",
            ratio * b
        ));
    }
    println!("{trials} trials, {label}\n{report}");
    assert!(
        ratios.iter().all(|r| (0.9..=1.1).contains(r)),
        "{label}\n{report}"
    );
}

/// Asserts that `bound` (an eye-in-hand bound at `sigma_px`) equals, to 1e-5 relative, the
/// inverse Fisher information of the eye-in-hand projection `(T_base_flange T_flange_cam)^-1
/// T_base_target b` of every observed point (each station's flange pose and point ids),
/// differentiated numerically in right perturbations (rotation, then translation) of `truth`'s
/// `flange_from_cam` and `base_from_target`: both images' pixels, or the left one's alone.
pub fn assert_eye_in_hand_bound_is_the_projections(
    (rig, board): (&handeye_solver::Rig, &Board),
    truth: &handeye_solver::eye_in_hand::EyeInHandTransforms,
    stations: &[(Pose, Vec<usize>)],
    (sigma_px, left_only): (f64, bool),
    bound: &handeye_solver::eye_in_hand::EyeInHandSigma,
) {
    let perturbed = |pose: &Pose, d: &[f64]| {
        pose * Translation3::new(d[3], d[4], d[5])
            * UnitQuaternion::from_scaled_axis(Vector3::new(d[0], d[1], d[2]))
    };
    let pair = rig.camera_pair().unwrap();
    let pixels = |p: &nalgebra::SVector<f64, 12>| {
        let x = perturbed(&truth.flange_from_cam, &p.as_slice()[..6]);
        let y = perturbed(&truth.base_from_target, &p.as_slice()[6..]);
        let mut out = Vec::new();
        for (flange, ids) in stations {
            let cam_from_target = (flange * x).inverse() * y;
            for id in ids {
                let px = pair
                    .project(&(cam_from_target * board.points[*id]))
                    .unwrap();
                out.extend([px.left.x, px.left.y]);
                if !left_only {
                    out.extend([px.right.x, px.right.y]);
                }
            }
        }
        out
    };
    let ours = finite_difference_sigma(pixels, sigma_px);
    let theirs = [
        bound.flange_cam_rot_deg,
        bound.flange_cam_trans_mm,
        bound.base_target_rot_deg,
        bound.base_target_trans_mm,
    ];
    for (a, b) in ours.iter().zip(theirs) {
        assert!(
            ((a - b) / b).abs() < 1e-5,
            "finite differences {ours:?}, bound {theirs:?}"
        );
    }
}

/// The eye-in-hand Cramer-Rao bound of `truth` seen by `cameras` of `rig` at the true flange
/// poses `flanges` (the bound of its eye-to-hand form, named for the eye-in-hand unknowns).
pub fn eye_in_hand_bound(
    cameras: handeye_solver::Cameras,
    (rig, board): (&handeye_solver::Rig, &Board),
    flanges: &[Pose],
    truth: &handeye_solver::eye_in_hand::EyeInHandTransforms,
    pixel_sigma_px: f64,
    robot: handeye_solver::RobotPoseNoise<'_>,
) -> Result<handeye_solver::eye_in_hand::EyeInHandBound, handeye_solver::HandEyeError> {
    bound_of(
        (handeye_solver::SetUp::EyeInHand, cameras),
        rig,
        board,
        flanges,
        &truth.eye_to_hand_form(),
        pixel_sigma_px,
        robot,
    )
    .map(handeye_solver::eye_in_hand::EyeInHandBound::from)
}

/// The Cramer-Rao bound of a set-up seen by `cameras` of `rig` at the true flange poses and
/// `truth` (in the eye-to-hand form; eye-in-hand: `EyeInHandTransforms::eye_to_hand_form`).
#[allow(clippy::too_many_arguments)]
pub fn bound_of(
    (setup, cameras): (handeye_solver::SetUp, handeye_solver::Cameras),
    rig: &handeye_solver::Rig,
    board: &Board,
    true_base_from_flange: &[Pose],
    truth: &HandEyeTransforms,
    pixel_sigma_px: f64,
    robot: handeye_solver::RobotPoseNoise<'_>,
) -> Result<handeye_solver::CramerRaoBound, handeye_solver::HandEyeError> {
    handeye_solver::cramer_rao_bound(&handeye_solver::BoundProblem {
        setup,
        cameras,
        rig: *rig,
        board,
        true_base_from_flange,
        truth: *truth,
        pixel_sigma_px,
        robot,
    })
}
