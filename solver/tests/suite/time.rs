//! Two clocks: pose streams, their interpolation, the camera clock's offset from the robot's
//! and keyframes of a dense stream.

use handeye_solver::Pose;
use handeye_solver::time::{
    KeyframeRule, OffsetOptions, PoseStream, TimeError, estimate_offset, keyframes,
    pairs_at_camera_times,
};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::{Distribution, Normal};

use super::common::{random_rotation, rng};

/// A smooth flange motion: each rotation angle and coordinate a sum of three sines of random
/// amplitude, frequency (0.05-0.5 Hz) and phase, about a random home pose.
struct Motion {
    home: Pose,
    terms: [[(f64, f64, f64); 3]; 6],
}

impl Motion {
    fn random(rng: &mut impl Rng) -> Self {
        let home = Pose::from_parts(Translation3::new(0.5, 0.1, 0.4), random_rotation(rng));
        let terms = std::array::from_fn(|axis| {
            std::array::from_fn(|_| {
                let amplitude = if axis < 3 { 0.25 } else { 0.08 } * rng.random_range(0.3..1.0);
                let frequency = rng.random_range(0.05..0.5);
                (
                    amplitude,
                    frequency,
                    rng.random_range(0.0..std::f64::consts::TAU),
                )
            })
        });
        Self { home, terms }
    }

    /// `base_from_flange` at true time `t` (seconds).
    fn at(&self, t: f64) -> Pose {
        let v: [f64; 6] = std::array::from_fn(|axis| {
            self.terms[axis]
                .iter()
                .map(|(a, f, p)| a * (std::f64::consts::TAU * f * t + p).sin())
                .sum()
        });
        self.home
            * Pose::from_parts(
                Translation3::new(v[3], v[4], v[5]),
                UnitQuaternion::from_euler_angles(v[0], v[1], v[2]),
            )
    }
}

/// A robot stream at `rate_hz` over `seconds`, and a camera stream of the board
/// (`cam_from_target`, eye-to-hand) at `camera_hz`, its stamps `offset_s` late on the camera
/// clock with Gaussian `jitter_s`, its poses with `pose_noise_rad` of rotation noise per axis.
fn streams(
    seed: u64,
    seconds: f64,
    camera_hz: f64,
    offset_s: f64,
    jitter_s: f64,
    pose_noise_rad: f64,
) -> (PoseStream, PoseStream) {
    let mut rng = rng(seed);
    let motion = Motion::random(&mut rng);
    let cam_from_base =
        Pose::from_parts(Translation3::new(0.1, -0.2, 1.2), random_rotation(&mut rng));
    let flange_from_target = Pose::from_parts(
        Translation3::new(0.01, 0.0, 0.06),
        random_rotation(&mut rng),
    );
    let robot_times: Vec<f64> = (0..=(seconds * 250.0) as usize)
        .map(|k| k as f64 / 250.0)
        .collect();
    let robot_poses = robot_times.iter().map(|&t| motion.at(t)).collect();
    let jitter = Normal::new(0.0, jitter_s.max(1e-300)).unwrap();
    let noise = Normal::new(0.0, pose_noise_rad.max(1e-300)).unwrap();
    let (mut stamps, mut poses) = (Vec::new(), Vec::new());
    let frames = ((seconds - 0.6) * camera_hz) as usize;
    for k in 0..frames {
        let t = 0.3 + k as f64 / camera_hz;
        let turn = Vector3::new(
            noise.sample(&mut rng),
            noise.sample(&mut rng),
            noise.sample(&mut rng),
        );
        let seen = cam_from_base * motion.at(t) * flange_from_target;
        poses.push(Pose::from_parts(
            seen.translation,
            UnitQuaternion::new(turn) * seen.rotation,
        ));
        stamps.push(
            t + offset_s
                + if jitter_s > 0.0 {
                    jitter.sample(&mut rng)
                } else {
                    0.0
                },
        );
    }
    (
        PoseStream::new(robot_times, robot_poses).unwrap(),
        PoseStream::new(stamps, poses).unwrap(),
    )
}

