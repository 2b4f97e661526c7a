//! Where `calibrate` and `doctor` take their data from: pose files (KinHEC, merged, TUM), a
//! ROS 2 bag's `/tf` or a folder of images, read into pose pairs (and, from images, the board points), with the
//! fewest pairs both take.

use std::path::PathBuf;

use anyhow::{Result, bail};
use handeye_solver::PosePair;
use handeye_solver::poses::{self, InputCounts};
use handeye_solver::time::PoseStream;

use crate::images::{self, ImageData};

/// Where the poses come from.
pub enum Source {
    /// KinHEC's robot and camera CSV files.
    Kinhec {
        /// `<id>_robot.csv`.
        robot: PathBuf,
        /// `<id>_camera.csv`.
        camera: PathBuf,
    },
    /// One merged pose CSV.
    Merged(PathBuf),
    /// A folder of images `<frame>_left.png` (and, for a pair, `<frame>_right.png`), a robot
    /// pose file with a `frame` column, and the rig file (`crate::images::read_rig_file`): the
    /// full pipeline through the detector.
    Images {
        /// The folder.
        dir: PathBuf,
        /// Robot poses by frame.
        robot: PathBuf,
        /// The rig file.
        rig: PathBuf,
        /// The board file (`crate::images::read_board_file`); `None`, the reference dot board.
        board: Option<PathBuf>,
    },
    /// TUM trajectories of the robot and the camera.
    Tum {
        /// Robot trajectory (`T_base_ee`).
        robot: PathBuf,
        /// Camera trajectory (`T_cam_target`).
        camera: PathBuf,
    },
    /// A rosbag2 recording's `/tf` and `/tf_static` (sqlite3 or MCAP): the robot's chain and
    /// the camera's, each camera frame paired with the robot's pose at its stamp.
    Bag {
        /// The bag's folder, or its storage file.
        path: PathBuf,
        /// The session's frames.
        frames: handeye_ros::SessionFrames,
    },
    /// Pose pairs already in memory (the Python package's arrays), `what` naming them for
    /// messages.
    Poses {
        /// The pairs, as a pose file would give them.
        pairs: Vec<PosePair>,
        /// What they are, for messages (`"the arrays"`).
        what: String,
    },
}

impl Source {
    /// The input files, for messages.
    pub(crate) fn files(&self) -> String {
        match self {
            Source::Kinhec { robot, camera } | Source::Tum { robot, camera } => {
                format!("{} + {}", robot.display(), camera.display())
            }
            Source::Merged(file) | Source::Bag { path: file, .. } => file.display().to_string(),
            Source::Images { dir, robot, .. } => format!("{} + {}", dir.display(), robot.display()),
            Source::Poses { what, .. } => what.clone(),
        }
    }
}

/// The fewest pose pairs `calibrate` and `doctor` take: three determine a hand-eye calibration
/// but leave almost nothing to check it by or to estimate the noise from, so both ask for
/// four.
pub const MIN_POSE_PAIRS: usize = 4;

/// Reads the pose pairs of `source`, at least `need` of them, and the board observations where
/// the source has images.
pub(crate) fn read(
    source: &Source,
    need: usize,
) -> Result<(Vec<PosePair>, InputCounts, Option<ImageData>)> {
    let (pairs, counts, data) = match source {
        Source::Kinhec { robot, camera } => with_none(poses::read_kinhec(robot, camera)?),
        Source::Merged(file) => with_none(poses::read_merged(file)?),
        Source::Tum { robot, camera } => with_none(poses::read_tum_pair(robot, camera)?),
        Source::Bag { path, frames } => {
            // Each camera stamp with the robot's pose at that instant (`--time-offset` for
            // another): a bag's streams are on one clock.
            let (robot, camera, mut counts) = bag_streams(path, frames)?;
            let (pairs, paired) = handeye_solver::time::pairs_at_camera_times(&robot, &camera, 0.0);
            counts.pairs = pairs.len();
            counts.unpaired_rows = camera.poses().len() - paired.len();
            (pairs, counts, None)
        }
        Source::Poses { pairs, .. } => {
            let counts = InputCounts {
                pairs: pairs.len(),
                ..InputCounts::default()
            };
            (pairs.clone(), counts, None)
        }
        Source::Images {
            dir,
            robot,
            rig,
            board,
        } => {
            let (pairs, counts, data) = images::read_images(dir, robot, rig, board.as_deref())?;
            (pairs, counts, Some(data))
        }
    };
    if pairs.len() < need {
        bail!(
            "{}: only {} usable pose pairs ({} robot and {} camera rows without a measurement, \
             {} unpaired); need at least {need}",
            source.files(),
            pairs.len(),
            counts.skipped_robot_rows,
            counts.skipped_camera_rows,
            counts.unpaired_rows
        );
    }
    Ok((pairs, counts, data))
}

/// The robot's and the camera's streams of a bag, with what was left out counted.
pub(crate) fn bag_streams(
    path: &std::path::Path,
    frames: &handeye_ros::SessionFrames,
) -> Result<(PoseStream, PoseStream, InputCounts)> {
    let recorded = handeye_ros::read_transforms(path)?;
    let session = handeye_ros::session(&recorded, frames)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let counts = InputCounts {
        skipped_robot_rows: session.robot_left_out,
        skipped_camera_rows: session.camera_left_out,
        ..InputCounts::default()
    };
    Ok((session.robot, session.camera, counts))
}

fn with_none(
    (pairs, counts): (Vec<PosePair>, InputCounts),
) -> (Vec<PosePair>, InputCounts, Option<ImageData>) {
    (pairs, counts, None)
}
