//! Motion protocols as flange poses, checked for reachability: the seed protocol, its extended
//! form, and well-spread random stations for the AX=XB baselines.

use handeye_solver::Pose;
use handeye_solver::SeedProtocol;
use handeye_solver::seed_stations;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::ik::IkOptions;
use super::{Arm, ArmError, Joints};

/// Stations that the arm can reach: commanded joints and the nominal flange poses.
#[derive(Debug, Clone, PartialEq)]
pub struct Stations {
    /// Joint angles commanded at each station, radians.
    pub joints: Vec<Joints>,
    /// Flange pose at each station by the nominal kinematics, base frame.
    pub base_from_flange: Vec<Pose>,
    /// Seed-protocol roles, where the stations follow that protocol.
    pub protocol: SeedProtocol,
}

/// A check every station must pass besides reachability (collisions, with the `physics`
/// feature's `Workcell`).
pub trait StationCheck {
    /// `Err` with a reason when the arm must not be at `q`.
    fn check(&self, arm: &Arm, q: &Joints) -> Result<(), String>;
}

/// No obstacles: every reachable station is accepted.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObstacles;

impl StationCheck for NoObstacles {
    fn check(&self, _: &Arm, _: &Joints) -> Result<(), String> {
        Ok(())
    }
}

/// Why a station was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// Inverse kinematics found no admissible solution.
    #[error(transparent)]
    Unreachable(#[from] ArmError),
    /// The station's check failed (for example a collision).
    #[error("rejected: {0}")]
    Check(String),
}

/// A station that cannot be used, with its index.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("station {index}: {source}")]
pub struct UnreachableStation {
    /// Index of the station in its protocol.
    pub index: usize,
    /// Why.
    pub source: Rejection,
}

/// Joints for one pose, from `current`, that pass `check`.
fn admit(
    arm: &Arm,
    pose: &Pose,
    current: &Joints,
    check: &dyn StationCheck,
) -> Result<Joints, Rejection> {
    let q = arm.inverse(pose, current, &IkOptions::default())?;
    check.check(arm, &q).map_err(Rejection::Check)?;
    Ok(q)
}

/// Reaches every pose in order, each from the previous station's joints (the first from
/// `start`), rejecting the first that is unreachable or fails `check`.
pub fn reach(
    arm: &Arm,
    poses: &[Pose],
    start: &Joints,
    check: &dyn StationCheck,
) -> Result<Vec<Joints>, UnreachableStation> {
    let mut current = *start;
    poses
        .iter()
        .enumerate()
        .map(|(index, pose)| {
            let q = admit(arm, pose, &current, check)
                .map_err(|source| UnreachableStation { index, source })?;
            current = q;
            Ok(q)
        })
        .collect()
}

/// The seed protocol around the flange pose at `home` joints: home, +-`translation_m` along the
/// base x, y, z axes, and +-`rotation_rad` about the tool x, y, z axes with the flange origin
/// fixed (13 stations).
pub fn seed(
    arm: &Arm,
    home: &Joints,
    translation_m: f64,
    rotation_rad: f64,
    check: &dyn StationCheck,
) -> Result<Stations, UnreachableStation> {
    let (poses, protocol) = seed_stations(&arm.forward(home), translation_m, rotation_rad);
    let joints = reach(arm, &poses, home, check)?;
    Ok(Stations {
        joints,
        base_from_flange: poses,
        protocol,
    })
}

/// The extended seed protocol: home, one pure translation per entry of `translations_m` (base
/// frame, metres), and one rotation about the flange origin per `(tool-frame axis, angle in
/// radians)` of `rotations`.
pub fn extended(
    arm: &Arm,
    home: &Joints,
    translations_m: &[Vector3<f64>],
    rotations: &[(Vector3<f64>, f64)],
    check: &dyn StationCheck,
) -> Result<Stations, UnreachableStation> {
    let h = arm.forward(home);
    let mut poses = vec![h];
    let mut protocol = SeedProtocol::default();
    for t in translations_m {
        protocol.translations.push(poses.len());
        poses.push(Translation3::from(*t) * h);
    }
    for (axis, angle) in rotations {
        protocol.rotations.push(poses.len());
        let axis = nalgebra::Unit::new_normalize(*axis);
        poses.push(h * UnitQuaternion::from_axis_angle(&axis, *angle));
    }
    let joints = reach(arm, &poses, home, check)?;
    Ok(Stations {
        joints,
        base_from_flange: poses,
        protocol,
    })
}

