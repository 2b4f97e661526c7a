//! `handeye doctor`: what is wrong with a set of pose data (the usual mistakes, each undone on
//! the streams as given, degenerate motions, a residual the data's own scatter does not
//! explain) and how precisely it determines the calibration.

use anyhow::Result;
use handeye_solver::scatter;
use handeye_solver::{Method, PosePair, SetUp, SolveOptions, calibrate_from_poses};

use crate::calibrate::{UNCERTAINTY_SEED, form};
use crate::console::outln;
use crate::source::{MIN_POSE_PAIRS, Source, read};

/// What `doctor` asks of the calibration the data give: the largest errors of the camera's
/// unknown its 95 % bound may reach, and the bootstrap draws that measure it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrecisionTarget {
    /// The largest 95 % bound of the rotation error allowed, degrees (`--target-deg`).
    pub rot_deg: Option<f64>,
    /// The largest 95 % bound of the translation error allowed, millimetres (`--target-mm`).
    pub trans_mm: Option<f64>,
    /// Bootstrap draws of the uncertainty (`--uncertainty-draws`); 0: none.
    pub draws: usize,
}

/// The method whose calibration `doctor` judges the data by: the one its diagnosis uses.
const DOCTOR_METHOD: Method = Method::ParkMartin;

/// `handeye doctor`: prints the diagnosis of the data read as `setup`'s and how precisely they
/// determine the calibration (the data's own scatter through [`DOCTOR_METHOD`]); `Ok(true)` when
/// the data are consistent and meet `target`.
pub fn doctor((source, setup): (Source, SetUp), target: PrecisionTarget) -> Result<bool> {
    let (given, counts, _) = read(&source, MIN_POSE_PAIRS)?;
    let d = handeye_solver::diagnose::diagnose_as(setup, &given);
    let pairs = form(setup, &given);
    outln!("{}: {} pose pairs", source.files(), counts.pairs);
    outln!(
        "paired motions differ by {:.4} deg in rotation angle and {} along their rotation axes \
         (medians)",
        d.angle_mismatch_deg,
        d.pitch_mismatch_m
            .map_or("- mm".into(), |p| format!("{:.3} mm", p * 1e3))
    );
    outln!(
        "station residual of the best calibration: {} (median); the data's own scatter explains \
         up to {:.3} mm ({} x (0.5 m x the angle difference + the axial difference))",
        d.residual_m
            .map_or("-".into(), |r| format!("{:.3} mm", r * 1e3)),
        d.explained_m * 1e3,
        handeye_solver::diagnose::EXPLAINED_FACTOR
    );
    if let Some((mistake, after_m)) = d.mistake {
        outln!(
            "MISTAKE: {} (median station residual after the fix: {:.3} mm)",
            mistake.in_set_up(setup),
            after_m * 1e3
        );
    } else if !d.residual_explained() {
        outln!(
            "INCONSISTENT: the station residual is more than the data's scatter explains, and \
             no single fix (inverted poses, quaternion order, millimetres, a shifted pairing) \
             explains it: check the frames and conventions of both streams"
        );
    }
    if let Some(g) = &d.degeneracy {
        outln!(
            "DEGENERATE: {} (translation condition {:.3}, 0 = unobservable, 1 = ideal)",
            g.problem,
            g.translation_condition
        );
        outln!(
            "add these stations (T_base_ee; the first station's flange turned {} deg; keep the \
             board in view):",
            handeye_solver::diagnose::SUGGESTED_TURN_DEG
        );
        for pose in &g.add_stations {
            let (t, q) = (pose.translation.vector * 1e3, pose.rotation.quaternion());
            outln!(
                "  position ({:.1}, {:.1}, {:.1}) mm, quaternion (w, x, y, z) ({:.4}, {:.4}, \
                 {:.4}, {:.4})",
                t.x,
                t.y,
                t.z,
                q.w,
                q.i,
                q.j,
                q.k
            );
        }
        outln!(
            "with them the translation condition becomes {:.3}",
            g.condition_after
        );
    }
    if d.consistent() {
        outln!("the data is consistent");
    }
    // The precision of wrong or degenerate data means nothing: it is judged on data without
    // a named mistake whose motions determine the calibration.
    let precise = if d.mistake.is_none() && d.degeneracy.is_none() {
        precision(setup, &pairs, target)
    } else {
        outln!("precision not judged: fix the data first");
        target.rot_deg.is_none() && target.trans_mm.is_none()
    };
    Ok(d.consistent() && precise)
}

/// Prints how precisely `pairs` (eye-to-hand form) determine the camera's unknown: the noise
/// their residuals show under [`DOCTOR_METHOD`]'s answer and that answer's 1-sigma and 95 %
/// bound from a bootstrap under it (`handeye_solver::scatter`, as `calibrate` gives them), then
/// the verdict against `target`; `true` where the target is met or none was given.
fn precision(setup: SetUp, pairs: &[PosePair], target: PrecisionTarget) -> bool {
    let camera = setup.unknown_matrices()[0];
    let judged = target.rot_deg.is_some() || target.trans_mm.is_some();
    let options = SolveOptions::default();
    let uncertainty = calibrate_from_poses(DOCTOR_METHOD, pairs, &options)
        .map_err(|e| e.to_string())
        .and_then(|s| {
            let noise = scatter::residual_noise(pairs, &s.transforms).map_err(|e| e.to_string())?;
            if target.draws == 0 {
                return Err("no bootstrap draws (--uncertainty-draws 0)".into());
            }
            scatter::scatter_uncertainty(
                DOCTOR_METHOD,
                (pairs, &noise),
                &s.transforms,
                &options,
                (target.draws, UNCERTAINTY_SEED),
            )
            .map_err(|e| e.to_string())
        });
    let u = match uncertainty {
        Ok(u) => u,
        Err(why) => {
            outln!("precision not measured: {why}");
            return !judged;
        }
    };
    outln!(
        "precision from the data's own scatter ({:.4} deg and {:.3} mm per axis per station): \
         {DOCTOR_METHOD}'s {camera} 1-sigma {:.4} deg / {:.3} mm, its 95 % bound {:.4} \
         deg / {:.3} mm",
        u.noise.rotation_sigma_rad().to_degrees(),
        u.noise.translation_sigma_m() * 1e3,
        u.sigma.base_cam_rot_deg,
        u.sigma.base_cam_trans_mm,
        u.bound_95.base_cam_rot_deg,
        u.bound_95.base_cam_trans_mm
    );
    if u.broke_down > 0 {
        outln!(
            "UNSTABLE: {} of {} data sets drawn around the answer gave an answer that broke \
             down: the calibration is fragile under this noise",
            u.broke_down,
            target.draws
        );
    }
    if !judged {
        return true;
    }
    let misses: Vec<String> = [
        (target.rot_deg, u.bound_95.base_cam_rot_deg, "deg"),
        (target.trans_mm, u.bound_95.base_cam_trans_mm, "mm"),
    ]
    .into_iter()
    .filter_map(|(limit, bound, unit)| {
        let limit = limit?;
        (bound > limit).then(|| format!("{bound:.4} {unit} over the target {limit} {unit}"))
    })
    .collect();
    if misses.is_empty() {
        outln!("PRECISE ENOUGH: the 95 % bound of {camera} is within the target");
        true
    } else {
        outln!(
            "NOT PRECISE ENOUGH: the 95 % bound of {camera} is {}: add stations with \
             larger rotations about more axes (`handeye plan` chooses them)",
            misses.join(" and ")
        );
        false
    }
}
