//! Checking a parsed scenario: every range, every name, every external method, the
//! thresholds (the cell's keys in `check_cell`, the detectors' in `detector`); each failure
//! names the key and what was expected.

use handeye_sim::arm::presets;
use std::path::Path;

use handeye_solver::{Method, Rig};

use crate::keys::check_keys;
use crate::sources;

use super::rules::{at, check_program, expect, finite3, is_method_name};
use super::*;

/// The `[[external]]` entries: names, commands, time-outs.
fn check_externals(
    f: &ScenarioFile,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    for (k, e) in f.external.iter().enumerate() {
        let key = |field: &str| format!("external.{k}.{field}");
        let at = |field: &str, message: String| {
            let key = key(field);
            let path: Vec<&str> = key.split('.').collect();
            fail(&path, message)
        };
        if !is_method_name(&e.name) {
            return Err(at(
                "name",
                format!(
                    "expected 1-64 lowercase letters, digits or '-', got {:?}",
                    e.name
                ),
            ));
        }
        if e.name.parse::<Method>().is_ok() {
            return Err(at(
                "name",
                format!(
                    "{:?} is a built-in method; give the external one another name",
                    e.name
                ),
            ));
        }
        if e.name.ends_with(ROBUST_SUFFIX) {
            return Err(at(
                "name",
                format!(
                    "{:?} ends in {ROBUST_SUFFIX:?}, which names a method run after station \
                     rejection; give the external method another name",
                    e.name
                ),
            ));
        }
        if e.setups.is_empty() || !e.setups.contains(&f.setup) {
            return Err(at(
                "setups",
                format!(
                    "{} calibrates {}; this scenario is {} (setup = \"{}\"): add \"{}\" to its \
                     setups once the program answers such requests (docs/external.md)",
                    e.name,
                    if e.setups.is_empty() {
                        "no set-up".to_string()
                    } else {
                        e.setups
                            .iter()
                            .map(|s| s.name())
                            .collect::<Vec<_>>()
                            .join(" and ")
                    },
                    f.setup,
                    f.setup,
                    f.setup
                ),
            ));
        }
        let cameras = f.rig.cameras();
        if e.cameras.is_empty() || e.cameras.iter().any(|c| !(1..=2).contains(c)) {
            return Err(at(
                "cameras",
                format!("a list of camera counts, 1 and/or 2, got {:?}", e.cameras),
            ));
        }
        if !e.cameras.contains(&cameras) {
            return Err(at(
                "cameras",
                format!(
                    "{} calibrates from {} camera(s); this scenario's rig has {cameras} ([rig] \
                     cameras = {cameras}): add {cameras} to its cameras once the program \
                     answers such requests (docs/external.md)",
                    e.name,
                    e.cameras
                        .iter()
                        .map(u32::to_string)
                        .collect::<Vec<_>>()
                        .join(" or "),
                ),
            ));
        }
        if f.external[..k].iter().any(|other| other.name == e.name) {
            return Err(at("name", format!("{:?} is declared twice", e.name)));
        }
        check_program(&e.command, e.timeout_s, "my_method.py", &at)?;
    }
    Ok(())
}

/// `[robot]`: a preset or a table (not both), the table's DH values, the errors, the dynamics.
fn check_robot(
    r: &RobotSection,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    expect(
        presets::by_name(&r.preset).is_some(),
        &["robot", "preset"],
        &format!("one of {}", presets::NAMES.join(", ")),
        format!("{:?}", r.preset),
        fail,
    )?;
    if let Some(table) = &r.arm {
        expect(
            r.preset == DEFAULT_PRESET,
            &["robot", "preset"],
            "either a preset or a [robot.arm] table, not both",
            format!("{:?} with [robot.arm]", r.preset),
            fail,
        )?;
        check_arm_table(table, fail)?;
    }
    sources::robot_noise::check(&r.noise).map_err(at(&["robot"], fail))?;
    if let Some(d) = &r.dynamics {
        sources::dynamics::check(d).map_err(at(&["robot", "dynamics"], fail))?;
    }
    Ok(())
}

/// `[protocol]`, `[evaluation]` and `[robust]`.
fn check_protocol(
    f: &ScenarioFile,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    let p = &f.protocol;
    expect(
        finite3(&p.home_in_camera_mm) && p.home_in_camera_mm[2] > 100.0,
        &["protocol", "home_in_camera_mm"],
        "a point in front of the camera (z over 100 mm)",
        format!("{:?}", p.home_in_camera_mm),
        fail,
    )?;
    check_keys(protocol::PROTOCOL_KEYS, p).map_err(at(&["protocol"], fail))?;
    expect(
        p.spread_min_angle_deg <= p.spread_max_angle_deg,
        &["protocol", "spread_min_angle_deg"],
        "an angle no larger than spread_max_angle_deg",
        p.spread_min_angle_deg,
        fail,
    )?;
    expect(
        p.spread_stations == 0 || (3..=1000).contains(&p.spread_stations),
        &["protocol", "spread_stations"],
        "0 (as many as the seed protocol) or 3 to 1000 stations",
        p.spread_stations,
        fail,
    )?;
    expect(
        (p.spread_stations.max(3)..=100_000).contains(&p.plan_candidates),
        &["protocol", "plan_candidates"],
        "at least spread_stations (and 3), at most 100000 candidates",
        p.plan_candidates,
        fail,
    )?;
    check_keys(protocol::EVALUATION_KEYS, &f.evaluation).map_err(at(&["evaluation"], fail))?;
    let draws = f.evaluation.bootstrap;
    expect(
        draws == 0 || draws >= crate::runner::MIN_BOOTSTRAP_DRAWS,
        &["evaluation", "bootstrap"],
        "0 (no bootstrap) or at least 20 draws (fewer give a covariance too noisy to test)",
        draws,
        fail,
    )?;
    check_keys(protocol::ROBUST_KEYS, &f.robust).map_err(at(&["robust"], fail))
}

