//! Reading real pose data: KinHEC's CSV export (robot and camera files paired by `t`, optional
//! ground-truth JSON), one merged pose CSV, and TUM trajectory files, with their checks (unit
//! quaternions, finite numbers, pairing by time). Every problem names the file, the row and
//! the column. `handeye calibrate` and the crate's examples read their files with these
//! (feature `files`).

use std::collections::BTreeMap;
use std::path::Path;

use crate::time::PoseStream;
use crate::{HandEyeTransforms, Pose, PosePair, SetUp};
use nalgebra::{Matrix4, Quaternion, Translation3, UnitQuaternion};

/// Unreadable or invalid input, with where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}{}: {message}", row.map_or(String::new(), |r| format!(":{r}")), column.as_ref().map_or(String::new(), |c| format!(": column `{c}`")))]
pub struct InputError {
    /// The file.
    pub file: String,
    /// 1-based line in the file, where one is to blame.
    pub row: Option<usize>,
    /// The column, where one is to blame.
    pub column: Option<String>,
    /// What is wrong.
    pub message: String,
}

fn error(file: &Path, row: Option<usize>, column: Option<&str>, message: String) -> InputError {
    InputError {
        file: file.display().to_string(),
        row,
        column: column.map(str::to_string),
        message,
    }
}

/// What the reader kept and skipped.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct InputCounts {
    /// Pose pairs used.
    pub pairs: usize,
    /// Robot rows without a complete measurement (empty or NaN cells), skipped.
    pub skipped_robot_rows: usize,
    /// Camera rows without a complete measurement, skipped.
    pub skipped_camera_rows: usize,
    /// Rows of one stream with no partner at the same time stamp, skipped.
    pub unpaired_rows: usize,
}

/// The seven numbers of a pose in a file.
const FIELDS: [&str; 7] = ["px", "py", "pz", "qw", "qx", "qy", "qz"];

/// A pose from position (metres) and a unit quaternion; `what` says where it came from.
fn pose_from(
    p: [f64; 3],
    q: [f64; 4],
    file: &Path,
    row: usize,
    column: &str,
) -> Result<Pose, InputError> {
    pose_from_position_quaternion(p, q)
        .map_err(|message| error(file, Some(row), Some(column), message))
}

/// A pose from a position (metres) and a unit quaternion in the order w, x, y, z, exactly as
/// the pose files are read; `Err` says why the quaternion is not a unit one.
pub fn pose_from_position_quaternion(p: [f64; 3], q_wxyz: [f64; 4]) -> Result<Pose, String> {
    let [w, x, y, z] = q_wxyz;
    let norm = (w * w + x * x + y * y + z * z).sqrt();
    if !((norm - 1.0).abs() < 1e-6) {
        return Err(format!(
            "the quaternion has norm {norm:.9}, not 1 (check the component order and that the \
             values are not rounded or in degrees)"
        ));
    }
    if p.iter().any(|v| !v.is_finite()) {
        return Err("the position is not finite".into());
    }
    Ok(Pose::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    ))
}

/// A CSV file: its header and rows of cells, with 1-based line numbers.
struct Csv {
    header_line: usize,
    header: Vec<String>,
    rows: Vec<(usize, Vec<String>)>,
}

fn read_csv(file: &Path) -> Result<Csv, InputError> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| error(file, None, None, format!("cannot read: {e}")))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (header_index, header) = lines
        .next()
        .ok_or_else(|| error(file, None, None, "the file is empty".into()))?;
    let header: Vec<String> = header.split(',').map(|h| h.trim().to_string()).collect();
    let rows = lines
        .map(|(i, l)| {
            let cells: Vec<String> = l.split(',').map(|c| c.trim().to_string()).collect();
            if cells.len() != header.len() {
                return Err(error(
                    file,
                    Some(i + 1),
                    None,
                    format!("{} cells, but the header has {}", cells.len(), header.len()),
                ));
            }
            Ok((i + 1, cells))
        })
        .collect::<Result<_, _>>()?;
    Ok(Csv {
        header_line: header_index + 1,
        header,
        rows,
    })
}

