//! Checking a parsed scenario: every range, every name, every external method, the
//! thresholds; each failure names the key and what was expected.

use handeye_sim::arm::presets;
use handeye_solver::Method;

use super::*;

/// A range check: `Ok` when `ok`, else the key and what was expected.
fn expect(
    ok: bool,
    path: &[&str],
    expected: &str,
    got: impl std::fmt::Display,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    if ok {
        Ok(())
    } else {
        Err(fail(path, format!("expected {expected}, got {got}")))
    }
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Whether `name` can name a method: 1-64 lowercase letters, digits or '-'.
pub(crate) fn is_method_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
}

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
        if f.external[..k].iter().any(|other| other.name == e.name) {
            return Err(at("name", format!("{:?} is declared twice", e.name)));
        }
        if e.command.is_empty() || e.command[0].is_empty() {
            return Err(at(
                "command",
                "expected the program and its arguments, e.g. [\"python3\", \"my_method.py\"]"
                    .into(),
            ));
        }
        if !(e.timeout_s > 0.0 && e.timeout_s <= 3600.0) {
            return Err(at(
                "timeout_s",
                format!("expected seconds in (0, 3600], got {}", e.timeout_s),
            ));
        }
    }
    Ok(())
}

/// `[robot.dynamics]` and `[workcell]`.
fn check_dynamics_and_workcell(
    f: &ScenarioFile,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    if let Some(d) = &f.robot.dynamics {
        let at = |key: &'static str| ["robot", "dynamics", key];
        let all = |values: &[f64], ok: &dyn Fn(f64) -> bool| values.iter().all(|v| ok(*v));
        expect(
            all(&d.stiffness_nm_per_rad, &|k| k > 0.0 && k <= 1e9),
            &at("stiffness_nm_per_rad"),
            "six stiffnesses in (0, 1e9] N m / rad",
            format!("{:?}", d.stiffness_nm_per_rad),
            fail,
        )?;
        expect(
            d.stiffness_scale > 0.0 && d.stiffness_scale <= 100.0,
            &at("stiffness_scale"),
            "a factor in (0, 100]",
            d.stiffness_scale,
            fail,
        )?;
        if let Some(c) = &d.damping_nms_per_rad {
            expect(
                all(c, &|v| (0.0..=1e7).contains(&v)),
                &at("damping_nms_per_rad"),
                "six dampings from 0 to 1e7 N m s / rad",
                format!("{c:?}"),
                fail,
            )?;
        }
        expect(
            all(&d.link_masses_kg, &|m| m > 0.0 && m <= 1000.0),
            &at("link_masses_kg"),
            "six masses in (0, 1000] kg",
            format!("{:?}", d.link_masses_kg),
            fail,
        )?;
        if let Some(m) = d.payload_kg {
            expect(
                (0.0..=100.0).contains(&m),
                &at("payload_kg"),
                "a mass from 0 to 100 kg",
                m,
                fail,
            )?;
        }
        expect(
            d.settle_time_s > 0.0 && d.settle_time_s <= 10.0,
            &at("settle_time_s"),
            "a time in (0, 10] s",
            d.settle_time_s,
            fail,
        )?;
    }
    if let Some(w) = &f.workcell {
        expect(
            w.table_top_mm.abs() <= 5000.0,
            &["workcell", "table_top_mm"],
            "a height from -5000 to 5000 mm",
            w.table_top_mm,
            fail,
        )?;
        expect(
            w.link_radius_mm > 0.0 && w.link_radius_mm <= 500.0,
            &["workcell", "link_radius_mm"],
            "a radius in (0, 500] mm",
            w.link_radius_mm,
            fail,
        )?;
        for (k, b) in w.boxes.iter().enumerate() {
            let k = k.to_string();
            let located = |key: &str, ok: bool, expected: &str, got: String| {
                expect(ok, &["workcell", "boxes", &k, key], expected, got, fail)
            };
            located(
                "name",
                !b.name.trim().is_empty(),
                "a name for messages",
                format!("{:?}", b.name),
            )?;
            located(
                "center_mm",
                finite3(&b.center_mm),
                "a finite point in mm",
                format!("{:?}", b.center_mm),
            )?;
            located(
                "half_extents_mm",
                b.half_extents_mm.iter().all(|h| *h > 0.0 && *h <= 1e5),
                "three half extents in (0, 1e5] mm",
                format!("{:?}", b.half_extents_mm),
            )?;
            located(
                "rpy_deg",
                finite3(&b.rpy_deg),
                "three finite angles in degrees",
                format!("{:?}", b.rpy_deg),
            )?;
        }
    }
    Ok(())
}

