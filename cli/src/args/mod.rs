//! The command line's arguments: every command, its options and the value enums that mirror
//! the libraries' (each turned into the library's type with `From` or at dispatch).

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};

use handeye_cli::{calibrate, streams};

mod poses;

pub(crate) use poses::{PoseArgs, SetUpArg};

/// Test harness and benchmark suite for robot hand-eye calibration: eye-to-hand or eye-in-hand,
/// a rectified stereo rig or one camera, every classic method and yours.
#[derive(Parser)]
#[command(name = "handeye", version, about)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Start a project: write DIR/scenario.toml (the reference set-up in the --setup with
    /// --cameras, park-martin and your method) and DIR/my_method.py (a working external method
    /// in standard-library Python, both set-ups, to replace with yours); `handeye run
    /// DIR/scenario.toml` runs them as they are. Existing files are kept (exit 2) unless
    /// --force.
    Init {
        /// The project folder.
        #[arg(default_value = "handeye-project")]
        dir: PathBuf,
        /// Overwrite the two files where they exist.
        #[arg(long)]
        force: bool,
        /// The set-up: eye-to-hand (the rig in the cell) or eye-in-hand (on the flange).
        #[arg(long, value_enum, default_value_t = SetUpArg::EyeToHand)]
        setup: SetUpArg,
        /// Cameras that see the board: 2 (the stereo rig) or 1 (its left camera alone).
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=2))]
        cameras: u32,
    },
    /// List every method a run can use: name, kind (built-in, external, library), set-ups,
    /// camera counts, station set and a description; with a scenario file, its external
    /// methods too.
    Methods {
        /// Scenario file (default: the built-in reference scenario).
        scenario: Option<PathBuf>,
    },
    /// Print a completion script for SHELL on stdout, e.g. `handeye completions bash >
    /// ~/.local/share/bash-completion/completions/handeye`, or `handeye completions zsh >
    /// ~/.zfunc/_handeye`.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Run scenario files: print a table, write DIR/<name>/{summary.json, trials.csv,
    /// report.md, timing.json, errors.{svg,png}, positioning.{svg,png} (with test stations),
    /// stereo.png (rendered observer)} and, with --junit, the thresholds as JUnit XML; exit 0
    /// when every threshold holds, 1 when one fails, 2 for bad input or a broken set-up (no
    /// graphics adapter, an unwritable output), checked before any trial.
    Run {
        /// Scenario files (TOML).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Override the files' observer.
        #[arg(long, value_enum)]
        observer: Option<ObserverArg>,
        /// Override the files' number of trials.
        #[arg(long)]
        trials: Option<usize>,
        /// Worker threads (results are identical for any count); default: all cores.
        #[arg(long)]
        threads: Option<usize>,
        /// Also write the thresholds as JUnit XML here.
        #[arg(long)]
        junit: Option<PathBuf>,
        #[command(flatten)]
        figures: FigureArgs,
    },
    /// Render one station of a scenario (default: the reference set-up, the seed protocol on
    /// the KR 6 R900) with wgpu and write left.png, right.png (a pair), truth.json, stereo.png
    /// (the images at half size with the detected points marked) and the told cameras'
    /// left/right_camera_info.yaml.
    Render {
        /// Scenario file; its rig, board, arm and image noise are used (the noise options below
        /// override the noise).
        scenario: Option<PathBuf>,
        /// Station: 0-12 the seed protocol (0 = home), then the spread stations of trial 0.
        #[arg(long, default_value_t = 0, conflicts_with = "stations")]
        station: usize,
        /// Render a calibration set instead: N spread stations (trial 0's, with `[protocol]
        /// spread_stations = N`) as K_left.png, K_right.png (a pair) and K_truth.json, with
        /// robot.csv, the cameras, rig.toml (a rectified pair: rig.json too) and truth.json,
        /// the layout `calibrate --images` reads.
        #[arg(long, value_name = "N")]
        stations: Option<usize>,
        /// Output folder.
        #[arg(long, default_value = "out/render")]
        out: PathBuf,
        /// Gaussian read noise, DN, 1 sigma (default: the scenario's, else 0).
        #[arg(long)]
        read_noise_dn: Option<f64>,
        /// Gaussian blur, pixels (1 sigma); 0 = none (default: the scenario's, else none).
        #[arg(long)]
        blur_px: Option<f64>,
        /// Full-well capacity for photon shot noise, electrons; 0 = none (default: the
        /// scenario's, else none).
        #[arg(long)]
        full_well_e: Option<f64>,
        /// Seed of the image noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Bits per sample of the PNGs: 8 or 16 (default: the scenario's, else 8).
        #[arg(long, value_enum)]
        bit_depth: Option<Depth>,
    },
    /// Calibrate real pose data: KinHEC CSV (--robot, --camera), one merged CSV (--poses), TUM
    /// trajectories (--robot-tum, --camera-tum) or a ROS 2 bag (--bag); every method that works
    /// on poses, or those named. Exit 0 when one solved, 2 for unreadable or invalid input.
    Calibrate {
        #[command(flatten)]
        input: PoseArgs,
        /// Ground truth JSON to score against: `X_matrix` = T_ee_target and `Y_matrix` =
        /// T_base_cam, or with `--setup eye-in-hand` `X_matrix` = T_ee_cam and `Y_matrix` =
        /// T_base_target (KinHEC's AX=YB unknowns in either set-up).
        #[arg(long)]
        truth: Option<PathBuf>,
        /// A method to run (repeatable); default: all that work on poses.
        #[arg(long = "method")]
        methods: Vec<String>,
        /// Motion pairs of the AX=XB methods.
        #[arg(long, value_enum, default_value_t = PairsArg::All)]
        pairs: PairsArg,
        /// Keyframes: the least turn from the last keyframe, degrees.
        #[arg(long, default_value_t = 5.0)]
        keyframe_deg: f64,
        /// Keyframes: the least move from the last keyframe, millimetres.
        #[arg(long, default_value_t = 20.0)]
        keyframe_mm: f64,
        /// Keyframes: the most kept (thinned evenly beyond it).
        #[arg(long, default_value_t = 200)]
        keyframe_max: usize,
        /// Pair two timestamped streams (--robot and --camera, or --robot-tum and --camera-tum)
        /// by instant, each camera frame with the robot's pose at its time (interpolated),
        /// instead of by equal stamps: `estimate` finds the camera clock's offset from the
        /// robot's (angular-speed cross-correlation, printed with its sigma), a number gives it
        /// in milliseconds (camera clock minus robot clock, KinHEC's convention).
        #[arg(long, value_name = "estimate|MS")]
        time_offset: Option<streams::TimeOffset>,
        /// Time each solver call this many times and report the median (after untimed
        /// warm-up calls, for up to 50 ms, when it is above 1).
        #[arg(long, default_value_t = 1)]
        repeat: usize,
        /// Output: a table, one JSON object, OpenCV FileStorage YAML, or the camera's pose as ROS
        /// takes it (a static transform command, a URDF joint, an easy_handeye file; frames
        /// from --base-frame, --tool-frame, --camera-frame).
        #[arg(long, visible_alias = "format", value_enum, default_value_t = OutputArg::Table)]
        output: OutputArg,
        /// Reject outlier stations first (least median of squares over random minimal sets)
        /// and list them.
        #[arg(long)]
        robust: bool,
        /// Bootstrap draws for each pose method's uncertainty from the data's own scatter
        /// (the noise the residuals show under the best fit); 0: none.
        #[arg(long, default_value_t = calibrate::DEFAULT_UNCERTAINTY_DRAWS)]
        uncertainty_draws: usize,
    },
    /// Run a sweep file (a base scenario and axes of values) cell by cell; each finished cell is
    /// appended to DIR/<name>/cells.jsonl, so `--resume` finishes an interrupted sweep, and
    /// `--shard I/N` runs every N-th cell from I (merge shards with `handeye report`).
    Sweep {
        /// The sweep file (TOML).
        file: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Run one deterministic slice: `I/N`, the cells whose index is I modulo N; `auto`, I
        /// and N from a Slurm job array (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT); `auto/N`,
        /// I from a Kubernetes Indexed Job (JOB_COMPLETION_INDEX) or Slurm. See docs/cluster.md.
        #[arg(long)]
        shard: Option<String>,
        /// Finish the cells a previous run of this sweep left.
        #[arg(long)]
        resume: bool,
        #[command(flatten)]
        figures: FigureArgs,
    },
    /// Plan a scenario's spread stations (default: the reference set-up): draw candidates as
    /// its spread stations are drawn (reachable, collision-free, the board in view), choose N
    /// that minimise the Cramer-Rao bound of the camera's unknown (greedily, then by
    /// exchange; deterministic for the file's seed) and write OUT/stations.csv (joints in
    /// degrees, flange poses), OUT/plan.json, OUT/plan.md (the predicted 1-sigma errors against
    /// random stations) and OUT/stations.{svg,png,pdf}. `[protocol] stations = "planned"` runs a
    /// scenario on such a plan.
    Plan {
        /// Scenario file.
        scenario: Option<PathBuf>,
        /// Stations to plan (default: the file's spread_stations); with --target-mm or
        /// --target-deg the most (default: 4x the file's spread_stations), with a warning and
        /// exit 1 where the target needs more.
        #[arg(long)]
        stations: Option<usize>,
        /// Candidate stations to draw (default: the file's plan_candidates, 2000).
        #[arg(long)]
        candidates: Option<usize>,
        /// What to minimise (default: the file's plan_objective, translation).
        #[arg(long, value_enum)]
        objective: Option<ObjectiveArg>,
        /// Order the stations so that every prefix is well conditioned (a user who stops early
        /// keeps a good set).
        #[arg(long)]
        order: bool,
        /// Plan the fewest stations whose bound of the camera's position is at most this,
        /// millimetres (1 sigma).
        #[arg(long)]
        target_mm: Option<f64>,
        /// Plan the fewest stations whose bound of the camera's rotation is at most this,
        /// degrees (1 sigma).
        #[arg(long)]
        target_deg: Option<f64>,
        /// Output folder.
        #[arg(long, default_value = "out/plan")]
        out: PathBuf,
        #[command(flatten)]
        figures: FigureArgs,
    },
    /// Run the standard suite (its newest version, shipped inside handeye): every track (one error source each) at a
    /// tier's cells and trials, each an ordinary sweep into OUT/tracks/<track>/, scored into
    /// OUT/leaderboard.md, OUT/leaderboard.json and OUT/efficiency.{svg,png,pdf} (docs/suite.md).
    /// FILE... are scenario files whose [[external]] methods join every track they calibrate.
    /// With --verify LEADERBOARD: rerun what it names, exit 0 when every figure is reproduced,
    /// 1 naming those that are not.
    Suite {
        /// Scenario files whose [[external]] methods join the tracks.
        files: Vec<PathBuf>,
        /// The tier: smoke (a minute here), standard (a quarter of an hour), full (a cluster).
        #[arg(long, value_enum, default_value_t = TierArg::Standard)]
        tier: TierArg,
        /// Run only this method (repeatable); default: every method of the tracks.
        #[arg(long = "method")]
        methods: Vec<String>,
        /// Output folder (must not hold a suite run); default out/suite, with --verify
        /// out/suite-verify.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run the suite version in this folder (a `suite.toml` with its tracks' files);
        /// default: the version shipped inside handeye (scenarios/suite/v2 as it was built).
        #[arg(long = "suite-dir", alias = "suite", value_name = "DIR")]
        suite_dir: Option<PathBuf>,
        /// Run one deterministic slice of every track (`I/N`, `auto`, `auto/N`, as `sweep
        /// --shard`) into OUT/tracks/<track>/shard-I-of-N/ and write no leaderboard; once every
        /// shard has run into OUT, the same command without --shard merges and scores them.
        #[arg(long, conflicts_with = "verify")]
        shard: Option<String>,
        /// Rerun the suite a leaderboard.json names (its tier, methods and files) and compare
        /// every figure.
        #[arg(long, value_name = "LEADERBOARD", conflicts_with_all = ["files", "methods"])]
        verify: Option<PathBuf>,
        #[command(flatten)]
        figures: FigureArgs,
    },
    /// Merge the output folders of a sweep's shards into OUT/{cells.csv, report.md,
    /// summary.json}, with errors.{svg,png} where the sweep has one numeric axis,
    /// errors-vs-pixel-sigma.{svg,png} where that axis changes the pixel sigma (image noise)
    /// and coverage.{svg,png} where a method stated covariances; exit 2 when the folders hold
    /// different sweeps or miss cells (unless --partial).
    Report {
        /// Shard output folders (each with a cells.jsonl).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the merged outputs go.
        #[arg(long, default_value = "out/report")]
        out: PathBuf,
        /// Merge even when cells of the sweep are missing (the report says which); without it
        /// an incomplete set of shards is exit 2.
        #[arg(long)]
        partial: bool,
        #[command(flatten)]
        figures: FigureArgs,
    },
    /// Write every trial's request for a method that cannot run as a process: OUT/<name>/
    /// requests.jsonl (one protocol-1 request per line, docs/external.md) and per trial
    /// trial-NNNN/{robot.csv, camera.csv, poses.csv, truth.json}, the pose streams and truth
    /// `calibrate` reads. Solve them offline, then `handeye score`.
    Export {
        /// Scenario file.
        scenario: PathBuf,
        /// The method's name (the scenario's [[external]] entry of that name, or a new one).
        #[arg(long)]
        method: String,
        /// Which stations a method not declared in the scenario gets.
        #[arg(long, value_enum, default_value_t = StationsArg::Spread)]
        stations: StationsArg,
        /// Output folder.
        #[arg(long, default_value = "out/export")]
        out: PathBuf,
        /// Override the file's number of trials.
        #[arg(long)]
        trials: Option<usize>,
        /// Also write each trial's streams as a ROS 2 bag, `trial-NNNN/bag/`, in this storage
        /// (`mcap` or `sqlite3`): /tf with the tool in the base (base_link -> tool0) and the
        /// target in the camera (camera -> target), station k at k seconds.
        #[arg(long, value_name = "mcap|sqlite3")]
        bag: Option<handeye_ros::Storage>,
    },
    /// Score estimates computed offline exactly as `run` scores a live method: FILE has one
    /// response per line with its `trial` and `method`; writes what `run` writes, with its exit
    /// codes.
    Score {
        /// Scenario file (the one the requests were exported from).
        scenario: PathBuf,
        /// The estimates (JSON lines).
        #[arg(long)]
        estimates: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Override the file's number of trials.
        #[arg(long)]
        trials: Option<usize>,
        /// Also write the thresholds as JUnit XML here.
        #[arg(long)]
        junit: Option<PathBuf>,
        /// Score a file that lacks some trials' answers (those trials fail); without it a
        /// missing trial is exit 2.
        #[arg(long)]
        partial: bool,
        #[command(flatten)]
        figures: FigureArgs,
    },
    /// Check pose data for the usual mistakes (inverted robot or camera poses, eye-in-hand data,
    /// quaternion order, millimetres, a shifted pairing, degenerate motions) and say which fix
    /// makes it consistent; then how precisely the data determine the camera's unknown (the
    /// data's own scatter, as `calibrate` states it), against --target-deg / --target-mm where
    /// given. Exit 0 when consistent (and precise enough), 1 when a mistake was found or a target
    /// missed, 2 for bad input.
    Doctor {
        #[command(flatten)]
        input: PoseArgs,
        /// The largest camera rotation error the calibration's 95 % bound (the error's 95 %
        /// quantile) may reach, degrees: exit 1 where the data's own scatter says it is not met.
        #[arg(long, value_name = "DEG")]
        target_deg: Option<f64>,
        /// The largest camera translation error the 95 % bound may reach, millimetres.
        #[arg(long, value_name = "MM")]
        target_mm: Option<f64>,
        /// Bootstrap draws of the calibration's uncertainty (at least 20; 0: none).
        #[arg(long, default_value_t = calibrate::DEFAULT_UNCERTAINTY_DRAWS, value_name = "N")]
        uncertainty_draws: usize,
    },
    /// Find the board (--board: a dot board, a chessboard or a ChArUco board; default the
    /// reference dot board) in one image or a pair (8- or 16-bit PNGs) through the cameras of
    /// --rig: its points by id with their covariances (a pair's triangulated, with the images'
    /// agreement) and the board pose, printed and written as JSON (detection.json, schema
    /// version 2).
    Detect {
        /// Left image (PNG).
        left: PathBuf,
        /// Right image (PNG), for a pair; without it, the left image alone through the rig's
        /// one camera.
        right: Option<PathBuf>,
        /// Rig file, as `calibrate --rig`: a `.toml` file's `[rig]` table, a camera file (one
        /// camera) or a rectified pair's `.json` (focal_px, left_cx_px, right_cx_px, cy_px,
        /// baseline_m, width_px, height_px); default: the reference rig (its left camera for
        /// one image).
        #[arg(long)]
        rig: Option<PathBuf>,
        /// Board file: a `.toml` file's `[board]` table (as `calibrate --board`); default: the
        /// reference dot board.
        #[arg(long)]
        board: Option<PathBuf>,
        /// Where to write the detection.
        #[arg(long, default_value = "out/detection.json")]
        out: PathBuf,
    },
}

