//! `calibrate`'s answers in its output formats: the JSON object
//! (`docs/schemas/calibrate.v1.schema.json`), the table for people, OpenCV FileStorage YAML
//! and the ROS formats of one camera pose.

use std::fmt::Write as _;

use handeye_scenarios::metric::Metric;
use handeye_solver::poses::InputCounts;
use handeye_solver::scatter::ResidualNoise;
use handeye_solver::{HandEyeSolution, HandEyeTransforms, Method, SetUp, SolutionSigma, pose_rows};
use serde_json::{Value, json};

use super::{CALIBRATE_SCHEMA_VERSION, Outcome, Uncertainty};

/// The metrics `value` gives (the four transform errors or uncertainties, of the eye-to-hand
/// form), by their names in `setup`.
fn by_metric(setup: SetUp, value: impl Fn(Metric) -> Option<f64>) -> Value {
    Value::Object(
        Metric::ALL
            .into_iter()
            .filter_map(|m| value(m).map(|v| (m.name(setup).to_string(), json!(v))))
            .collect(),
    )
}

fn errors(setup: SetUp, solution: &HandEyeSolution, truth: Option<&HandEyeTransforms>) -> Value {
    truth.map_or(Value::Null, |t| {
        let e = solution.errors_against(t);
        by_metric(setup, |m| m.of_errors(&e))
    })
}

/// A method's uncertainty in the JSON: whose it is, its 1-sigma and the 95 % bound of the
/// error's size per unknown (by metric name), and the bootstrap draws that broke down.
fn uncertainty_json(setup: SetUp, u: &Uncertainty) -> Value {
    json!({
        "source": u.source,
        "sigma": by_metric(setup, |m| m.bound(&u.sigma)),
        "bound_95": by_metric(setup, |m| m.bound(&u.bound_95)),
        "broke_down": u.broke_down,
    })
}

pub(super) fn to_json(
    setup: SetUp,
    outcomes: &[Outcome],
    (counts, noise): (&InputCounts, Option<&ResidualNoise>),
    truth: Option<&HandEyeTransforms>,
    warnings: &[String],
) -> Value {
    let [camera, other] = setup.unknowns();
    let results: Vec<Value> = outcomes
        .iter()
        .map(|o| match &o.solution {
            Ok(s) => json!({
                "method": o.method.name(),
                "status": "ok",
                camera: pose_rows(&s.transforms.base_from_cam),
                other: pose_rows(&s.transforms.flange_from_target),
                "sigma": s.diagnostics.sigma.map(|g| by_metric(setup, |m| m.bound(&g))),
                "errors": errors(setup, s, truth),
                "consistency_residual_mm": o.residual_mm,
                "uncertainty": o.uncertainty.as_ref().map(|u| uncertainty_json(setup, u)),
                "rejected_stations": o.rejected,
                "runtime_us": o.runtime_us,
            }),
            Err(message) => json!({
                "method": o.method.name(),
                "status": "error",
                "message": message,
                "runtime_us": o.runtime_us,
            }),
        })
        .collect();
    let mut out = json!({
        "schema_version": CALIBRATE_SCHEMA_VERSION,
        "inputs": counts,
        "noise": noise.map(|n| json!({
            "rotation_deg": n.rotation_sigma_rad().to_degrees(),
            "translation_mm": n.translation_sigma_m() * 1e3,
            "stations": n.stations,
        })),
        "warnings": warnings,
        "results": results,
    });
    // Eye-to-hand output stays as it was: no `setup` key means eye-to-hand.
    if setup == SetUp::EyeInHand {
        out["setup"] = json!(setup.name());
    }
    out
}