/// A stream's pose at a sample is the sample, bit for bit; halfway between two, the rotation is turned
/// half way (Slerp) and the translation is the midpoint; outside its span there is none.
#[test]
fn a_stream_interpolates_between_its_samples() {
    let a = Pose::from_parts(Translation3::new(0.0, 0.0, 0.0), UnitQuaternion::identity());
    let b = Pose::from_parts(
        Translation3::new(0.2, -0.4, 0.6),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.8),
    );
    let stream = PoseStream::new(vec![1.0, 3.0], vec![a, b]).unwrap();
    assert_eq!(stream.at(1.0), Some(a));
    assert_eq!(stream.at(3.0), Some(b));
    let mid = stream.at(2.0).unwrap();
    assert!((mid.rotation.angle() - 0.4).abs() < 1e-12);
    assert!((mid.translation.vector - Vector3::new(0.1, -0.2, 0.3)).norm() < 1e-12);
    let quarter = stream.at(1.5).unwrap();
    assert!((quarter.rotation.angle() - 0.2).abs() < 1e-12);
    assert_eq!(stream.at(0.999), None);
    assert_eq!(stream.at(3.001), None);
}

/// A stream whose times go back, or whose counts differ, is refused naming the sample.
#[test]
fn a_bad_stream_is_refused_naming_the_sample() {
    let p = Pose::identity();
    let err = PoseStream::new(vec![0.0, 0.1, 0.1], vec![p; 3]).unwrap_err();
    assert!(err.to_string().contains("sample 2"), "{err}");
    let err = PoseStream::new(vec![0.0, 0.1], vec![p; 3]).unwrap_err();
    assert!(err.to_string().contains("2 times for 3 poses"), "{err}");
    let err = PoseStream::new(vec![0.0, f64::NAN], vec![p; 2]).unwrap_err();
    assert!(err.to_string().contains("not finite"), "{err}");
    assert!(matches!(
        PoseStream::new(vec![0.0], vec![p]),
        Err(TimeError::Stream { .. })
    ));
}

/// A planted 33 ms offset, a 30 Hz camera with 2 ms of stamp jitter and 0.005 deg of pose
/// noise, a 250 Hz robot, 20 s of smooth motion: over 100 trials the estimate's median error
/// is under 1 ms (and none is off by more than 5 ms), and its stated standard error is honest:
/// the RMS of the errors over each trial's sigma within 0.7-1.4 and 90-99 % of the errors
/// within 2 sigma; with neither jitter nor noise it is under 0.1 ms.
#[test]
fn a_planted_offset_is_found_within_a_millisecond() {
    let options = OffsetOptions::default();
    let found: Vec<(f64, f64)> = (0..100)
        .map(|trial| {
            let (robot, camera) = streams(trial, 20.0, 30.0, 0.033, 0.002, 0.005f64.to_radians());
            let found = estimate_offset(&robot, &camera, &options).unwrap();
            (found.offset_s - 0.033, found.sigma_s)
        })
        .collect();
    let mut errors: Vec<f64> = found.iter().map(|(e, _)| e.abs()).collect();
    errors.sort_by(f64::total_cmp);
    let median_ms = errors[50] * 1e3;
    let normalised = (found.iter().map(|(e, s)| (e / s).powi(2)).sum::<f64>() / 100.0).sqrt();
    let within = found.iter().filter(|(e, s)| e.abs() <= 2.0 * s).count();
    let mut sigmas: Vec<f64> = found.iter().map(|(_, s)| *s).collect();
    sigmas.sort_by(f64::total_cmp);
    println!(
        "offset error over 100 trials: median {median_ms:.3} ms, 90th percentile {:.3} ms, \
         worst {:.3} ms; stated sigma median {:.3} ms, RMS of error / sigma {normalised:.2}, \
         {within} of 100 within 2 sigma",
        errors[90] * 1e3,
        errors[99] * 1e3,
        sigmas[50] * 1e3
    );
    assert!(median_ms < 1.0, "median {median_ms} ms");
    assert!(errors[99] < 0.005, "worst {} ms", errors[99] * 1e3);
    assert!((0.7..=1.4).contains(&normalised), "{normalised}");
    assert!((90..=99).contains(&within), "{within}");
    for trial in 0..5 {
        let (robot, camera) = streams(trial, 20.0, 30.0, -0.0718, 0.0, 0.0);
        let found = estimate_offset(&robot, &camera, &options).unwrap();
        assert!(
            (found.offset_s + 0.0718).abs() < 1e-4,
            "noise-free: {} ms",
            found.offset_s * 1e3
        );
        assert!(found.correlation > 0.999, "{found:?}");
    }
}

