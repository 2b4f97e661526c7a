//! Station design: the design beats random subsets and no single swap improves it, the order is
//! a permutation whose prefixes are good, and impossible requests are typed errors.

use handeye_solver::design::{Objective, design, order};
use handeye_solver::reference::ReferenceSetup;
use handeye_solver::{Cameras, HandEyeError, Mat12, RobotPoseNoise, bound_from_information};
use rand::Rng;
use rand::seq::index::sample;

use super::common::rng;

/// Pixel noise per image coordinate, pixels.
const SIGMA_PX: f64 = 0.1;

/// The reference set-up's information at 60 candidate spread stations.
fn candidates() -> Vec<Mat12> {
    let reference = ReferenceSetup::spread(60);
    reference
        .bound_problem(Cameras::Stereo, SIGMA_PX, RobotPoseNoise::Exact)
        .station_information()
        .unwrap()
}

/// The objective of the candidates `set`, or infinity where it is singular.
fn value(information: &[Mat12], set: &[usize], objective: Objective) -> f64 {
    let h: Mat12 = set.iter().map(|&c| information[c]).sum();
    bound_from_information(&h).map_or(f64::INFINITY, |b| objective.value(&b.covariance))
}

#[test]
fn the_design_beats_random_subsets_and_no_swap_improves_it() {
    let information = candidates();
    let mut r = rng(32);
    for objective in [
        Objective::Translation,
        Objective::Rotation,
        Objective::Both { lever_m: 0.8 },
    ] {
        let n = 8;
        let plan = design(&information, n, objective).unwrap();
        assert_eq!(
            plan,
            design(&information, n, objective).unwrap(),
            "deterministic"
        );
        let mut distinct = plan.chosen.clone();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(distinct.len(), n, "{:?}", plan.chosen);
        let v = value(&information, &plan.chosen, objective);
        assert!(
            (v - plan.objective).abs() <= 1e-9 * v,
            "{v} {}",
            plan.objective
        );
        let mut random: Vec<f64> = (0..300)
            .map(|_| {
                value(
                    &information,
                    &sample(&mut r, information.len(), n).into_vec(),
                    objective,
                )
            })
            .collect();
        random.sort_by(f64::total_cmp);
        assert!(
            v <= random[0],
            "{objective:?}: design {v:e}, best random {:e}",
            random[0]
        );
        println!(
            "{objective:?}: design / median random {:.3}",
            v / random[150]
        );
        for slot in 0..n {
            for c in (0..information.len()).filter(|c| !plan.chosen.contains(c)) {
                let mut swapped = plan.chosen.clone();
                swapped[slot] = c;
                let w = value(&information, &swapped, objective);
                assert!(w >= v * (1.0 - 1e-9), "swap {slot} -> {c}: {w:e} < {v:e}");
            }
        }
    }
}

#[test]
fn the_order_is_a_permutation_whose_prefixes_are_good() {
    let information = candidates();
    let objective = Objective::Translation;
    let plan = design(&information, 12, objective).unwrap();
    let ordered = order(&information, &plan.chosen, objective);
    let mut a = ordered.clone();
    let mut b = plan.chosen.clone();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a, b);
    // Every prefix of 4 or more beats the median prefix of the same length from random
    // orders of the same stations.
    let mut r = rng(33);
    for k in 4..=12 {
        let mine = value(&information, &ordered[..k], objective);
        let mut random: Vec<f64> = (0..101)
            .map(|_| {
                let picks = sample(&mut r, 12, k);
                let set: Vec<usize> = picks.iter().map(|i| plan.chosen[i]).collect();
                value(&information, &set, objective)
            })
            .collect();
        random.sort_by(f64::total_cmp);
        assert!(
            mine <= random[50],
            "prefix {k}: {mine:e} vs median {:e}",
            random[50]
        );
    }
    assert!(value(&information, &ordered[..3], objective).is_finite());
}

#[test]
fn impossible_designs_are_typed_errors() {
    let information = candidates();
    assert!(matches!(
        design(&information, 2, Objective::Translation),
        Err(HandEyeError::TooFewStations { need: 3, .. })
    ));
    assert!(matches!(
        design(&information[..5], 6, Objective::Translation),
        Err(HandEyeError::TooFewStations {
            got: 5,
            need: 6,
            ..
        })
    ));
    // Candidates that all turn about one axis leave the unknowns undetermined: an error, not
    // a confident set.
    let same = vec![information[3]; 20];
    let mut r = rng(34);
    let jitter: Vec<Mat12> = same
        .iter()
        .map(|h| h * (1.0 + 1e-3 * r.random::<f64>()))
        .collect();
    let result = design(&jitter, 5, Objective::Translation);
    assert!(
        matches!(result, Err(HandEyeError::Degenerate { .. })),
        "{result:?}"
    );
}
