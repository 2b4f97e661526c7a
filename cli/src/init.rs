//! `handeye init`: a project a new user can run at once, a scenario with their method next to
//! a built-in one, and a working Python method to turn into theirs.

use std::path::Path;

use anyhow::{Context, Result, bail};
use handeye_solver::SetUp;

use crate::console::outln;
use crate::output::write_file;

/// The scenario's head: the reference set-up on the analytic observer, `park-martin` and the
/// stub; `{setup_keys}` and `{rig}` are the set-up's and the camera count's keys.
const SCENARIO: &str = r#"# A scenario made by `handeye init`: your method next to a built-in one on the seed paper's
# reference set-up (a KUKA KR 6 R900, the 11 x 8 dot board, a 150 mm stereo rig{rig_words}). Every key
# is documented in handeye's scenarios/README.md. Run it with `handeye run scenario.toml`.
name = "my-project"
description = "my-method (my_method.py) next to park-martin on the reference set-up, {what}."
{setup_keys}seed = 1
trials = 20
observer = "analytic"
methods = ["park-martin", "my-method"]
{rig}
[analytic]
# Gaussian image noise of the analytic observer, pixels (1 sigma per coordinate).
pixel_sigma_px = 0.1

[[external]]
name = "my-method"
# Run in this file's folder: one JSON request per line on stdin, one answer per line on stdout
# (handeye's docs/external.md). `setups` and `cameras` say what it calibrates.
command = ["python3", "my_method.py"]
timeout_s = 20
setups = ["{setup}"]
cameras = [{cameras}]

# The run fails (exit 1) when a threshold does not hold: CI can gate on your method.
[thresholds.my-method]
{prefix}_rot_deg = { median = 0.2 }
{prefix}_trans_mm = { median = 3.0 }
"#;

/// The eye-in-hand keys: the rig on the flange, the board in the cell (as
/// `scenarios/ci/eye-in-hand.toml`).
const EYE_IN_HAND: &str = r#"# Eye-in-hand: the rig on the flange, the board fixed in the cell; the unknown is T_ee_cam.
setup = "eye-in-hand"
"#;

/// The eye-in-hand rig mount and board placement.
const EYE_IN_HAND_CELL: &str = r#"mount_mm = [-75.0, 0.0, 100.0]
mount_rpy_deg = [0.0, 0.0, 90.0]

[board]
position_mm = [500.0, 0.0, -200.0]

[protocol]
seed_rotation_deg = 8.0
"#;

/// The scenario for `setup` and `cameras` (1 or 2).
fn scenario_text(setup: SetUp, cameras: u32) -> String {
    let eye_in_hand = setup == SetUp::EyeInHand;
    let mut rig = String::new();
    if cameras == 1 || eye_in_hand {
        rig.push_str("\n[rig]\n");
        if cameras == 1 {
            rig.push_str("# One camera: the rig's left camera alone (its board poses by PnP).\ncameras = 1\n");
        }
        if eye_in_hand {
            rig.push_str(EYE_IN_HAND_CELL);
        }
    }
    let what = format!(
        "{}, {}",
        setup.name(),
        if cameras == 1 {
            "one camera"
        } else {
            "two cameras"
        }
    );
    SCENARIO
        .replace(
            "{rig_words}",
            if cameras == 1 {
                ", its left camera alone"
            } else {
                ""
            },
        )
        .replace("{what}", &what)
        .replace("{setup_keys}", if eye_in_hand { EYE_IN_HAND } else { "" })
        .replace("{rig}", &rig)
        .replace("{setup}", setup.name())
        .replace("{cameras}", &cameras.to_string())
        .replace("{prefix}", setup.error_prefixes()[0])
}

/// The stub's header, above the working example method it copies.
const STUB_HEADER: &str = "# Made by `handeye init`: a working external method to start from (Park & Martin, the\n\
# same as handeye's `park-martin`). Replace `calibrate(request)` with your method; keep `main()`\n\
# as it is (one answer per request on stdout, flushed, with the request's trial).\n";

/// The working example the stub copies.
const EXAMPLE: &str = include_str!("../../examples/external/minimal.py");

/// Writes `dir/scenario.toml` (for `setup` and `cameras`, 1 or 2) and `dir/my_method.py`;
/// existing files are an error unless `force`.
pub fn init(dir: &Path, force: bool, setup: SetUp, cameras: u32) -> Result<()> {
    if !(1..=2).contains(&cameras) {
        bail!("--cameras is 1 or 2, not {cameras}");
    }
    let scenario = dir.join("scenario.toml");
    let stub = dir.join("my_method.py");
    if !force {
        for path in [&scenario, &stub] {
            if path.exists() {
                bail!(
                    "{} exists; give another folder, or --force to overwrite it",
                    path.display()
                );
            }
        }
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    write_file(&scenario, scenario_text(setup, cameras))?;
    // The example's shebang stays the first line.
    let (shebang, rest) = EXAMPLE.split_once('\n').unwrap_or(("", EXAMPLE));
    write_file(&stub, format!("{shebang}\n{STUB_HEADER}{rest}"))?;
    outln!(
        "wrote {} and {}; run them with `handeye run {}`",
        scenario.display(),
        stub.display(),
        scenario.display()
    );
    Ok(())
}
