//! ChArUco boards against OpenCV 5.1 (`fixtures/opencv-charuco`, drawn by
//! `cv2.aruco.CharucoBoard.generateImage` in `peers/make_charuco_fixtures.py`): handeye's layout
//! inks every pixel as OpenCV does, and its detector finds OpenCV's own boards with OpenCV's
//! corner ids.

use std::path::{Path, PathBuf};

use handeye_solver::detect::io::read_png;
use handeye_solver::detect::{DetectorOptions, GrayImage, detect_board};
use handeye_solver::target::{Charuco, MarkerDictionary, Target};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/opencv-charuco")
}

/// Each fixture board (in pixels as the metre: one pixel = 1 m) and its image.
fn boards() -> Vec<(Charuco, GrayImage, String)> {
    let listed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixtures().join("boards.json")).unwrap())
            .unwrap();
    listed["boards"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            let board = Charuco {
                squares_x: b["squares_x"].as_u64().unwrap() as usize,
                squares_y: b["squares_y"].as_u64().unwrap() as usize,
                square_m: b["square_px"].as_f64().unwrap(),
                marker_m: b["marker_px"].as_f64().unwrap(),
                dictionary: MarkerDictionary::named(b["dictionary"].as_str().unwrap()).unwrap(),
            };
            let name = b["image"].as_str().unwrap().to_owned();
            (board, read_png(&fixtures().join(&name)).unwrap(), name)
        })
        .collect()
}

#[test]
fn charuco_boards_are_drawn_as_opencv_draws_them() {
    for (board, image, name) in boards() {
        assert!(board.validate().is_ok(), "{name}");
        let (w, h) = (image.width(), image.height());
        assert_eq!(
            (w, h),
            (
                board.squares_x * board.square_m as usize,
                board.squares_y * board.square_m as usize
            ),
            "{name}"
        );
        let (hx, hy) = board.half_extents_m();
        let mut wrong = 0;
        for v in 0..h {
            for u in 0..w {
                // Pixel (u, v) covers [u, u + 1) x [v, v + 1) of OpenCV's board frame; its
                // centre in the target frame (x = X - W / 2, y = H / 2 - Y).
                let (x, y) = (u as f64 + 0.5 - hx, hy - (v as f64 + 0.5));
                let opencv_black = image.data()[v * w + u] < 0.5;
                if board.inked(x, y) != opencv_black {
                    wrong += 1;
                }
            }
        }
        println!("{name}: {wrong} of {} pixels differ", w * h);
        assert_eq!(wrong, 0, "{name}");
    }
}

#[test]
fn opencvs_own_boards_are_detected_with_opencvs_ids() {
    for (board, image, name) in boards() {
        // The board drawn edge to edge: pad it with white so the outer squares have corners
        // to find (a printed board's plate).
        let pad = board.square_m as usize;
        let (w, h) = (image.width() + 2 * pad, image.height() + 2 * pad);
        let samples: Vec<f32> = (0..w * h)
            .map(|k| {
                let (u, v) = (k % w, k / w);
                let inside = (pad..w - pad).contains(&u) && (pad..h - pad).contains(&v);
                if inside {
                    image.data()[(v - pad) * image.width() + u - pad]
                } else {
                    1.0
                }
            })
            .collect();
        let padded = GrayImage::new(w, h, &samples, 1.0).unwrap();
        let found = detect_board(
            &padded,
            &Target::Charuco(board),
            &DetectorOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let count = board.inner_cols() * board.inner_rows();
        assert_eq!(found.points.len(), count, "{name}: every corner");
        for point in &found.points {
            // OpenCV's corner `id` at ((id % cols + 1) s, (id / cols + 1) s) of its frame,
            // the pixel convention's (0, 0) at the first pixel's centre.
            let cols = board.inner_cols();
            let expected = (
                ((point.id % cols + 1) as f64 * board.square_m + pad as f64) - 0.5,
                ((point.id / cols + 1) as f64 * board.square_m + pad as f64) - 0.5,
            );
            let off = (point.pixel.x - expected.0).hypot(point.pixel.y - expected.1);
            assert!(off < 0.2, "{name}: corner {} {off} px off", point.id);
        }
    }
}