/// The `[outliers]` and `[robust]` sections.
fn check_outliers(
    f: &ScenarioFile,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    crate::sources::outliers::check(&f.outliers)
        .map_err(|p| fail(&["outliers", p.key], p.message))?;
    let r = &f.robust;
    expect(
        (10..=100_000).contains(&r.samples),
        &["robust", "samples"],
        "a number of minimal sets from 10 to 100000",
        r.samples,
        fail,
    )?;
    expect(
        r.cutoff >= 1.0 && r.cutoff <= 100.0,
        &["robust", "cutoff"],
        "robust standard deviations from 1 to 100",
        r.cutoff,
        fail,
    )?;
    expect(
        r.lever_mm > 0.0 && r.lever_mm <= 10_000.0,
        &["robust", "lever_mm"],
        "a length in (0, 10000] mm",
        r.lever_mm,
        fail,
    )
}

/// The `[rig_error]` section ([`crate::sources::rig_error::check`]), its problem located at
/// its key.
fn check_rig_error(
    f: &ScenarioFile,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    crate::sources::rig_error::check(&f.rig_error, &f.rig.stereo_rig())
        .map_err(|p| fail(&["rig_error", p.key], p.message))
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

/// Every range and cross-key check; the methods by name.
pub(super) fn check(
    f: &ScenarioFile,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<Vec<MethodRun>, ScenarioError> {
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
    let r = &f.robot;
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
    for (key, value, max) in [
        ("encoder_sigma_deg", r.encoder_sigma_deg, 1.0),
        ("joint_offset_sigma_deg", r.joint_offset_sigma_deg, 1.0),
        ("dh_length_sigma_mm", r.dh_length_sigma_mm, 5.0),
        ("dh_angle_sigma_deg", r.dh_angle_sigma_deg, 1.0),
        (
            "reported_rotation_sigma_deg",
            r.reported_rotation_sigma_deg,
            1.0,
        ),
        (
            "reported_translation_sigma_mm",
            r.reported_translation_sigma_mm,
            5.0,
        ),
    ] {
        expect(
            (0.0..=max).contains(&value),
            &["robot", key],
            &format!("a sigma from 0 to {max}"),
            value,
            fail,
        )?;
    }
    let g = &f.rig;
    for (key, value) in [
        ("focal_px", g.focal_px),
        ("baseline_mm", g.baseline_mm),
        ("left_cx_px", g.left_cx_px),
        ("right_cx_px", g.right_cx_px),
        ("cy_px", g.cy_px),
    ] {
        expect(
            value > 0.0 && value.is_finite(),
            &["rig", key],
            "a positive number",
            value,
            fail,
        )?;
    }
    for (key, value) in [("width_px", g.width_px), ("height_px", g.height_px)] {
        expect(
            (16..=8192).contains(&value),
            &["rig", key],
            "an image size from 16 to 8192 pixels",
            value,
            fail,
        )?;
    }
    expect(
        finite3(&g.position_mm),
        &["rig", "position_mm"],
        "three finite millimetre values",
        format!("{:?}", g.position_mm),
        fail,
    )?;
    let view: Vec<f64> = (0..3)
        .map(|i| g.looks_at_mm[i] - g.position_mm[i])
        .collect();
    let horizontal = view[0].hypot(view[1]);
    expect(
        finite3(&g.looks_at_mm) && horizontal > 1e-3 * view[2].abs().max(1.0),
        &["rig", "looks_at_mm"],
        "a point away from the camera and not straight above or below it",
        format!("{:?}", g.looks_at_mm),
        fail,
    )?;
    let b = &f.board;
    expect(
        (3..=100).contains(&b.cols),
        &["board", "cols"],
        "3 to 100 dots per row",
        b.cols,
        fail,
    )?;
    expect(
        (3..=100).contains(&b.rows),
        &["board", "rows"],
        "3 to 100 rows",
        b.rows,
        fail,
    )?;
    expect(
        b.pitch_mm > 0.0 && b.pitch_mm < 1000.0,
        &["board", "pitch_mm"],
        "a pitch in (0, 1000) mm",
        b.pitch_mm,
        fail,
    )?;
    expect(
        b.dot_radius_mm > 0.0 && b.dot_radius_mm < 0.35 * b.pitch_mm,
        &["board", "dot_radius_mm"],
        &format!(
            "a radius in (0, {:.2}) mm (0.35 x pitch)",
            0.35 * b.pitch_mm
        ),
        b.dot_radius_mm,
        fail,
    )?;
    expect(
        b.marker_radius_mm > 1.2 * b.dot_radius_mm && b.marker_radius_mm < 0.45 * b.pitch_mm,
        &["board", "marker_radius_mm"],
        &format!(
            "a radius in ({:.2}, {:.2}) mm (over 1.2 x the dot radius, under 0.45 x pitch)",
            1.2 * b.dot_radius_mm,
            0.45 * b.pitch_mm
        ),
        b.marker_radius_mm,
        fail,
    )?;
    for (key, v) in [
        ("mount_mm", &b.mount_mm),
        ("mount_rpy_deg", &b.mount_rpy_deg),
    ] {
        expect(
            finite3(v),
            &["board", key],
            "three finite numbers",
            format!("{v:?}"),
            fail,
        )?;
    }
    let p = &f.protocol;
    expect(
        finite3(&p.home_in_camera_mm) && p.home_in_camera_mm[2] > 100.0,
        &["protocol", "home_in_camera_mm"],
        "a point in front of the camera (z over 100 mm)",
        format!("{:?}", p.home_in_camera_mm),
        fail,
    )?;
    expect(
        p.seed_translation_mm > 1.0 && p.seed_translation_mm <= 500.0,
        &["protocol", "seed_translation_mm"],
        "a translation in (1, 500] mm",
        p.seed_translation_mm,
        fail,
    )?;
    expect(
        p.seed_rotation_deg > 1.0 && p.seed_rotation_deg <= 90.0,
        &["protocol", "seed_rotation_deg"],
        "an angle in (1, 90] degrees",
        p.seed_rotation_deg,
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
        p.spread_min_angle_deg > 0.0 && p.spread_min_angle_deg <= p.spread_max_angle_deg,
        &["protocol", "spread_min_angle_deg"],
        "a positive angle no larger than spread_max_angle_deg",
        p.spread_min_angle_deg,
        fail,
    )?;
    expect(
        p.spread_max_angle_deg <= 90.0,
        &["protocol", "spread_max_angle_deg"],
        "an angle up to 90 degrees",
        p.spread_max_angle_deg,
        fail,
    )?;
    expect(
        (0.0..=500.0).contains(&p.spread_shift_mm),
        &["protocol", "spread_shift_mm"],
        "a shift from 0 to 500 mm",
        p.spread_shift_mm,
        fail,
    )?;
    expect(
        p.spread_axis_cone_deg > 0.0 && p.spread_axis_cone_deg <= 180.0,
        &["protocol", "spread_axis_cone_deg"],
        "an angle in (0, 180] degrees",
        p.spread_axis_cone_deg,
        fail,
    )?;
    crate::sources::image_noise::check(&f.image_noise)
        .map_err(|p| fail(&["image_noise", p.key], p.message))?;
    if let Some(s) = f.analytic.pixel_sigma_px {
        expect(
            s > 0.0 && s <= 20.0,
            &["analytic", "pixel_sigma_px"],
            "a sigma in (0, 20] pixels",
            s,
            fail,
        )?;
    }
    let e = &f.evaluation;
    expect(
        e.groups <= 100,
        &["evaluation", "groups"],
        "0 to 100 test stations",
        e.groups,
        fail,
    )?;
    expect(
        (0.0..=500.0).contains(&e.shift_mm),
        &["evaluation", "shift_mm"],
        "a shift from 0 to 500 mm",
        e.shift_mm,
        fail,
    )?;
    expect(
        e.rotation_deg > 0.0 && e.rotation_deg <= 90.0,
        &["evaluation", "rotation_deg"],
        "an angle in (0, 90] degrees",
        e.rotation_deg,
        fail,
    )?;
    for (path, value, max, expected) in [
        (
            ["rig", "placement_sigma_mm"],
            f.rig.placement_sigma_mm,
            100.0,
            "0 to 100 mm",
        ),
        (
            ["rig", "placement_sigma_deg"],
            f.rig.placement_sigma_deg,
            10.0,
            "0 to 10 degrees",
        ),
        (
            ["board", "mount_sigma_mm"],
            f.board.mount_sigma_mm,
            100.0,
            "0 to 100 mm",
        ),
        (
            ["board", "mount_sigma_deg"],
            f.board.mount_sigma_deg,
            10.0,
            "0 to 10 degrees",
        ),
    ] {
        expect(
            (0.0..=max).contains(&value),
            &path,
            &format!("a per-trial sigma from {expected}"),
            value,
            fail,
        )?;
    }
    check_outliers(f, fail)?;
    check_rig_error(f, fail)?;
    check_dynamics_and_workcell(f, fail)?;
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
        let checked = limits.checked().map_err(|unknown| {
            let mut path = vec!["thresholds", name.as_str()];
            path.extend(unknown.path.iter().map(String::as_str));
            fail(&path, unknown.message)
        })?;
        for (metric, limit) in checked {
            for (statistic, value) in limit {
                expect(
                    value >= 0.0 && value.is_finite(),
                    &["thresholds", name, metric.name(), statistic.name()],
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
    Ok(methods)
}
