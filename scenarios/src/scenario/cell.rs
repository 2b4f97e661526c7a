//! What else stands in the cell: the board and its mount (`[board]`) and the obstacles
//! (`[workcell]`), with their keys' ranges and meanings (the rig is `super::rig`'s). The board's
//! per-trial variation is `crate::sources::setup_variation`'s.

use serde::{Deserialize, Serialize};

use handeye_solver::detect::DotGrid;
use handeye_solver::target::{Charuco, Chessboard, MarkerDictionary, Target};

use crate::keys::{KeyDoc, Unit};

/// Default `[board]` `mount_mm` (eye-to-hand).
pub const BOARD_MOUNT_MM: [f64; 3] = [10.0, -5.0, 60.0];
/// Default `[board]` `mount_rpy_deg` (eye-to-hand): 0.03 and -0.02 rad, as in the solver's
/// reference set-up.
pub const BOARD_MOUNT_RPY_DEG: [f64; 3] = [1.718_873_385_393_1, -1.145_915_590_261_6, 90.0];
/// Default `[board]` `position_mm` (eye-in-hand): on a table 200 mm below the robot base, 500
/// mm out along base x.
pub const BOARD_POSITION_MM: [f64; 3] = [500.0, 0.0, -200.0];

/// Which pattern the board carries (`[board] kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoardKind {
    /// The seed's dot grid with its three marker dots.
    #[default]
    Dots,
    /// A chessboard; `cols` x `rows` are its inner corners, `square_mm` its square.
    Chessboard,
    /// A ChArUco board as OpenCV draws it: `squares_x` x `squares_y` squares of `square_mm`,
    /// markers of `marker_mm` from OpenCV's `dictionary`.
    Charuco,
}

/// The board (its pattern) and its mounting on the flange or its place in the cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoardSection {
    /// The pattern: `dots` (default), `chessboard` or `charuco`.
    pub kind: BoardKind,
    /// Points per row: dots, or a chessboard's inner corners.
    pub cols: usize,
    /// Rows of points.
    pub rows: usize,
    /// Dot spacing, millimetres (a dot board's).
    pub pitch_mm: f64,
    /// A chessboard's or a ChArUco board's square, millimetres. Default: 30.
    pub square_mm: f64,
    /// A ChArUco board's squares per row. Default: 11.
    pub squares_x: usize,
    /// A ChArUco board's rows of squares. Default: 8.
    pub squares_y: usize,
    /// A ChArUco board's marker side (its black border included), millimetres. Default: 22.
    pub marker_mm: f64,
    /// A ChArUco board's marker dictionary, OpenCV's name. Default: `DICT_5X5_100`.
    pub dictionary: MarkerDictionary,
    /// Dot radius, millimetres.
    pub dot_radius_mm: f64,
    /// Marker dot radius, millimetres.
    pub marker_radius_mm: f64,
    /// Whether the rendered observer's detector corrects each dot's centroid for perspective
    /// (the image of the dot's centre in place of its image's centroid); `false` measures what
    /// the correction is worth. A dot board's only. Default: `true`.
    pub correct_perspective: bool,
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

impl BoardSection {
    /// The target the board carries, in metres.
    pub fn target(&self) -> Target {
        match self.kind {
            BoardKind::Dots => Target::Dots(DotGrid {
                cols: self.cols,
                rows: self.rows,
                pitch_m: self.pitch_mm * 1e-3,
                dot_radius_m: self.dot_radius_mm * 1e-3,
                marker_radius_m: self.marker_radius_mm * 1e-3,
            }),
            BoardKind::Chessboard => Target::Chessboard(Chessboard {
                cols: self.cols,
                rows: self.rows,
                square_m: self.square_mm * 1e-3,
            }),
            BoardKind::Charuco => Target::Charuco(Charuco {
                squares_x: self.squares_x,
                squares_y: self.squares_y,
                square_m: self.square_mm * 1e-3,
                marker_m: self.marker_mm * 1e-3,
                dictionary: self.dictionary,
            }),
        }
    }
}

impl Default for BoardSection {
    fn default() -> Self {
        Self {
            kind: BoardKind::Dots,
            cols: 11,
            rows: 8,
            pitch_mm: 30.0,
            square_mm: 30.0,
            squares_x: 11,
            squares_y: 8,
            marker_mm: 22.0,
            dictionary: MarkerDictionary::default(),
            dot_radius_mm: 7.5,
            marker_radius_mm: 10.5,
            correct_perspective: true,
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

/// The keys of `[board]` with a range of their own (the dot and marker radii are checked
/// against the pitch, the mount's arrays apart; the mount sigmas are
/// `crate::sources::setup_variation`'s).
pub const BOARD_KEYS: &[KeyDoc<BoardSection>] = &[
    KeyDoc::closed(
        "cols",
        Unit::Count,
        "a number of points per row",
        (3.0, 100.0),
        "points per row: dots, or a chessboard's inner corners",
        |s| s.cols as f64,
    ),
    KeyDoc::closed(
        "rows",
        Unit::Count,
        "a number of rows",
        (3.0, 100.0),
        "rows of points",
        |s| s.rows as f64,
    ),
    KeyDoc::closed(
        "pitch_mm",
        Unit::Mm,
        "a pitch",
        (0.0, 1000.0),
        "dot spacing (a dot board's)",
        |s: &BoardSection| s.pitch_mm,
    )
    .open_low()
    .open_high(),
    KeyDoc::closed(
        "square_mm",
        Unit::Mm,
        "a square",
        (0.0, 1000.0),
        "a chessboard's or a ChArUco board's square",
        |s: &BoardSection| s.square_mm,
    )
    .open_low()
    .open_high(),
    KeyDoc::closed(
        "squares_x",
        Unit::Count,
        "a number of squares per row",
        (3.0, 100.0),
        "a ChArUco board's squares per row",
        |s| s.squares_x as f64,
    ),
    KeyDoc::closed(
        "squares_y",
        Unit::Count,
        "a number of rows of squares",
        (3.0, 100.0),
        "a ChArUco board's rows of squares",
        |s| s.squares_y as f64,
    ),
    KeyDoc::closed(
        "marker_mm",
        Unit::Mm,
        "a marker side",
        (0.0, 1000.0),
        "a ChArUco board's marker side, its black border included (under the square)",
        |s: &BoardSection| s.marker_mm,
    )
    .open_low()
    .open_high(),
];

/// The key table's rows of `[board]`'s kind, radii and mount.
pub const BOARD_OTHER_ROWS: &str = "\
| `kind` | - | `dots`, `chessboard` (inner corners `cols` x `rows`, one even and one odd) or `charuco` (OpenCV's board of `squares_x` x `squares_y`) | `dots` | the board's pattern |
| `dictionary` | - | OpenCV's predefined names, `DICT_4X4_50` to `DICT_7X7_1000`, `DICT_ARUCO_ORIGINAL`, `DICT_APRILTAG_*`; a code for every white square | `DICT_5X5_100` | a ChArUco board's markers (OpenCV's bits) |
| `dot_radius_mm` | mm | above 0, under 0.35 x pitch | 7.5 | dot radius |
| `marker_radius_mm` | mm | over 1.2 x the dot radius, under 0.45 x pitch | 10.5 | marker radius |
| `correct_perspective` | - | `true` or `false`; a dot board's | `true` | the detector moves each dot's centroid to the image of its centre (`false`: the centroid, to measure the bias) |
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
