mod arm;
#[cfg(feature = "render")]
mod detect;
#[cfg(feature = "physics")]
mod physics;
#[cfg(feature = "render")]
mod render;

/// Joints that put the flange of `arm` at the home pose of the solver's reference set-up
/// (`ReferenceSetup::seed_protocol`), elbow up, wrist flipped towards the rig.
fn reference_home(arm: &handeye_sim::arm::Arm) -> handeye_sim::arm::Joints {
    let home = handeye_solver::reference::ReferenceSetup::seed_protocol().base_from_flange[0];
    let hint = handeye_sim::arm::Joints::from([0.2, -0.3, 0.3, 0.0, 0.8, 0.0]);
    arm.inverse(&home, &hint, &handeye_sim::arm::ik::IkOptions::default())
        .expect("the reference home is reachable")
}
