//! What both examples need: one line per answer (the files are read by `handeye_solver::poses`).

use handeye_solver::{HandEyeSolution, HandEyeTransforms};

/// An error of the example, as text naming the file.
pub type Error = Box<dyn std::error::Error>;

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
