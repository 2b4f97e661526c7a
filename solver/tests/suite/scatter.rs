//! The uncertainty from the data's own scatter: over the ten noisy fixtures of one size
//! (N = 20, 0.1 deg / 0.5 mm on both streams) the stated 1-sigma of `T_base_cam` matches the
//! spread of each method's answers about the truth, the noise estimate matches the generator's,
//! and too little data is a typed error.

use handeye_solver::scatter::{ResidualNoise, data_noise, residual_noise, scatter_uncertainty};
use handeye_solver::{
    HandEyeError, HandEyeTransforms, Method, Pose, PosePair, SolveOptions, calibrate_from_poses,
};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::common::{
    exact_pairs, fixture_dir, fixture_sets, json_pairs, json_pose, random_setup, random_stations,
    rng,
};

/// The ten sets and their truths.
fn spread_sets() -> Vec<(Vec<PosePair>, HandEyeTransforms)> {
    let sets: Vec<_> = fixture_sets(&fixture_dir().join("../opencv-noisy"))
        .into_iter()
        .filter(|(stem, _)| stem.starts_with("e2h_n20_r0.1_t0.5_s"))
        .map(|(_, json)| {
            let truth = HandEyeTransforms {
                base_from_cam: json_pose(&json["truth"]["T_base_cam"]),
                flange_from_target: json_pose(&json["truth"]["T_ee_target"]),
            };
            (json_pairs(&json), truth)
        })
        .collect();
    assert_eq!(sets.len(), 10);
    sets
}

/// `count` sets drawn as the fixtures are: 20 stations around a random set-up, 0.1 deg and
/// 0.5 mm per axis of noise on both streams (rotation as a right-multiplied rotation vector).
fn synthetic_sets(count: usize) -> Vec<(Vec<PosePair>, HandEyeTransforms)> {
    synthetic_sets_of(count, 20)
}

/// `count` sets of `stations` stations drawn as [`synthetic_sets`]'.
fn synthetic_sets_of(count: usize, stations: usize) -> Vec<(Vec<PosePair>, HandEyeTransforms)> {
    let mut r = rng(51);
    let (truth, home) = random_setup(&mut r);
    let noisy = |pose: &Pose, r: &mut ChaCha8Rng| {
        let v = |r: &mut ChaCha8Rng, s: f64| {
            Vector3::from_fn(|_, _| {
                s * <StandardNormal as Distribution<f64>>::sample(&StandardNormal, r)
            })
        };
        let (w, t) = (v(r, 0.1f64.to_radians()), v(r, 0.5e-3));
        Translation3::from(t) * pose * UnitQuaternion::from_scaled_axis(w)
    };
    (0..count)
        .map(|_| {
            let robot = random_stations(&mut r, &home, stations);
            let pairs = exact_pairs(&truth, &robot)
                .into_iter()
                .map(|p| PosePair {
                    base_from_flange: noisy(&p.base_from_flange, &mut r),
                    cam_from_target: noisy(&p.cam_from_target, &mut r),
                })
                .collect();
            (pairs, truth)
        })
        .collect()
}

/// Per pose method, the RMS error of `T_base_cam` over `sets` against the RMS of the stated
/// 1-sigma (each set's expected squared error is its own sigma squared), rotation and
/// translation.
fn ratios(sets: &[(Vec<PosePair>, HandEyeTransforms)]) -> Vec<(Method, [f64; 2])> {
    let options = SolveOptions::default();
    let methods: Vec<Method> = Method::ALL
        .into_iter()
        .filter(|m| m.uses_poses_only())
        .collect();
    // Per set: every method's answer, and the data's noise under the best of them.
    let solved: Vec<(Vec<HandEyeTransforms>, ResidualNoise)> = sets
        .iter()
        .map(|(pairs, _)| {
            let answers: Vec<HandEyeTransforms> = methods
                .iter()
                .map(|&m| calibrate_from_poses(m, pairs, &options).unwrap().transforms)
                .collect();
            let noise = data_noise(pairs, &answers).unwrap();
            (answers, noise)
        })
        .collect();
    methods
        .iter()
        .enumerate()
        .map(|(k, &method)| {
            let (mut error, mut stated) = ([0.0f64; 2], [0.0f64; 2]);
            for ((pairs, truth), (answers, noise)) in sets.iter().zip(&solved) {
                let answer = &answers[k];
                let e = answer.errors_against(truth);
                let u = scatter_uncertainty(method, (pairs, noise), answer, &options, (200, 7))
                    .unwrap();
                // The bound is the error size's 95 % quantile, which a heavy tail (andreff's
                // translation) can put below the RMS: positive and finite is all it must be.
                let b = u.bound_95.base_cam_trans_mm;
                assert!(b > 0.0 && b.is_finite(), "{method}: {:?}", u.bound_95);
                for (b, (e, s)) in [
                    (e.base_cam_rot_deg, u.sigma.base_cam_rot_deg),
                    (e.base_cam_trans_mm, u.sigma.base_cam_trans_mm),
                ]
                .into_iter()
                .enumerate()
                {
                    error[b] += e * e;
                    stated[b] += s * s;
                }
            }
            (method, [0, 1].map(|k| (error[k] / stated[k]).sqrt()))
        })
        .collect()
}

