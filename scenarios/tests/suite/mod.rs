//! The runner's checks, one module per subject.

pub mod cells;
pub mod eye_in_hand;
pub mod observers;
pub mod robust;
pub mod scenario_files;
pub mod told_rig;
pub mod uncertainty;

/// One check for the harness: its name and its function.
pub type Check = (&'static str, fn());

/// Every module's checks, for the harness.
pub const CHECKS: &[&[Check]] = &[
    cells::CHECKS,
    eye_in_hand::CHECKS,
    observers::CHECKS,
    robust::CHECKS,
    scenario_files::CHECKS,
    told_rig::CHECKS,
    uncertainty::CHECKS,
];
