//! Order statistics for summaries, and the bootstrap intervals of the median and the RMS.

use rand::{Rng, SeedableRng};

/// Bootstrap resamples behind [`Summary::median_ci95`] and [`Summary::rms_ci95`].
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
    /// The RMS's 95 % confidence interval `[low, high]`: the percentile bootstrap of
    /// [`Summary::median_ci95`] (the same resamples) applied to the RMS. What an efficiency
    /// against a Cramer-Rao bound (`(bound / RMS)^2`) is uncertain by.
    pub rms_ci95: [f64; 2],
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

/// The ranks of `values` from 1, ties given their mean rank.
fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && values[order[end]] == values[order[start]] {
            end += 1;
        }
        let mean = (start + end + 1) as f64 / 2.0;
        for &i in &order[start..end] {
            ranks[i] = mean;
        }
        start = end;
    }
    ranks
}

/// Spearman's rank correlation of the pairs `(x, y)`: Pearson's correlation of their ranks
/// (ties at their mean rank), from -1 to 1; `None` with fewer than 3 pairs or where either
/// side is constant.
pub fn spearman(pairs: &[(f64, f64)]) -> Option<f64> {
    if pairs.len() < 3 {
        return None;
    }
    let x = ranks(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
    let y = ranks(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    let mean = (pairs.len() + 1) as f64 / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(&y) {
        sxy += (a - mean) * (b - mean);
        sxx += (a - mean) * (a - mean);
        syy += (b - mean) * (b - mean);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// The 95 % percentile-bootstrap interval of `statistic` over `n` values: its 2.5th and 97.5th
/// percentiles over [`BOOTSTRAP_RESAMPLES`] resamples with replacement, each handed to
/// `statistic` as the resample's indices into the values (seeded: the same for every call).
fn bootstrap_interval(n: usize, mut statistic: impl FnMut(&mut [usize]) -> f64) -> [f64; 2] {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED);
    let mut picks = vec![0usize; n];
    let mut values: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| {
            for p in &mut picks {
                *p = rng.random_range(0..n);
            }
            statistic(&mut picks)
        })
        .collect();
    values.sort_by(f64::total_cmp);
    [quantile(&values, 0.025), quantile(&values, 0.975)]
}

/// The 95 % percentile-bootstrap interval of the median of ascending `sorted` (non-empty).
fn median_interval(sorted: &[f64]) -> [f64; 2] {
    let n = sorted.len();
    // The k-th smallest index is the k-th smallest value.
    bootstrap_interval(n, |picks| {
        let (_, &mut upper, _) = picks.select_nth_unstable(n / 2);
        if n % 2 == 1 {
            sorted[upper]
        } else {
            let lower = picks[..n / 2].iter().max().copied().unwrap_or(upper);
            0.5 * (sorted[lower] + sorted[upper])
        }
    })
}

/// The 95 % percentile-bootstrap interval of the RMS of `values` (non-empty).
fn rms_interval(values: &[f64]) -> [f64; 2] {
    bootstrap_interval(values.len(), |picks| {
        let squares: f64 = picks.iter().map(|&i| values[i] * values[i]).sum();
        (squares / picks.len() as f64).sqrt()
    })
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
            rms_ci95: rms_interval(&sorted),
            p90: quantile(&sorted, 0.9),
            max: sorted[n - 1],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::{Summary, spearman};
    use rand::SeedableRng;
    use rand_distr::Distribution;

    /// Spearman's rho: 1 for any increasing relation, -1 for a decreasing one, ties at their
    /// mean rank (Pearson's correlation of the ranks, 18 / 19 here), none for a constant side
    /// or too few pairs.
    #[test]
    fn spearman_ranks_with_ties() {
        let up: Vec<(f64, f64)> = (1..20)
            .map(|i| (f64::from(i), f64::from(i).powi(3)))
            .collect();
        assert!((spearman(&up).unwrap() - 1.0).abs() < 1e-12);
        let down: Vec<(f64, f64)> = up.iter().map(|&(x, y)| (x, -y)).collect();
        assert!((spearman(&down).unwrap() + 1.0).abs() < 1e-12);
        // Ranks x: 1, 2.5, 2.5, 4, 5; y: 1, 3, 2, 4.5, 4.5.
        let tied = [(1.0, 1.0), (2.0, 3.0), (2.0, 2.0), (3.0, 4.0), (4.0, 4.0)];
        let r = spearman(&tied).unwrap();
        assert!((r - 18.0 / 19.0).abs() < 1e-12, "{r}");
        assert_eq!(spearman(&[(1.0, 2.0), (2.0, 2.0), (3.0, 2.0)]), None);
        assert_eq!(spearman(&[(1.0, 2.0), (2.0, 3.0)]), None);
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

    /// The RMS's interval holds the sample's RMS and covers the true RMS of the norm of a
    /// standard normal 3-vector (sqrt(3): an error like a block's) close to 95 % of the time
    /// over 400 samples of 100, the trials of a rendered suite cell (the binomial's 3-sigma
    /// band around 0.95 is 0.917 to 0.983; the percentile bootstrap runs a little narrow, so
    /// the floor is 0.9).
    #[test]
    fn rms_interval_covers_the_true_rms() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let normal = rand_distr::StandardNormal;
        let norm = |rng: &mut rand_chacha::ChaCha8Rng| {
            (0..3)
                .map(|_| {
                    let x: f64 = normal.sample(rng);
                    x * x
                })
                .sum::<f64>()
                .sqrt()
        };
        let mut covered = 0;
        for _ in 0..400 {
            let sample: Vec<f64> = (0..100).map(|_| norm(&mut rng)).collect();
            let s = Summary::of(&sample).unwrap();
            let [lo, hi] = s.rms_ci95;
            assert!(lo <= s.rms && s.rms <= hi, "{lo} {} {hi}", s.rms);
            covered += usize::from(lo <= 3f64.sqrt() && 3f64.sqrt() <= hi);
        }
        let fraction = covered as f64 / 400.0;
        println!("RMS interval coverage {fraction}");
        assert!((0.9..=0.99).contains(&fraction), "{fraction}");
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
