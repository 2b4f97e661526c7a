//! The key tables of `scenarios/README.md`, made from the key definitions; each stands there
//! between `<!-- keys: NAME -->` and `<!-- /keys -->`, and a test holds them current (with
//! `HANDEYE_BLESS_KEYS=1` it writes them).

use crate::keys::key_table;
use crate::sources::{
    dynamics, image_noise, outliers, pixel_noise, rig_error, robot_noise, setup_variation,
};

use super::{cell, protocol, rig};

/// Every key table as Markdown (key, unit, range, default, meaning), with the name of its
/// README marker, in the README's order.
pub fn key_tables() -> Vec<(&'static str, String)> {
    vec![
        ("robot_noise", key_table(robot_noise::KEYS)),
        ("dynamics", key_table(dynamics::KEYS) + dynamics::ARRAY_ROWS),
        ("workcell", key_table(cell::WORKCELL_KEYS) + cell::BOXES_ROW),
        ("rig", key_table(rig::RIG_KEYS) + rig::RIG_POINT_ROWS),
        ("rig_variation", key_table(setup_variation::RIG_KEYS)),
        ("rig_error", key_table(rig_error::KEYS)),
        (
            "board",
            key_table(cell::BOARD_KEYS) + cell::BOARD_OTHER_ROWS,
        ),
        ("board_variation", key_table(setup_variation::BOARD_KEYS)),
        (
            "protocol",
            key_table(protocol::PROTOCOL_KEYS) + protocol::PROTOCOL_OTHER_ROWS,
        ),
        (
            "image_noise",
            key_table(image_noise::KEYS) + image_noise::BIT_DEPTH_ROW,
        ),
        ("analytic", pixel_noise::key_table()),
        (
            "evaluation",
            key_table(protocol::EVALUATION_KEYS) + protocol::EVALUATION_OTHER_ROWS,
        ),
        (
            "outliers",
            key_table(outliers::KEYS) + outliers::PIXEL_T_DOF_ROW,
        ),
        ("robust", key_table(protocol::ROBUST_KEYS)),
    ]
}

#[cfg(test)]
/// The committed tables are the generated ones (or, with `HANDEYE_BLESS_KEYS=1`, become them).
#[test]
fn the_readme_key_tables_are_generated_from_the_key_definitions() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
    let mut text = std::fs::read_to_string(&path).expect("scenarios/README.md");
    let mut stale = Vec::new();
    for (section, table) in key_tables() {
        let (open, close) = (format!("<!-- keys: {section} -->\n"), "<!-- /keys -->");
        let start = text.find(&open).expect("the section's key-table marker") + open.len();
        let end = start + text[start..].find(close).expect("the marker's end");
        if text[start..end] != table {
            stale.push(section);
            text.replace_range(start..end, &table);
        }
    }
    if std::env::var_os("HANDEYE_BLESS_KEYS").is_some() {
        std::fs::write(&path, text).expect("README written");
    } else {
        assert!(
            stale.is_empty(),
            "scenarios/README.md's key tables of {stale:?} are stale: run \
             `HANDEYE_BLESS_KEYS=1 cargo test -p handeye-scenarios --lib key_tables`"
        );
    }
}
