//! `handeye methods`: the registry a run uses, listed.

use crate::{assert_exit, handeye, repo};

/// Every built-in method with its set-ups (both), camera counts (both) and station set, and a
/// scenario's external method as external (its own set-ups and cameras: eye-to-hand, two).
#[test]
fn methods_lists_the_registry_of_a_run() {
    let r = handeye(&["methods"]);
    assert_exit(&r, 0);
    let stdout = String::from_utf8_lossy(&r.stdout);
    let rows: Vec<Vec<&str>> = stdout
        .lines()
        .skip(1)
        .take_while(|l| !l.is_empty())
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert_eq!(rows.len(), 13, "{stdout}");
    for row in &rows {
        assert_eq!(row[1], "built-in", "{row:?}");
        assert_eq!(row[2], "eye-to-hand,eye-in-hand", "{row:?}");
        assert_eq!(row[3], "1,2", "{row:?}");
        let seed = row[0].starts_with("xie-peng");
        assert_eq!(row[4], if seed { "seed" } else { "spread" }, "{row:?}");
    }
    let r = handeye(&[
        "methods",
        repo("scenarios/external/minimal.toml").to_str().unwrap(),
    ]);
    assert_exit(&r, 0);
    let stdout = String::from_utf8_lossy(&r.stdout);
    let minimal = stdout
        .lines()
        .find(|l| l.starts_with("minimal "))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        minimal.contains("external")
            && minimal.contains("minimal.py")
            && !minimal.contains("eye-in-hand")
            && minimal.split_whitespace().nth(3) == Some("2"),
        "{minimal}"
    );
}
