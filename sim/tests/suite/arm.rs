//! The arm: forward kinematics against published poses, inverse kinematics round trips,
//! protocols, joint-error statistics and determinism.

use std::f64::consts::{FRAC_PI_2, PI};

use handeye_sim::arm::ik::IkOptions;
use handeye_sim::arm::{Arm, ArmError, DhConvention, DhLink, Joints, presets, protocol};
use handeye_sim::noise::robot::{DhSigma, JointErrorModel};
use handeye_solver::Pose;
use handeye_solver::reference::ReferenceSetup;
use nalgebra::{Matrix3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::Config;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn assert_pose(actual: &Pose, position: [f64; 3], rotation: Matrix3<f64>, what: &str) {
    let dp = (actual.translation.vector - Vector3::from(position)).amax();
    let dr = (actual.rotation.to_rotation_matrix().into_inner() - rotation).amax();
    assert!(
        dp < 1e-9 && dr < 1e-9,
        "{what}: position off by {dp:e} m, rotation by {dr:e}\n{actual}"
    );
}

fn rx(angle: f64) -> Matrix3<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), angle)
        .to_rotation_matrix()
        .into_inner()
}

/// Universal Robots publish the UR5e's zero pose: (-0.8172, -0.2329, 0.0628) m, the flange
/// frame rotated by +90 deg about base x.
#[test]
fn ur5e_zero_pose_matches_universal_robots() {
    let pose = presets::ur5e().forward(&Joints::zeros());
    assert_pose(&pose, [-0.8172, -0.2329, 0.0628], rx(FRAC_PI_2), "ur5e q=0");
}

/// Corke's Robotics Toolbox: `p560.fkine(qz)` is the identity rotation at (0.4521, -0.15005,
/// 0.4318), `p560.fkine(qr)` with qr = (0, 90, -90, 0, 0, 0) deg points straight up at
/// (0.0203, -0.15005, 0.8636).
#[test]
fn puma560_matches_the_robotics_toolbox() {
    let arm = presets::puma560();
    assert_pose(
        &arm.forward(&Joints::zeros()),
        [0.4521, -0.15005, 0.4318],
        Matrix3::identity(),
        "qz",
    );
    let qr = Joints::from([0.0, FRAC_PI_2, -FRAC_PI_2, 0.0, 0.0, 0.0]);
    assert_pose(
        &arm.forward(&qr),
        [0.0203, -0.15005, 0.8636],
        Matrix3::identity(),
        "qr",
    );
}

/// KUKA's datasheet: 901.5 mm from axis 1 to the wrist centre at full stretch; at q = 0 the
/// arm points along +x with the flange 80 mm beyond the wrist, its z axis forward.
#[test]
fn kr6_matches_the_kuka_datasheet() {
    let arm = presets::kr6_r900();
    let zero = arm.forward(&Joints::zeros());
    let forward = Matrix3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0);
    assert_pose(
        &zero,
        [0.025 + 0.455 + 0.420 + 0.080, 0.0, 0.435],
        forward,
        "kr6 q=0",
    );
    // Upper arm level (q2 = 0) and the forearm turned down by atan(35 / 420) so that it lines
    // up with the upper arm: the wrist centre's distance from axis 1 is the maximum reach.
    let bend = (0.035f64).atan2(0.420);
    let frames = arm.frames(&Joints::from([0.0, 0.0, bend, 0.0, 0.0, 0.0]));
    let wrist = frames[4].translation.vector;
    let stretched = wrist - frames[1].translation.vector;
    assert!((stretched.norm() - (0.455 + 0.42f64.hypot(0.035))).abs() < 1e-9);
    assert!(
        stretched.z.abs() < 1e-12,
        "stretched arm must be level: {stretched}"
    );
    let reach = wrist.x.hypot(wrist.y);
    assert!((reach - 0.9015).abs() < 5e-5, "reach {reach}");
}

