//! Checking a scenario's cell: `[rig]` (the told rig), `[board]` (the pattern) and
//! `[workcell]`, and where the set-up puts the rig and the board; each failure names the key and
//! what was expected.

use std::path::Path;

use handeye_sim::physics::collision::BUILT_IN_BODIES;
use handeye_solver::Rig;

use crate::keys::check_keys;

use super::rules::{at, expect, finite3};
use super::*;

/// `[rig]`: its keys' ranges, then the rig the methods are told (camera files relative to
/// `dir`).
pub(super) fn check_rig(
    g: &RigSection,
    dir: &Path,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<Rig, ScenarioError> {
    check_keys(rig::RIG_KEYS, g).map_err(at(&["rig"], fail))?;
    g.told_rig(dir).map_err(|p| {
        let mut key = vec!["rig"];
        key.extend(p.key);
        fail(&key, p.message)
    })
}

/// `[board]`'s pattern: the keys' ranges, a dot board's radii against its pitch, a
/// chessboard's inner-corner counts of different parity, a ChArUco board's marker inside its
/// square and codes for all its markers.
pub(super) fn check_board(
    b: &cell::BoardSection,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    check_keys(cell::BOARD_KEYS, b).map_err(at(&["board"], fail))?;
    match b.kind {
        cell::BoardKind::Dots => {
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
                b.marker_radius_mm > 1.2 * b.dot_radius_mm
                    && b.marker_radius_mm < 0.45 * b.pitch_mm,
                &["board", "marker_radius_mm"],
                &format!(
                    "a radius in ({:.2}, {:.2}) mm (over 1.2 x the dot radius, under 0.45 x pitch)",
                    1.2 * b.dot_radius_mm,
                    0.45 * b.pitch_mm
                ),
                b.marker_radius_mm,
                fail,
            )?;
        }
        _ if !b.correct_perspective => expect(
            false,
            &["board", "correct_perspective"],
            "true: only a dot board's centres have a perspective correction (a corner's image \
             is the image of the corner)",
            false,
            fail,
        )?,
        cell::BoardKind::Charuco => {
            expect(
                b.marker_mm < b.square_mm,
                &["board", "marker_mm"],
                &format!("a marker side under the square, {} mm", b.square_mm),
                b.marker_mm,
                fail,
            )?;
            let markers = b.squares_x * b.squares_y / 2;
            let codes = b.dictionary.codes().len();
            expect(
                codes >= markers,
                &["board", "dictionary"],
                &format!(
                    "a dictionary of at least {markers} codes (one per white square of {} x {})",
                    b.squares_x, b.squares_y
                ),
                format!("{} ({codes} codes)", b.dictionary.name()),
                fail,
            )?;
        }
        cell::BoardKind::Chessboard => expect(
            !(b.cols + b.rows).is_multiple_of(2),
            &["board", "rows"],
            &format!(
                "a count of the other parity from cols = {} (one of a chessboard's inner-corner \
                 counts even and the other odd, else a half turn of the board looks the same)",
                b.cols
            ),
            b.rows,
            fail,
        )?,
    }
    Ok(())
}

