//! The camera clock's offset from the robot's, from the angular speeds of the two streams.

use super::{PoseStream, TimeError};

/// How [`estimate_offset`] searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetOptions {
    /// The widest offset searched either way, seconds. Default: 0.2 (KinHEC's offsets reach
    /// 200 ms).
    pub max_offset_s: f64,
    /// The search grid's step, seconds; the peak is placed between grid points by a parabola.
    /// Default: 0.001.
    pub step_s: f64,
}

impl Default for OffsetOptions {
    fn default() -> Self {
        Self {
            max_offset_s: 0.2,
            step_s: 0.001,
        }
    }
}

/// The camera clock minus the robot clock that matches the two streams best.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetEstimate {
    /// The offset, seconds: a frame stamped `s` by the camera was taken at `s - offset_s` on
    /// the robot's clock.
    pub offset_s: f64,
    /// Its standard error, seconds: the block jackknife over ten contiguous tenths of the
    /// camera intervals (each left out in turn, the offset searched again near the estimate).
    pub sigma_s: f64,
    /// The correlation of the two angular-speed series at the offset (1: a perfect match).
    pub correlation: f64,
    /// The camera intervals compared.
    pub intervals: usize,
}

/// Fewest camera intervals compared.
const MIN_INTERVALS: usize = 10;

/// The offset of the camera stream's clock from the robot stream's (the camera's poses of the
/// board, or of anything the flange moves rigidly, against the robot's flange poses; either
/// set-up). Each camera interval between consecutive frames turns through the same angle as
/// the flange over the same interval of true time, from any frame of reference; so for each
/// offset on a grid of `options.step_s` within `+/-options.max_offset_s`, the camera's
/// angular speed over its intervals is correlated with the robot's over the same intervals
/// moved by the offset (the robot's poses interpolated, [`PoseStream::at`]), and the best
/// offset is refined by the parabola through the correlation at it and its two neighbours.
/// Only the camera intervals inside the robot's span at every offset searched are compared.
/// The standard error is the block jackknife's (each tenth of the intervals left out).
/// Fails where fewer than 10 are, where the camera's angular speed barely varies, or where
/// the best match lies at the edge of the search.
pub fn estimate_offset(
    robot: &PoseStream,
    camera: &PoseStream,
    options: &OffsetOptions,
) -> Result<OffsetEstimate, TimeError> {
    let (max, step) = (options.max_offset_s, options.step_s);
    if !(max > 0.0 && step > 0.0 && step < max && max.is_finite()) {
        return Err(TimeError::Stream {
            reason: format!("offset search of +/-{max} s in steps of {step} s"),
        });
    }
    let (start, end) = robot.span_s();
    let times = camera.times_s();
    // The camera intervals whose ends stay inside the robot's span at every offset.
    let usable: Vec<usize> = (0..times.len() - 1)
        .filter(|&k| times[k] - max >= start && times[k + 1] + max <= end)
        .collect();
    if usable.len() < MIN_INTERVALS {
        return Err(TimeError::TooShort {
            usable: usable.len(),
            need: MIN_INTERVALS,
            max_offset_ms: max * 1e3,
        });
    }
    let poses = camera.poses();
    let camera_speed: Vec<f64> = usable
        .iter()
        .map(|&k| {
            (poses[k].rotation.inverse() * poses[k + 1].rotation).angle()
                / (times[k + 1] - times[k])
        })
        .collect();
    let spread = standard_deviation(&camera_speed);
    if !(spread > 1e-3f64.to_radians()) {
        return Err(TimeError::NoMotion {
            spread_deg_s: spread.to_degrees(),
        });
    }
    let steps = (max / step).floor() as i64;
    let intervals: Vec<usize> = (0..usable.len()).collect();
    let search = Search {
        robot,
        times,
        usable: &usable,
        camera_speed: &camera_speed,
        step,
    };
    let (offset_s, correlation, best) = search.peak(&intervals, -steps, steps)?;
    if best == -steps || best == steps {
        return Err(TimeError::AtTheEdge {
            offset_ms: best as f64 * step * 1e3,
            max_offset_ms: max * 1e3,
        });
    }
    // The block jackknife: each tenth of the intervals left out, the peak searched again
    // within 20 steps of the estimate's.
    const BLOCKS: usize = 10;
    let n = intervals.len();
    let leave_outs: Vec<f64> = (0..BLOCKS)
        .filter_map(|b| {
            let kept: Vec<usize> = intervals
                .iter()
                .copied()
                .filter(|&i| i * BLOCKS / n != b)
                .collect();
            search
                .peak(&kept, best - 20, best + 20)
                .ok()
                .map(|(o, _, _)| o)
        })
        .collect();
    let sigma_s = if leave_outs.len() == BLOCKS {
        let mean = leave_outs.iter().sum::<f64>() / BLOCKS as f64;
        let spread = leave_outs.iter().map(|o| (o - mean).powi(2)).sum::<f64>();
        ((BLOCKS - 1) as f64 / BLOCKS as f64 * spread).sqrt()
    } else {
        f64::INFINITY
    };
    Ok(OffsetEstimate {
        offset_s,
        sigma_s,
        correlation,
        intervals: n,
    })
}

