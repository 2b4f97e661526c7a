mod arm;
#[cfg(feature = "render")]
mod detect;
#[cfg(feature = "physics")]
mod physics;
#[cfg(feature = "render")]
mod render;
mod urdf;

/// Joints that put the flange of `arm` at the home pose of the solver's reference set-up
/// (`ReferenceSetup::seed_protocol`), elbow up, wrist flipped towards the rig.
fn reference_home(arm: &handeye_sim::arm::Arm) -> handeye_sim::arm::Joints {
    let home = handeye_solver::reference::ReferenceSetup::seed_protocol().base_from_flange[0];
    let hint = handeye_sim::arm::Joints::from([0.2, -0.3, 0.3, 0.0, 0.8, 0.0]);
    arm.inverse(&home, &hint, &handeye_sim::arm::ik::IkOptions::default())
        .expect("the reference home is reachable")
}

/// The ChArUco board the render and detection tests draw: 10 x 7 squares of 30 mm, 22 mm
/// markers of OpenCV's `DICT_5X5_100`, on the reference plate (a 30 mm border).
fn charuco_board() -> handeye_sim::render::pattern::PrintedBoard {
    use handeye_solver::target::{Charuco, MarkerDictionary, Target};
    handeye_sim::render::pattern::PrintedBoard {
        target: Target::Charuco(Charuco {
            squares_x: 10,
            squares_y: 7,
            square_m: 0.030,
            marker_m: 0.022,
            dictionary: MarkerDictionary::named("DICT_5X5_100").expect("OpenCV's name"),
        }),
        ..handeye_sim::render::pattern::PrintedBoard::reference()
    }
}
