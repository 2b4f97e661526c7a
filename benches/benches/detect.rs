#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! Detector speed: one 1280x960 8-bit image of the reference station 3 (board, arm links,
//! background, 1 DN read noise), rendered once, then detected; and a whole stereo pair (both
//! detections, rectification check, triangulation, board pose).

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::station::{Gray16, ImageNoise};
use handeye_solver::detect::{DetectorOptions, DotGrid, GrayImage, detect_board, detect_stereo};

fn gray(samples: &Gray16) -> GrayImage {
    GrayImage::new(
        samples.width() as usize,
        samples.height() as usize,
        samples.as_raw(),
        255.0,
    )
    .expect("image size")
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
        DotGrid::reference(),
        DetectorOptions::default(),
    );
    let found = detect_board(&left, &grid, &options).expect("board in view");
    println!("{} dots identified", found.dots.len());
    let mut group = c.benchmark_group("detect");
    group.throughput(Throughput::Elements(1));
    group.bench_function("image-1280x960", |b| {
        b.iter(|| detect_board(&left, &grid, &options).expect("board"))
    });
    group.bench_function("stereo-pair-1280x960", |b| {
        b.iter(|| detect_stereo(&rig, &left, &right, &grid, &options).expect("pair"))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(Duration::from_secs(4));
    targets = detection
}
criterion_main!(benches);
