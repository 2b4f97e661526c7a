#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! Detector speed: one 1280x960 8-bit image of the reference station 3 (board, arm links,
//! background, 1 DN read noise), rendered once, then detected; a whole stereo pair (both
//! detections, rectification check, triangulation, board pose); and the same station with a
//! 9 x 6 chessboard of 30 mm squares, and with a ChArUco board of the same field (10 x 7
//! squares, 22 mm `DICT_5X5_100` markers), at 2 DN and 0.8 px blur, in place of the dot board.

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::path::Path;

use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::Scenario;
use handeye_scenarios::station::{Blur, Gray16, ImageNoise};
use handeye_solver::detect::{DetectorOptions, GrayImage, detect_board, detect_stereo};
use handeye_solver::target::Target;

fn gray(samples: &Gray16) -> GrayImage {
    GrayImage::new(
        samples.width() as usize,
        samples.height() as usize,
        samples.as_raw(),
        255.0,
    )
    .expect("image size")
}

/// Station 3 of the reference set-up with the `[board]` keys `board` (a `kind` named `what`),
/// its left image at 2 DN read noise and 0.8 px of blur, and the board.
fn board_image(what: &str, board: &str) -> (GrayImage, Target) {
    let source = format!("name = \"{what}\"\nobserver = \"rendered\"\n\n[board]\n{board}");
    let scenario = Scenario::parse(&source, Path::new("board.toml")).expect("the scenario");
    let experiment = Experiment::new(scenario, None, None).expect("the set-up");
    let noise = ImageNoise {
        read_noise_dn: 2.0,
        blur: Some(Blur::Gaussian { sigma_px: 0.8 }),
        ..ImageNoise::default()
    };
    let station = experiment
        .render_station(3, &noise, 1)
        .expect("a wgpu adapter (scripts/setup)");
    let target = experiment.scenario().file.board.target();
    let found = detect_board(&gray(&station.left), &target, &DetectorOptions::default())
        .expect("the board in view");
    println!("{} {what} corners identified", found.points.len());
    (gray(&station.left), target)
}

fn detection(c: &mut Criterion) {
    let noise = ImageNoise {
        read_noise_dn: 1.0,
        ..ImageNoise::default()
    };
    let station = Experiment::reference()
        .expect("the reference set-up")
        .render_station(3, &noise, 1)
        .expect("a wgpu adapter (scripts/setup)");
    let right = station.right.as_ref().expect("the reference rig is a pair");
    let (left, right) = (gray(&station.left), gray(right));
    let (rig, grid, options) = (
        station.truth.rig.expect("the reference rig is rectified"),
        Target::reference(),
        DetectorOptions::default(),
    );
    let found = detect_board(&left, &grid, &options).expect("board in view");
    println!("{} dots identified", found.points.len());
    let mut group = c.benchmark_group("detect");
    group.throughput(Throughput::Elements(1));
    group.bench_function("image-1280x960", |b| {
        b.iter(|| detect_board(&left, &grid, &options).expect("board"))
    });
    group.bench_function("stereo-pair-1280x960", |b| {
        b.iter(|| detect_stereo(&rig, &left, &right, &grid, &options).expect("pair"))
    });
    let boards = [
        (
            "chessboard",
            "kind = \"chessboard\"\ncols = 9\nrows = 6\nsquare_mm = 30.0\n",
        ),
        (
            "charuco",
            "kind = \"charuco\"\nsquares_x = 10\nsquares_y = 7\nsquare_mm = 30.0\n\
             marker_mm = 22.0\n",
        ),
    ];
    for (what, keys) in boards {
        let (image, target) = board_image(what, keys);
        group.bench_function(format!("{what}-1280x960"), |b| {
            b.iter(|| detect_board(&image, &target, &options).expect(what))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(Duration::from_secs(4));
    targets = detection
}
criterion_main!(benches);
