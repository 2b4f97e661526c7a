#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! Detector speed: one 1280x960 8-bit image of the reference station (board, arm links,
//! background, 1 DN read noise), rendered once, then detected; and a whole stereo pair
//! (both detections, rectification check, triangulation, board pose).

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use handeye_sim::arm::ik::IkOptions;
use handeye_sim::arm::presets;
use handeye_sim::render::noise::ImageNoise;
use handeye_sim::render::pattern::DotBoard;
use handeye_sim::render::{Renderer, Scene, arm_links};
use handeye_solver::detect::{DetectorOptions, GrayImage, detect_board, detect_stereo};
use handeye_solver::reference::ReferenceSetup;
use rand::SeedableRng;

fn detection(c: &mut Criterion) {
    let setup = ReferenceSetup::seed_protocol();
    let arm = presets::kr6_r900();
    let home = presets::reference_home(&arm).expect("reference home is reachable");
    let q = arm
        .inverse(&setup.base_from_flange[3], &home, &IkOptions::default())
        .expect("reference station is reachable");
    let cam_from_base = setup.truth.base_from_cam.inverse();
    let links = arm_links(&arm, &q, 0.04);
    let pattern = DotBoard::reference();
    let scene = Scene {
        rig: &setup.rig,
        pattern: &pattern,
        cam_from_target: cam_from_base * arm.forward(&q) * setup.truth.flange_from_target,
        cam_from_base,
        links: &links,
        background: 0.3,
        link_albedo: 0.55,
    };
    let mut renderer = Renderer::new().expect("a wgpu adapter (scripts/setup installs lavapipe)");
    let frame = renderer.render(&scene).expect("render");
    let noise = ImageNoise {
        read_noise_dn: 1.0,
        ..ImageNoise::default()
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let [left, right] = [&frame.left, &frame.right].map(|image| {
        let samples = noise.apply(image, &mut rng).expect("valid noise");
        GrayImage::new(
            samples.width() as usize,
            samples.height() as usize,
            samples.as_raw(),
            255.0,
        )
        .expect("image size")
    });
    let options = DetectorOptions::default();
    let found = detect_board(&left, &pattern.grid, &options).expect("board in view");
    println!("{} dots identified", found.dots.len());
    let mut group = c.benchmark_group("detect");
    group.throughput(Throughput::Elements(1));
    group.bench_function("image-1280x960", |b| {
        b.iter(|| detect_board(&left, &pattern.grid, &options).expect("board"))
    });
    group.bench_function("stereo-pair-1280x960", |b| {
        b.iter(|| detect_stereo(&setup.rig, &left, &right, &pattern.grid, &options).expect("pair"))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(Duration::from_secs(4));
    targets = detection
}
criterion_main!(benches);
