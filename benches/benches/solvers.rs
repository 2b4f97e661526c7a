#![allow(missing_docs)] // criterion_group! generates undocumented functions
//! Solver speed: every closed form at N = 10, 20, 30, 100, 300, 1000 stations under both pair
//! policies (all pairs: N(N-1)/2 motions, so N = 1000 is 499500 of them),
//! the seed methods on the 13-station reference protocol, and ml-refine on the reference rig.
//! Inputs are built outside the timed closure; only the solver call is measured.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use handeye_sim::noise::pixel::{PixelNoise, perturbed};
use handeye_solver::reference::ReferenceSetup;
use handeye_solver::{Method, PairPolicy, SolveOptions, calibrate, calibrate_from_poses};
use rand::SeedableRng;

fn closed_forms(c: &mut Criterion) {
    for policy in [PairPolicy::All, PairPolicy::Consecutive] {
        let mut group = c.benchmark_group(format!("closed-form/{}", policy.name()));
        let options = SolveOptions {
            pair_policy: policy,
            ..SolveOptions::default()
        };
        for n in [10usize, 20, 30, 100, 300, 1000] {
            // Large inputs take tens of milliseconds a call: fewer samples keep the run short.
            group.sample_size(if n >= 300 { 10 } else { 30 });
            let pairs = ReferenceSetup::spread(n).exact_pose_pairs();
            for method in Method::ALL.into_iter().filter(|m| m.uses_poses_only()) {
                group.bench_with_input(BenchmarkId::new(method.name(), n), &pairs, |b, pairs| {
                    b.iter(|| calibrate_from_poses(method, black_box(pairs), &options))
                });
            }
        }
        group.finish();
    }
}

fn reference_rig(c: &mut Criterion) {
    let setup = ReferenceSetup::seed_protocol();
    let exact = setup.observe_exact().expect("reference set-up is visible");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut data = exact.clone();
    for station in &mut data.stations {
        station.points = perturbed(
            &station.points,
            PixelNoise::Gaussian { sigma_px: 0.3 },
            &mut rng,
        );
    }
    let mut literal = SolveOptions::default();
    literal.seed.allow_min_norm = true;
    let mut group = c.benchmark_group("reference-rig");
    for (method, options) in [
        (Method::XiePeng, literal),
        (Method::XiePengLs, SolveOptions::default()),
        (Method::MlRefine, SolveOptions::default()),
    ] {
        group.bench_function(method.name(), |b| {
            b.iter(|| calibrate(method, black_box(&data), &options))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(900));
    targets = closed_forms, reference_rig
}
criterion_main!(benches);
