//! Calibration from your own pose data: robot flange poses and board poses, one pair per
//! station, in a CSV file with the columns `base_ee_meas_{px,py,pz,qw,qx,qy,qz}` (the flange in
//! the base) and `cam_target_meas_{...}` (the board in the left camera), metres and (w, x, y, z)
//! quaternions, the form `handeye calibrate --poses` reads.
//!
//! ```text
//! cargo run -p handeye-solver --features files --example from_poses -- POSES.csv [TRUTH.json]
//! ```
//!
//! Without arguments it calibrates the noise-free fixture `fixtures/opencv/e2h_n20_s1001.csv`
//! and checks every answer against its truth to 1e-6 (deg and mm).

mod common;

use std::path::{Path, PathBuf};

use handeye_solver::poses::{read_merged, read_truth};
use handeye_solver::{Method, SolveOptions, calibrate_from_poses};

fn main() -> Result<(), common::Error> {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/opencv");
    let (poses, truth, check) = match args.as_slice() {
        [] => (
            fixture.join("e2h_n20_s1001.csv"),
            Some(fixture.join("e2h_n20_s1001_groundtruth.json")),
            true,
        ),
        [poses] => (poses.clone(), None, false),
        [poses, truth] => (poses.clone(), Some(truth.clone()), false),
        _ => return Err("usage: from_poses [POSES.csv [TRUTH.json]]".into()),
    };
    // The crate's readers check what `handeye calibrate` checks: rows with an empty or NaN
    // cell are skipped and counted, a quaternion that is not of unit norm is an error naming
    // the row and column.
    let (pairs, counts) = read_merged(&poses)?;
    if counts.skipped_robot_rows + counts.skipped_camera_rows > 0 {
        println!(
            "skipped {} robot and {} camera rows without a complete measurement",
            counts.skipped_robot_rows, counts.skipped_camera_rows
        );
    }
    let truth = truth.map(|t| read_truth(&t)).transpose()?;
    println!("{}: {} pose pairs", poses.display(), pairs.len());
    let options = SolveOptions::default();
    for method in Method::ALL.into_iter().filter(|m| m.uses_poses_only()) {
        match calibrate_from_poses(method, &pairs, &options) {
            Ok(solution) => {
                common::print_solution(&solution, truth.as_ref());
                if let (true, Some(truth)) = (check, &truth) {
                    let e = solution.errors_against(truth);
                    if e.base_cam_rot_deg > 1e-6 || e.base_cam_trans_mm > 1e-6 {
                        return Err(format!("{method} is off on noise-free data: {e:?}").into());
                    }
                }
            }
            Err(e) => println!("{:<16} error: {e}", method.name()),
        }
    }
    Ok(())
}
