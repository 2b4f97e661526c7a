//! `handeye init`: a project a new user can run at once, a scenario with their method next to
//! a built-in one, and a working Python method to turn into theirs.

use std::path::Path;

use anyhow::{Context, Result, bail};

use crate::console::outln;
use crate::output::write_file;

/// The scenario: the reference set-up on the analytic observer, `park-martin` and the stub.
const SCENARIO: &str = r#"# A scenario made by `handeye init`: your method next to a built-in one on the seed paper's
# reference set-up (a KUKA KR 6 R900, the 11 x 8 dot board, a 150 mm stereo rig). Every key is
# documented in handeye's scenarios/README.md. Run it with `handeye run scenario.toml`.
name = "my-project"
description = "my-method (my_method.py) next to park-martin on the reference set-up."
seed = 1
trials = 20
observer = "analytic"
methods = ["park-martin", "my-method"]

[analytic]
# Gaussian image noise of the analytic observer, pixels (1 sigma per coordinate).
pixel_sigma_px = 0.1

[[external]]
name = "my-method"
# Run in this file's folder: one JSON request per line on stdin, one answer per line on stdout
# (handeye's docs/external.md).
command = ["python3", "my_method.py"]
timeout_s = 20

# The run fails (exit 1) when a threshold does not hold: CI can gate on your method.
[thresholds.my-method]
base_cam_rot_deg = { median = 0.2 }
base_cam_trans_mm = { median = 3.0 }
"#;

/// The stub's header, above the working example method it copies.
const STUB_HEADER: &str = "# Made by `handeye init`: a working external method to start from (Park & Martin, the\n\
# same as handeye's `park-martin`). Replace `calibrate(request)` with your method; keep `main()`\n\
# as it is (one answer per request on stdout, flushed, with the request's trial).\n";

/// The working example the stub copies.
const EXAMPLE: &str = include_str!("../../examples/external/minimal.py");

/// Writes `dir/scenario.toml` and `dir/my_method.py`; existing files are an error unless `force`.
pub fn init(dir: &Path, force: bool) -> Result<()> {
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
    write_file(&scenario, SCENARIO)?;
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
