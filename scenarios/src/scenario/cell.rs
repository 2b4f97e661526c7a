//! What stands in the cell: the rig (`[rig]`), the board and its mount (`[board]`), and the
//! obstacles (`[workcell]`), with their keys' ranges and meanings. Their per-trial variation is
//! `crate::sources::setup_variation`'s, the rig's calibration error `crate::sources::rig_error`'s.

use serde::{Deserialize, Serialize};

use crate::keys::{KeyDoc, Unit};

/// The rectified stereo rig and where it stands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RigSection {
    /// Focal length of both cameras, pixels.
    pub focal_px: f64,
    /// Principal column of the left camera, pixels.
    pub left_cx_px: f64,
    /// Principal column of the right camera, pixels.
    pub right_cx_px: f64,
    /// Principal row of both, pixels.
    pub cy_px: f64,
    /// Baseline, millimetres.
    pub baseline_mm: f64,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Cameras that see the board: 2 (the stereo rig) or 1 (its left camera alone, the board's
    /// pose from each view by PnP). Default: 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cameras: Option<u32>,
    /// Eye-to-hand: left camera centre in the robot base frame, millimetres. Default:
    /// [`RIG_POSITION_MM`].
    pub position_mm: Option<[f64; 3]>,
    /// Eye-to-hand: a base-frame point on the left camera's optical axis, millimetres (image
    /// rows point as nearly as they can along the base's -z). Default: [`RIG_LOOKS_AT_MM`].
    pub looks_at_mm: Option<[f64; 3]>,
    /// Eye-in-hand: `T_ee_cam` translation (the left camera centre in the flange frame),
    /// millimetres. Default: [`RIG_MOUNT_MM`].
    pub mount_mm: Option<[f64; 3]>,
    /// Eye-in-hand: `T_ee_cam` rotation as roll, pitch, yaw (about x, then y, then z of the
    /// flange), degrees. Default: 0 (the camera looks along the tool z axis).
    pub mount_rpy_deg: Option<[f64; 3]>,
    /// Eye-to-hand: per-trial variation of the rig's placement (`T_base_cam`), translation
    /// per axis, 1 sigma, millimetres; each trial's truth differs, the robot program does not.
    /// Default: 0.
    pub placement_sigma_mm: Option<f64>,
    /// Eye-to-hand: the same, rotation per axis (camera frame), 1 sigma, degrees. Default: 0.
    pub placement_sigma_deg: Option<f64>,
    /// Eye-in-hand: per-trial variation of the rig's mount (`T_ee_cam`), translation per axis,
    /// 1 sigma, millimetres. Default: 0.
    pub mount_sigma_mm: Option<f64>,
    /// Eye-in-hand: the same, rotation per axis (camera frame), 1 sigma, degrees. Default: 0.
    pub mount_sigma_deg: Option<f64>,
}

/// Default `[rig]` `position_mm`: 1.4 m out along base x.
pub const RIG_POSITION_MM: [f64; 3] = [1400.0, 50.0, 750.0];
/// Default `[rig]` `looks_at_mm`: back and down towards the arm.
pub const RIG_LOOKS_AT_MM: [f64; 3] = [400.0, 50.0, 400.0];
/// Default `[rig]` `mount_mm` (eye-in-hand): the left camera half a baseline beside the tool
/// axis, 100 mm out along it, so that the rig's middle is on the axis.
pub const RIG_MOUNT_MM: [f64; 3] = [-75.0, 0.0, 100.0];
/// Default `[board]` `mount_mm` (eye-to-hand).
pub const BOARD_MOUNT_MM: [f64; 3] = [10.0, -5.0, 60.0];
/// Default `[board]` `mount_rpy_deg` (eye-to-hand): 0.03 and -0.02 rad, as in the solver's
/// reference set-up.
pub const BOARD_MOUNT_RPY_DEG: [f64; 3] = [1.718_873_385_393_1, -1.145_915_590_261_6, 90.0];
/// Default `[board]` `position_mm` (eye-in-hand): on a table 200 mm below the robot base, 500
/// mm out along base x.
pub const BOARD_POSITION_MM: [f64; 3] = [500.0, 0.0, -200.0];

