//! Calibration from your own stereo images: a folder with `K_left.png` and `K_right.png` per
//! station K (rectified, the board a dot grid of the reference layout), `robot.csv` (a `frame`
//! column with K and the flange poses as `base_ee_meas_{px,py,pz,qw,qx,qy,qz}`, metres and a
//! (w, x, y, z) quaternion) and `rig.json` (the rectified rig); optionally `truth.json`
//! (`X_matrix` = `flange_from_target`, `Y_matrix` = `base_from_cam`). `handeye render --stations
//! 16 --out DIR` writes such a folder from the simulator.
//!
//! ```text
//! cargo run -p handeye-solver --features png --example from_images -- DIR
//! ```
//!
//! It detects the board in every pair, triangulates it, and calibrates with the corrected seed
//! method (where the stations include the seed protocol's translations; otherwise it prints the
//! method's typed error), Tsai-Lenz and the maximum-likelihood refinement; with a truth file, it
//! checks that `ml-refine` is within 0.01 deg and 0.05 mm.

mod common;

use std::path::PathBuf;

use handeye_solver::detect::io::{read_png, read_rig};
use handeye_solver::detect::{DetectorOptions, detect_stereo};
use handeye_solver::poses::{read_robot_frames, read_truth};
use handeye_solver::target::Target;
use handeye_solver::{CalibrationData, Method, SolveOptions, calibrate};

fn main() -> Result<(), common::Error> {
    let dir: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .ok_or("usage: from_images DIR (see the example's docs for the layout)")?;
    let rig = read_rig(&dir.join("rig.json"))?;
    let target = Target::reference();
    let mut stations = Vec::new();
    let (frames, skipped) = read_robot_frames(&dir.join("robot.csv"))?;
    if skipped > 0 {
        println!("skipped {skipped} robot rows without a complete measurement");
    }
    for (frame, base_from_flange) in frames {
        let [left, right] = ["left", "right"].map(|side| dir.join(format!("{frame}_{side}.png")));
        match detect_stereo(
            &rig,
            &read_png(&left)?,
            &read_png(&right)?,
            &target,
            &DetectorOptions::default(),
        ) {
            Ok(found) => stations.push(found.observation(base_from_flange)),
            Err(e) => println!("frame {frame}: no board measured ({e}); skipped"),
        }
    }
    let data = CalibrationData {
        rig: rig.into(),
        board: target.model(),
        stations,
        protocol: None,
    };
    let truth_file = dir.join("truth.json");
    let truth = truth_file
        .exists()
        .then(|| read_truth(&truth_file))
        .transpose()?;
    println!(
        "{}: the board measured in {} stations",
        dir.display(),
        data.stations.len()
    );
    let options = SolveOptions::default();
    for method in [Method::XiePengLs, Method::TsaiLenz, Method::MlRefine] {
        let solution = match calibrate(method, &data, &options) {
            Ok(solution) => solution,
            // The seed method needs the seed protocol's translation stations, which a set of
            // spread stations (`handeye render --stations`) has not: its typed error says so.
            Err(e) if method == Method::XiePengLs => {
                println!("{method}: {e}");
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        common::print_solution(&solution, truth.as_ref());
        if let (Method::MlRefine, Some(truth)) = (method, &truth) {
            let e = solution.errors_against(truth);
            if e.base_cam_rot_deg > 0.01 || e.base_cam_trans_mm > 0.05 {
                return Err(format!("ml-refine is off: {e:?}").into());
            }
        }
    }
    Ok(())
}