/// The same UR5e written in modified (Craig) DH, by regrouping the standard product: link k
/// takes a and alpha of standard link k-1, the last a and alpha move into the tool offset. Both
/// code paths must give the same flange pose everywhere.
#[test]
fn modified_dh_matches_standard_dh() {
    let standard = presets::ur5e();
    let mut links = standard.links;
    for k in (1..6).rev() {
        links[k].a_m = standard.links[k - 1].a_m;
        links[k].alpha_rad = standard.links[k - 1].alpha_rad;
    }
    links[0].a_m = 0.0;
    links[0].alpha_rad = 0.0;
    let last = standard.links[5];
    let modified = Arm {
        name: "ur5e-modified".into(),
        convention: DhConvention::Modified,
        links,
        last_from_flange: Pose::from_parts(
            Translation3::new(last.a_m, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), last.alpha_rad),
        ),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..100 {
        let q = Joints::from_fn(|_, _| rng.random_range(-PI..PI));
        let a = standard.forward(&q);
        let b = modified.forward(&q);
        assert!((a.to_homogeneous() - b.to_homogeneous()).amax() < 1e-12);
        let ja = standard.jacobian(&q);
        let jb = modified.jacobian(&q);
        assert!((ja - jb).amax() < 1e-12, "jacobians differ");
    }
}

/// The geometric Jacobian matches finite differences of the forward kinematics.
#[test]
fn jacobian_matches_finite_differences() {
    for arm in [presets::kr6_r900(), presets::ur5e(), presets::puma560()] {
        let q = Joints::from([0.3, -0.4, 0.5, 0.6, -0.7, 0.8]);
        let j = arm.jacobian(&q);
        let base = arm.forward(&q);
        for i in 0..6 {
            let mut dq = q;
            dq[i] += 1e-7;
            let moved = arm.forward(&dq);
            let w = (moved.rotation * base.rotation.inverse()).scaled_axis() / 1e-7;
            let v = (moved.translation.vector - base.translation.vector) / 1e-7;
            assert!(
                (w - j.fixed_view::<3, 1>(0, i)).amax() < 1e-6,
                "{} joint {i}",
                arm.name
            );
            assert!(
                (v - j.fixed_view::<3, 1>(3, i)).amax() < 1e-6,
                "{} joint {i}",
                arm.name
            );
        }
    }
}

fn random_joints(arm: &Arm, rng: &mut impl Rng) -> Joints {
    // Away from the limits and from the wrist singularity (q5 = 0).
    Joints::from_fn(|i, _| {
        let l: &DhLink = &arm.links[i];
        let (lo, hi) = (l.min_rad.max(-2.5), l.max_rad.min(2.5));
        let mut v = rng.random_range(lo * 0.9..hi * 0.9);
        if i == 4 && v.abs() < 0.2 {
            v = 0.2f64.copysign(v);
        }
        v
    })
}

proptest! {
    #![proptest_config(Config {
        cases: std::env::var("HANDEYE_PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64),
        rng_seed: proptest::test_runner::RngSeed::Fixed(
            std::env::var("HANDEYE_PROPTEST_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(2018),
        ),
        failure_persistence: None,
        ..Config::default()
    })]

    /// Random reachable poses -> IK (from a start up to 0.3 rad away) -> FK, within 1e-10.
    #[test]
    fn ik_round_trips(seed in any::<u64>(), which in 0usize..3) {
        let arm = [presets::kr6_r900(), presets::ur5e(), presets::puma560()][which].clone();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let q = random_joints(&arm, &mut rng);
        let target = arm.forward(&q);
        let start = q + Joints::from_fn(|_, _| rng.random_range(-0.3..0.3));
        let solved = arm.inverse(&target, &start, &IkOptions::default())
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let reached = arm.forward(&solved);
        let dp = (reached.translation.vector - target.translation.vector).norm();
        let dr = reached.rotation.angle_to(&target.rotation);
        prop_assert!(dp < 1e-10 && dr < 1e-10, "{}: dp {dp:e} dr {dr:e}", arm.name);
        prop_assert!(arm.within_limits(&solved));
    }
}

/// IK picks the solution nearest the current joints, not another branch.
#[test]
fn ik_keeps_the_current_branch() {
    let arm = presets::kr6_r900();
    let q = Joints::from([0.2, -0.5, 0.4, 0.3, 0.9, -0.2]);
    let solved = arm
        .inverse(
            &arm.forward(&q),
            &(q + Joints::repeat(0.01)),
            &IkOptions::default(),
        )
        .unwrap();
    assert!((solved - q).amax() < 1e-9, "{solved}");
}

