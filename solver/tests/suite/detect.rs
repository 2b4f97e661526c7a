//! The dot detector on images drawn here on the CPU (no renderer): identification at any spin
//! and tilt, 8- and 16-bit input, and garbage that must give typed errors.

use handeye_solver::detect::{DetectError, DetectorOptions, DotGrid, GrayImage, detect_board};
use handeye_solver::target::{Chessboard, Target};
use handeye_solver::{Pose, StereoRig};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A small camera for fast drawing: 640 x 480 px, f = 700 px.
fn camera() -> StereoRig {
    StereoRig {
        focal_px: 700.0,
        left_cx_px: 320.0,
        right_cx_px: 310.0,
        cy_px: 240.0,
        baseline_m: 0.15,
        width_px: 640,
        height_px: 480,
    }
}

/// Coverage (0-1) of the board's dots in each pixel of the left camera, `k x k` rays per pixel;
/// `dot` says whether a board point (metres) is inside a dot. Off the plate: `background`.
fn draw(
    cam_from_target: &Pose,
    half_extent_m: (f64, f64),
    k: usize,
    background: f64,
    dot: impl Fn(f64, f64) -> bool,
) -> Vec<f64> {
    let rig = camera();
    let target_from_cam = cam_from_target.inverse();
    let o = cam_from_target.translation.vector;
    let n: Vector3<f64> = cam_from_target.rotation * Vector3::z();
    let (w, h) = (rig.width_px as usize, rig.height_px as usize);
    let mut out = vec![background; w * h];
    for v in 0..h {
        for u in 0..w {
            let mut sum = 0.0;
            for i in 0..k {
                for j in 0..k {
                    let su = u as f64 + (i as f64 + 0.5) / k as f64 - 0.5;
                    let sv = v as f64 + (j as f64 + 0.5) / k as f64 - 0.5;
                    let dir = Vector3::new(
                        (su - rig.left_cx_px) / rig.focal_px,
                        (sv - rig.cy_px) / rig.focal_px,
                        1.0,
                    );
                    let t = o.dot(&n) / dir.dot(&n);
                    let q = target_from_cam * Point3::from(dir * t);
                    sum +=
                        if !(t > 0.0) || q.x.abs() > half_extent_m.0 || q.y.abs() > half_extent_m.1
                        {
                            background
                        } else if dot(q.x, q.y) {
                            0.1
                        } else {
                            0.9
                        };
                }
            }
            out[v * w + u] = sum / (k * k) as f64;
        }
    }
    out
}

/// Whether board point (x, y) lies inside a dot of `grid`.
fn in_grid_dot(grid: &DotGrid, x: f64, y: f64) -> bool {
    let model = grid.model();
    let col = (x / grid.pitch_m + 0.5 * (grid.cols as f64 - 1.0)).round();
    let row = (y / grid.pitch_m + 0.5 * (grid.rows as f64 - 1.0)).round();
    if col < 0.0 || row < 0.0 || col >= grid.cols as f64 || row >= grid.rows as f64 {
        return false;
    }
    let id = row as usize * grid.cols + col as usize;
    let c = model.points[id];
    (x - c.x).hypot(y - c.y) < grid.radius_m(id)
}

fn facing(t: [f64; 3], tilt_rad: f64, tilt_axis_rad: f64, spin_rad: f64) -> Pose {
    let axis =
        nalgebra::Unit::new_normalize(Vector3::new(tilt_axis_rad.cos(), tilt_axis_rad.sin(), 0.0));
    Pose::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_axis_angle(&axis, tilt_rad)
            * UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, spin_rad),
    )
}

fn quantise(values: &[f64], full_scale: f64) -> Vec<u16> {
    values
        .iter()
        .map(|v| (v * full_scale).round().clamp(0.0, full_scale) as u16)
        .collect()
}

fn image8(values: &[f64]) -> GrayImage {
    let samples: Vec<u8> = quantise(values, 255.0).iter().map(|&v| v as u8).collect();
    GrayImage::new(640, 480, &samples, 255.0).unwrap()
}

/// At any spin (the marker L may point anywhere) and tilts to 55 deg, 8- and 16-bit, every
/// visible dot is identified with its id within 0.02 px of the projection of its centre.
#[test]
fn drawn_boards_are_identified_at_any_spin_and_tilt() {
    let grid = DotGrid::reference();
    let model = grid.model();
    let rig = camera();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for case in 0..6 {
        let pose = facing(
            [
                rng.random_range(-0.03..0.03),
                rng.random_range(-0.02..0.02),
                0.75,
            ],
            rng.random_range(0.0..55f64).to_radians(),
            rng.random_range(0.0..std::f64::consts::TAU),
            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
        );
        let values = draw(&pose, (0.18, 0.135), 6, 0.3, |x, y| {
            in_grid_dot(&grid, x, y)
        });
        let sixteen = case % 2 == 1;
        let image = if sixteen {
            GrayImage::new(640, 480, &quantise(&values, 65535.0), 65535.0).unwrap()
        } else {
            image8(&values)
        };
        let found = detect_board(&image, &Target::Dots(grid), &DetectorOptions::default()).unwrap();
        let mut worst: f64 = 0.0;
        for dot in &found.points {
            let truth = rig.project(&(pose * model.points[dot.id])).unwrap().left;
            worst = worst.max((dot.pixel - truth).norm());
        }
        let expected = model
            .points
            .iter()
            .filter(|p| {
                let px = rig.project(&(pose * *p)).unwrap().left;
                px.x > 12.0 && px.y > 12.0 && px.x < 628.0 && px.y < 468.0
            })
            .count();
        assert!(
            found.points.len() + 2 >= expected,
            "case {case}: {} of {expected} dots",
            found.points.len()
        );
        // 6 x 6 rays per pixel leave ~0.01 px of drawing error.
        assert!(worst < 0.02, "case {case} ({sixteen}): worst {worst} px");
    }
}

