//! `handeye doctor`: consistent data and named mistakes.

use crate::{fixture, handeye, scratch};

/// `doctor` calls good data consistent (exit 0) and names camera translations written in
/// millimetres (exit 1).
#[test]
fn doctor_names_millimetres() {
    let good = handeye(&["doctor", "--poses", &fixture("e2h_n20_s1002.csv")]);
    let stdout = String::from_utf8_lossy(&good.stdout);
    assert_eq!(good.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("the data is consistent"), "{stdout}");
    // The verdict states its threshold, in millimetres.
    assert!(
        stdout.contains("the data's own scatter explains up to") && stdout.contains(" mm (5 x"),
        "{stdout}"
    );
    let text = std::fs::read_to_string(fixture("e2h_n20_s1002.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let scale: Vec<bool> = header
        .iter()
        .map(|h| {
            [
                "cam_target_meas_px",
                "cam_target_meas_py",
                "cam_target_meas_pz",
            ]
            .contains(h)
        })
        .collect();
    let mut out = vec![header.join(",")];
    for line in lines {
        let cells: Vec<String> = line
            .split(',')
            .zip(&scale)
            .map(|(c, s)| {
                if *s {
                    (c.parse::<f64>().unwrap() * 1000.0).to_string()
                } else {
                    c.to_string()
                }
            })
            .collect();
        out.push(cells.join(","));
    }
    let bad = scratch("camera-mm.csv");
    std::fs::write(&bad, out.join("\n")).unwrap();
    let result = handeye(&["doctor", "--poses", bad.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert_eq!(result.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("camera translations are in millimetres"),
        "{stdout}"
    );
}
