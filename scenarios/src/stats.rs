//! Order statistics for summaries, and the median's bootstrap interval.

use rand::{Rng, SeedableRng};

/// Bootstrap resamples behind [`Summary::median_ci95`].
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// The bootstrap's fixed seed: the same values give the same interval in every run, on any
/// thread count.
const BOOTSTRAP_SEED: u64 = 0x4D45_4449_414E_4349;

/// Median, mean, 90th percentile and maximum of a sample, and the median's 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Number of values.
    pub count: usize,
    /// Median (mean of the two middle values for an even count).
    pub median: f64,
    /// The median's 95 % confidence interval `[low, high]`: the 2.5th and 97.5th percentiles of
    /// the medians of [`BOOTSTRAP_RESAMPLES`] resamples of the values with replacement (a
    /// percentile bootstrap with a fixed seed).
    pub median_ci95: [f64; 2],
    /// Arithmetic mean.
    pub mean: f64,
    /// Root mean square.
    pub rms: f64,
    /// 90th percentile (linear interpolation between order statistics).
    pub p90: f64,
    /// Largest value.
    pub max: f64,
}

/// The `q` quantile of ascending `sorted` (linear interpolation between order statistics).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// The median of `values` as [`Summary::median`] takes it, without the rest of a summary (its
/// interval's resampling); `None` when empty.
pub fn median(values: &[f64]) -> Option<f64> {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    (!sorted.is_empty()).then(|| quantile(&sorted, 0.5))
}

/// The 95 % percentile-bootstrap interval of the median of ascending `sorted` (non-empty).
fn median_interval(sorted: &[f64]) -> [f64; 2] {
    let n = sorted.len();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED);
    // Resampled indices into `sorted`: the k-th smallest index is the k-th smallest value.
    let mut picks = vec![0usize; n];
    let mut medians: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| {
            for p in &mut picks {
                *p = rng.random_range(0..n);
            }
            let (_, &mut upper, _) = picks.select_nth_unstable(n / 2);
            if n % 2 == 1 {
                sorted[upper]
            } else {
                let lower = picks[..n / 2].iter().max().copied().unwrap_or(upper);
                0.5 * (sorted[lower] + sorted[upper])
            }
        })
        .collect();
    medians.sort_by(f64::total_cmp);
    [quantile(&medians, 0.025), quantile(&medians, 0.975)]
}

impl Summary {
    /// Summarises `values`; `None` when it is empty or holds a non-finite value.
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        Some(Self {
            count: n,
            median: quantile(&sorted, 0.5),
            median_ci95: median_interval(&sorted),
            mean: sorted.iter().sum::<f64>() / n as f64,
            rms: (sorted.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt(),
            p90: quantile(&sorted, 0.9),
            max: sorted[n - 1],
        })
    }
}

/// The chi-square distribution function with 3 degrees of freedom at `x`:
/// `erf(sqrt(x / 2)) - sqrt(2 x / pi) exp(-x / 2)`; 0 for `x <= 0`.
pub fn chi_square_3_cdf(x: f64) -> f64 {
    if !(x > 0.0) {
        return 0.0;
    }
    (libm::erf((x / 2.0).sqrt()) - (2.0 * x / std::f64::consts::PI).sqrt() * (-x / 2.0).exp())
        .clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::Summary;
    use rand::SeedableRng;
    use rand_distr::Distribution;

    /// The chi-square(3) distribution function gives the regions' quantiles their probability.
    #[test]
    fn chi_square_3_cdf_at_its_quantiles() {
        let [q68, q95] = handeye_solver::uncertainty::CHI2_3_QUANTILES;
        assert!((super::chi_square_3_cdf(q68) - 0.68).abs() < 1e-4);
        assert!((super::chi_square_3_cdf(q95) - 0.95).abs() < 1e-4);
        assert_eq!(super::chi_square_3_cdf(0.0), 0.0);
        assert!((super::chi_square_3_cdf(1e3) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn quantiles_of_a_known_sample() {
        let s = Summary::of(&[4.0, 1.0, 3.0, 2.0, 5.0]).unwrap();
        assert_eq!((s.median, s.mean, s.max, s.count), (3.0, 3.0, 5.0, 5));
        assert!((s.p90 - 4.6).abs() < 1e-12);
        assert!(Summary::of(&[]).is_none());
        assert!(Summary::of(&[1.0, f64::NAN]).is_none());
        assert_eq!(Summary::of(&[2.5]).unwrap().median_ci95, [2.5, 2.5]);
        let [lo, hi] = s.median_ci95;
        assert!(
            1.0 <= lo && lo <= s.median && s.median <= hi && hi <= 5.0,
            "{lo} {hi}"
        );
    }

    /// The interval is the same for the same values in any order, and covers the true median
    /// of a normal sample close to 95 % of the time (400 samples of 20: the binomial's 3-sigma
    /// band around 0.95 is 0.917 to 0.983; the percentile bootstrap of a median runs a little
    /// narrow at 20, so the floor is 0.88).
    #[test]
    fn median_interval_is_deterministic_and_covers() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let normal = rand_distr::Normal::new(3.0, 1.0).unwrap();
        let mut covered = 0;
        for _ in 0..400 {
            let mut sample: Vec<f64> = (0..20).map(|_| normal.sample(&mut rng)).collect();
            let [lo, hi] = Summary::of(&sample).unwrap().median_ci95;
            sample.reverse();
            assert_eq!(Summary::of(&sample).unwrap().median_ci95, [lo, hi]);
            covered += usize::from(lo <= 3.0 && 3.0 <= hi);
        }
        let coverage = covered as f64 / 400.0;
        assert!((0.88..=0.99).contains(&coverage), "coverage {coverage}");
    }
}