impl RigSection {
    /// `cameras`, or its default (2).
    pub fn cameras(&self) -> u32 {
        self.cameras.unwrap_or(2)
    }

    /// `position_mm`, or its default.
    pub fn position_mm(&self) -> [f64; 3] {
        self.position_mm.unwrap_or(RIG_POSITION_MM)
    }

    /// `looks_at_mm`, or its default.
    pub fn looks_at_mm(&self) -> [f64; 3] {
        self.looks_at_mm.unwrap_or(RIG_LOOKS_AT_MM)
    }

    /// `mount_mm`, or its default.
    pub fn mount_mm(&self) -> [f64; 3] {
        self.mount_mm.unwrap_or(RIG_MOUNT_MM)
    }

    /// `mount_rpy_deg`, or its default.
    pub fn mount_rpy_deg(&self) -> [f64; 3] {
        self.mount_rpy_deg.unwrap_or([0.0; 3])
    }

    /// The rig the methods are told, in metres.
    pub fn stereo_rig(&self) -> handeye_solver::StereoRig {
        handeye_solver::StereoRig {
            focal_px: self.focal_px,
            left_cx_px: self.left_cx_px,
            right_cx_px: self.right_cx_px,
            cy_px: self.cy_px,
            baseline_m: self.baseline_mm * 1e-3,
            width_px: self.width_px,
            height_px: self.height_px,
        }
    }
}

impl Default for RigSection {
    fn default() -> Self {
        let rig = handeye_solver::StereoRig::reference();
        Self {
            focal_px: rig.focal_px,
            left_cx_px: rig.left_cx_px,
            right_cx_px: rig.right_cx_px,
            cy_px: rig.cy_px,
            baseline_mm: rig.baseline_m * 1e3,
            width_px: rig.width_px,
            height_px: rig.height_px,
            cameras: None,
            position_mm: None,
            looks_at_mm: None,
            mount_mm: None,
            mount_rpy_deg: None,
            placement_sigma_mm: None,
            placement_sigma_deg: None,
            mount_sigma_mm: None,
            mount_sigma_deg: None,
        }
    }
}

/// The dot board and its mounting on the flange.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoardSection {
    /// Dots per row.
    pub cols: usize,
    /// Rows of dots.
    pub rows: usize,
    /// Dot spacing, millimetres.
    pub pitch_mm: f64,
    /// Dot radius, millimetres.
    pub dot_radius_mm: f64,
    /// Marker dot radius, millimetres.
    pub marker_radius_mm: f64,
    /// Eye-to-hand: `T_ee_target` translation, millimetres. Default: [`BOARD_MOUNT_MM`].
    pub mount_mm: Option<[f64; 3]>,
    /// Eye-to-hand: `T_ee_target` rotation as roll, pitch, yaw (about x, then y, then z of the
    /// flange), degrees. Default: [`BOARD_MOUNT_RPY_DEG`].
    pub mount_rpy_deg: Option<[f64; 3]>,
    /// Eye-in-hand: `T_base_target` translation (the board's centre in the base), millimetres.
    /// Default: [`BOARD_POSITION_MM`].
    pub position_mm: Option<[f64; 3]>,
    /// Eye-in-hand: `T_base_target` rotation as roll, pitch, yaw (about base x, then y, then
    /// z), degrees. Default: 0 (lying face up).
    pub rpy_deg: Option<[f64; 3]>,
    /// Eye-to-hand: per-trial variation of the mount (`T_ee_target`), translation per axis, 1
    /// sigma, millimetres. Default: 0.
    pub mount_sigma_mm: Option<f64>,
    /// Eye-to-hand: the same, rotation per axis (target frame), 1 sigma, degrees. Default: 0.
    pub mount_sigma_deg: Option<f64>,
    /// Eye-in-hand: per-trial variation of the board's placement (`T_base_target`),
    /// translation per axis, 1 sigma, millimetres. Default: 0.
    pub placement_sigma_mm: Option<f64>,
    /// Eye-in-hand: the same, rotation per axis (target frame), 1 sigma, degrees. Default: 0.
    pub placement_sigma_deg: Option<f64>,
}

