//! What both examples need: pose columns from a CSV file, the truth file, one line per answer.

use std::path::Path;

use handeye_solver::{HandEyeSolution, HandEyeTransforms, Pose, pose_from_matrix};
use nalgebra::{Matrix4, Quaternion, Translation3, UnitQuaternion};

/// An error of the example, as text naming the file.
pub type Error = Box<dyn std::error::Error>;

/// The rows of a CSV file with a header: per row the value of column `key` and the pose in the
/// columns `{prefix}_px`, `_py`, `_pz` (metres) and `_qw`, `_qx`, `_qy`, `_qz` (a unit
/// quaternion, w first). Rows with an empty pose cell are skipped.
pub fn read_poses(file: &Path, key: &str, prefix: &str) -> Result<Vec<(String, Pose)>, Error> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut lines = text.lines().enumerate();
    let (_, header) = lines.next().ok_or(format!("{}: empty", file.display()))?;
    let header: Vec<&str> = header.split(',').map(str::trim).collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("{}: no column `{name}`", file.display()))
    };
    let key = column(key)?;
    let fields: Vec<usize> = ["px", "py", "pz", "qw", "qx", "qy", "qz"]
        .iter()
        .map(|f| column(&format!("{prefix}_{f}")))
        .collect::<Result<_, _>>()?;
    let mut poses = Vec::new();
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let mut v = [0.0; 7];
        let mut empty = false;
        for (slot, &c) in v.iter_mut().zip(&fields) {
            match cells.get(c).copied().unwrap_or("") {
                "" => empty = true,
                cell => {
                    *slot = cell.parse().map_err(|e| {
                        format!("{}:{}: column {}: {e}", file.display(), n + 1, header[c])
                    })?
                }
            }
        }
        if empty {
            continue;
        }
        let rotation = UnitQuaternion::from_quaternion(Quaternion::new(v[3], v[4], v[5], v[6]));
        let pose = Pose::from_parts(Translation3::new(v[0], v[1], v[2]), rotation);
        poses.push((cells.get(key).copied().unwrap_or("").to_owned(), pose));
    }
    Ok(poses)
}

/// The truth in KinHEC's form: `X_matrix` = `flange_from_target`, `Y_matrix` =
/// `base_from_cam`, each 4 x 4 row-major in metres.
pub fn read_truth(file: &Path) -> Result<HandEyeTransforms, Error> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let json: serde_json::Value = serde_json::from_str(&text)?;
    let matrix = |key: &str| -> Result<Pose, Error> {
        let mut m = Matrix4::zeros();
        for r in 0..4 {
            for c in 0..4 {
                m[(r, c)] = json[key][r][c].as_f64().ok_or(format!(
                    "{}: {key}[{r}][{c}] is not a number",
                    file.display()
                ))?;
            }
        }
        Ok(pose_from_matrix(&m, 1e-6, key)?)
    };
    Ok(HandEyeTransforms {
        flange_from_target: matrix("X_matrix")?,
        base_from_cam: matrix("Y_matrix")?,
    })
}

/// Prints a solution's camera position (millimetres) and, against `truth`, its errors.
pub fn print_solution(solution: &HandEyeSolution, truth: Option<&HandEyeTransforms>) {
    let t = solution.transforms.base_from_cam.translation.vector * 1e3;
    print!(
        "{:<16} base_from_cam t = ({:9.3}, {:9.3}, {:9.3}) mm",
        solution.method.name(),
        t.x,
        t.y,
        t.z
    );
    if let Some(truth) = truth {
        let e = solution.errors_against(truth);
        print!(
            "   error {:.2e} deg, {:.2e} mm",
            e.base_cam_rot_deg, e.base_cam_trans_mm
        );
    }
    if let Some(sigma) = &solution.diagnostics.sigma {
        print!(
            "   1-sigma {:.2e} deg, {:.2e} mm",
            sigma.base_cam_rot_deg, sigma.base_cam_trans_mm
        );
    }
    println!();
}