impl Csv {
    fn column(&self, file: &Path, name: &str) -> Result<usize, InputError> {
        self.header.iter().position(|h| h == name).ok_or_else(|| {
            error(
                file,
                Some(self.header_line),
                Some(name),
                format!(
                    "missing column (the header has: {})",
                    self.header.join(", ")
                ),
            )
        })
    }

    /// Per row: the time stamp and the pose of `prefix_{px..qz}`, or `None` when a cell of the
    /// pose is empty or NaN (no measurement).
    fn poses(&self, file: &Path, prefix: &str, time_column: &str) -> Result<Rows, InputError> {
        let t = self.column(file, time_column)?;
        let names: Vec<String> = FIELDS.iter().map(|f| format!("{prefix}_{f}")).collect();
        let columns = names
            .iter()
            .map(|n| self.column(file, n))
            .collect::<Result<Vec<_>, _>>()?;
        self.rows
            .iter()
            .map(|(line, cells)| {
                let mut values = [0.0; 7];
                for (k, &c) in columns.iter().enumerate() {
                    let cell = &cells[c];
                    if cell.is_empty() || cell.eq_ignore_ascii_case("nan") {
                        return Ok((*line, cells[t].clone(), None));
                    }
                    let v: f64 = cell.parse().map_err(|_| {
                        error(
                            file,
                            Some(*line),
                            Some(&names[k]),
                            format!("{cell:?} is not a number"),
                        )
                    })?;
                    if !v.is_finite() {
                        return Err(error(
                            file,
                            Some(*line),
                            Some(&names[k]),
                            format!("{cell:?} is not finite"),
                        ));
                    }
                    values[k] = v;
                }
                let pose = pose_from(
                    [values[0], values[1], values[2]],
                    [values[3], values[4], values[5], values[6]],
                    file,
                    *line,
                    &names[3],
                )?;
                Ok((*line, cells[t].clone(), Some(pose)))
            })
            .collect()
    }
}

/// One stream's rows: line, time stamp, and the pose (`None`: no measurement in that row).
type Rows = Vec<(usize, String, Option<Pose>)>;

/// Pairs robot and camera rows that carry the same time stamp, skipping rows without a
/// measurement and counting what was skipped.
fn pair_by_time(
    (robot, robot_file): (Rows, &Path),
    (camera, camera_file): (Rows, &Path),
    counts: &mut InputCounts,
) -> Result<Vec<PosePair>, InputError> {
    let key = |t: &str, line: usize, file: &Path| {
        t.parse::<f64>()
            .map(|v| (v * 1e6).round() as i64)
            .map_err(|_| error(file, Some(line), Some("t"), format!("{t:?} is not a time")))
    };
    let mut cameras: BTreeMap<i64, Pose> = BTreeMap::new();
    for (line, t, pose) in camera {
        match pose {
            Some(p) => {
                cameras.insert(key(&t, line, camera_file)?, p);
            }
            None => counts.skipped_camera_rows += 1,
        }
    }
    let mut pairs = Vec::new();
    for (line, t, pose) in robot {
        let Some(base_from_flange) = pose else {
            counts.skipped_robot_rows += 1;
            continue;
        };
        match cameras.remove(&key(&t, line, robot_file)?) {
            Some(cam_from_target) => pairs.push(PosePair {
                base_from_flange,
                cam_from_target,
            }),
            None => counts.unpaired_rows += 1,
        }
    }
    counts.unpaired_rows += cameras.len();
    counts.pairs = pairs.len();
    Ok(pairs)
}

/// KinHEC's export: `<id>_robot.csv` (`base_ee_meas_*`) and `<id>_camera.csv`
/// (`cam_target_meas_*`), metres and quaternions (w, x, y, z), paired by `t`.
pub fn read_kinhec(
    robot: &Path,
    camera: &Path,
) -> Result<(Vec<PosePair>, InputCounts), InputError> {
    let r = read_csv(robot)?.poses(robot, "base_ee_meas", "t")?;
    let c = read_csv(camera)?.poses(camera, "cam_target_meas", "t")?;
    let mut counts = InputCounts::default();
    let pairs = pair_by_time((r, robot), (c, camera), &mut counts)?;
    Ok((pairs, counts))
}