/// A chessboard at any spin (a half turn included) and tilts to 50 deg, in both of the board's
/// parities (9 x 6 and 6 x 9 inner corners), its transposed labels and mirrored grids resolved:
/// every corner identified with its own id, within 0.1 px of the projection of its corner (a
/// corner of the wrong id would be a square, 25 px, off; these sharp drawings, unblurred, are
/// harder for the saddle fit than a lens's images).
#[test]
fn drawn_chessboards_are_identified_at_any_spin_and_tilt() {
    let rig = camera();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for case in 0..8 {
        let (cols, rows) = if case % 2 == 0 { (9, 6) } else { (6, 9) };
        let board = Chessboard {
            cols,
            rows,
            square_m: 0.025,
        };
        let target = Target::Chessboard(board);
        let (hx, hy) = board.half_extents_m();
        // A quarter turn per case and a little more, so every orientation is drawn.
        let spin = case as f64 * std::f64::consts::FRAC_PI_2 + rng.random_range(-0.3..0.3);
        let pose = facing(
            [
                rng.random_range(-0.02..0.02),
                rng.random_range(-0.02..0.02),
                0.7,
            ],
            rng.random_range(0.0..50f64).to_radians(),
            rng.random_range(0.0..std::f64::consts::TAU),
            spin,
        );
        let values = draw(&pose, (hx + 0.02, hy + 0.02), 6, 0.3, |x, y| {
            board
                .square_at(x, y)
                .is_some_and(|(i, j)| Chessboard::is_black(i, j))
        });
        let found = detect_board(&image8(&values), &target, &DetectorOptions::default()).unwrap();
        let model = target.model();
        assert_eq!(found.points.len(), cols * rows, "case {case}");
        for corner in &found.points {
            let truth = rig.project(&(pose * model.points[corner.id])).unwrap().left;
            let e = (corner.pixel - truth).norm();
            assert!(e < 0.1, "case {case}: corner {} {e} px off", corner.id);
        }
    }
}

fn assert_no_board(image: &GrayImage, what: &str) -> DetectError {
    let grid = DotGrid::reference();
    match detect_board(image, &Target::Dots(grid), &DetectorOptions::default()) {
        Ok(found) => panic!("{what}: found a board of {} dots", found.points.len()),
        Err(e) => {
            println!("{what}: {e}");
            e
        }
    }
}

/// Blank images, noise, other patterns and a board without its markers give typed errors.
#[test]
fn garbage_images_give_typed_errors() {
    let blank = GrayImage::new(640, 480, &vec![128u8; 640 * 480], 255.0).unwrap();
    assert!(matches!(
        assert_no_board(&blank, "blank"),
        DetectError::Blank { .. }
    ));
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let noise: Vec<u8> = (0..640 * 480).map(|_| rng.random()).collect();
    let noise = GrayImage::new(640, 480, &noise, 255.0).unwrap();
    assert_no_board(&noise, "uniform noise");
    let pose = facing([0.0, 0.0, 0.75], 0.3, 0.4, 0.2);
    // A checkerboard of 30 mm squares.
    let checker = draw(&pose, (0.18, 0.135), 2, 0.3, |x, y| {
        ((x / 0.03).floor() + (y / 0.03).floor()) as i64 % 2 == 0
    });
    assert_no_board(&image8(&checker), "checkerboard");
    // Dots all of one size: no orientation cue.
    let plain = DotGrid {
        marker_radius_m: DotGrid::reference().dot_radius_m,
        ..DotGrid::reference()
    };
    let dots = draw(&pose, (0.18, 0.135), 2, 0.3, |x, y| {
        in_grid_dot(&plain, x, y)
    });
    assert!(matches!(
        assert_no_board(&image8(&dots), "dots without markers"),
        DetectError::NoMarkers { .. }
    ));
    // The board with its marker corner out of the image.
    let shifted = facing([-0.33, 0.0, 0.75], 0.0, 0.0, 0.0);
    let cut = draw(&shifted, (0.18, 0.135), 2, 0.3, |x, y| {
        in_grid_dot(&DotGrid::reference(), x, y)
    });
    assert!(matches!(
        assert_no_board(&image8(&cut), "marker corner out of view"),
        DetectError::NoMarkers { .. }
    ));
    // Buffers that do not fit their size, and layouts that cannot work.
    assert!(matches!(
        GrayImage::new(640, 480, &[0u8; 100], 255.0),
        Err(DetectError::ImageSize { .. })
    ));
    let bad = DotGrid {
        marker_radius_m: 0.02,
        ..DotGrid::reference()
    };
    assert!(matches!(
        detect_board(&blank, &Target::Dots(bad), &DetectorOptions::default()),
        Err(DetectError::InvalidTarget(_))
    ));
}