#[test]
fn unreachable_poses_say_why() {
    let arm = presets::kr6_r900();
    let far = Pose::from_parts(Translation3::new(3.0, 0.0, 0.5), UnitQuaternion::identity());
    let err = arm
        .inverse(&far, &Joints::zeros(), &IkOptions::default())
        .unwrap_err();
    assert!(matches!(err, ArmError::OutOfReach { .. }), "{err}");
    assert!(err.to_string().contains("3.0000"), "{err}");

    // A pose only reachable with joint 1 at 175 deg (limit 170).
    let mut q = Joints::from([175f64.to_radians(), -0.5, 0.4, 0.3, 0.9, -0.2]);
    let target = arm.forward(&q);
    q[0] = 160f64.to_radians();
    let err = arm.inverse(&target, &q, &IkOptions::default()).unwrap_err();
    assert!(
        matches!(err, ArmError::JointLimit { joint: 1, .. }),
        "{err}"
    );
}

/// The default preset reaches the seed protocol at its default steps (80 mm, 20 deg) around the
/// solver's reference home pose.
#[test]
fn seed_protocol_is_reachable_for_the_default_preset() {
    let arm = presets::kr6_r900();
    let home = super::reference_home(&arm);
    let home_pose = ReferenceSetup::seed_protocol().base_from_flange[0];
    assert!((arm.forward(&home).translation.vector - home_pose.translation.vector).norm() < 1e-10);
    let stations = protocol::seed(
        &arm,
        &home,
        handeye_solver::SEED_TRANSLATION_M,
        handeye_solver::SEED_ROTATION_RAD,
        &protocol::NoObstacles,
    )
    .unwrap();
    assert_eq!(stations.joints.len(), 13);
    for (q, pose) in stations.joints.iter().zip(&stations.base_from_flange) {
        let reached = arm.forward(q);
        assert!((reached.translation.vector - pose.translation.vector).norm() < 1e-10);
        assert!(arm.within_limits(q));
    }
    let spread = protocol::spread(
        &arm,
        &home,
        12,
        &Default::default(),
        &protocol::NoObstacles,
        &mut ChaCha8Rng::seed_from_u64(3),
    )
    .unwrap();
    assert_eq!(spread.joints.len(), 12);
    // A narrow cone of axes gives nearly parallel rotations: the observability descriptor says so.
    let narrow = protocol::spread(
        &arm,
        &home,
        12,
        &protocol::SpreadOptions {
            axis_cone_rad: 1f64.to_radians(),
            ..Default::default()
        },
        &protocol::NoObstacles,
        &mut ChaCha8Rng::seed_from_u64(3),
    )
    .unwrap();
    let spread_of = |s: &protocol::Stations| {
        let pairs = handeye_solver::PosePair {
            base_from_flange: Pose::identity(),
            cam_from_target: Pose::identity(),
        };
        let pairs: Vec<_> = s
            .base_from_flange
            .iter()
            .map(|p| handeye_solver::PosePair {
                base_from_flange: *p,
                ..pairs
            })
            .collect();
        handeye_solver::Observability::of_pose_pairs(&pairs, handeye_solver::PairPolicy::All, 0.01)
            .rotation_axis_spread_deg
    };
    assert!(spread_of(&spread) > 15.0, "{}", spread_of(&spread));
    assert!(spread_of(&narrow) < 5.0, "{}", spread_of(&narrow));
}

