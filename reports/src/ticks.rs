//! Axis tick values and labels: log axes keyed at the swept values or at 1, 2 and 5 per decade,
//! labels of three significant digits in one notation per axis, linear labels with the decimals
//! their spacing needs.

/// A log-axis tick label: three significant digits without trailing zeros, scientific below
/// 0.001 and from 10^5.
pub(crate) fn tick(v: f64) -> String {
    if !(v > 0.0) {
        return format!("{v}");
    }
    let exponent = v.log10().floor();
    if !(-3.0..5.0).contains(&exponent) {
        return format!("{v:.1e}");
    }
    let decimals = (2.0 - exponent).max(0.0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// Whether an axis with the tick values `ticks` labels them all in scientific notation: where
/// any of them would be on its own ([`tick`]: below 0.001 or from 10^5), so that one axis never
/// mixes `5.0e-4` with `0.001`.
pub(crate) fn scientific_axis(ticks: &[f64]) -> bool {
    ticks
        .iter()
        .any(|&v| v > 0.0 && !(-3.0..5.0).contains(&v.log10().floor()))
}

/// A tick label on an axis that [`scientific_axis`] says is scientific (`5.0e-4`, `1.0e-3`), or
/// else as [`tick`] writes it.
pub(crate) fn axis_tick(v: f64, scientific: bool) -> String {
    if scientific && v > 0.0 {
        format!("{v:.1e}")
    } else {
        tick(v)
    }
}

/// A tick label of a linear axis from 0 to `top`: the decimals its tick spacing needs and no
/// more (`50`, `2.5`, `0.05`), never `50.00`.
pub(crate) fn linear_tick(v: f64, top: f64) -> String {
    let decimals = if top > 0.0 {
        (1.0 - (top / 5.0).log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        0
    };
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// `v` to three significant digits without trailing zeros, scientific below 0.001 and from
/// 10^5 (as the log axes label their ticks): for figures whose scale is not known in advance.
pub fn significant(v: f64) -> String {
    tick(v)
}

/// Ticks of a log x axis: the swept values themselves (at most 12, spread evenly).
pub(crate) fn x_ticks(points: &[(f64, f64)]) -> Vec<f64> {
    let mut x: Vec<f64> = points.iter().map(|p| p.0).collect();
    x.sort_by(f64::total_cmp);
    x.dedup();
    let step = x.len().div_ceil(12).max(1);
    x.into_iter().step_by(step).collect()
}

/// Ticks of a log axis at 1, 2 and 5 times each power of ten in `[lo, hi]`, thinned to the
/// powers of ten when that makes more than 12.
pub(crate) fn decade_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let all: Vec<f64> = (first..=last)
        .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
        .filter(|v| (lo..=hi).contains(v))
        .collect();
    if all.len() > 12 {
        all.into_iter()
            .filter(|v| (v.log10() - v.log10().round()).abs() < 1e-9)
            .collect()
    } else {
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_short() {
        let cases = [
            (0.01, "0.01"),
            (0.005, "0.005"),
            (0.0001, "1.0e-4"),
            (2.5, "2.5"),
            (100.0, "100"),
            (1e6, "1.0e6"),
        ];
        for (v, text) in cases {
            assert_eq!(tick(v), text);
        }
    }

    #[test]
    fn one_axis_has_one_notation() {
        let ticks = decade_ticks(4e-4, 2e-2);
        assert!(scientific_axis(&ticks));
        let labels: Vec<String> = ticks.iter().map(|&v| axis_tick(v, true)).collect();
        assert_eq!(labels[..3], ["5.0e-4", "1.0e-3", "2.0e-3"]);
        let plain = decade_ticks(0.01, 2.0);
        assert!(!scientific_axis(&plain));
        assert_eq!(axis_tick(0.05, false), "0.05");
        for (v, top, text) in [(50.0, 60.0, "50"), (2.5, 4.0, "2.5"), (0.05, 0.2, "0.05")] {
            assert_eq!(linear_tick(v, top), text, "{v} on an axis to {top}");
        }
    }
}
