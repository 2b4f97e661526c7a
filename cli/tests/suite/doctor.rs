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

/// Eye-in-hand poses checked as eye-to-hand are named eye-in-hand data (exit 1), and are
/// consistent checked as eye-in-hand (exit 0); eye-to-hand poses checked as eye-in-hand are
/// named eye-to-hand data.
#[test]
fn doctor_tells_the_set_ups_apart() {
    let eye_in_hand = crate::repo("fixtures/opencv-eye-in-hand/eih_n20_r0.1_t0.5_s1.csv");
    let eye_in_hand = eye_in_hand.to_str().unwrap();
    let eye_to_hand = fixture("e2h_n20_s1002.csv");
    for (poses, setup, code, says) in [
        (
            eye_in_hand,
            "eye-to-hand",
            1,
            "these poses look like eye-in-hand data",
        ),
        (eye_in_hand, "eye-in-hand", 0, "the data is consistent"),
        (
            eye_to_hand.as_str(),
            "eye-in-hand",
            1,
            "these poses look like eye-to-hand data",
        ),
    ] {
        let out = handeye(&["doctor", "--poses", poses, "--setup", setup]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(code), "{setup}: {stdout}");
        assert!(stdout.contains(says), "{setup}: {stdout}");
    }
}

/// `doctor` states how precisely the data determine `T_base_cam` from their own scatter, with
/// the same model, seed and draws as `calibrate` (so the same 1-sigma as `calibrate --method
/// park-martin`), and judges it against `--target-mm` / `--target-deg`: exit 0 where the
/// 95 % bound is within, 1 where not.
#[test]
fn doctor_judges_the_precision_by_the_data_scatter() {
    let poses = fixture("e2h_n20_s1002.csv");
    let plain = handeye(&["doctor", "--poses", &poses]);
    let stdout = String::from_utf8_lossy(&plain.stdout).to_string();
    assert_eq!(plain.status.code(), Some(0), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("precision from the data's own scatter"))
        .unwrap_or_else(|| panic!("{stdout}"));
    let json = crate::json_of(&handeye(&[
        "calibrate",
        "--poses",
        &poses,
        "--method",
        "park-martin",
        "--output",
        "json",
    ]));
    let u = &json["results"][0]["uncertainty"];
    let [sigma_deg, sigma_mm, bound_mm] = [
        &u["sigma"]["base_cam_rot_deg"],
        &u["sigma"]["base_cam_trans_mm"],
        &u["bound_95"]["base_cam_trans_mm"],
    ]
    .map(|v| v.as_f64().unwrap());
    assert!(
        line.contains(&format!("1-sigma {sigma_deg:.4} deg / {sigma_mm:.3} mm")),
        "{line} against calibrate's {u}"
    );
    let loose = format!("{:.3}", 2.0 * bound_mm);
    let tight = format!("{:.3}", 0.5 * bound_mm);
    let ok = handeye(&["doctor", "--poses", &poses, "--target-mm", &loose]);
    let text = String::from_utf8_lossy(&ok.stdout);
    assert_eq!(ok.status.code(), Some(0), "{text}");
    assert!(text.contains("PRECISE ENOUGH"), "{text}");
    let short = handeye(&["doctor", "--poses", &poses, "--target-mm", &tight]);
    let text = String::from_utf8_lossy(&short.stdout);
    assert_eq!(short.status.code(), Some(1), "{text}");
    assert!(
        text.contains("NOT PRECISE ENOUGH") && text.contains("handeye plan"),
        "{text}"
    );
}