#[test]
fn scatter_uncertainty_matches_the_spread_of_the_answers() {
    // The ten fixtures: the RMS over ten sets of a 3-vector error is itself uncertain by about
    // 13 % (and the ten noise draws are shared by every method); these ten sit high (1.05-1.34),
    // 100 more seeds of their generator give 0.96-1.03.
    for (method, [rot, trans]) in ratios(&spread_sets()) {
        println!(
            "{method}, 10 fixtures: RMS error / RMS stated 1-sigma: rotation {rot:.3}, translation {trans:.3}"
        );
        assert!(
            (0.7..=1.4).contains(&rot) && (0.7..=1.4).contains(&trans),
            "{method}"
        );
    }
    // 100 sets drawn as the fixtures are: about 4 % of sampling error.
    for (method, [rot, trans]) in ratios(&synthetic_sets(100)) {
        println!("{method}, 100 sets: rotation {rot:.3}, translation {trans:.3}");
        assert!(
            (0.85..=1.15).contains(&rot) && (0.85..=1.15).contains(&trans),
            "{method}"
        );
    }
}

/// The stated 95 % bound holds the true error near 95 % of the time with few stations as with
/// many: over 150 synthetic sets of 4 and of 20 stations (isotropic noise on both streams),
/// park-martin's and tsai-lenz's `T_base_cam` rotation and translation errors fall inside it
/// in 0.86-0.96 of the sets (binomial sd 0.018; 600 sets gave 0.88-0.91 at 4 stations and
/// 0.93-0.96 at 20, where the old bound, a ball around the ellipsoid of a noise taken as
/// known, gave 0.84-0.91 and 0.96-0.98). On the exported stereo sets of `scripts/bound-coverage`
/// the gain is larger (docs/uncertainty.md).
#[test]
fn the_bound_covers_95_percent_at_few_stations_and_many() {
    let options = SolveOptions::default();
    for stations in [4, 20] {
        let sets = synthetic_sets_of(150, stations);
        for method in [Method::ParkMartin, Method::TsaiLenz] {
            let mut inside = [0usize; 2];
            for (pairs, truth) in &sets {
                let answer = calibrate_from_poses(method, pairs, &options)
                    .unwrap()
                    .transforms;
                let noise = data_noise(pairs, &[answer]).unwrap();
                let u = scatter_uncertainty(method, (pairs, &noise), &answer, &options, (200, 3))
                    .unwrap();
                let e = answer.errors_against(truth);
                inside[0] += usize::from(e.base_cam_rot_deg <= u.bound_95.base_cam_rot_deg);
                inside[1] += usize::from(e.base_cam_trans_mm <= u.bound_95.base_cam_trans_mm);
            }
            let fractions = inside.map(|n| n as f64 / sets.len() as f64);
            println!("{method}, {stations} stations: inside the 95 % bound {fractions:?}");
            for f in fractions {
                assert!(
                    (0.84..=0.99).contains(&f),
                    "{method}, {stations}: {fractions:?}"
                );
            }
        }
    }
}

#[test]
fn the_noise_estimate_and_its_limits() {
    let (pairs, truth) = spread_sets().remove(0);
    let noise = residual_noise(&pairs, &truth).unwrap();
    // Both streams carry 0.1 deg per axis: the mismatch about sqrt(2) x 0.1 deg per axis.
    let rot = noise.rotation_sigma_rad().to_degrees();
    assert!((0.1..0.2).contains(&rot), "{rot}");
    assert!(matches!(
        residual_noise(&pairs[..2], &truth),
        Err(HandEyeError::TooFewStations { need: 3, .. })
    ));
    let options = SolveOptions::default();
    assert!(matches!(
        scatter_uncertainty(
            Method::ParkMartin,
            (&pairs, &noise),
            &truth,
            &options,
            (10, 1)
        ),
        Err(HandEyeError::TooFewStations { need: 20, .. })
    ));
}
