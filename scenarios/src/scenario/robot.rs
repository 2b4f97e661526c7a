//! `[robot]` and `[robot.arm]`: the arm, a preset or a DH table of your own, and where its
//! home station's inverse kinematics starts. Its errors are `crate::sources::robot_noise`'s,
//! its dynamics `crate::sources::dynamics`'; the file writes them in the same `[robot]` table.

use serde::{Deserialize, Serialize};

use crate::sources::dynamics::DynamicsSection;
use crate::sources::robot_noise::RobotNoiseSection;

/// Joints near which the home pose is looked for (elbow up, wrist towards the rig), radians;
/// `[robot.arm]` may give its own (`home_hint_deg`).
pub const HOME_HINT_RAD: [f64; 6] = [0.2, -0.3, 0.3, 0.0, 0.8, 0.0];

/// The robot and what it gets wrong: the arm (a preset or a DH table), its errors (keys of
/// `[robot]` itself, [`RobotNoiseSection`]) and its dynamics. Read from, and written as, one
/// flat `[robot]` table ([`RobotTable`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "RobotTable", into = "RobotTable")]
pub struct RobotSection {
    /// Arm preset: `kr6-r900`, `ur5e` or `puma560` (`[robot.arm]` replaces it).
    pub preset: String,
    /// A custom arm from its DH table; absent: `preset`.
    pub arm: Option<ArmSection>,
    /// What the robot gets wrong: encoder noise, joint offsets, DH errors, reported-pose noise.
    pub noise: RobotNoiseSection,
    /// The arm's dynamics; absent: kinematic (the real joints are where they are commanded,
    /// plus the joint errors).
    pub dynamics: Option<DynamicsSection>,
}

/// `[robot]` as a file writes it: the arm's keys and the robot's error keys side by side.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RobotTable {
    preset: String,
    arm: Option<ArmSection>,
    encoder_sigma_deg: f64,
    joint_offset_sigma_deg: f64,
    dh_length_sigma_mm: f64,
    dh_angle_sigma_deg: f64,
    reported_rotation_sigma_deg: f64,
    reported_translation_sigma_mm: f64,
    dynamics: Option<DynamicsSection>,
}

impl Default for RobotTable {
    fn default() -> Self {
        RobotSection::default().into()
    }
}

impl From<RobotTable> for RobotSection {
    fn from(t: RobotTable) -> Self {
        Self {
            preset: t.preset,
            arm: t.arm,
            noise: RobotNoiseSection {
                encoder_sigma_deg: t.encoder_sigma_deg,
                joint_offset_sigma_deg: t.joint_offset_sigma_deg,
                dh_length_sigma_mm: t.dh_length_sigma_mm,
                dh_angle_sigma_deg: t.dh_angle_sigma_deg,
                reported_rotation_sigma_deg: t.reported_rotation_sigma_deg,
                reported_translation_sigma_mm: t.reported_translation_sigma_mm,
            },
            dynamics: t.dynamics,
        }
    }
}

impl From<RobotSection> for RobotTable {
    fn from(s: RobotSection) -> Self {
        let RobotNoiseSection {
            encoder_sigma_deg,
            joint_offset_sigma_deg,
            dh_length_sigma_mm,
            dh_angle_sigma_deg,
            reported_rotation_sigma_deg,
            reported_translation_sigma_mm,
        } = s.noise;
        Self {
            preset: s.preset,
            arm: s.arm,
            encoder_sigma_deg,
            joint_offset_sigma_deg,
            dh_length_sigma_mm,
            dh_angle_sigma_deg,
            reported_rotation_sigma_deg,
            reported_translation_sigma_mm,
            dynamics: s.dynamics,
        }
    }
}

/// The arm of `[robot]` when no `preset` is named.
pub const DEFAULT_PRESET: &str = "kr6-r900";

/// Which Denavit-Hartenberg convention a `[robot.arm]` table follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DhTableConvention {
    /// Standard (distal) DH: `Rz(theta) Tz(d) Tx(a) Rx(alpha)` per link.
    Standard,
    /// Modified (proximal, Craig) DH: `Rx(alpha) Tx(a) Rz(theta) Tz(d)` per link, each link's
    /// row holding the `a` and `alpha` before its joint.
    Modified,
}

