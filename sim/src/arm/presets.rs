//! Published six-axis arms.

use std::f64::consts::FRAC_PI_2;

use handeye_solver::Pose;

use super::{Arm, DhConvention, DhLink};

fn link(
    a_m: f64,
    alpha_rad: f64,
    d_m: f64,
    theta_offset_rad: f64,
    limits_deg: (f64, f64),
) -> DhLink {
    DhLink {
        a_m,
        alpha_rad,
        d_m,
        theta_offset_rad,
        min_rad: limits_deg.0.to_radians(),
        max_rad: limits_deg.1.to_radians(),
    }
}

/// Universal Robots UR5e (5 kg), standard DH as published by Universal Robots ("DH parameters
/// for calculations of kinematics and dynamics", UR e-Series): d1 = 0.1625, a2 = -0.425,
/// a3 = -0.3922, d4 = 0.1333, d5 = 0.0997, d6 = 0.0996 m, alpha = (90, 0, 0, 90, -90, 0) deg.
/// Joint ranges +-360 deg (datasheet). At q = 0 the flange is at (-0.8172, -0.2329, 0.0628) m.
pub fn ur5e() -> Arm {
    let r = (-360.0, 360.0);
    Arm {
        name: "ur5e".into(),
        convention: DhConvention::Standard,
        links: [
            link(0.0, FRAC_PI_2, 0.1625, 0.0, r),
            link(-0.425, 0.0, 0.0, 0.0, r),
            link(-0.3922, 0.0, 0.0, 0.0, r),
            link(0.0, FRAC_PI_2, 0.1333, 0.0, r),
            link(0.0, -FRAC_PI_2, 0.0997, 0.0, r),
            link(0.0, 0.0, 0.0996, 0.0, r),
        ],
        last_from_flange: Pose::identity(),
    }
}

/// Unimation PUMA 560, standard DH of Corke's Robotics Toolbox (`mdl_puma560`, after Armstrong,
/// Khatib & Burdick 1986): a2 = 0.4318, a3 = 0.0203, d3 = 0.15005, d4 = 0.4318 m,
/// alpha = (90, 0, -90, 90, -90, 0) deg, limits as in the toolbox. The toolbox gives
/// `fkine(qz)` = identity rotation at (0.4521, -0.15005, 0.4318) m.
pub fn puma560() -> Arm {
    Arm {
        name: "puma560".into(),
        convention: DhConvention::Standard,
        links: [
            link(0.0, FRAC_PI_2, 0.0, 0.0, (-160.0, 160.0)),
            link(0.4318, 0.0, 0.0, 0.0, (-45.0, 225.0)),
            link(0.0203, -FRAC_PI_2, 0.15005, 0.0, (-225.0, 45.0)),
            link(0.0, FRAC_PI_2, 0.4318, 0.0, (-110.0, 170.0)),
            link(0.0, -FRAC_PI_2, 0.0, 0.0, (-100.0, 100.0)),
            link(0.0, 0.0, 0.0, 0.0, (-266.0, 266.0)),
        ],
        last_from_flange: Pose::identity(),
    }
}

/// KUKA KR 6 R900 sixx (KR AGILUS, 6 kg payload: the seed's SIASUN SR6C class, whose DH table
/// is not public), standard DH built from the KUKA datasheet dimensions: axis 2 is 400 mm above
/// the base and 25 mm in front of axis 1, the upper arm is 455 mm, the forearm 420 mm with a
/// 35 mm offset, the flange 80 mm beyond the wrist centre. At q = 0 the arm points along +x with
/// the flange's z axis forward; the datasheet's maximum reach, 901.5 mm from axis 1 to the wrist
/// centre, is 25 + 455 + sqrt(420^2 + 35^2) mm. Joint range widths follow the datasheet
/// (A1 +-170, A4 +-185, A5 +-120, A6 +-350 deg); A2 and A3 are centred on this DH zero.
pub fn kr6_r900() -> Arm {
    Arm {
        name: "kr6-r900".into(),
        convention: DhConvention::Standard,
        links: [
            link(0.025, -FRAC_PI_2, 0.400, 0.0, (-170.0, 170.0)),
            link(0.455, 0.0, 0.0, 0.0, (-140.0, 95.0)),
            link(0.035, -FRAC_PI_2, 0.0, -FRAC_PI_2, (-120.0, 156.0)),
            link(0.0, FRAC_PI_2, 0.420, 0.0, (-185.0, 185.0)),
            link(0.0, -FRAC_PI_2, 0.0, 0.0, (-120.0, 120.0)),
            link(0.0, 0.0, 0.080, 0.0, (-350.0, 350.0)),
        ],
        last_from_flange: Pose::identity(),
    }
}

/// Every preset by name.
pub fn by_name(name: &str) -> Option<Arm> {
    match name {
        "ur5e" => Some(ur5e()),
        "puma560" => Some(puma560()),
        "kr6-r900" => Some(kr6_r900()),
        _ => None,
    }
}

/// The names [`by_name`] accepts.
pub const NAMES: [&str; 3] = ["kr6-r900", "ur5e", "puma560"];
