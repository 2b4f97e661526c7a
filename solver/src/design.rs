//! Station design: which of a set of candidate stations to measure so that the Cramer-Rao
//! bound of the camera's unknown is smallest.
//!
//! Stations are independent, so a set's Fisher information is the sum of its stations'
//! ([`crate::BoundProblem::station_information`], in the 12 parameters of
//! [`crate::ml_refine`]: rotation then translation of the camera's unknown, then of the
//! other); the bound is its inverse.
//! [`design`] picks `n` candidates greedily (each step the one that lowers the objective most, a
//! tiny ridge keeping the first, singular, steps comparable), then exchanges a chosen station for
//! an unchosen one while that lowers the objective (Fedorov's exchange), so the result is a local
//! optimum no single swap improves. [`order`] sorts a chosen set so that every prefix is as good
//! as a greedy choice makes it: a user who stops early still has a well-conditioned set.

use nalgebra::{Cholesky, Matrix3};

use crate::{HandEyeError, Mat12, Result};

/// The ridge, relative to the mean candidate's information diagonal, that makes the greedy
/// steps' singular information invertible; small enough to leave a determined set's
/// objective unchanged to 1e-9.
const RIDGE: f64 = 1e-9;

/// Exchange passes at most (each tries every chosen station against every candidate).
const MAX_PASSES: usize = 50;

/// What a station design minimises: a variance of the camera's unknown (`base_from_cam`
/// eye-to-hand, `flange_from_cam` eye-in-hand) under the Cramer-Rao bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Objective {
    /// The mean squared error of the camera's position, square metres (the trace of its
    /// translation block).
    Translation,
    /// The mean squared error of the camera's rotation, square radians.
    Rotation,
    /// The translation's plus the rotation's times `lever_m` squared, square metres: the mean
    /// squared error a point `lever_m` from the camera gets from both.
    Both {
        /// The distance that turns a rotation error into a displacement, metres.
        lever_m: f64,
    },
}

impl Objective {
    /// This objective's value for a bound `covariance` of the 12 parameters (square metres or
    /// square radians).
    pub fn value(self, covariance: &Mat12) -> f64 {
        let trace = |k: usize| covariance.fixed_view::<3, 3>(k, k).trace();
        match self {
            Objective::Translation => trace(3),
            Objective::Rotation => trace(0),
            Objective::Both { lever_m } => trace(3) + lever_m * lever_m * trace(0),
        }
    }

    /// The value for an `information` matrix, or infinity where it is not positive definite.
    fn of_information(self, information: &Mat12) -> f64 {
        let Some(chol) = Cholesky::new(*information) else {
            return f64::INFINITY;
        };
        // Only the camera's diagonal blocks of the inverse are needed.
        let block = |k: usize| -> Matrix3<f64> {
            let mut columns = nalgebra::SMatrix::<f64, 12, 3>::zeros();
            for j in 0..3 {
                columns[(k + j, j)] = 1.0;
            }
            chol.solve(&columns).fixed_rows::<3>(k).into_owned()
        };
        match self {
            Objective::Translation => block(3).trace(),
            Objective::Rotation => block(0).trace(),
            Objective::Both { lever_m } => block(3).trace() + lever_m * lever_m * block(0).trace(),
        }
    }
}

/// A chosen station set.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Indices of the chosen candidates, in the order chosen (greedy, then exchanged in place).
    pub chosen: Vec<usize>,
    /// The objective's value at the chosen set (square metres or square radians).
    pub objective: f64,
    /// Swaps the exchange made after the greedy choice.
    pub exchanges: usize,
}

/// The per-parameter ridge: [`RIDGE`] times the mean candidate's information diagonal.
fn ridge(information: &[Mat12]) -> Mat12 {
    let mean: Mat12 = information.iter().sum::<Mat12>() / information.len() as f64;
    Mat12::from_diagonal(&mean.diagonal()) * RIDGE
}

/// The candidate not in `taken` whose information added to `base` gives the lowest objective,
/// with that value; `None` where every candidate is taken.
fn best_addition(
    information: &[Mat12],
    taken: &[bool],
    base: &Mat12,
    objective: Objective,
) -> Option<(usize, f64)> {
    information
        .iter()
        .enumerate()
        .filter(|(c, _)| !taken[*c])
        .map(|(c, info)| (c, objective.of_information(&(base + info))))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
}

/// Chooses `n` of the candidate stations whose Fisher informations are `information` (from
/// [`crate::BoundProblem::station_information`]) to minimise `objective`'s value of their bound: greedily, then by
/// exchange until no single swap improves it. Deterministic (ties go to the lower index).
/// Fails with fewer than 3 stations asked or fewer candidates than asked, and where the best
/// set found leaves the unknowns undetermined.
pub fn design(information: &[Mat12], n: usize, objective: Objective) -> Result<Design> {
    if n < 3 {
        return Err(HandEyeError::TooFewStations {
            what: "stations to plan",
            got: n,
            need: 3,
        });
    }
    if information.len() < n {
        return Err(HandEyeError::TooFewStations {
            what: "candidate stations",
            got: information.len(),
            need: n,
        });
    }
    let ridge = ridge(information);
    let mut taken = vec![false; information.len()];
    let mut chosen = Vec::with_capacity(n);
    let mut sum = ridge;
    while chosen.len() < n {
        let (c, _) = best_addition(information, &taken, &sum, objective)
            .expect("fewer stations chosen than candidates");
        taken[c] = true;
        chosen.push(c);
        sum += information[c];
    }
    let mut value = objective.of_information(&sum);
    let mut exchanges = 0;
    for _ in 0..MAX_PASSES {
        let mut improved = false;
        for slot in chosen.iter_mut() {
            let out = *slot;
            let without = sum - information[out];
            if let Some((c, v)) = best_addition(information, &taken, &without, objective)
                && v < value * (1.0 - 1e-12)
            {
                taken[out] = false;
                taken[c] = true;
                *slot = c;
                sum = without + information[c];
                value = v;
                exchanges += 1;
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    let exact: Mat12 = chosen.iter().map(|&c| information[c]).sum();
    let covariance = crate::refine::check_information(&exact)?;
    Ok(Design {
        chosen,
        objective: objective.value(&covariance),
        exchanges,
    })
}

/// `chosen` (indices into `information`) reordered so that each prefix is the greedy best
/// extension of the one before: the first stations are the most informative together, and a
/// user who stops early keeps a well-conditioned set.
pub fn order(information: &[Mat12], chosen: &[usize], objective: Objective) -> Vec<usize> {
    let subset: Vec<Mat12> = chosen.iter().map(|&c| information[c]).collect();
    if subset.is_empty() {
        return Vec::new();
    }
    let mut taken = vec![false; subset.len()];
    let mut sum = ridge(&subset);
    let mut ordered = Vec::with_capacity(subset.len());
    while let Some((k, _)) = best_addition(&subset, &taken, &sum, objective) {
        taken[k] = true;
        sum += subset[k];
        ordered.push(chosen[k]);
    }
    ordered
}