/// The correlation search over the camera intervals `usable` (by index into the camera
/// stream) with their angular speeds `camera_speed`, on a grid of `step` seconds.
struct Search<'a> {
    robot: &'a PoseStream,
    times: &'a [f64],
    usable: &'a [usize],
    camera_speed: &'a [f64],
    step: f64,
}

impl Search<'_> {
    /// The correlation of the camera's angular speed over the intervals `chosen` (indices into
    /// `usable`) with the robot's over the same intervals `offset` seconds earlier.
    fn correlation_at(&self, chosen: &[usize], offset: f64) -> f64 {
        let (camera, robot): (Vec<f64>, Vec<f64>) = chosen
            .iter()
            .map(|&i| {
                let k = self.usable[i];
                let (a, b) = (self.times[k] - offset, self.times[k + 1] - offset);
                let robot = match (self.robot.at(a), self.robot.at(b)) {
                    (Some(p), Some(q)) => (p.rotation.inverse() * q.rotation).angle() / (b - a),
                    _ => f64::NAN,
                };
                (self.camera_speed[i], robot)
            })
            .unzip();
        pearson(&camera, &robot)
    }

    /// The best offset on the grid points `from..=to` (in steps) for the intervals `chosen`,
    /// refined by the parabola through it and its neighbours: the offset (seconds), the
    /// correlation there and the grid point.
    fn peak(&self, chosen: &[usize], from: i64, to: i64) -> Result<(f64, f64, i64), TimeError> {
        let grid: Vec<(i64, f64)> = (from..=to)
            .map(|i| (i, self.correlation_at(chosen, i as f64 * self.step)))
            .collect();
        let best = (0..grid.len())
            .filter(|&i| grid[i].1.is_finite())
            .max_by(|&i, &j| grid[i].1.total_cmp(&grid[j].1))
            .ok_or(TimeError::NoMotion { spread_deg_s: 0.0 })?;
        let (point, c) = grid[best];
        let shift = if best > 0 && best + 1 < grid.len() {
            // The vertex of the parabola through the peak and its neighbours.
            let (l, r) = (grid[best - 1].1, grid[best + 1].1);
            let curvature = l - 2.0 * c + r;
            if curvature < 0.0 {
                (0.5 * (l - r) / curvature).clamp(-0.5, 0.5)
            } else {
                0.0
            }
        } else {
            0.0
        };
        Ok(((point as f64 + shift) * self.step, c, point))
    }
}

/// The standard deviation of `x` (population).
fn standard_deviation(x: &[f64]) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
}

/// Pearson's correlation of `x` and `y` (equal lengths); NaN where either is constant or `y`
/// holds a NaN.
fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx).powi(2);
        syy += (b - my).powi(2);
    }
    sxy / (sxx * syy).sqrt()
}
