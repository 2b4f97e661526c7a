//! `handeye detect`: bad input exits 2 naming the file.

use crate::{handeye, scratch};

/// A truncated PNG, a missing file and a bad rig file each exit 2 naming the file.
#[test]
fn detect_rejects_unreadable_input_with_exit_code_2() {
    let png = scratch("ok.png");
    image::GrayImage::from_fn(64, 48, |x, _| image::Luma([(x * 4) as u8]))
        .save(&png)
        .unwrap();
    let bytes = std::fs::read(&png).unwrap();
    let cut = scratch("cut.png");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let rig = scratch("rig.json");
    std::fs::write(&rig, "{\"focal_px\": \"twelve hundred\"}").unwrap();
    let out = scratch("detection.json");
    let out = out.to_str().unwrap();
    let cases: [(Vec<&str>, &str); 4] = [
        (
            vec![cut.to_str().unwrap(), png.to_str().unwrap()],
            "cut.png",
        ),
        (
            vec!["no-such-left.png", png.to_str().unwrap()],
            "no-such-left.png",
        ),
        (
            vec![
                png.to_str().unwrap(),
                png.to_str().unwrap(),
                "--rig",
                rig.to_str().unwrap(),
            ],
            "rig.json",
        ),
        // A readable image of the wrong size for the reference rig.
        (
            vec![png.to_str().unwrap(), png.to_str().unwrap()],
            "does not match",
        ),
    ];
    for (args, needle) in cases {
        let mut all = vec!["detect"];
        all.extend(args);
        all.extend(["--out", out]);
        let output = handeye(&all);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{all:?}: {stderr}");
        assert!(stderr.contains(needle), "{all:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}