/// `[rig]`, `[board]` and `[workcell]`: the keys' ranges, the rig's view, the board's radii
/// against its pitch, the boxes.
pub(super) fn check_cell(
    f: &ScenarioFile,
    dir: &Path,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<Rig, ScenarioError> {
    let rig = check_rig(&f.rig, dir, fail)?;
    let b = &f.board;
    check_board(b, fail)?;
    check_placement(f, fail)?;
    let Some(w) = &f.workcell else {
        return Ok(rig);
    };
    check_keys(cell::WORKCELL_KEYS, w).map_err(at(&["workcell"], fail))?;
    for (k, b) in w.boxes.iter().enumerate() {
        let k = k.to_string();
        let located = |key: &str, ok: bool, expected: &str, got: String| {
            expect(ok, &["workcell", "boxes", &k, key], expected, got, fail)
        };
        located(
            "name",
            !b.name.trim().is_empty() && !BUILT_IN_BODIES.contains(&b.name.as_str()),
            &format!(
                "a name for messages, not one of the cell's own bodies ({})",
                BUILT_IN_BODIES.join(", ")
            ),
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
    Ok(rig)
}

/// Where the rig and the board are, for the file's set-up: eye-to-hand the rig stands in the
/// cell (`[rig]` `position_mm`, `looks_at_mm`) and the board is on the flange (`[board]`
/// `mount_mm`, `mount_rpy_deg`); eye-in-hand the rig is on the flange (`[rig]` `mount_mm`,
/// `mount_rpy_deg`) and the board in the cell (`[board]` `position_mm`, `rpy_deg`). A key of
/// the other set-up is an error naming the set-up (the per-trial sigmas too: eye-in-hand the
/// rig has `mount_sigma_*`, the board `placement_sigma_*`).
fn check_placement(
    f: &ScenarioFile,
    fail: &dyn Fn(&[&str], String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    let (g, b) = (&f.rig, &f.board);
    // The set-up's own points (the direction `looks_at_mm` is checked below), and whether the
    // file gives the other set-up's.
    type Points<'a> = Vec<(&'a str, &'a str, [f64; 3], &'a str)>;
    let (ours, theirs): (Points<'_>, [(&str, &str, bool); 8]) = match f.setup {
        SetUp::EyeToHand => (
            vec![
                (
                    "rig",
                    "position_mm",
                    g.position_mm(),
                    "three finite millimetre values",
                ),
                ("board", "mount_mm", b.mount_mm(), "three finite numbers"),
                (
                    "board",
                    "mount_rpy_deg",
                    b.mount_rpy_deg(),
                    "three finite numbers",
                ),
            ],
            [
                ("rig", "mount_mm", g.mount_mm.is_some()),
                ("rig", "mount_rpy_deg", g.mount_rpy_deg.is_some()),
                ("rig", "mount_sigma_mm", g.mount_sigma_mm.is_some()),
                ("rig", "mount_sigma_deg", g.mount_sigma_deg.is_some()),
                ("board", "position_mm", b.position_mm.is_some()),
                ("board", "rpy_deg", b.rpy_deg.is_some()),
                (
                    "board",
                    "placement_sigma_mm",
                    b.placement_sigma_mm.is_some(),
                ),
                (
                    "board",
                    "placement_sigma_deg",
                    b.placement_sigma_deg.is_some(),
                ),
            ],
        ),
        SetUp::EyeInHand => (
            vec![
                (
                    "rig",
                    "mount_mm",
                    g.mount_mm(),
                    "three finite millimetre values",
                ),
                (
                    "rig",
                    "mount_rpy_deg",
                    g.mount_rpy_deg(),
                    "three finite angles in degrees",
                ),
                (
                    "board",
                    "position_mm",
                    b.position_mm(),
                    "three finite millimetre values",
                ),
                (
                    "board",
                    "rpy_deg",
                    b.rpy_deg(),
                    "three finite angles in degrees",
                ),
            ],
            [
                ("rig", "position_mm", g.position_mm.is_some()),
                ("rig", "looks_at_mm", g.looks_at_mm.is_some()),
                ("rig", "placement_sigma_mm", g.placement_sigma_mm.is_some()),
                (
                    "rig",
                    "placement_sigma_deg",
                    g.placement_sigma_deg.is_some(),
                ),
                ("board", "mount_mm", b.mount_mm.is_some()),
                ("board", "mount_rpy_deg", b.mount_rpy_deg.is_some()),
                ("board", "mount_sigma_mm", b.mount_sigma_mm.is_some()),
                ("board", "mount_sigma_deg", b.mount_sigma_deg.is_some()),
            ],
        ),
    };
    let where_they_are = match f.setup {
        SetUp::EyeToHand => {
            "the rig stands in the cell (rig.position_mm, rig.looks_at_mm) and the board is on \
             the flange (board.mount_mm, board.mount_rpy_deg)"
        }
        SetUp::EyeInHand => {
            "the rig is on the flange (rig.mount_mm, rig.mount_rpy_deg) and the board stands \
             in the cell (board.position_mm, board.rpy_deg)"
        }
    };
    for (section, key, given) in theirs {
        if given {
            return Err(fail(
                &[section, key],
                format!(
                    "{section}.{key} belongs to the other set-up: in this {} scenario (setup = \
                     \"{}\") {where_they_are}",
                    f.setup, f.setup
                ),
            ));
        }
    }
    for (section, key, value, expected) in ours {
        expect(
            finite3(&value),
            &[section, key],
            expected,
            format!("{value:?}"),
            fail,
        )?;
    }
    match f.setup {
        SetUp::EyeToHand => {
            let (position, looks_at) = (g.position_mm(), g.looks_at_mm());
            let view: Vec<f64> = (0..3).map(|i| looks_at[i] - position[i]).collect();
            let horizontal = view[0].hypot(view[1]);
            expect(
                finite3(&looks_at) && horizontal > 1e-3 * view[2].abs().max(1.0),
                &["rig", "looks_at_mm"],
                "a point away from the camera and not straight above or below it",
                format!("{looks_at:?}"),
                fail,
            )
        }
        SetUp::EyeInHand => Ok(()),
    }
}
