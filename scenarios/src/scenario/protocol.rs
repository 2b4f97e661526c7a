//! Where the stations are (`[protocol]`), how the methods are scored (`[evaluation]`) and how
//! the `-robust` methods reject stations (`[robust]`), with their keys' ranges and meanings.

use serde::{Deserialize, Serialize};

use crate::keys::{KeyDoc, Unit};

/// Where the stations are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProtocolSection {
    /// The board centre at home, in the left camera frame, millimetres.
    pub home_in_camera_mm: [f64; 3],
    /// Seed protocol: translation of each pure move, millimetres.
    pub seed_translation_mm: f64,
    /// Seed protocol: angle of each rotation about the flange origin, degrees.
    pub seed_rotation_deg: f64,
    /// Stations of the AX=XB / AX=YB methods and `ml-refine` (home included); 0: as many as the
    /// seed protocol (13), so every method gets the same number.
    pub spread_stations: usize,
    /// Smallest rotation of a spread station from home, degrees.
    pub spread_min_angle_deg: f64,
    /// Largest rotation of a spread station from home, degrees.
    pub spread_max_angle_deg: f64,
    /// Largest shift of a spread station from home, millimetres.
    pub spread_shift_mm: f64,
    /// The spread stations' rotation axes are uniform within this angle of the tool z axis,
    /// degrees: 180 spreads them over the sphere, a few degrees makes them nearly parallel (a
    /// degenerate set).
    pub spread_axis_cone_deg: f64,
    /// How the spread stations are chosen: drawn afresh each trial, or planned once.
    pub stations: StationChoice,
    /// Planned stations: candidates drawn (as the spread stations are) to choose from.
    pub plan_candidates: usize,
    /// Planned stations: what the plan minimises.
    pub plan_objective: PlanObjective,
}

/// How the spread stations are chosen (`[protocol] stations`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StationChoice {
    /// `random`: each trial draws its own (`spread_*` keys).
    #[default]
    Random,
    /// `planned`: chosen once from `plan_candidates` draws of the nominal set-up to minimise
    /// the Cramer-Rao bound (`plan_objective`); every trial measures the same set.
    Planned,
}

/// What a station plan minimises: the bound's mean squared error of the camera's unknown
/// (`base_from_cam` eye-to-hand, `flange_from_cam` eye-in-hand).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlanObjective {
    /// `translation`: the camera's position.
    #[default]
    Translation,
    /// `rotation`: the camera's rotation.
    Rotation,
    /// `both`: the position's plus the rotation's times the working distance (the length of
    /// `home_in_camera_mm`) squared, the error both give a point on the board.
    Both,
}

impl PlanObjective {
    /// The name files and the command line use.
    pub fn name(self) -> &'static str {
        match self {
            PlanObjective::Translation => "translation",
            PlanObjective::Rotation => "rotation",
            PlanObjective::Both => "both",
        }
    }
}

impl Default for ProtocolSection {
    fn default() -> Self {
        Self {
            home_in_camera_mm: [75.0, 0.0, 800.0],
            seed_translation_mm: 80.0,
            seed_rotation_deg: 20.0,
            spread_stations: 0,
            spread_min_angle_deg: 10.0,
            spread_max_angle_deg: 30.0,
            spread_shift_mm: 50.0,
            spread_axis_cone_deg: 180.0,
            stations: StationChoice::Random,
            plan_candidates: 2000,
            plan_objective: PlanObjective::Translation,
        }
    }
}

/// The least-median-of-squares station rejection of the `-robust` methods (`tsai-lenz-robust`
/// in `methods` is `tsai-lenz` on the stations that survive it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobustSection {
    /// Random minimal sets of 4 stations tried. Default: 300.
    pub samples: usize,
    /// Rejection threshold, robust standard deviations of the best fit. Default: 3.
    pub cutoff: f64,
    /// Length that turns a station's rotation residual into a distance, millimetres. Default:
    /// 500.
    pub lever_mm: f64,
}

impl Default for RobustSection {
    fn default() -> Self {
        let solver = handeye_solver::RobustOptions::default();
        Self {
            samples: solver.samples,
            cutoff: solver.cutoff,
            lever_mm: solver.lever_m * 1e3,
        }
    }
}

/// The positioning test of the seed paper (eq. 12).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvaluationSection {
    /// Test stations (groups of board points) at the calibration orientation, and as many at
    /// varied orientations.
    pub groups: usize,
    /// Largest shift of a test station from home, millimetres.
    pub shift_mm: f64,
    /// Rotation of a varied-orientation test station from home, degrees.
    pub rotation_deg: f64,
    /// Parametric bootstrap draws per trial for the covariance of each method that states
    /// none (`runner::bootstrap`); 0: none.
    pub bootstrap: usize,
    /// Whether each method is also solved once without each calibration station, for the
    /// leave-one-station-out quality figure (as many more solves as stations).
    pub leave_one_out: bool,
}

impl Default for EvaluationSection {
    fn default() -> Self {
        Self {
            groups: 5,
            shift_mm: 60.0,
            rotation_deg: 20.0,
            bootstrap: 0,
            leave_one_out: false,
        }
    }
}