pub(super) fn table(
    setup: SetUp,
    outcomes: &[Outcome],
    counts: &InputCounts,
    truth: Option<&HandEyeTransforms>,
    noise: Option<&ResidualNoise>,
) -> String {
    let mut out = format!(
        "{} pose pairs ({} robot and {} camera rows skipped without a measurement, {} unpaired)\n",
        counts.pairs, counts.skipped_robot_rows, counts.skipped_camera_rows, counts.unpaired_rows
    );
    if let Some(n) = noise {
        let ml_refine_ran = outcomes.iter().any(|o| o.method == Method::MlRefine);
        let _ = writeln!(
            out,
            "noise from the residuals under the best fit: {:.4} deg and {:.3} mm per axis; \
             1-sigma and 95 % bound of {} from it{}",
            n.rotation_sigma_rad().to_degrees(),
            n.translation_sigma_m() * 1e3,
            setup.unknown_matrices()[0],
            if ml_refine_ran {
                " (ml-refine: its own covariance)"
            } else {
                ""
            }
        );
    }
    let _ = writeln!(
        out,
        "{:<16} {:>34} {:>13} {:>10} {:>22} {:>22}{}",
        "method",
        format!("{} t (mm)", setup.unknown_matrices()[0]),
        "residual (mm)",
        "time (us)",
        "1-sigma deg / mm",
        "95 % bound deg / mm",
        if truth.is_some() {
            "   rot err (deg)  trans err (mm)"
        } else {
            ""
        }
    );
    for o in outcomes {
        match &o.solution {
            Ok(s) => {
                let t = s.transforms.base_from_cam.translation.vector * 1e3;
                let _ = write!(
                    out,
                    "{:<16} {:>34} {:>13} {:>10.1}",
                    o.method.name(),
                    format!("({:.3}, {:.3}, {:.3})", t.x, t.y, t.z),
                    o.residual_mm.map_or("-".into(), |r| format!("{r:.3}")),
                    o.runtime_us
                );
                let pair = |s: &SolutionSigma| {
                    format!("{:.4} / {:.3}", s.base_cam_rot_deg, s.base_cam_trans_mm)
                };
                let (sigma, bound) = o
                    .uncertainty
                    .as_ref()
                    .map_or(("-".into(), "-".into()), |u| {
                        (pair(&u.sigma), pair(&u.bound_95))
                    });
                let _ = write!(out, " {sigma:>22} {bound:>22}");
                if let Some(truth) = truth {
                    let e = s.errors_against(truth);
                    let _ = write!(
                        out,
                        " {:>15.6} {:>15.4}",
                        e.base_cam_rot_deg, e.base_cam_trans_mm
                    );
                }
                let _ = writeln!(out);
            }
            Err(message) => {
                let _ = writeln!(out, "{:<16} error: {message}", o.method.name());
            }
        }
    }
    out
}

/// OpenCV FileStorage YAML: per solved method `<method>_T_base_cam` and `<method>_T_ee_target`
/// (eye-in-hand: `<method>_T_ee_cam` and `<method>_T_base_target`) as 4 x 4 `!!opencv-matrix`
/// of doubles (`cv::FileStorage` reads them back).
pub(super) fn yaml_opencv(setup: SetUp, outcomes: &[Outcome]) -> String {
    let mut out = String::from("%YAML:1.0\n---\n");
    let [camera, other] = setup.unknown_matrices();
    for o in outcomes {
        let Ok(s) = &o.solution else { continue };
        let name = o.method.name().replace('-', "_");
        for (what, pose) in [
            (camera, &s.transforms.base_from_cam),
            (other, &s.transforms.flange_from_target),
        ] {
            let data: Vec<String> = pose_rows(pose)
                .into_iter()
                .flatten()
                .map(|v| format!("{v:.17e}"))
                .collect();
            let _ = writeln!(
                out,
                "{name}_{what}: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n   data: [ {} ]",
                data.join(", ")
            );
        }
    }
    out
}

/// A ROS format of one calibrated camera pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RosFormat {
    /// `ros2 run tf2_ros static_transform_publisher ...`.
    StaticTf,
    /// A fixed URDF joint.
    UrdfJoint,
    /// easy_handeye2's calibration YAML.
    EasyHandeye,
}

impl RosFormat {
    fn name(self) -> &'static str {
        match self {
            Self::StaticTf => "ros2-static-tf",
            Self::UrdfJoint => "urdf-joint",
            Self::EasyHandeye => "easy-handeye",
        }
    }
}

/// The one method's camera pose in `format`: the pose of the camera in the base (eye-to-hand)
/// or the tool (eye-in-hand), under `frames`' names. An error where not exactly one method was
/// asked for or it did not solve.
pub(super) fn ros(
    format: RosFormat,
    setup: SetUp,
    outcomes: &[Outcome],
    frames: &handeye_ros::SessionFrames,
) -> anyhow::Result<String> {
    let [o] = outcomes else {
        anyhow::bail!(
            "--output {} writes one transform: name its method with --method (one of {} asked)",
            format.name(),
            outcomes.len()
        );
    };
    let s = o.solution.as_ref().map_err(|e| {
        anyhow::anyhow!(
            "--output {}: {} did not solve: {e}",
            format.name(),
            o.method
        )
    })?;
    // In the eye-to-hand form's `base_from_cam` an eye-in-hand run holds `flange_from_cam`.
    let pose = &s.transforms.base_from_cam;
    let parent = match setup {
        SetUp::EyeToHand => frames.base.as_str(),
        SetUp::EyeInHand => frames.tool.as_str(),
    };
    let child = frames.camera.as_str();
    Ok(match format {
        RosFormat::StaticTf => handeye_ros::answer::static_transform_command(pose, parent, child),
        RosFormat::UrdfJoint => handeye_ros::answer::urdf_joint(pose, parent, child),
        RosFormat::EasyHandeye => handeye_ros::answer::easy_handeye(
            pose,
            &handeye_ros::answer::EasyHandeyeFrames {
                robot_base: &frames.base,
                robot_effector: &frames.tool,
                tracking_base: child,
                tracking_marker: &frames.target,
            },
            setup == SetUp::EyeInHand,
        ),
    })
}