/// KinHEC's robot and camera files as two pose streams, each on its own clock (for pairing by
/// instant, `crate::time`): the rows with a measurement by their `t` column, seconds; rows
/// without one are skipped and counted, and a time that is not after the row before is an
/// error naming its line.
pub fn read_kinhec_streams(
    robot: &Path,
    camera: &Path,
) -> Result<(PoseStream, PoseStream, InputCounts), InputError> {
    let r = read_csv(robot)?.poses(robot, "base_ee_meas", "t")?;
    let c = read_csv(camera)?.poses(camera, "cam_target_meas", "t")?;
    streams_of((r, robot), (c, camera))
}

/// Two TUM trajectories, robot (`T_base_ee`) and camera (`T_cam_target`), as pose streams on
/// their own clocks (their timestamps, seconds).
pub fn read_tum_streams(
    robot: &Path,
    camera: &Path,
) -> Result<(PoseStream, PoseStream, InputCounts), InputError> {
    streams_of((read_tum(robot)?, robot), (read_tum(camera)?, camera))
}

/// The robot's and the camera's rows as streams, with the rows skipped counted.
fn streams_of(
    (robot, robot_file): (Rows, &Path),
    (camera, camera_file): (Rows, &Path),
) -> Result<(PoseStream, PoseStream, InputCounts), InputError> {
    let mut counts = InputCounts::default();
    let r = stream(robot, robot_file, &mut counts.skipped_robot_rows)?;
    let c = stream(camera, camera_file, &mut counts.skipped_camera_rows)?;
    Ok((r, c, counts))
}

/// The rows with a pose as a stream, the rows without one counted in `skipped`.
fn stream(rows: Rows, file: &Path, skipped: &mut usize) -> Result<PoseStream, InputError> {
    let (mut times, mut poses): (Vec<f64>, Vec<Pose>) = (Vec::new(), Vec::new());
    let mut previous: Option<(usize, f64)> = None;
    for (line, t, pose) in rows {
        let Some(pose) = pose else {
            *skipped += 1;
            continue;
        };
        let time: f64 = t
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| error(file, Some(line), Some("t"), format!("{t:?} is not a time")))?;
        if let Some((at, before)) = previous
            && time <= before
        {
            return Err(error(
                file,
                Some(line),
                Some("t"),
                format!("{time} s is not after line {at}'s {before} s: a stream's times increase"),
            ));
        }
        previous = Some((line, time));
        times.push(time);
        poses.push(pose);
    }
    PoseStream::new(times, poses).map_err(|e| error(file, None, None, e.to_string()))
}

/// A robot pose file for an image folder: a `frame` column naming each station's images and
/// the `base_ee_meas_*` columns. Rows without a measurement are skipped and counted.
pub fn read_robot_frames(file: &Path) -> Result<(Vec<(String, Pose)>, usize), InputError> {
    let rows = read_csv(file)?.poses(file, "base_ee_meas", "frame")?;
    let skipped = rows.iter().filter(|(_, _, p)| p.is_none()).count();
    Ok((
        rows.into_iter()
            .filter_map(|(_, frame, pose)| pose.map(|p| (frame, p)))
            .collect(),
        skipped,
    ))
}

/// One merged pose CSV with both poses per row (`base_ee_meas_*` and `cam_target_meas_*`).
pub fn read_merged(file: &Path) -> Result<(Vec<PosePair>, InputCounts), InputError> {
    let csv = read_csv(file)?;
    let r = csv.poses(file, "base_ee_meas", "t")?;
    let c = csv.poses(file, "cam_target_meas", "t")?;
    let mut counts = InputCounts::default();
    let mut pairs = Vec::new();
    for ((_, _, robot), (_, _, camera)) in r.into_iter().zip(c) {
        match (robot, camera) {
            (Some(base_from_flange), Some(cam_from_target)) => pairs.push(PosePair {
                base_from_flange,
                cam_from_target,
            }),
            (None, _) => counts.skipped_robot_rows += 1,
            (_, None) => counts.skipped_camera_rows += 1,
        }
    }
    counts.pairs = pairs.len();
    Ok((pairs, counts))
}

