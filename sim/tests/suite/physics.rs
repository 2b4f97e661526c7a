//! rapier3d: dynamic settling against statics, and collision checks.

use handeye_sim::arm::{Joints, presets, protocol};
use handeye_sim::physics::collision::Workcell;
use handeye_sim::physics::settling::{Dynamics, settle, static_deflection};
use handeye_solver::reference::ReferenceSetup;
use nalgebra::Vector3;

fn pose_q() -> Joints {
    Joints::from([0.2, -0.3, 0.5, 0.3, 0.9, -0.2])
}

fn flange_error(q: &Joints, dynamics: &Dynamics) -> (f64, Joints) {
    let arm = presets::kr6_r900();
    let settled = settle(&arm, q, dynamics).unwrap();
    let d = (arm.forward(&settled).translation.vector - arm.forward(q).translation.vector).norm();
    (d, settled - q)
}

/// With very stiff motors the settled pose is the commanded one within 1e-5 m.
#[test]
fn very_stiff_motors_hold_the_commanded_pose() {
    let dynamics = Dynamics {
        stiffness_nm_per_rad: [1e8; 6],
        ..Dynamics::default()
    };
    let (d, _) = flange_error(&pose_q(), &dynamics);
    assert!(d < 1e-5, "settled {d} m away from the commanded pose");
}

/// The steady-state joint error is the gravity torque over the stiffness, as our own statics
/// predict, and halving the stiffness doubles it.
#[test]
fn steady_state_error_follows_statics() {
    let arm = presets::kr6_r900();
    let q = pose_q();
    let base = Dynamics::default();
    let (d1, e1) = flange_error(&q, &base);
    let predicted = static_deflection(&arm, &q, &base);
    let rel = (e1 - predicted).norm() / predicted.norm();
    assert!(rel < 0.05, "rapier {e1} vs statics {predicted} (rel {rel})");

    let soft = Dynamics {
        stiffness_nm_per_rad: base.stiffness_nm_per_rad.map(|k| k / 2.0),
        ..base
    };
    let (d2, _) = flange_error(&q, &soft);
    let ratio = d2 / d1;
    assert!(
        (ratio - 2.0).abs() < 0.1,
        "halving the stiffness scaled the error by {ratio} ({d1} -> {d2} m)"
    );

    // More payload, more error; no gravity, no error.
    let heavy = Dynamics {
        payload_kg: 3.0,
        ..base
    };
    let (d3, e3) = flange_error(&q, &heavy);
    assert!(d3 > d1);
    let predicted = static_deflection(&arm, &q, &heavy);
    assert!((e3 - predicted).norm() / predicted.norm() < 0.05);
    let weightless = Dynamics {
        gravity_m_s2: Vector3::zeros(),
        ..base
    };
    let (d0, _) = flange_error(&q, &weightless);
    assert!(d0 < 1e-6, "{d0}");
}

fn reference_workcell() -> (Workcell, Joints) {
    let setup = ReferenceSetup::seed_protocol();
    let arm = presets::kr6_r900();
    let home = super::reference_home(&arm);
    let cell = Workcell::standard(
        0.0,
        &setup.truth.base_from_cam,
        setup.truth.flange_from_target,
        Vector3::new(0.2, 0.15, 0.0025),
    );
    (cell, home)
}

/// The seed protocol at its default steps is collision-free for the default preset and
/// placement; a station that drives the forearm into the table is rejected, naming both.
#[test]
fn collisions_are_found_and_named() {
    let arm = presets::kr6_r900();
    let (cell, home) = reference_workcell();
    // Building the protocol with the workcell as its check passes every station.
    let stations = protocol::seed(
        &arm,
        &home,
        handeye_solver::SEED_TRANSLATION_M,
        handeye_solver::SEED_ROTATION_RAD,
        &cell,
    )
    .unwrap();
    assert_eq!(stations.joints.len(), 13);
    // Shoulder down: the upper arm and forearm reach below the table top.
    let down = Joints::from([0.0, 1.2, 0.3, 0.0, 0.5, 0.0]);
    let err = cell.check(&arm, &down).unwrap_err();
    assert!(err.second == "table" || err.first == "table", "{err}");
    // A 6 cm fixture where the board's centre is at station 1 (80 mm towards the camera).
    let mut cluttered = cell.clone();
    let board_at = arm.forward(&stations.joints[1]) * cluttered.carried.flange_from_box;
    cluttered
        .obstacles
        .push(handeye_sim::physics::collision::Obstacle {
            name: "fixture".into(),
            base_from_box: board_at,
            half_extents_m: Vector3::new(0.03, 0.03, 0.03),
        });
    let err = cluttered.check(&arm, &stations.joints[1]).unwrap_err();
    // The fixture reaches back to the flange, so the wrist's last link meets it first.
    assert_eq!(err.second, "fixture", "{err}");
    assert!(["board", "link 6"].contains(&err.first.as_str()), "{err}");
    assert!(cluttered.check(&arm, &stations.joints[0]).is_ok());
    // The protocol builder rejects that station by index, saying why.
    let err = protocol::seed(
        &arm,
        &home,
        handeye_solver::SEED_TRANSLATION_M,
        handeye_solver::SEED_ROTATION_RAD,
        &cluttered,
    )
    .unwrap_err();
    assert_eq!(err.index, 1);
    assert!(err.to_string().contains("collides with fixture"), "{err}");
    assert!(err.to_string().contains("collides with"));
}