impl BoardSection {
    /// `mount_mm`, or its default.
    pub fn mount_mm(&self) -> [f64; 3] {
        self.mount_mm.unwrap_or(BOARD_MOUNT_MM)
    }

    /// `mount_rpy_deg`, or its default.
    pub fn mount_rpy_deg(&self) -> [f64; 3] {
        self.mount_rpy_deg.unwrap_or(BOARD_MOUNT_RPY_DEG)
    }

    /// `position_mm`, or its default.
    pub fn position_mm(&self) -> [f64; 3] {
        self.position_mm.unwrap_or(BOARD_POSITION_MM)
    }

    /// `rpy_deg`, or its default.
    pub fn rpy_deg(&self) -> [f64; 3] {
        self.rpy_deg.unwrap_or([0.0; 3])
    }
}

impl Default for BoardSection {
    fn default() -> Self {
        Self {
            cols: 11,
            rows: 8,
            pitch_mm: 30.0,
            dot_radius_mm: 7.5,
            marker_radius_mm: 10.5,
            mount_mm: None,
            mount_rpy_deg: None,
            position_mm: None,
            rpy_deg: None,
            mount_sigma_mm: None,
            mount_sigma_deg: None,
            placement_sigma_mm: None,
            placement_sigma_deg: None,
        }
    }
}

/// `[workcell]`: what the arm must not touch. Every station (seed, spread, test) is checked
/// for collisions of the links and the board with the table, the camera and its stand, the
/// boxes and each other; absent: no checks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorkcellSection {
    /// Height of the table top in the base frame (the robot stands on it), millimetres.
    /// Default: 0.
    pub table_top_mm: f64,
    /// Radius of the links' collision capsules, millimetres. Default: 40.
    pub link_radius_mm: f64,
    /// Further obstacles.
    pub boxes: Vec<BoxSection>,
}

impl Default for WorkcellSection {
    fn default() -> Self {
        Self {
            table_top_mm: 0.0,
            link_radius_mm: 40.0,
            boxes: Vec::new(),
        }
    }
}

/// One `[[workcell.boxes]]` obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSection {
    /// Its name in messages.
    pub name: String,
    /// Centre in the base frame, millimetres.
    pub center_mm: [f64; 3],
    /// Half extents along its axes, millimetres.
    pub half_extents_mm: [f64; 3],
    /// Orientation as roll, pitch, yaw about base x, y, z, degrees. Default: 0.
    #[serde(default)]
    pub rpy_deg: [f64; 3],
}

/// The keys of `[rig]` with a range (the points `position_mm` and `looks_at_mm` are checked
/// apart; the placement sigmas are `crate::sources::setup_variation`'s).
pub const RIG_KEYS: &[KeyDoc<RigSection>] = &[
    positive("focal_px", Unit::Px, "focal length of both cameras", |s| {
        s.focal_px
    }),
    positive(
        "left_cx_px",
        Unit::Px,
        "principal column of the left camera (c1)",
        |s| s.left_cx_px,
    ),
    positive(
        "right_cx_px",
        Unit::Px,
        "principal column of the right camera (c2)",
        |s| s.right_cx_px,
    ),
    positive("cy_px", Unit::Px, "principal row of both", |s| s.cy_px),
    positive(
        "baseline_mm",
        Unit::Mm,
        "left-to-right camera distance",
        |s| s.baseline_mm,
    ),
    KeyDoc::closed(
        "width_px",
        Unit::Px,
        "an image size",
        (16.0, 8192.0),
        "image width",
        |s| f64::from(s.width_px),
    ),
    KeyDoc::closed(
        "height_px",
        Unit::Px,
        "an image size",
        (16.0, 8192.0),
        "image height",
        |s| f64::from(s.height_px),
    ),
    KeyDoc::closed(
        "cameras",
        Unit::Count,
        "a number of cameras",
        (1.0, 2.0),
        "cameras that see the board: 2, the stereo rig; 1, its left camera alone (each \
         station's board pose by PnP; built-in methods)",
        |s| f64::from(s.cameras()),
    ),
];