/// A TUM trajectory: `timestamp tx ty tz qx qy qz qw` per line (w last), `#` comments.
fn read_tum(file: &Path) -> Result<Rows, InputError> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| error(file, None, None, format!("cannot read: {e}")))?;
    const NAMES: [&str; 8] = ["timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"];
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| {
            let line = i + 1;
            let cells: Vec<&str> = l.split_whitespace().collect();
            if cells.len() != 8 {
                return Err(error(
                    file,
                    Some(line),
                    None,
                    format!("{} values, expected 8: {}", cells.len(), NAMES.join(" ")),
                ));
            }
            let mut v = [0.0; 8];
            for (k, cell) in cells.iter().enumerate() {
                v[k] = cell
                    .parse()
                    .ok()
                    .filter(|x: &f64| x.is_finite())
                    .ok_or_else(|| {
                        error(
                            file,
                            Some(line),
                            Some(NAMES[k]),
                            format!("{cell:?} is not a finite number"),
                        )
                    })?;
            }
            let pose = pose_from(
                [v[1], v[2], v[3]],
                [v[7], v[4], v[5], v[6]],
                file,
                line,
                "qw",
            )?;
            Ok((line, cells[0].to_string(), Some(pose)))
        })
        .collect()
}

/// Two TUM files, robot (`T_base_ee`) and camera (`T_cam_target`), paired by time stamp.
pub fn read_tum_pair(
    robot: &Path,
    camera: &Path,
) -> Result<(Vec<PosePair>, InputCounts), InputError> {
    let mut counts = InputCounts::default();
    let pairs = pair_by_time(
        (read_tum(robot)?, robot),
        (read_tum(camera)?, camera),
        &mut counts,
    )?;
    Ok((pairs, counts))
}

/// Ground truth: a JSON object with `X_matrix` (`T_ee_target`) and `Y_matrix` (`T_base_cam`),
/// 4 x 4 row-major, metres, as KinHEC writes it (bare `NaN` tokens are tolerated). A file whose
/// `configuration` (KinHEC's key) is `eye_in_hand` holds the other set-up's unknowns: an error
/// that says so.
pub fn read_truth(file: &Path) -> Result<HandEyeTransforms, InputError> {
    let [x, y] = read_xy(file, SetUp::EyeToHand)?;
    Ok(HandEyeTransforms {
        flange_from_target: x,
        base_from_cam: y,
    })
}

/// Eye-in-hand ground truth: the same layout, with KinHEC's eye-in-hand unknowns (`A_i X B_i =
/// Y`): `X_matrix` is `T_ee_cam`, `Y_matrix` is `T_base_target`; a `configuration` of
/// `eye_to_hand` is an error.
pub fn read_eye_in_hand_truth(
    file: &Path,
) -> Result<crate::eye_in_hand::EyeInHandTransforms, InputError> {
    let [x, y] = read_xy(file, SetUp::EyeInHand)?;
    Ok(crate::eye_in_hand::EyeInHandTransforms {
        flange_from_cam: x,
        base_from_target: y,
    })
}

