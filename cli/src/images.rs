//! A folder of calibration images (`calibrate --images`): the rig file that describes its
//! cameras, and the board detected in every frame's image (one camera) or pair (two).

use std::path::Path;

use anyhow::Result;
use handeye_scenarios::observer::left_points;
use handeye_solver::detect::io::read_png;
use handeye_solver::detect::{DetectorOptions, detect_board_through, detect_pair, detect_stereo};
use handeye_solver::monocular::{MonoCalibrationData, MonoStation};
use handeye_solver::poses::{self, InputCounts};
use handeye_solver::target::Target;
use handeye_solver::{CalibrationData, PosePair, Rig};

/// Reads a rig file, by its extension: `.json`, a rectified pair (`focal_px`, `left_cx_px`,
/// `right_cx_px`, `cy_px`, `baseline_m`, `width_px`, `height_px`); `.toml`, the `[rig]` table
/// of a scenario file (or `render --stations`' `rig.toml`), one camera or any pair; anything
/// else a camera file (ROS `camera_info` YAML, OpenCV FileStorage YAML or XML), one camera.
pub fn read_rig_file(path: &Path) -> Result<Rig> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    Ok(match extension.as_deref() {
        Some("json") => handeye_solver::detect::io::read_rig(path)?.into(),
        Some("toml") => handeye_scenarios::scenario::read_rig(path)?,
        _ => Rig::one(handeye_solver::camera::files::read_camera(path)?),
    })
}

/// Reads a board file, the `[board]` table of a TOML file (a scenario file, or `render
/// --stations`' `board.toml`); `None`, the reference dot board.
pub fn read_board_file(path: Option<&Path>) -> Result<Target> {
    Ok(match path {
        Some(path) => handeye_scenarios::scenario::read_board(path)?,
        None => Target::reference(),
    })
}

/// The board points of an image set, as its cameras saw them.
pub enum ImageData {
    /// Both images of every frame (a pair).
    Pair(CalibrationData),
    /// The one camera's image of every frame.
    Left(MonoCalibrationData),
}

/// Detects the board of the board file `board` ([`read_board_file`]) in every frame of `dir`
/// that `robot` (a `frame` column and `base_ee_meas_*`) lists, through the cameras of the rig
/// file `rig` ([`read_rig_file`]):
/// `<frame>_left.png` and, for a pair, `<frame>_right.png`. A frame whose image is missing is
/// unpaired, one without a board (or, one camera, without a board pose) skipped, each said on
/// stderr. Gives the pose pairs (the board pose of each frame), the counts and the points.
pub fn read_images(
    dir: &Path,
    robot: &Path,
    rig: &Path,
    board: Option<&Path>,
) -> Result<(Vec<PosePair>, InputCounts, ImageData)> {
    let rig_file = rig;
    let rig = read_rig_file(rig)?;
    let target = read_board_file(board)?;
    let (frames, skipped) = poses::read_robot_frames(robot)?;
    let options = DetectorOptions::default();
    let mut counts = InputCounts {
        skipped_robot_rows: skipped,
        ..InputCounts::default()
    };
    let image = |frame: &str, side: &str| dir.join(format!("{frame}_{side}.png"));
    // Whether a frame lacks one of its images (said on stderr).
    let missing = |frame: &str, paths: &[&Path]| {
        let absent: Vec<String> = paths
            .iter()
            .filter(|p| !p.exists())
            .map(|p| p.display().to_string())
            .collect();
        if !absent.is_empty() {
            eprintln!("frame {frame}: no {}; skipped", absent.join(" or "));
        }
        !absent.is_empty()
    };
    let mut pairs = Vec::new();
    let data = match rig.right.is_some() {
        true => {
            let pair = rig.camera_pair()?;
            let rectified = rig.rectified();
            let mut stations = Vec::new();
            for (frame, base_from_flange) in frames {
                let (left, right) = (image(&frame, "left"), image(&frame, "right"));
                if missing(&frame, &[&left, &right]) {
                    counts.unpaired_rows += 1;
                    continue;
                }
                let (left, right) = (read_png(&left)?, read_png(&right)?);
                // A rectified pair is detected row by row, as the rendered observer does.
                let found = match &rectified {
                    Some(stereo) => detect_stereo(stereo, &left, &right, &target, &options),
                    None => detect_pair(&pair, &left, &right, &target, &options),
                };
                match found {
                    Ok(found) => {
                        pairs.push(PosePair {
                            base_from_flange,
                            cam_from_target: found.cam_from_target,
                        });
                        stations.push(found.observation(base_from_flange));
                    }
                    Err(e) => {
                        eprintln!("frame {frame}: no board measured ({e}); skipped");
                        counts.skipped_camera_rows += 1;
                    }
                }
            }
            ImageData::Pair(CalibrationData {
                rig,
                board: target.model(),
                stations,
                protocol: None,
            })
        }
        false => {
            let mut data = MonoCalibrationData {
                rig,
                board: target.model(),
                stations: Vec::new(),
                protocol: None,
            };
            for (frame, base_from_flange) in frames {
                let left = image(&frame, "left");
                if missing(&frame, &[&left]) {
                    counts.unpaired_rows += 1;
                    continue;
                }
                let found = detect_board_through(&read_png(&left)?, &rig.left, &target, &options)
                    .map(|found| MonoStation {
                        base_from_flange,
                        points: left_points(&found, &options),
                        pose_covariance: None,
                    });
                let board_pose = found.map_err(anyhow::Error::from).and_then(|station| {
                    data.stations.push(station);
                    let pose = data.station_board_pose(data.stations.len() - 1);
                    if pose.is_err() {
                        data.stations.pop();
                    }
                    Ok(pose?)
                });
                match board_pose {
                    Ok(pose) => pairs.push(PosePair {
                        base_from_flange,
                        cam_from_target: pose.cam_from_target,
                    }),
                    Err(e) => {
                        eprintln!("frame {frame}: no board measured ({e}); skipped");
                        counts.skipped_camera_rows += 1;
                    }
                }
            }
            ImageData::Left(data)
        }
    };
    counts.pairs = pairs.len();
    if pairs.is_empty() && counts.unpaired_rows > 0 {
        eprintln!(
            "no frame of {} has the images {} expects ({})",
            dir.display(),
            rig_file.display(),
            match &data {
                ImageData::Pair(_) => "<frame>_left.png and <frame>_right.png: a pair",
                ImageData::Left(_) => "<frame>_left.png: one camera",
            }
        );
    }
    Ok((pairs, counts, data))
}