/// How the figures are laid out.
#[derive(Clone, Copy, clap::Args)]
pub(crate) struct FigureArgs {
    /// Lay every figure out for a paper this many millimetres wide (85: one column, 178: both
    /// columns): its text prints at 7 pt or more and its PDF page is this wide. Default: a
    /// screen layout, the PDF one point per SVG unit.
    #[arg(long, value_name = "MM", value_parser = figure_width)]
    pub(crate) figure_width_mm: Option<handeye_reports::FigureWidth>,
}

/// `--figure-width-mm`'s value, checked.
pub(crate) fn figure_width(text: &str) -> Result<handeye_reports::FigureWidth, String> {
    let mm: f64 = text
        .parse()
        .map_err(|_| format!("'{text}' is not a number of millimetres"))?;
    handeye_reports::FigureWidth::new(mm).map_err(|e| e.to_string())
}

/// A suite tier on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum TierArg {
    /// About a minute on a 2-core machine (CI runs it).
    Smoke,
    /// About a quarter of an hour on a 2-core machine.
    Standard,
    /// Every cell at many trials, for a cluster.
    Full,
}

impl From<TierArg> for handeye_scenarios::suite::Tier {
    fn from(tier: TierArg) -> Self {
        match tier {
            TierArg::Smoke => Self::Smoke,
            TierArg::Standard => Self::Standard,
            TierArg::Full => Self::Full,
        }
    }
}