/// Settings of [`spread`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpreadOptions {
    /// Smallest rotation from home, radians. Default: 10 deg.
    pub min_angle_rad: f64,
    /// Largest rotation from home, radians. Default: 30 deg.
    pub max_angle_rad: f64,
    /// Rotation axes are uniform within this angle of the tool z axis (pi: uniform over the
    /// sphere; small values make the axes nearly parallel), radians. Default: pi.
    pub axis_cone_rad: f64,
    /// Largest flange shift from home, metres. Default: 0.05.
    pub max_shift_m: f64,
    /// Attempts per station before giving up. Default: 50.
    pub attempts: usize,
    /// The point the rotations turn about, fixed in the flange frame, metres. Default: the
    /// flange origin. With the camera on the flange, the point it looks at (the board's centre
    /// at home) keeps the board in view: the camera orbits it.
    pub pivot_in_flange_m: Vector3<f64>,
}

impl Default for SpreadOptions {
    fn default() -> Self {
        Self {
            min_angle_rad: 10f64.to_radians(),
            max_angle_rad: 30f64.to_radians(),
            axis_cone_rad: std::f64::consts::PI,
            max_shift_m: 0.05,
            attempts: 50,
            pivot_in_flange_m: Vector3::zeros(),
        }
    }
}

/// A unit vector uniform on the spherical cap within `cone_rad` of +z.
fn cone_axis(cone_rad: f64, rng: &mut impl Rng) -> Vector3<f64> {
    let cos_min = cone_rad.clamp(0.0, std::f64::consts::PI).cos();
    let z = rng.random_range(cos_min..=1.0);
    let phi = rng.random_range(0.0..2.0 * std::f64::consts::PI);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

/// `flange` turned by `turn` (tool frame) about `pivot` (a point fixed in the flange frame,
/// metres): the pivot stays where it is in the base.
pub fn turned(flange: &Pose, turn: &UnitQuaternion<f64>, pivot: &Vector3<f64>) -> Pose {
    if *pivot == Vector3::zeros() {
        return flange * turn;
    }
    flange * Translation3::from(*pivot) * turn * Translation3::from(-pivot)
}

/// `n` reachable stations spread around home: station 0 is home, each other rotates the flange
/// (about `pivot_in_flange_m`) about a random tool axis (uniform within `axis_cone_rad` of the tool z axis) by a uniform angle in the configured range and shifts it
/// by up to `max_shift_m`; draws that are unreachable or fail `check` are redrawn.
pub fn spread(
    arm: &Arm,
    home: &Joints,
    n: usize,
    options: &SpreadOptions,
    check: &dyn StationCheck,
    rng: &mut impl Rng,
) -> Result<Stations, UnreachableStation> {
    let h = arm.forward(home);
    let mut poses = vec![h];
    let mut joints = vec![*home];
    while poses.len() < n {
        let index = poses.len();
        let mut last_error = None;
        let mut found = false;
        for _ in 0..options.attempts {
            let axis = cone_axis(options.axis_cone_rad, rng);
            let angle = rng.random_range(options.min_angle_rad..=options.max_angle_rad);
            let shift: Vector3<f64> = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
            let shift = shift.normalize() * (options.max_shift_m * rng.random::<f64>());
            let turn = UnitQuaternion::from_scaled_axis(axis.normalize() * angle);
            let pose = Translation3::from(shift) * turned(&h, &turn, &options.pivot_in_flange_m);
            match admit(arm, &pose, home, check) {
                Ok(q) => {
                    poses.push(pose);
                    joints.push(q);
                    found = true;
                    break;
                }
                Err(e) => last_error = Some(e),
            }
        }
        if !found {
            return Err(UnreachableStation {
                index,
                source: last_error.unwrap_or(Rejection::Check("no attempts allowed".into())),
            });
        }
    }
    Ok(Stations {
        joints,
        base_from_flange: poses,
        protocol: SeedProtocol::default(),
    })
}