/// The error sources' own sections and keys (each source checks its keys).
fn check_sources(
    f: &ScenarioFile,
    rig: &Rig,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    sources::setup_variation::check(&f.setup_variation(), f.setup)
        .map_err(|(section, p)| fail(&[section, p.key], p.message))?;
    sources::rig_error::check(&f.rig_error, rig).map_err(at(&["rig_error"], fail))?;
    sources::image_noise::check(&f.image_noise).map_err(at(&["image_noise"], fail))?;
    sources::pixel_noise::check(&f.analytic).map_err(at(&["analytic"], fail))?;
    sources::outliers::check(&f.outliers).map_err(at(&["outliers"], fail))
}

/// A `[robot.arm]` DH table: a name, finite lengths and angles in range, non-empty limits.
fn check_arm_table(
    table: &ArmSection,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    expect(
        is_method_name(&table.name),
        &["robot", "arm", "name"],
        "1-64 lowercase letters, digits or '-'",
        format!("{:?}", table.name),
        fail,
    )?;
    let six = [
        ("a_mm", table.a_mm, 5000.0, "a length from -5000 to 5000 mm"),
        ("d_mm", table.d_mm, 5000.0, "a length from -5000 to 5000 mm"),
        (
            "alpha_deg",
            table.alpha_deg,
            360.0,
            "an angle from -360 to 360 degrees",
        ),
        (
            "theta_offset_deg",
            table.theta_offset_deg,
            360.0,
            "an angle from -360 to 360 degrees",
        ),
        (
            "min_deg",
            table.min_deg,
            720.0,
            "a limit from -720 to 720 degrees",
        ),
        (
            "max_deg",
            table.max_deg,
            720.0,
            "a limit from -720 to 720 degrees",
        ),
    ];
    let hint = table.home_hint_deg.map(|h| {
        (
            "home_hint_deg",
            h,
            720.0,
            "an angle from -720 to 720 degrees",
        )
    });
    for (key, values, max, expected) in six.into_iter().chain(hint) {
        for (joint, value) in values.iter().enumerate() {
            expect(
                value.abs() <= max,
                &["robot", "arm", key],
                &format!("{expected} (joint {})", joint + 1),
                value,
                fail,
            )?;
        }
    }
    for joint in 0..6 {
        let (min, max) = (table.min_deg[joint], table.max_deg[joint]);
        expect(
            min < max,
            &["robot", "arm", "max_deg"],
            &format!("joint {} limits with min_deg below max_deg", joint + 1),
            format!("{min} to {max}"),
            fail,
        )?;
    }
    for (key, values, max, expected) in [
        (
            "flange_mm",
            table.flange_mm,
            5000.0,
            "a length from -5000 to 5000 mm",
        ),
        (
            "flange_rpy_deg",
            table.flange_rpy_deg,
            360.0,
            "an angle from -360 to 360 degrees",
        ),
    ] {
        expect(
            values.iter().all(|v| v.abs() <= max),
            &["robot", "arm", key],
            expected,
            format!("{values:?}"),
            fail,
        )?;
    }
    let arm = table.arm();
    let reach: f64 = arm.links.iter().map(|l| l.a_m.abs() + l.d_m.abs()).sum();
    expect(
        reach > 0.05,
        &["robot", "arm", "a_mm"],
        "an arm longer than 50 mm in all (the sum of |a| and |d|)",
        format!("{:.1} mm", reach * 1e3),
        fail,
    )
}