/// The key table's rows of `[rig]`'s points.
pub const RIG_POINT_ROWS: &str = "\
| `position_mm` | mm | finite; eye-to-hand only | `[1400, 50, 750]` | left camera centre in the robot base |
| `looks_at_mm` | mm | away from the camera, not straight above or below it; eye-to-hand only | `[400, 50, 400]` | a base point on the optical axis (image rows point as nearly as they can along base -z) |
| `mount_mm` | mm | finite; eye-in-hand only | `[-75, 0, 100]` | `T_ee_cam` translation: the left camera centre in the flange frame |
| `mount_rpy_deg` | deg | finite; eye-in-hand only | `[0, 0, 0]` | `T_ee_cam` rotation: roll, pitch, yaw about flange x, y, z (0: looking along the tool z axis) |
";

/// A key of `[rig]` that must be positive and finite.
const fn positive(
    name: &'static str,
    unit: Unit,
    meaning: &'static str,
    value: fn(&RigSection) -> f64,
) -> KeyDoc<RigSection> {
    KeyDoc::closed(
        name,
        unit,
        "a positive number",
        (0.0, f64::INFINITY),
        meaning,
        value,
    )
    .open_low()
    .open_high()
}

/// The keys of `[board]` with a range of their own (the dot and marker radii are checked
/// against the pitch, the mount's arrays apart; the mount sigmas are
/// `crate::sources::setup_variation`'s).
pub const BOARD_KEYS: &[KeyDoc<BoardSection>] = &[
    KeyDoc::closed(
        "cols",
        Unit::Count,
        "a number of dots per row",
        (3.0, 100.0),
        "dots per row",
        |s| s.cols as f64,
    ),
    KeyDoc::closed(
        "rows",
        Unit::Count,
        "a number of rows",
        (3.0, 100.0),
        "rows of dots",
        |s| s.rows as f64,
    ),
    KeyDoc::closed(
        "pitch_mm",
        Unit::Mm,
        "a pitch",
        (0.0, 1000.0),
        "dot spacing",
        |s: &BoardSection| s.pitch_mm,
    )
    .open_low()
    .open_high(),
];

/// The key table's rows of `[board]`'s radii and mount.
pub const BOARD_OTHER_ROWS: &str = "\
| `dot_radius_mm` | mm | above 0, under 0.35 x pitch | 7.5 | dot radius |
| `marker_radius_mm` | mm | over 1.2 x the dot radius, under 0.45 x pitch | 10.5 | marker radius |
| `mount_mm` | mm | finite; eye-to-hand only | `[10, -5, 60]` | `T_ee_target` translation |
| `mount_rpy_deg` | deg | finite; eye-to-hand only | `[1.72, -1.15, 90]` | `T_ee_target` rotation: roll, pitch, yaw about flange x, y, z |
| `position_mm` | mm | finite; eye-in-hand only | `[500, 0, -200]` | `T_base_target` translation: the board's centre in the base |
| `rpy_deg` | deg | finite; eye-in-hand only | `[0, 0, 0]` | `T_base_target` rotation: roll, pitch, yaw about base x, y, z (0: face up) |
";

/// The keys of `[workcell]` with a range (`[[workcell.boxes]]` are checked apart).
pub const WORKCELL_KEYS: &[KeyDoc<WorkcellSection>] = &[
    KeyDoc::closed(
        "table_top_mm",
        Unit::Mm,
        "a height",
        (-5000.0, 5000.0),
        "height of the table top in the base frame (the robot stands on it)",
        |s| s.table_top_mm,
    ),
    KeyDoc::closed(
        "link_radius_mm",
        Unit::Mm,
        "a radius",
        (0.0, 500.0),
        "radius of the link capsules",
        |s: &WorkcellSection| s.link_radius_mm,
    )
    .open_low(),
];

/// The key table's row of `[[workcell.boxes]]`.
pub const BOXES_ROW: &str = "| `[[workcell.boxes]]` | mm, deg | half extents in (0, 1e5] | none | further obstacles: `name`, `center_mm` (base frame), `half_extents_mm`, `rpy_deg` (roll, pitch, yaw about base x, y, z; default 0) |\n";
