//! The error sources of a scenario, one module each, owning the section's keys (a serde
//! struct), their documentation ([`KeyDoc`], rendered into `scenarios/README.md` and held
//! current by a test), their checks, and the per-trial draws (each from a stream of its own).
//! Adding a source is adding a module here:
//!
//! * [`robot_noise`]: encoder noise, joint offsets, DH errors, reported-pose noise (`[robot]`);
//! * [`dynamics`]: the arm's sag under gravity (`[robot.dynamics]`);
//! * [`setup_variation`]: per-trial rig placement and board mount (`[rig]`, `[board]`);
//! * [`rig_error`]: the rig as built against the rig told (`[rig_error]`);
//! * [`image_noise`]: the rendered observer's sensor (`[image_noise]`);
//! * [`pixel_noise`]: the analytic observer's pixel noise (`[analytic]`);
//! * [`outliers`]: gross errors planted in the calibration stations (`[outliers]`).
//!
//! The models of how each error acts (the arm, the renderer and sensor, the rig as built, the
//! physics) are `handeye_sim`'s; a source here says what a file asks for and draws it.

pub mod dynamics;
pub mod image_noise;
pub mod outliers;
pub mod pixel_noise;
pub mod rig_error;
pub mod robot_noise;
pub mod setup_variation;