/// `[rig] cameras = 1`: what one camera runs with so far (the built-in and external methods,
/// in either set-up and with either observer, and the left camera's rig errors); anything else
/// is an error naming the key that asks for it.
fn check_cameras(
    f: &ScenarioFile,
    methods: &[MethodRun],
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    if f.rig.cameras() != 1 {
        return Ok(());
    }
    let one = "with [rig] cameras = 1";
    // The pair's own rig errors: one camera's are the left camera's (focal_px, fy_px,
    // left_cx_px, cy_px, the lens keys and their sigmas).
    let e = &f.rig_error;
    for (key, value) in [
        ("right_cx_px", e.right_cx_px),
        ("right_cy_px", e.right_cy_px),
        ("right_y_mm", e.right_y_mm),
        ("right_z_mm", e.right_z_mm),
        ("right_shift_sigma_mm", e.right_shift_sigma_mm),
        ("baseline_mm", e.baseline_mm),
        ("rectification_x_deg", e.rectification_x_deg),
        ("rectification_y_deg", e.rectification_y_deg),
        ("rectification_z_deg", e.rectification_z_deg),
        ("baseline_sigma_mm", e.baseline_sigma_mm),
        ("rectification_sigma_deg", e.rectification_sigma_deg),
    ] {
        expect(
            value == 0.0,
            &["rig_error", key],
            &format!(
                "0 {one} (an error of the stereo pair; one camera's are focal_px, fy_px, \
                 left_cx_px, cy_px, k1, k2, k3, p1, p2 and their sigmas)"
            ),
            format!("{value}"),
            fail,
        )?;
    }
    let not_yet = methods.iter().find_map(|r| match r.method {
        MethodId::BuiltIn(_) | MethodId::External(_) => None,
        MethodId::Library(k) => Some(format!("library method {k}")),
    });
    match not_yet {
        Some(name) => Err(fail(
            &["methods"],
            format!(
                "built-in or external methods {one} (library methods get stereo points only \
                 so far), got {name:?}"
            ),
        )),
        None => Ok(()),
    }
}

/// Every range and cross-key check; the methods by name.
pub(super) fn check(
    f: &ScenarioFile,
    dir: &Path,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(Vec<MethodRun>, Rig), ScenarioError> {
    let name_ok = !f.name.is_empty()
        && f.name.len() <= 64
        && f.name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    expect(
        name_ok,
        &["name"],
        "1-64 letters, digits, '-' or '_' (it names the output folder)",
        format!("{:?}", f.name),
        fail,
    )?;
    expect(
        (1..=100_000).contains(&f.trials),
        &["trials"],
        "a number of trials from 1 to 100000",
        f.trials,
        fail,
    )?;
    check_externals(f, fail)?;
    super::detector::check_detectors(f, fail)?;
    let known = || {
        Method::ALL
            .iter()
            .map(|m| m.name().to_string())
            .chain(f.external.iter().map(|e| e.name.clone()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let exact = |name: &str| -> Option<MethodId> {
        name.parse::<Method>()
            .ok()
            .map(MethodId::BuiltIn)
            .or_else(|| {
                f.external
                    .iter()
                    .position(|e| e.name == name)
                    .map(MethodId::External)
            })
    };
    // A method's own name first, then `<method>-robust`.
    let resolve = |name: &str| -> Option<MethodRun> {
        exact(name).map(MethodRun::plain).or_else(|| {
            let method = exact(name.strip_suffix(ROBUST_SUFFIX)?)?;
            Some(MethodRun {
                method,
                robust: true,
            })
        })
    };
    let methods = if f.methods.is_empty() {
        Method::ALL
            .map(MethodId::BuiltIn)
            .into_iter()
            .chain((0..f.external.len()).map(MethodId::External))
            .map(MethodRun::plain)
            .collect()
    } else {
        let mut out = Vec::new();
        for name in &f.methods {
            let method = resolve(name).ok_or_else(|| {
                fail(
                    &["methods"],
                    format!(
                        "unknown method {name:?}; expected one of {} (or one of them with \
                         {ROBUST_SUFFIX:?} after it)",
                        known()
                    ),
                )
            })?;
            if out.contains(&method) {
                return Err(fail(&["methods"], format!("{name:?} is listed twice")));
            }
            out.push(method);
        }
        out
    };
    check_robot(&f.robot, fail)?;
    let rig = super::check_cell::check_cell(f, dir, fail)?;
    check_cameras(f, &methods, fail)?;
    check_protocol(f, fail)?;
    check_sources(f, &rig, fail)?;
    for (name, limits) in &f.thresholds {
        let method = resolve(name).ok_or_else(|| {
            fail(
                &["thresholds", name],
                format!("unknown method {name:?}; expected one of {}", known()),
            )
        })?;
        if !methods.contains(&method) {
            return Err(fail(
                &["thresholds", name],
                format!("{name} has thresholds but is not in `methods`"),
            ));
        }
        let checked = limits.checked(f.setup).map_err(|unknown| {
            let mut path = vec!["thresholds", name.as_str()];
            path.extend(unknown.path.iter().map(String::as_str));
            fail(&path, unknown.message)
        })?;
        for (metric, limit) in checked {
            for (statistic, value) in limit {
                expect(
                    value >= 0.0 && value.is_finite(),
                    &["thresholds", name, metric.name(f.setup), statistic.name()],
                    "a non-negative limit",
                    value,
                    fail,
                )?;
            }
        }
        if let Some(v) = limits.max_failure_fraction {
            expect(
                (0.0..=1.0).contains(&v),
                &["thresholds", name, "max_failure_fraction"],
                "a fraction from 0 to 1",
                v,
                fail,
            )?;
        }
    }
    Ok((methods, rig))
}