/// The eye-in-hand cell: the table, the board on its stand (a post from the table to just under
/// the board), the rig's body on the flange; a board where the rig's body is collides, naming
/// both.
#[test]
fn an_eye_in_hand_cell_carries_the_rig_and_stands_the_board() {
    use handeye_sim::physics::collision::Carried;
    use handeye_solver::Pose;
    let arm = presets::kr6_r900();
    let q = pose_q();
    let flange_from_cam = Pose::translation(-0.075, 0.0, 0.1);
    let rig = Carried::stereo_rig(&flange_from_cam, 0.15);
    // The body's centre on the tool axis (half a baseline beside the left camera), 4 cm back.
    let centre = rig.flange_from_box.translation.vector;
    assert!(
        (centre - Vector3::new(0.0, 0.0, 0.06)).norm() < 1e-12,
        "{centre}"
    );
    let board_half = Vector3::new(0.18, 0.135, 0.0025);
    let base_from_board = Pose::translation(0.5, 0.0, -0.2);
    let cell = Workcell::eye_in_hand(-0.3, rig.clone(), &base_from_board, board_half);
    let names: Vec<&str> = cell.obstacles.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["table", "board", "board stand"]);
    assert!((cell.lowest_z_of("board").unwrap() + 0.2025).abs() < 1e-12);
    let stand = &cell.obstacles[2];
    let (z, h) = (
        stand.base_from_box.translation.vector.z,
        stand.half_extents_m.z,
    );
    assert!(
        (z - h + 0.3).abs() < 1e-12 && (z + h + 0.205).abs() < 1e-12,
        "{stand:?}"
    );
    assert!(cell.check(&arm, &q).is_ok());
    // The board where the rig's body is at q.
    let at_rig = arm.forward(&q) * rig.flange_from_box;
    let crashed = Workcell::eye_in_hand(-0.3, rig, &at_rig, Vector3::new(0.02, 0.02, 0.0025));
    let err = crashed.check(&arm, &q).unwrap_err();
    assert_eq!(
        (err.first.as_str(), err.second.as_str()),
        ("camera", "board"),
        "{err}"
    );
}

/// Settling a station moves the truth by the gravity sag and leaves the report alone.
#[test]
fn settled_stations_carry_the_gravity_sag() {
    use handeye_sim::noise::robot::JointErrorModel;
    use handeye_sim::physics::settling::settle_station;
    use rand::SeedableRng;
    let arm = presets::kr6_r900();
    let q = pose_q();
    let station = JointErrorModel::default().station(
        &arm,
        &arm,
        &q,
        &mut rand_chacha::ChaCha8Rng::seed_from_u64(1),
    );
    let dynamics = Dynamics::default();
    let settled = settle_station(&station, &arm, &dynamics).unwrap();
    assert_eq!(
        settled.reported_base_from_flange,
        station.reported_base_from_flange
    );
    let expected = q + static_deflection(&arm, &q, &dynamics);
    assert!(
        (settled.true_joints - expected).amax()
            < 0.05 * static_deflection(&arm, &q, &dynamics).amax()
    );
    let sag = (settled.true_base_from_flange.translation.vector
        - station.reported_base_from_flange.translation.vector)
        .norm();
    assert!(sag > 1e-5 && sag < 5e-3, "sag {sag} m");
}

/// A settled station depends on its own stream alone: 8 stations settled in order, in reverse
/// order and over 2 threads are the same bits (each settling builds its own physics world, and
/// nothing of one carries into the next), and no two are alike.
#[test]
fn settled_stations_depend_on_their_stream_alone() {
    use handeye_sim::noise::robot::JointErrorModel;
    use handeye_sim::physics::settling::settle_station;
    use rand::{Rng, SeedableRng};
    use rayon::prelude::*;
    let arm = presets::kr6_r900();
    let model = JointErrorModel {
        encoder_sigma_rad: [1e-4; 6],
        ..Default::default()
    };
    let settle = |k: u64| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        rng.set_stream(k);
        let q = pose_q() + Joints::from_fn(|_, _| rng.random_range(-0.2..0.2));
        let s = model.station(&arm, &arm, &q, &mut rng);
        let s = settle_station(&s, &arm, &Dynamics::default()).unwrap();
        s.true_base_from_flange
            .to_homogeneous()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<u64>>()
    };
    let forward: Vec<_> = (0..8).map(settle).collect();
    let mut reverse: Vec<_> = (0..8).rev().map(settle).collect();
    reverse.reverse();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let parallel: Vec<_> = pool.install(|| (0..8).into_par_iter().map(settle).collect());
    assert_eq!(forward, reverse);
    assert_eq!(forward, parallel);
    let distinct: std::collections::HashSet<_> = forward.iter().collect();
    assert_eq!(distinct.len(), forward.len(), "two streams settled alike");
}
