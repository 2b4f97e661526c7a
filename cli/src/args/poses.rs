//! Where `calibrate` and `doctor` take pose data from on the command line: the files, the
//! bag and its frames, the images, and the set-up.

use std::path::PathBuf;

use anyhow::Result;
use handeye_cli::source;

/// Where pose data comes from (pose files, a bag, or images).
#[derive(clap::Args)]
pub(crate) struct PoseArgs {
    /// KinHEC robot file (`base_ee_meas_*` columns, metres, quaternion w, x, y, z).
    #[arg(long)]
    pub(crate) robot: Option<PathBuf>,
    /// KinHEC camera file (`cam_target_meas_*` columns).
    #[arg(long, requires = "robot")]
    pub(crate) camera: Option<PathBuf>,
    /// One CSV with both poses per row: columns `base_ee_meas_{px,py,pz,qw,qx,qy,qz}` and
    /// `cam_target_meas_{px,py,pz,qw,qx,qy,qz}` (metres, quaternion w, x, y, z) and `t` (time
    /// stamp, seconds).
    #[arg(long, conflicts_with_all = ["robot", "camera", "robot_tum", "camera_tum"])]
    pub(crate) poses: Option<PathBuf>,
    /// TUM trajectory of the flange in the base (`timestamp tx ty tz qx qy qz qw`).
    #[arg(long, requires = "camera_tum", conflicts_with_all = ["robot", "camera"])]
    pub(crate) robot_tum: Option<PathBuf>,
    /// TUM trajectory of the board in the camera.
    #[arg(long, requires = "robot_tum")]
    pub(crate) camera_tum: Option<PathBuf>,
    /// A folder of images of the board (--board; default the reference dot board),
    /// `<frame>_left.png` (one camera) or `<frame>_left.png` and `<frame>_right.png` (a pair);
    /// with --robot (a `frame` column and `base_ee_meas_*`) and --rig.
    #[arg(long, requires_all = ["robot", "rig"], conflicts_with_all = ["camera", "poses"])]
    pub(crate) images: Option<PathBuf>,
    /// The cameras of --images: a `.toml` file's `[rig]` table (scenario keys; `render
    /// --stations` writes rig.toml), a ROS camera_info YAML or OpenCV FileStorage YAML/XML (one
    /// camera), or a rectified pair's `.json` (focal_px, left_cx_px, right_cx_px, cy_px,
    /// baseline_m, width_px, height_px).
    #[arg(long, requires = "images")]
    pub(crate) rig: Option<PathBuf>,
    /// The board of --images: a `.toml` file's `[board]` table (scenario keys: `kind = "dots"`,
    /// `"chessboard"` or `"charuco"`, `cols`, `rows`, `pitch_mm` or `square_mm`, the dots'
    /// radii, a ChArUco board's `squares_x`, `squares_y`, `marker_mm`, `dictionary`; a scenario
    /// file, or the `board.toml` `render --stations` writes). Default: the reference dot board.
    #[arg(long, requires = "images")]
    pub(crate) board: Option<PathBuf>,
    /// A ROS 2 bag (its folder, or its .db3 or .mcap file) whose /tf and /tf_static hold the
    /// session: the tool in the base (--base-frame to --tool-frame) and the target in the
    /// camera (--camera-frame to --target-frame), each chained through the tf tree and each
    /// camera stamp paired with the robot's pose at that instant (--time-offset for another).
    #[arg(
        long,
        requires_all = ["camera_frame", "target_frame"],
        conflicts_with_all = ["robot", "camera", "poses", "robot_tum", "images"]
    )]
    pub(crate) bag: Option<PathBuf>,
    /// The robot's base frame in --bag, and the parent of the camera's pose in the ROS output
    /// formats eye-to-hand.
    #[arg(long, default_value = "base_link")]
    pub(crate) base_frame: String,
    /// The robot's tool (flange) frame in --bag, and the parent of the camera's pose in the ROS
    /// output formats eye-in-hand.
    #[arg(long, default_value = "tool0")]
    pub(crate) tool_frame: String,
    /// The camera's frame in --bag (the frame the detections are given in), and the child of
    /// the calibrated pose in the ROS output formats (default there: camera).
    #[arg(long)]
    pub(crate) camera_frame: Option<String>,
    /// The target's frame in --bag (the detected board's).
    #[arg(long)]
    pub(crate) target_frame: Option<String>,
    /// Where the camera is: `eye-to-hand` (in the cell, the board on the flange; the unknowns
    /// T_base_cam and T_ee_target) or `eye-in-hand` (on the flange, the board in the cell;
    /// T_ee_cam and T_base_target). The poses are T_base_ee and T_cam_target either way.
    #[arg(long, value_enum, default_value_t = SetUpArg::EyeToHand)]
    pub(crate) setup: SetUpArg,
}

/// A set-up on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum SetUpArg {
    /// The camera in the cell, the board on the flange.
    EyeToHand,
    /// The camera on the flange, the board in the cell.
    EyeInHand,
}

impl From<SetUpArg> for handeye_solver::SetUp {
    fn from(setup: SetUpArg) -> Self {
        match setup {
            SetUpArg::EyeToHand => Self::EyeToHand,
            SetUpArg::EyeInHand => Self::EyeInHand,
        }
    }
}

impl PoseArgs {
    /// The poses' source, their set-up and the frames named (for the ROS output formats).
    pub(crate) fn source(
        self,
    ) -> Result<(
        source::Source,
        handeye_solver::SetUp,
        handeye_ros::SessionFrames,
    )> {
        let PoseArgs {
            robot,
            camera,
            poses,
            robot_tum,
            camera_tum,
            images,
            rig,
            board,
            bag,
            base_frame,
            tool_frame,
            camera_frame,
            target_frame,
            setup,
        } = self;
        let setup = setup.into();
        let frames = handeye_ros::SessionFrames {
            base: base_frame,
            tool: tool_frame,
            camera: camera_frame.unwrap_or_else(|| "camera".into()),
            target: target_frame.unwrap_or_else(|| "target".into()),
        };
        if let Some(path) = bag {
            let bag = source::Source::Bag {
                path,
                frames: frames.clone(),
            };
            return Ok((bag, setup, frames));
        }
        let source = match (images, rig, robot, camera, poses, robot_tum, camera_tum) {
            (Some(dir), Some(rig), Some(robot), None, None, None, None) => source::Source::Images {
                dir,
                robot,
                rig,
                board,
            },
            (None, None, Some(robot), Some(camera), None, None, None) => {
                source::Source::Kinhec { robot, camera }
            }
            (None, None, None, None, Some(file), None, None) => source::Source::Merged(file),
            (None, None, None, None, None, Some(robot), Some(camera)) => {
                source::Source::Tum { robot, camera }
            }
            _ => anyhow::bail!(
                "give the poses as --robot and --camera, --poses, --robot-tum and \
                     --camera-tum, --bag, or --images with --robot and --rig"
            ),
        };
        Ok((source, setup, frames))
    }
}
