//! The stations of the seed paper's calibration protocol, which the seed methods need: home,
//! pure translations of the flange along the base axes, and rotations about the tool's own axes
//! with the flange origin kept.

use nalgebra::{Translation3, UnitQuaternion, Vector3};

use crate::Pose;
use crate::data::SeedProtocol;

/// The seed protocol's default translation step, metres.
pub const SEED_TRANSLATION_M: f64 = 0.080;

/// The seed protocol's default rotation step, radians (20 deg).
pub const SEED_ROTATION_RAD: f64 = 20.0 * (std::f64::consts::PI / 180.0);

/// The seed protocol around `home`: home, then translations of `+-translation_m` along base x,
/// y and z (orientation kept), then rotations of `+-rotation_rad` about the tool's own x, y and
/// z axes (flange origin kept). 13 stations.
pub fn seed_stations(
    home: &Pose,
    translation_m: f64,
    rotation_rad: f64,
) -> (Vec<Pose>, SeedProtocol) {
    let mut poses = vec![*home];
    let mut protocol = SeedProtocol {
        home: 0,
        ..SeedProtocol::default()
    };
    for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
        for sign in [1.0, -1.0] {
            protocol.translations.push(poses.len());
            poses.push(Translation3::from(axis * (sign * translation_m)) * home);
        }
    }
    for axis in [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()] {
        for sign in [1.0, -1.0] {
            protocol.rotations.push(poses.len());
            poses.push(home * UnitQuaternion::from_axis_angle(&axis, sign * rotation_rad));
        }
    }
    (poses, protocol)
}