fn default_arm_name() -> String {
    "custom-arm".into()
}

fn standard() -> DhTableConvention {
    DhTableConvention::Standard
}

fn zeros6() -> [f64; 6] {
    [0.0; 6]
}

fn min_limits() -> [f64; 6] {
    [-360.0; 6]
}

fn max_limits() -> [f64; 6] {
    [360.0; 6]
}

/// `[robot.arm]`: a six-axis arm from its DH table, one entry per joint from the base out
/// (`a_mm`, `d_mm` and `alpha_deg` required).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSection {
    /// The arm's name in reports and messages. Default: `custom-arm`.
    #[serde(default = "default_arm_name")]
    pub name: String,
    /// `standard` or `modified`. Default: `standard`.
    #[serde(default = "standard")]
    pub convention: DhTableConvention,
    /// Link lengths `a`, millimetres.
    pub a_mm: [f64; 6],
    /// Link offsets `d`, millimetres.
    pub d_mm: [f64; 6],
    /// Link twists `alpha`, degrees.
    pub alpha_deg: [f64; 6],
    /// Joint zero offsets (`theta = q + offset`), degrees. Default: 0.
    #[serde(default = "zeros6")]
    pub theta_offset_deg: [f64; 6],
    /// Lower joint limits on `q`, degrees. Default: -360.
    #[serde(default = "min_limits")]
    pub min_deg: [f64; 6],
    /// Upper joint limits on `q`, degrees. Default: 360.
    #[serde(default = "max_limits")]
    pub max_deg: [f64; 6],
    /// The flange in the last DH frame: translation, millimetres. Default: 0.
    #[serde(default)]
    pub flange_mm: [f64; 3],
    /// The same, rotation as roll, pitch, yaw about the last frame's x, y, z, degrees.
    /// Default: 0.
    #[serde(default)]
    pub flange_rpy_deg: [f64; 3],
    /// Joints the home station's inverse kinematics starts from, degrees; absent: the presets'
    /// elbow-up, wrist-to-the-rig guess (`[11.5, -17.2, 17.2, 0, 45.8, 0]`).
    #[serde(default)]
    pub home_hint_deg: Option<[f64; 6]>,
}

impl ArmSection {
    /// The arm of the table, in metres and radians.
    pub fn arm(&self) -> handeye_sim::arm::Arm {
        use handeye_sim::arm::{Arm, DhConvention, DhLink};
        let [roll, pitch, yaw] = self.flange_rpy_deg.map(f64::to_radians);
        Arm {
            name: self.name.clone(),
            convention: match self.convention {
                DhTableConvention::Standard => DhConvention::Standard,
                DhTableConvention::Modified => DhConvention::Modified,
            },
            links: std::array::from_fn(|i| DhLink {
                a_m: self.a_mm[i] * 1e-3,
                alpha_rad: self.alpha_deg[i].to_radians(),
                d_m: self.d_mm[i] * 1e-3,
                theta_offset_rad: self.theta_offset_deg[i].to_radians(),
                min_rad: self.min_deg[i].to_radians(),
                max_rad: self.max_deg[i].to_radians(),
            }),
            last_from_flange: handeye_solver::Pose::from_parts(
                nalgebra::Translation3::from(nalgebra::Vector3::from(self.flange_mm) * 1e-3),
                nalgebra::UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            ),
        }
    }
}

impl RobotSection {
    /// The arm: `[robot.arm]`'s table, else the preset (`None` for an unknown preset name).
    pub fn arm(&self) -> Option<handeye_sim::arm::Arm> {
        match &self.arm {
            Some(table) => Some(table.arm()),
            None => handeye_sim::arm::presets::by_name(&self.preset),
        }
    }

    /// The joints, radians, that the home station's inverse kinematics starts from.
    pub fn home_hint_rad(&self) -> [f64; 6] {
        self.arm
            .as_ref()
            .and_then(|a| a.home_hint_deg)
            .map_or(HOME_HINT_RAD, |q| q.map(f64::to_radians))
    }
}

impl Default for RobotSection {
    fn default() -> Self {
        Self {
            preset: DEFAULT_PRESET.into(),
            arm: None,
            noise: RobotNoiseSection::default(),
            dynamics: None,
        }
    }
}