/// The flange position error from encoder noise has the spread the Jacobian predicts
/// (trace of J_v diag(sigma^2) J_v^T), within 10 % over 1000 samples.
#[test]
fn encoder_noise_has_the_jacobian_propagated_spread() {
    let arm = presets::kr6_r900();
    let q = Joints::from([0.2, -0.5, 0.4, 0.3, 0.9, -0.2]);
    let sigma = [2e-4, 3e-4, 2e-4, 5e-4, 5e-4, 8e-4];
    let model = JointErrorModel {
        encoder_sigma_rad: sigma,
        ..Default::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let n = 1000;
    let mut sum_sq = 0.0;
    for _ in 0..n {
        let s = model.station(&arm, &arm, &q, &mut rng);
        sum_sq += (s.true_base_from_flange.translation.vector
            - s.reported_base_from_flange.translation.vector)
            .norm_squared();
    }
    let jv = arm.jacobian(&q).fixed_view::<3, 6>(3, 0).into_owned();
    let cov =
        jv * nalgebra::Matrix6::from_diagonal(&nalgebra::Vector6::from_iterator(
            sigma.iter().map(|s| s * s),
        )) * jv.transpose();
    let predicted = cov.trace().sqrt();
    let measured = (sum_sq / n as f64).sqrt();
    assert!(
        (measured / predicted - 1.0).abs() < 0.1,
        "measured {measured} predicted {predicted}"
    );
}

/// Joint offsets and DH errors give a systematic, pose-dependent error; an exact model none.
#[test]
fn systematic_errors_are_smooth_and_pose_dependent() {
    let arm = presets::kr6_r900();
    let exact = JointErrorModel::default();
    let q = Joints::from([0.2, -0.5, 0.4, 0.3, 0.9, -0.2]);
    let s = exact.station(&arm, &arm, &q, &mut ChaCha8Rng::seed_from_u64(1));
    assert_eq!(s.true_base_from_flange, s.reported_base_from_flange);

    let model = JointErrorModel {
        dh_sigma: DhSigma {
            length_m: 2e-4,
            angle_rad: 2e-4,
        },
        ..Default::default()
    };
    let real = model.realise(&arm, &mut ChaCha8Rng::seed_from_u64(2));
    let error_at = |q: &Joints| {
        let s = model.station(&arm, &real, q, &mut ChaCha8Rng::seed_from_u64(3));
        s.true_base_from_flange.translation.vector - s.reported_base_from_flange.translation.vector
    };
    let e0 = error_at(&q);
    let near = error_at(&(q + Joints::repeat(1e-3)));
    let far = error_at(&(q + Joints::from([0.8, 0.5, -0.6, 1.0, -0.5, 0.7])));
    assert!(e0.norm() > 1e-4, "DH errors should move the flange: {e0}");
    assert!(
        (near - e0).norm() < 0.02 * e0.norm(),
        "error must be smooth"
    );
    assert!(
        (far - e0).norm() > 0.1 * e0.norm(),
        "error must depend on the pose"
    );
}

/// A station's true and reported poses depend on its own random stream alone: drawn in order,
/// in reverse order and spread over 2 threads, the 200 stations are the same bits (no state
/// is carried from one draw to the next), and no two streams draw the same station (the
/// stream is used). Thread-count independence of whole runs is the runner's (scenarios and CLI
/// tests); this is what it rests on.
#[test]
fn stations_depend_on_their_stream_alone() {
    use rayon::prelude::*;
    use std::hash::{Hash, Hasher};
    let arm = presets::kr6_r900();
    let model = JointErrorModel {
        encoder_sigma_rad: [1e-4; 6],
        joint_offsets_rad: [1e-4, -2e-4, 0.0, 3e-4, 0.0, -1e-4],
        dh_sigma: DhSigma {
            length_m: 1e-4,
            angle_rad: 1e-4,
        },
        reported_pose_sigma: Some(handeye_solver::PoseSigma {
            rotation_rad: 1e-4,
            translation_m: 1e-4,
        }),
    };
    let real = model.realise(&arm, &mut ChaCha8Rng::seed_from_u64(5));
    let draw = |k: u64| {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        rng.set_stream(k);
        let q = Joints::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let s = model.station(&arm, &real, &q, &mut rng);
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for p in [s.true_base_from_flange, s.reported_base_from_flange] {
            for v in p.to_homogeneous().iter() {
                v.to_bits().hash(&mut h);
            }
        }
        h.finish()
    };
    let forward: Vec<u64> = (0..200).map(draw).collect();
    let mut reverse: Vec<u64> = (0..200).rev().map(draw).collect();
    reverse.reverse();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let parallel: Vec<u64> = pool.install(|| (0..200).into_par_iter().map(draw).collect());
    assert_eq!(forward, reverse);
    assert_eq!(forward, parallel);
    let distinct: std::collections::HashSet<_> = forward.iter().collect();
    assert_eq!(
        distinct.len(),
        forward.len(),
        "two streams drew the same station"
    );
}
