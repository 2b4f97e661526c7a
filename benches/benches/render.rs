#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! Renderer speed: one 1280x960 stereo pair of the reference station (board, arm links,
//! background), rendered on the default adapter and read back into memory.

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use handeye_sim::arm::ik::IkOptions;
use handeye_sim::arm::presets;
use handeye_sim::render::pattern::DotBoard;
use handeye_sim::render::{Renderer, Scene, arm_links};
use handeye_solver::reference::ReferenceSetup;

fn stereo_pair(c: &mut Criterion) {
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
    println!("adapter: {}", renderer.adapter());
    let mut group = c.benchmark_group("render");
    group.throughput(Throughput::Elements(1));
    group.bench_function("stereo-pair-1280x960", |b| {
        b.iter(|| renderer.render(&scene).expect("render"))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(4));
    targets = stereo_pair
}
criterion_main!(benches);
