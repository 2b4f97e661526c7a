#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! Renderer speed: one 1280x960 stereo pair of the reference station (board, arm links,
//! background), rendered on the default adapter and read back into memory; the same pair with
//! the demo's sensor (0.7 px blur, 6 DN read noise, 8 bit) applied to both images; and the
//! sensor alone on one image, the demo's and the rendered studies' (2 DN read noise only).

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use handeye_sim::arm::ik::IkOptions;
use handeye_sim::arm::{Joints, presets};
use handeye_sim::noise::image::{Blur, ImageNoise, NoiseKey, SensorScratch};
use handeye_sim::render::pattern::PrintedBoard;
use handeye_sim::render::{Renderer, Scene, Views, arm_links};
use handeye_sim::rig::TrueRig;
use handeye_solver::reference::ReferenceSetup;

fn stereo_pair(c: &mut Criterion) {
    let setup = ReferenceSetup::seed_protocol();
    let arm = presets::kr6_r900();
    let hint = Joints::from(handeye_scenarios::scenario::HOME_HINT_RAD);
    let home = arm
        .inverse(&setup.base_from_flange[0], &hint, &IkOptions::default())
        .expect("reference home is reachable");
    let q = arm
        .inverse(&setup.base_from_flange[3], &home, &IkOptions::default())
        .expect("reference station is reachable");
    let cam_from_base = setup.truth.base_from_cam.inverse();
    let links = arm_links(&arm, &q, 0.04);
    let pattern = PrintedBoard::reference();
    let rig = TrueRig::exact(setup.rig);
    let scene = Scene {
        rig: &rig,
        pattern: &pattern,
        cam_from_target: cam_from_base * arm.forward(&q) * setup.truth.flange_from_target,
        cam_from_base,
        links: &links,
        solids: &[],
        background: 0.3,
        link_albedo: 0.55,
        views: Views::Pair,
    };
    let mut renderer = Renderer::new().expect("a wgpu adapter (scripts/setup installs lavapipe)");
    println!("adapter: {}", renderer.adapter());
    let mut group = c.benchmark_group("render");
    group.throughput(Throughput::Elements(1));
    group.bench_function("stereo-pair-1280x960", |b| {
        b.iter(|| renderer.render(&scene).expect("render"))
    });
    let noise = ImageNoise {
        blur: Some(Blur::Gaussian { sigma_px: 0.7 }),
        read_noise_dn: 6.0,
        ..ImageNoise::default()
    };
    let mut frame = renderer.render(&scene).expect("render");
    let mut scratch = SensorScratch::default();
    let (mut left, mut right) = (Vec::new(), Vec::new());
    let keys = [NoiseKey::new(1, 0), NoiseKey::new(1, 1)];
    group.bench_function("stereo-pair-1280x960-blur-read-noise", |b| {
        b.iter(|| {
            renderer.render_into(&scene, &mut frame).expect("render");
            noise
                .apply_pair_into(&frame, keys, &mut scratch, [&mut left, &mut right])
                .expect("valid noise");
        })
    });
    // The scenario runner's loop: the next pair renders while this thread senses the last,
    // straight from its mapped readback buffers.
    let mut pending = Some(renderer.submit(&scene).expect("submit"));
    group.bench_function("stereo-pair-1280x960-blur-read-noise-pipelined", |b| {
        b.iter(|| {
            let next = renderer.submit(&scene).expect("submit");
            let done = pending.replace(next).expect("a frame in flight");
            let mapped = renderer.wait(done).expect("wait");
            mapped
                .sense_into(&noise, keys, &mut scratch, [&mut left, &mut right])
                .expect("valid noise");
            renderer.recycle(mapped);
        })
    });
    if let Some(last) = pending {
        renderer.finish(last, &mut frame).expect("finish");
    }
    let on_device = renderer.sensor_on_device();
    renderer
        .set_sensor_on_device(true)
        .expect("an adapter with compute shaders");
    group.bench_function("stereo-pair-1280x960-blur-read-noise-device-sensor", |b| {
        b.iter(|| {
            renderer
                .render_samples_into(&scene, &noise, keys, [&mut left, &mut right])
                .expect("render")
        })
    });
    renderer.set_sensor_on_device(on_device).expect("as it was");
    // The sensor alone on one image: the demo's, the rendered studies' (read noise only), and
    // the image-noise study's middle cell (shot noise of a 10000 e- well, read noise).
    let read_only = ImageNoise {
        read_noise_dn: 2.0,
        ..ImageNoise::default()
    };
    let shot = ImageNoise {
        full_well_e: Some(10_000.0),
        ..read_only
    };
    for (name, noise) in [
        ("blur-read-noise", noise),
        ("read-noise", read_only),
        ("shot-read-noise", shot),
    ] {
        group.bench_function(format!("sensor-1280x960-{name}"), |b| {
            b.iter(|| {
                noise
                    .apply_into(&frame.left, NoiseKey::new(1, 0), &mut scratch, &mut left)
                    .expect("valid noise")
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(4));
    targets = stereo_pair
}
criterion_main!(benches);
