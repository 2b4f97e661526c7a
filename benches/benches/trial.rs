#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! One whole trial of the demo scenario (`scenarios/demo.toml`: the seed protocol and 12 spread
//! stations, the test stations of the positioning test, every method, their errors), with the
//! analytic observer (exact projection plus pixel noise) and with the rendered one (wgpu
//! rendering, image noise, the detector, triangulation), and of its eye-in-hand twin (the same
//! rig on the flange, the board in the cell, the tool turned 8 deg in the seed protocol, the
//! thresholds renamed): `demo-eye-in-hand/rendered` against `demo/rendered` in one run; and of
//! its one-camera twin (`[rig] cameras = 1`: only the left image rendered, sensed and
//! detected), `demo-one-camera/rendered`. The set-up (arm, stations, bound) is built once
//! outside the timed closure.

use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::{Observer, Scenario};

fn one_trial(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/demo.toml");
    let text = std::fs::read_to_string(&path).expect("the demo scenario reads");
    let scenario = Scenario::parse(&text, &path).expect("the demo scenario loads");
    let twin = text
        .replace(
            "observer = \"rendered\"\n",
            "observer = \"rendered\"\nsetup = \"eye-in-hand\"\n",
        )
        .replace("base_cam_", "flange_cam_")
        + "\n[protocol]\nseed_rotation_deg = 8.0\n";
    let eye_in_hand = Scenario::parse(&twin, &path).expect("the eye-in-hand twin loads");
    let one_camera = Scenario::parse(&(text.clone() + "\n[rig]\ncameras = 1\n"), &path)
        .expect("the one-camera twin loads");
    let mut group = c.benchmark_group("trial");
    group.sample_size(10);
    for (name, scenario, observers) in [
        (
            "demo",
            &scenario,
            &[Observer::Analytic, Observer::Rendered][..],
        ),
        ("demo-eye-in-hand", &eye_in_hand, &[Observer::Rendered][..]),
        ("demo-one-camera", &one_camera, &[Observer::Rendered][..]),
    ] {
        for &observer in observers {
            let experiment = Experiment::new(scenario.clone(), Some(observer), Some(1))
                .expect("the demo set-up is valid");
            group.bench_function(format!("{name}/{}", observer.name()), |b| {
                b.iter(|| experiment.run(&|| ()))
            });
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4));
    targets = one_trial
}
criterion_main!(benches);