/// The keys of `[protocol]` with a range of their own (`home_in_camera_mm` and
/// `spread_stations` are checked apart, and `spread_min_angle_deg` against
/// `spread_max_angle_deg`).
pub const PROTOCOL_KEYS: &[KeyDoc<ProtocolSection>] = &[
    KeyDoc::closed(
        "seed_translation_mm",
        Unit::Mm,
        "a translation",
        (1.0, 500.0),
        "seed protocol: the +-x, y, z pure translations",
        |s: &ProtocolSection| s.seed_translation_mm,
    )
    .open_low(),
    KeyDoc::closed(
        "seed_rotation_deg",
        Unit::Deg,
        "an angle",
        (1.0, 90.0),
        "seed protocol: the +-rotations about the tool x, y, z axes at a fixed flange origin",
        |s: &ProtocolSection| s.seed_rotation_deg,
    )
    .open_low(),
    KeyDoc::closed(
        "spread_min_angle_deg",
        Unit::Deg,
        "an angle",
        (0.0, 90.0),
        "smallest rotation of a spread station from home (random axis); at most \
         `spread_max_angle_deg`",
        |s: &ProtocolSection| s.spread_min_angle_deg,
    )
    .open_low(),
    KeyDoc::closed(
        "spread_max_angle_deg",
        Unit::Deg,
        "an angle",
        (0.0, 90.0),
        "largest rotation of a spread station from home",
        |s: &ProtocolSection| s.spread_max_angle_deg,
    )
    .open_low(),
    KeyDoc::closed(
        "spread_shift_mm",
        Unit::Mm,
        "a shift",
        (0.0, 500.0),
        "largest shift of a spread station from home",
        |s| s.spread_shift_mm,
    ),
    KeyDoc::closed(
        "spread_axis_cone_deg",
        Unit::Deg,
        "an angle",
        (0.0, 180.0),
        "the spread stations' rotation axes are uniform within this angle of the tool z \
         axis; a few degrees makes the set nearly degenerate",
        |s: &ProtocolSection| s.spread_axis_cone_deg,
    )
    .open_low(),
];

/// The key table's rows of `home_in_camera_mm` and `spread_stations`.
pub const PROTOCOL_OTHER_ROWS: &str = "\
| `home_in_camera_mm` | mm | z over 100 | `[75, 0, 800]` | board centre at home in the left camera frame (the board faces the rig with the reference set-up's slight tilt) |
| `spread_stations` | - | 0, or 3 to 1000 | 0 | stations for the AX=XB / AX=YB methods and `ml-refine`, home included; 0 = as many as the seed protocol (13), so every method gets the same number |
| `stations` | - | `random`, `planned` | `random` | `random`: each trial draws its spread stations; `planned`: chosen once from `plan_candidates` spread draws of the nominal set-up to minimise the Cramer-Rao bound (`handeye plan`), every trial measuring that set with its own errors |
| `plan_candidates` | - | `spread_stations` to 100000 | 2000 | planned stations: candidates drawn to choose from |
| `plan_objective` | - | `translation`, `rotation`, `both` | `translation` | planned stations: the bound's mean squared error of the camera's position, its rotation, or the position's plus the rotation's times the working distance squared |
";

/// The keys of `[evaluation]`.
pub const EVALUATION_KEYS: &[KeyDoc<EvaluationSection>] = &[
    KeyDoc::closed(
        "groups",
        Unit::Count,
        "a number of test stations",
        (0.0, 100.0),
        "test stations at the calibration orientation (shifted only), and as many at varied \
         orientations; each gives one group of board points",
        |s| s.groups as f64,
    ),
    KeyDoc::closed(
        "shift_mm",
        Unit::Mm,
        "a shift",
        (0.0, 500.0),
        "largest shift of a test station from home",
        |s| s.shift_mm,
    ),
    KeyDoc::closed(
        "rotation_deg",
        Unit::Deg,
        "an angle",
        (0.0, 90.0),
        "rotation of a varied-orientation test station (random axis)",
        |s: &EvaluationSection| s.rotation_deg,
    )
    .open_low(),
    KeyDoc::closed(
        "bootstrap",
        Unit::Count,
        "a number of draws",
        (0.0, 10000.0),
        "0, or at least 20: for each method that states no covariance, that many data sets drawn \
         around its answer and solved by it (a parametric bootstrap), their answers' covariance \
         its uncertainty; costs that many solves a method and trial",
        |s: &EvaluationSection| s.bootstrap as f64,
    ),
];

/// The key table's row of `leave_one_out`.
pub const EVALUATION_OTHER_ROWS: &str = "\
| `leave_one_out` | - | `true`, `false` | `false` | also solve each method once without each calibration station, and report the leave-one-station-out prediction error as a quality figure (`leave_one_out_mm`); costs as many solves as stations a method and trial |
";

/// The keys of `[robust]`.
pub const ROBUST_KEYS: &[KeyDoc<RobustSection>] = &[
    KeyDoc::closed(
        "samples",
        Unit::Count,
        "a number of minimal sets",
        (10.0, 100_000.0),
        "random minimal sets of 4 stations tried",
        |s| s.samples as f64,
    ),
    KeyDoc::closed(
        "cutoff",
        Unit::Factor,
        "robust standard deviations",
        (1.0, 100.0),
        "rejection threshold, robust standard deviations of the best fit",
        |s| s.cutoff,
    ),
    KeyDoc::closed(
        "lever_mm",
        Unit::Mm,
        "a length",
        (0.0, 10_000.0),
        "length that turns a rotation residual into a distance",
        |s: &RobustSection| s.lever_mm,
    )
    .open_low(),
];