/// `X_matrix` and `Y_matrix` of a truth file read as `setup`'s (its KinHEC `configuration`,
/// where it has one, must name that set-up).
fn read_xy(file: &Path, setup: SetUp) -> Result<[Pose; 2], InputError> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| error(file, None, None, format!("cannot read: {e}")))?;
    let value: serde_json::Value = serde_json::from_str(&non_finite_to_null(&text))
        .map_err(|e| error(file, Some(e.line()), None, format!("not JSON: {e}")))?;
    let written = value
        .get("configuration")
        .and_then(serde_json::Value::as_str);
    let theirs = SetUp::ALL
        .into_iter()
        .find(|s| Some(s.configuration()) == written);
    if let Some(theirs) = theirs.filter(|t| *t != setup) {
        // KinHEC's X is the unknown on the flange side: T_ee_target, or T_ee_cam.
        let [camera, board] = theirs.unknown_matrices();
        let (x, y) = match theirs {
            SetUp::EyeToHand => (board, camera),
            SetUp::EyeInHand => (camera, board),
        };
        return Err(error(
            file,
            None,
            Some("configuration"),
            format!(
                "the truth is {theirs} ({}: X_matrix = {x}, Y_matrix = {y}), but the poses are \
                 read as {setup}: calibrate with --setup {theirs}",
                theirs.configuration()
            ),
        ));
    }
    let matrix = |key: &str| -> Result<Pose, InputError> {
        let m = value.get(key).ok_or_else(|| {
            error(
                file,
                None,
                Some(key),
                "missing (need X_matrix and Y_matrix)".into(),
            )
        })?;
        let mut out = Matrix4::zeros();
        for r in 0..4 {
            for c in 0..4 {
                out[(r, c)] = m[r][c].as_f64().ok_or_else(|| {
                    error(
                        file,
                        None,
                        Some(key),
                        format!("entry ({r}, {c}) is not a number"),
                    )
                })?;
            }
        }
        crate::pose_from_matrix(&out, 1e-6, key)
            .map_err(|e| error(file, None, Some(key), e.to_string()))
    };
    Ok([matrix("X_matrix")?, matrix("Y_matrix")?])
}

/// Replaces the bare `NaN`, `Infinity` and `-Infinity` tokens that Python's `json` writes (KinHEC's
/// truth files have them for unset rates and conditions) outside strings by `null`, so a strict
/// JSON parser accepts the file.
fn non_finite_to_null(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut in_string = false;
    let mut escaped = false;
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if in_string {
            in_string = c != '"' || escaped;
            escaped = c == '\\' && !escaped;
        } else if c == '"' {
            in_string = true;
        } else if let Some(token) = ["NaN", "Infinity", "-Infinity"]
            .into_iter()
            .find(|t| rest.starts_with(t))
        {
            out.push_str("null");
            rest = &rest[token.len()..];
            continue;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A truth file of the other set-up (KinHEC's `configuration`) is an error naming both and
    /// the fix; one without the key reads either way.
    #[test]
    fn a_truth_of_the_other_set_up_is_named() {
        let dir = std::env::temp_dir().join(format!("handeye-truth-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let identity = "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";
        let file = |name: &str, configuration: &str| {
            let path = dir.join(name);
            std::fs::write(
                &path,
                format!("{{{configuration}\"X_matrix\": {identity}, \"Y_matrix\": {identity}}}"),
            )
            .unwrap();
            path
        };
        let eih = file("eih.json", "\"configuration\": \"eye_in_hand\", ");
        let e = read_truth(&eih).unwrap_err();
        assert_eq!(e.column.as_deref(), Some("configuration"));
        assert!(
            e.message.contains("X_matrix = T_ee_cam") && e.message.contains("--setup eye-in-hand"),
            "{e}"
        );
        assert!(read_eye_in_hand_truth(&eih).is_ok());
        let e2h = file("e2h.json", "\"configuration\": \"eye_to_hand\", ");
        assert!(
            read_eye_in_hand_truth(&e2h)
                .unwrap_err()
                .message
                .contains("X_matrix = T_ee_target")
        );
        let plain = file("plain.json", "");
        assert!(read_truth(&plain).is_ok() && read_eye_in_hand_truth(&plain).is_ok());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bare_non_finite_numbers_become_null_outside_strings() {
        assert_eq!(
            non_finite_to_null(r#"{"a": NaN, "b": "NaN", "c": [Infinity, -Infinity, -1]}"#),
            r#"{"a": null, "b": "NaN", "c": [null, null, -1]}"#
        );
    }
}
