//! The arm's sag (`[robot.dynamics]`): every station's real joints settle under gravity with
//! rapier3d (`handeye_sim::physics::settling`), PD position motors on the joints, the links'
//! masses and the board (eye-in-hand the rig) as payload; the settled pose is the truth, the controller still reports
//! the commanded one. Its keys, checks and documentation, and the dynamic model of a set-up.
//! Nothing is drawn: the sag is deterministic.

use handeye_sim::physics::collision::Carried;
use handeye_sim::physics::settling::Dynamics;
use handeye_sim::render::pattern::PrintedBoard;
use handeye_solver::SetUp;
use serde::{Deserialize, Serialize};

use crate::keys::{KeyDoc, KeyProblem, Unit, check_keys};

/// `[robot.dynamics]`: the arm's motors, masses and payload.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsSection {
    /// Motor stiffness per joint, N m / rad.
    pub stiffness_nm_per_rad: [f64; 6],
    /// Factor on every joint's stiffness (for sweeps). Default: 1.
    pub stiffness_scale: f64,
    /// Motor damping per joint, N m s / rad; absent: near-critical per joint.
    pub damping_nms_per_rad: Option<[f64; 6]>,
    /// Mass of each moving link, kg.
    pub link_masses_kg: [f64; 6],
    /// Payload on the flange (board and mount eye-to-hand, the rig eye-in-hand), kg; absent:
    /// the board as a 3 mm aluminium plate (8.1 kg/m^2) plus a 0.2 kg mount, centred at the
    /// board, or a 1 kg rig at the rig body's centre.
    pub payload_kg: Option<f64>,
    /// Simulated time before the joints are read, seconds. Default: 0.3 (the default arm's
    /// joints are then within 1e-8 rad of where they are after 1 s).
    pub settle_time_s: f64,
}

impl Default for DynamicsSection {
    fn default() -> Self {
        let d = Dynamics::default();
        Self {
            stiffness_nm_per_rad: d.stiffness_nm_per_rad,
            stiffness_scale: 1.0,
            damping_nms_per_rad: None,
            link_masses_kg: d.link_masses_kg,
            payload_kg: None,
            settle_time_s: DEFAULT_SETTLE_TIME_S,
        }
    }
}

/// Default of [`DynamicsSection::settle_time_s`], seconds.
const DEFAULT_SETTLE_TIME_S: f64 = 0.3;

/// The board as a 3 mm aluminium plate, kg per square metre.
const BOARD_AREAL_DENSITY_KG_M2: f64 = 8.1;

/// The board's mount on the flange, kg.
const BOARD_MOUNT_KG: f64 = 0.2;
/// The stereo rig on the flange eye-in-hand (two machine-vision cameras with lenses, their bar
/// and the mount), kg.
pub const RIG_KG: f64 = 1.0;

/// The scalar keys of `[robot.dynamics]` (the per-joint arrays and the optional payload are
/// checked apart).
pub const KEYS: &[KeyDoc<DynamicsSection>] = &[
    KeyDoc::closed(
        "stiffness_scale",
        Unit::Factor,
        "a factor",
        (0.0, 100.0),
        "factor on every joint's stiffness (for sweeps)",
        |s: &DynamicsSection| s.stiffness_scale,
    )
    .open_low(),
    KeyDoc::closed(
        "settle_time_s",
        Unit::Seconds,
        "a time",
        (0.0, 10.0),
        "simulated time before the joints are read (the default arm is then within \
                  1e-8 rad of its 1 s state)",
        |s: &DynamicsSection| s.settle_time_s,
    )
    .open_low(),
];

/// The key table's rows of the per-joint arrays and the optional payload.
pub const ARRAY_ROWS: &str = "\
| `stiffness_nm_per_rad` | N m/rad | six in (0, 1e9] | `[2e5, 2e5, 1e5, 3e4, 3e4, 1e4]` | motor stiffness per joint |
| `damping_nms_per_rad` | N m s/rad | six from 0 to 1e7, or absent | near-critical per joint | motor damping per joint |
| `link_masses_kg` | kg | six in (0, 1000] | `[9, 7, 3.5, 2.5, 1.2, 0.5]` | mass of each moving link |
| `payload_kg` | kg | 0 to 100, or absent | the board as 3 mm aluminium (8.1 kg/m^2) plus a 0.2 kg mount; eye-in-hand 1 kg | what the flange carries: board and mount at the board centre, or eye-in-hand the rig at its body's centre |
";

/// Checks `[robot.dynamics]`: the scalar keys in range, six stiffnesses, dampings and masses,
/// a payload from 0 to 100 kg.
pub fn check(section: &DynamicsSection) -> Result<(), KeyProblem> {
    check_keys(KEYS, section)?;
    let six = |key: &'static str, values: &[f64; 6], ok: fn(f64) -> bool, expected: &str| {
        if values.iter().all(|v| ok(*v)) {
            Ok(())
        } else {
            Err(KeyProblem {
                key,
                message: format!("expected {expected}, got {values:?}"),
            })
        }
    };
    six(
        "stiffness_nm_per_rad",
        &section.stiffness_nm_per_rad,
        |k| k > 0.0 && k <= 1e9,
        "six stiffnesses in (0, 1e9] N m / rad",
    )?;
    if let Some(c) = &section.damping_nms_per_rad {
        six(
            "damping_nms_per_rad",
            c,
            |v| (0.0..=1e7).contains(&v),
            "six dampings from 0 to 1e7 N m s / rad",
        )?;
    }
    six(
        "link_masses_kg",
        &section.link_masses_kg,
        |m| m > 0.0 && m <= 1000.0,
        "six masses in (0, 1000] kg",
    )?;
    match section.payload_kg {
        Some(m) if !(0.0..=100.0).contains(&m) => Err(KeyProblem {
            key: "payload_kg",
            message: format!("expected a mass from 0 to 100 kg, got {m}"),
        }),
        _ => Ok(()),
    }
}

/// The dynamic model of `section` in `setup` with `carried` on the flange (the board
/// eye-to-hand, the rig's body eye-in-hand): the payload sits at the carried box's centre and
/// weighs, unless given, what the board plate and its mount weigh, or [`RIG_KG`].
pub fn model(
    section: &DynamicsSection,
    setup: SetUp,
    board: &PrintedBoard,
    carried: &Carried,
) -> Dynamics {
    let default_kg = match setup {
        SetUp::EyeToHand => {
            let (hx, hy) = board.half_extents_m();
            4.0 * hx * hy * BOARD_AREAL_DENSITY_KG_M2 + BOARD_MOUNT_KG
        }
        SetUp::EyeInHand => RIG_KG,
    };
    Dynamics {
        link_masses_kg: section.link_masses_kg,
        payload_kg: section.payload_kg.unwrap_or(default_kg),
        payload_com_m: carried.flange_from_box.translation.vector,
        stiffness_nm_per_rad: section
            .stiffness_nm_per_rad
            .map(|k| k * section.stiffness_scale),
        damping_nms_per_rad: section.damping_nms_per_rad,
        settle_time_s: section.settle_time_s,
        ..Dynamics::default()
    }
}