/// An exported method's station set on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum StationsArg {
    /// The spread stations.
    Spread,
    /// The seed protocol.
    Seed,
}

/// Motion pairs on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum PairsArg {
    /// Every pair of stations.
    All,
    /// Consecutive stations only.
    Consecutive,
    /// The consecutive motions of the keyframes a dense stream holds: a station once the
    /// flange has turned --keyframe-deg or moved --keyframe-mm from the last one kept, at most
    /// --keyframe-max (KinHEC's protocol by default).
    Keyframes,
}

/// Output formats of `calibrate`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum OutputArg {
    /// A table.
    Table,
    /// One JSON object on stdout.
    Json,
    /// OpenCV FileStorage YAML.
    #[value(alias = "yaml")]
    YamlOpencv,
    /// The `ros2 run tf2_ros static_transform_publisher` command publishing the camera's pose
    /// (one method's: name it with --method).
    Ros2StaticTf,
    /// A fixed URDF joint placing the camera (one method's).
    UrdfJoint,
    /// easy_handeye2's calibration YAML (one method's).
    EasyHandeye,
}

/// A plan's objective on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum ObjectiveArg {
    /// The camera's position.
    Translation,
    /// The camera's rotation.
    Rotation,
    /// The position plus the rotation at the working distance.
    Both,
}

/// The observer on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum ObserverArg {
    /// wgpu renders, the detector, triangulation.
    Rendered,
    /// Exact projection plus Gaussian pixel noise; no GPU.
    Analytic,
}

/// Bits per PNG sample.
#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum Depth {
    /// 8-bit grayscale.
    #[value(name = "8")]
    Eight,
    /// 16-bit grayscale.
    #[value(name = "16")]
    Sixteen,
}