/// No offset can be told from a constant turn, beyond the search, or from streams that
/// overlap too little: each a typed error, never a confident wrong answer.
#[test]
fn offsets_that_cannot_be_told_are_typed_errors() {
    let turn = |t: f64| {
        Pose::from_parts(
            Translation3::new(0.5, 0.0, 0.3),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3 * t),
        )
    };
    let times: Vec<f64> = (0..2500).map(|k| k as f64 / 250.0).collect();
    let robot = PoseStream::new(times.clone(), times.iter().map(|&t| turn(t)).collect()).unwrap();
    let frames: Vec<f64> = (0..250).map(|k| 0.5 + k as f64 / 30.0).collect();
    let camera = PoseStream::new(
        frames.clone(),
        frames.iter().map(|&t| turn(t - 0.02)).collect(),
    )
    .unwrap();
    let options = OffsetOptions::default();
    assert!(matches!(
        estimate_offset(&robot, &camera, &options),
        Err(TimeError::NoMotion { .. })
    ));
    let (robot, camera) = streams(7, 20.0, 30.0, 0.3, 0.0, 0.0);
    let err = estimate_offset(&robot, &camera, &options).unwrap_err();
    assert!(matches!(err, TimeError::AtTheEdge { .. }), "{err}");
    assert!(err.to_string().contains("widen max_offset_s"), "{err}");
    let wide = OffsetOptions {
        max_offset_s: 0.4,
        ..options
    };
    let found = estimate_offset(&robot, &camera, &wide).unwrap();
    assert!((found.offset_s - 0.3).abs() < 1e-4, "{found:?}");
    let short = PoseStream::new(vec![0.0, 0.1, 0.2], vec![Pose::identity(); 3]).unwrap();
    let err = estimate_offset(&robot, &short, &options).unwrap_err();
    assert!(
        matches!(err, TimeError::TooShort { usable: 0, .. }),
        "{err}"
    );
}

/// Each camera frame pairs with the robot's pose at its instant on the robot's clock: with the
/// true offset the pairs are the true ones (the board's pose is the flange's seen through the
/// fixed camera and mount), and frames outside the robot's span are left out.
#[test]
fn camera_frames_pair_with_the_robots_pose_at_their_instant() {
    let (robot, camera) = streams(3, 10.0, 30.0, 0.05, 0.0, 0.0);
    let (pairs, frames) = pairs_at_camera_times(&robot, &camera, 0.05);
    assert_eq!(pairs.len(), camera.poses().len());
    assert_eq!(frames, (0..camera.poses().len()).collect::<Vec<_>>());
    // cam_from_target = cam_from_base * base_from_flange * flange_from_target for every pair:
    // the same cam_from_base * ... relation between any two pairs' relative motions.
    let relative = |a: &handeye_solver::PosePair, b: &handeye_solver::PosePair| {
        let robot = a.base_from_flange.inverse() * b.base_from_flange;
        let seen = a.cam_from_target.inverse() * b.cam_from_target;
        (robot.rotation.angle() - seen.rotation.angle()).abs()
    };
    // Interpolating the 250 Hz robot between its samples costs under 0.001 deg here.
    let worst = pairs
        .windows(2)
        .map(|w| relative(&w[0], &w[1]))
        .fold(0.0, f64::max);
    assert!(worst < 0.001f64.to_radians(), "{worst}");
    // Shifted by a second, the frames of the first second have no robot pose.
    let (shifted, frames) = pairs_at_camera_times(&robot, &camera, 1.0);
    assert_eq!(shifted.len(), frames.len());
    assert!(frames[0] > 0 && shifted.len() < pairs.len());
}

/// KinHEC's rule keeps a pose once it has turned 5 deg or moved 2 cm from the last one kept,
/// and thins evenly to its cap.
#[test]
fn keyframes_keep_poses_far_enough_apart() {
    // 1.01 deg and 3 mm a pose: turning decides (every 5th pose).
    let poses: Vec<Pose> = (0..51)
        .map(|k| {
            Pose::from_parts(
                Translation3::new(0.003 * k as f64, 0.0, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), (1.01 * k as f64).to_radians()),
            )
        })
        .collect();
    let rule = KeyframeRule::default();
    let kept = keyframes(&poses, &rule);
    assert_eq!(kept, (0..=50).step_by(5).collect::<Vec<_>>());
    // Moving 1.01 cm a pose without turning: every second pose.
    let moving: Vec<Pose> = (0..11)
        .map(|k| {
            Pose::from_parts(
                Translation3::new(0.0101 * k as f64, 0.0, 0.0),
                UnitQuaternion::identity(),
            )
        })
        .collect();
    assert_eq!(keyframes(&moving, &rule), [0, 2, 4, 6, 8, 10]);
    let capped = KeyframeRule {
        max_keyframes: 3,
        ..rule
    };
    assert_eq!(keyframes(&poses, &capped), [0, 25, 50]);
    let none = KeyframeRule {
        max_keyframes: 0,
        ..rule
    };
    assert!(keyframes(&poses, &none).is_empty());
}
