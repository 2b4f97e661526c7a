//! Dot candidates: a tiled local threshold, run-length connected components, a shape test; and
//! the sub-pixel centre of one dot given its predicted ellipse.

use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};

use super::{DetectError, DetectorOptions, GrayImage};

/// Tile size of the local threshold, pixels.
const TILE: usize = 16;
/// Tiles on each side of a tile whose range sets its threshold (7 x 7 tiles, 112 px).
const REACH: usize = 3;
/// Most dot-like blobs considered (more is clutter or noise, not a board).
pub(super) const MAX_CANDIDATES: usize = 4000;

/// A dark, filled, elliptical blob: a dot candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Candidate {
    /// Centroid of the thresholded blob, pixels.
    pub centre: Point2<f64>,
    /// Thresholded area, pixels.
    pub area_px: f64,
}

/// Per-tile threshold halfway between the darkest and lightest sample of its neighbourhood, or
/// `-inf` where the neighbourhood's tile means differ by less than `min_contrast` (means of 256
/// samples, so image noise alone does not count as contrast).
fn tile_thresholds(image: &GrayImage, min_contrast: f32) -> (Vec<f32>, usize) {
    let (w, h) = (image.width, image.height);
    let (tw, th) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let (mut lo, mut hi, mut mean) = (Vec::new(), Vec::new(), Vec::new());
    for ty in 0..th {
        let rows = ty * TILE..((ty + 1) * TILE).min(h);
        for tx in 0..tw {
            let cols = tx * TILE..((tx + 1) * TILE).min(w);
            // One lane per column, folded down the tile's rows in registers (a loop that
            // vectorises: no sum runs along a row), then the lanes reduced. Compare-and-select
            // rather than `f32::min`/`max` (the samples are finite).
            let (mut a, mut b) = ([f32::INFINITY; TILE], [f32::NEG_INFINITY; TILE]);
            let mut s = [0.0f32; TILE];
            for y in rows.clone() {
                let chunk = &image.data[y * w + cols.start..y * w + cols.end];
                let mut fold = |i: usize, v: f32| {
                    a[i] = if v < a[i] { v } else { a[i] };
                    b[i] = if v > b[i] { v } else { b[i] };
                    s[i] += v;
                };
                // A whole tile's row has a length the compiler knows.
                match <&[f32; TILE]>::try_from(chunk) {
                    Ok(whole) => (0..TILE).for_each(|i| fold(i, whole[i])),
                    Err(_) => chunk.iter().enumerate().for_each(|(i, &v)| fold(i, v)),
                }
            }
            lo.push(a.into_iter().fold(f32::INFINITY, f32::min));
            hi.push(b.into_iter().fold(f32::NEG_INFINITY, f32::max));
            mean.push(s.into_iter().sum::<f32>() / (rows.len() * cols.len()) as f32);
        }
    }
    let dilate = |values: &[f32], pick: fn(f32, f32) -> f32| {
        let rows = dilate_axis(values, (tw, th), (1, tw), pick);
        dilate_axis(&rows, (th, tw), (tw, 1), pick)
    };
    let (lo, hi) = (dilate(&lo, f32::min), dilate(&hi, f32::max));
    let (mean_lo, mean_hi) = (dilate(&mean, f32::min), dilate(&mean, f32::max));
    let thresholds = (0..tw * th)
        .map(|k| {
            if mean_hi[k] - mean_lo[k] >= min_contrast {
                0.5 * (lo[k] + hi[k])
            } else {
                f32::NEG_INFINITY
            }
        })
        .collect();
    (thresholds, tw)
}

/// `pick` over the `REACH` neighbours on each side along one axis of a tile grid: `len` cells
/// along it and `lines` across, at `(step along, step across)` in `values`.
fn dilate_axis(
    values: &[f32],
    (len, lines): (usize, usize),
    (along, across): (usize, usize),
    pick: fn(f32, f32) -> f32,
) -> Vec<f32> {
    let mut out = values.to_vec();
    for line in 0..lines {
        for i in 0..len {
            let window = i.saturating_sub(REACH)..(i + REACH + 1).min(len);
            out[line * across + i * along] = window
                .map(|j| values[line * across + j * along])
                .reduce(pick)
                .unwrap_or(values[line * across + i * along]);
        }
    }
    out
}

/// Moments of one connected component.
#[derive(Debug, Clone, Copy)]
struct Moments {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

impl Moments {
    fn run(y: usize, a: usize, b: usize) -> Self {
        let n = (b - a + 1) as f64;
        let s = |k: f64| k * (k + 1.0) * (2.0 * k + 1.0) / 6.0;
        let sx = n * (a + b) as f64 * 0.5;
        let yf = y as f64;
        Self {
            n,
            sx,
            sy: n * yf,
            sxx: s(b as f64) - if a == 0 { 0.0 } else { s(a as f64 - 1.0) },
            sxy: yf * sx,
            syy: n * yf * yf,
            x0: a,
            x1: b,
            y0: y,
            y1: y,
        }
    }

    fn add(&mut self, o: &Moments) {
        self.n += o.n;
        self.sx += o.sx;
        self.sy += o.sy;
        self.sxx += o.sxx;
        self.sxy += o.sxy;
        self.syy += o.syy;
        self.x0 = self.x0.min(o.x0);
        self.x1 = self.x1.max(o.x1);
        self.y0 = self.y0.min(o.y0);
        self.y1 = self.y1.max(o.y1);
    }
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// The dark, filled, elliptical blobs of `image` that lie wholly inside it.
pub(super) fn candidates(
    image: &GrayImage,
    options: &DetectorOptions,
) -> Result<Vec<Candidate>, DetectError> {
    let (w, h) = (image.width, image.height);
    let (thresholds, tw) = tile_thresholds(image, options.min_contrast);
    if thresholds.iter().all(|t| *t == f32::NEG_INFINITY) {
        return Err(DetectError::Blank {
            min_contrast: options.min_contrast,
        });
    }
    // Runs of dark samples, row by row; each run is a node of the union-find.
    let mut runs: Vec<(usize, usize, usize)> = Vec::new();
    let mut parent: Vec<usize> = Vec::new();
    let mut previous = 0..0;
    let mut row_runs: Vec<(usize, usize)> = Vec::new();
    for y in 0..h {
        let row = &image.data[y * w..(y + 1) * w];
        let tile_row = &thresholds[(y / TILE) * tw..(y / TILE + 1) * tw];
        row_runs.clear();
        let mut open: Option<usize> = None;
        for (tx, chunk) in row.chunks(TILE).enumerate() {
            let (t, base) = (tile_row[tx], tx * TILE);
            if t == f32::NEG_INFINITY {
                if let Some(a) = open.take() {
                    row_runs.push((a, base - 1));
                }
                continue;
            }
            // Most chunks are plate or background: count the dark samples first (a loop
            // that vectorises) and walk the chunk only where a run may start or end in it.
            let dark = chunk.iter().filter(|&&v| v < t).count();
            if dark == 0 {
                if let Some(a) = open.take() {
                    row_runs.push((a, base - 1));
                }
                continue;
            }
            if dark == chunk.len() {
                open.get_or_insert(base);
                continue;
            }
            for (i, &v) in chunk.iter().enumerate() {
                match (v < t, open) {
                    (true, None) => open = Some(base + i),
                    (false, Some(a)) => {
                        row_runs.push((a, base + i - 1));
                        open = None;
                    }
                    _ => {}
                }
            }
        }
        if let Some(a) = open {
            row_runs.push((a, w - 1));
        }
        let start = runs.len();
        // 8-connected to the previous row's runs overlapping [a - 1, b + 1]; both rows are
        // sorted by x, so one pointer walks the previous row.
        let mut p = previous.start;
        for &(a, b) in &row_runs {
            let id = runs.len();
            runs.push((y, a, b));
            parent.push(id);
            while p < previous.end && runs[p].2 + 1 < a {
                p += 1;
            }
            let mut k = p;
            while k < previous.end && runs[k].1 <= b + 1 {
                let (ra, rb) = (find(&mut parent, k), find(&mut parent, id));
                if ra != rb {
                    parent[ra.max(rb)] = ra.min(rb);
                }
                k += 1;
            }
        }
        previous = start..runs.len();
    }
    let mut components: Vec<Option<Moments>> = vec![None; runs.len()];
    for (i, &(y, a, b)) in runs.iter().enumerate() {
        let root = find(&mut parent, i);
        let m = Moments::run(y, a, b);
        match &mut components[root] {
            Some(acc) => acc.add(&m),
            slot => *slot = Some(m),
        }
    }
    let max_area = (w * h) as f64 / 20.0;
    let mut out: Vec<Candidate> = components
        .into_iter()
        .flatten()
        .filter(|m| {
            m.n >= options.min_dot_area_px
                && m.n <= max_area
                && m.x0 > 0
                && m.y0 > 0
                && m.x1 + 1 < w
                && m.y1 + 1 < h
        })
        .filter_map(|m| {
            let (cx, cy) = (m.sx / m.n, m.sy / m.n);
            // Central second moments of the thresholded area (plus the pixel's own 1/12).
            let cov = Matrix2::new(
                m.sxx / m.n - cx * cx + 1.0 / 12.0,
                m.sxy / m.n - cx * cy,
                m.sxy / m.n - cx * cy,
                m.syy / m.n - cy * cy + 1.0 / 12.0,
            );
            let det = cov.determinant();
            let trace = cov.trace();
            if !(det > 0.0) {
                return None;
            }
            // A filled ellipse of area A has det(cov) = (A / 4 pi)^2.
            let fill = m.n / (4.0 * std::f64::consts::PI * det.sqrt());
            let disc = (0.25 * trace * trace - det).max(0.0).sqrt();
            let axis_ratio = ((0.5 * trace - disc) / (0.5 * trace + disc)).sqrt();
            (fill > 0.8 && fill < 1.2 && axis_ratio > 0.2).then_some(Candidate {
                centre: Point2::new(cx, cy),
                area_px: m.n,
            })
        })
        .collect();
    out.sort_by(|a, b| {
        (a.centre.y, a.centre.x)
            .partial_cmp(&(b.centre.y, b.centre.x))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(out)
}

/// The predicted image of one dot: its centre and the local affine map from board offsets
/// (metres) to pixel offsets.
pub(super) struct DotWindow {
    /// Where the dot's centroid is expected, pixels.
    pub centre: Point2<f64>,
    /// Pixels per metre of board offset (the homography's Jacobian at the dot).
    pub jacobian: Matrix2<f64>,
    /// Dot radius, metres.
    pub radius_m: f64,
    /// Distance from the dot's centre to the nearest edge of a neighbouring dot, metres.
    pub clearance_m: f64,
}

/// A dot measured to sub-pixel accuracy.
pub(super) struct MeasuredDot {
    /// Centroid of the dot's darkness, pixels (the area centroid of its image).
    pub centroid: Point2<f64>,
    /// The dot's area measured from its darkness, pixels.
    pub area_px: f64,
    /// First-order covariance of `centroid` from the image noise, whose level is the RMS of
    /// the plate ring about its fitted plane, px^2.
    pub covariance_px: Matrix2<f64>,
}

/// The standard deviation of Gaussian samples estimated from their median absolute deviation
/// (1.4826 MAD): robust to a minority of outliers. Reorders `samples`.
fn robust_sigma(samples: &mut [f64]) -> f64 {
    if samples.is_empty() {
        return 0.0;
    }
    let mid = samples.len() / 2;
    let median = *samples.select_nth_unstable_by(mid, f64::total_cmp).1;
    for v in samples.iter_mut() {
        *v = (*v - median).abs();
    }
    1.4826 * *samples.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// `P(Z > z)` for a standard normal `Z` (Abramowitz & Stegun 7.1.26, absolute error under
/// 1.5e-7); 0 for a non-finite or huge `z`.
fn upper_tail(z: f64) -> f64 {
    if !z.is_finite() {
        return if z < 0.0 { 1.0 } else { 0.0 };
    }
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erfc = poly * (-x * x).exp();
    if z >= 0.0 {
        0.5 * erfc
    } else {
        1.0 - 0.5 * erfc
    }
}

/// Centroid of `B - I` over the predicted ellipse of the dot grown by a margin, with `B` a plane
/// fitted to a ring of plate around it. `None` when the ring is not clean plate (an occluder, the
/// plate's edge, the image border) or the dot's darkness does not match its predicted area.
pub(super) fn measure(image: &GrayImage, window: &DotWindow) -> Option<MeasuredDot> {
    let j = window.jacobian;
    let j_inv = j.try_inverse()?;
    // Smallest pixels-per-metre over directions: margins in metres that are >= a pixel count.
    let svd = j.svd(false, false);
    let px_per_m = svd.singular_values.min();
    if !(px_per_m > 0.0) {
        return None;
    }
    let r = window.radius_m;
    let gap = window.clearance_m - r;
    if !(gap > 0.0) {
        return None;
    }
    let inner = r + (3.0 / px_per_m).min(0.45 * gap);
    let outer = (inner + (2.5 / px_per_m).max(0.25 * r)).min(r + 0.8 * gap);
    if outer <= inner {
        return None;
    }
    // One pass suffices: the window holds the whole dot and margin, and its plate part adds
    // nothing to the centroid, so a window centred a fraction of a pixel off does not bias it.
    let clear = (r + 2.0 / px_per_m).min(inner);
    let m = measure_at(image, &window.centre, &j, &j_inv, [r, clear, inner, outer])?;
    let predicted_area = std::f64::consts::PI * r * r * j.determinant().abs();
    let ratio = m.area_px / predicted_area;
    (ratio > 0.85 && ratio < 1.15).then_some(m)
}

fn measure_at(
    image: &GrayImage,
    centre: &Point2<f64>,
    j: &Matrix2<f64>,
    j_inv: &Matrix2<f64>,
    [radius, clear, inner, outer]: [f64; 4],
) -> Option<MeasuredDot> {
    let jj = j * j.transpose();
    let (ex, ey) = (outer * jj[(0, 0)].sqrt(), outer * jj[(1, 1)].sqrt());
    let (x0, x1) = ((centre.x - ex).floor(), (centre.x + ex).ceil());
    let (y0, y1) = ((centre.y - ey).floor(), (centre.y + ey).ceil());
    if !(x0 >= 0.0 && y0 >= 0.0 && x1 < image.width as f64 && y1 < image.height as f64) {
        return None;
    }
    let (x0, x1, y0, y1) = (x0 as usize, x1 as usize, y0 as usize, y1 as usize);
    // Squared board distance (m^2) of a pixel offset: d^T (J^-T J^-1) d.
    let q = j_inv.transpose() * j_inv;
    let (qxx, qxy, qyy) = (q[(0, 0)], q[(0, 1)] + q[(1, 0)], q[(1, 1)]);
    let rho = |x: usize, y: usize| -> (f64, Vector2<f64>) {
        let d = Vector2::new(x as f64 - centre.x, y as f64 - centre.y);
        (qxx * d.x * d.x + qxy * d.x * d.y + qyy * d.y * d.y, d)
    };
    let (core, clear, inner, outer) = (
        0.25 * radius * radius,
        clear * clear,
        inner * inner,
        outer * outer,
    );
    // Plane fit of the plate ring: normal equations in (1, dx, dy).
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    let mut ring = 0usize;
    let mut core_sum = 0.0;
    let mut core_n = 0usize;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (q, d) = rho(x, y);
            let v = f64::from(image.at(x, y));
            if q >= inner && q <= outer {
                let a = Vector3::new(1.0, d.x, d.y);
                normal += a * a.transpose();
                rhs += a * v;
                ring += 1;
            } else if q <= core {
                core_sum += v;
                core_n += 1;
            }
        }
    }
    if ring < 12 || core_n == 0 {
        return None;
    }
    let plane_fit = normal.cholesky()?;
    let plane = plane_fit.solve(&rhs);
    let mut residual_sq = 0.0;
    let mut ring_residuals: Vec<f64> = Vec::with_capacity(ring);
    let dark = core_sum / core_n as f64;
    let contrast = plane[0] - dark;
    // The plate's own shading is nearly flat across one dot; a steep plane means the ring holds
    // something else (an occluder, the plate's edge) that the fit has absorbed.
    let slope = plane[1].hypot(plane[2]) * ex.max(ey);
    if !(contrast > 0.0) || slope > 0.1 * contrast {
        return None;
    }
    // Everything from just outside the dot's edge to the ring must be clean plate: no sample far
    // darker than the plane (an occluder cutting the dot always covers plate next to it).
    let (mut outliers, mut checked) = (0usize, 0usize);
    // The weight is the normalised darkness w = 1 - I / B, so shading that multiplies the whole
    // image (uneven exposure, vignetting) does not weight one side of the dot. Moments for the
    // centroid's first-order covariance: with e = 1 / B^2 and u = I / B^2, a window sample's
    // noise moves c by -(d - c) / (B mass) and the plane's (covariance s^2 N^-1) by
    // sum u (d - c) (1, dx, dy) dplane / mass.
    let (mut mass, mut moment) = (0.0, Vector2::zeros());
    let (mut e0, mut e1, mut e2) = (0.0, Vector2::zeros(), Matrix2::zeros());
    let (mut u0, mut u1, mut u2) = (0.0, Vector2::zeros(), Matrix2::zeros());
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (q, d) = rho(x, y);
            let v = f64::from(image.at(x, y));
            let background = plane[0] + plane[1] * d.x + plane[2] * d.y;
            if q >= inner && q <= outer {
                residual_sq += (v - background).powi(2);
                ring_residuals.push(v - background);
            }
            if q >= clear && q <= outer {
                checked += 1;
                if background - v > 0.25 * contrast {
                    outliers += 1;
                }
            }
            if q < inner {
                let w = 1.0 - v / background;
                mass += w;
                moment += d * w;
                let dd = d * d.transpose();
                let e = 1.0 / (background * background);
                e0 += e;
                e1 += d * e;
                e2 += dd * e;
                let u = v * e;
                u0 += u;
                u1 += d * u;
                u2 += dd * u;
            }
        }
    }
    let noise_var = residual_sq / (ring_residuals.len().saturating_sub(3).max(1)) as f64;
    // Noise alone puts a few plate samples past the threshold when it is within a few sigma
    // (read noise over a twelfth of the contrast): allow what Gaussian noise explains, plus four
    // of its standard deviations. The noise is the ring residuals' median absolute deviation,
    // which an occluder in the ring does not inflate; its tens of dark samples still fail.
    let noise_explains = |ring_residuals: &mut [f64]| {
        let false_alarms =
            checked as f64 * upper_tail(0.25 * contrast / robust_sigma(ring_residuals));
        outliers <= checked / 1000 + (false_alarms + 4.0 * false_alarms.sqrt()).floor() as usize
    };
    let clean = outliers <= checked / 1000 || noise_explains(&mut ring_residuals);
    if !clean || !(mass > 0.0) || !(plane[0] > 0.0) {
        return None;
    }
    let c = moment / mass;
    let window = e2 - c * e1.transpose() - e1 * c.transpose() + c * c.transpose() * e0;
    let first = u1 - c * u0;
    let second = u2 - c * u1.transpose();
    let through_plane = nalgebra::Matrix2x3::new(
        first.x,
        second[(0, 0)],
        second[(0, 1)],
        first.y,
        second[(1, 0)],
        second[(1, 1)],
    );
    let plane_part = through_plane * plane_fit.inverse() * through_plane.transpose();
    Some(MeasuredDot {
        centroid: Point2::new(centre.x + c.x, centre.y + c.y),
        area_px: mass / (contrast / plane[0]),
        covariance_px: (window + plane_part) * (noise_var / (mass * mass)),
    })
}

#[cfg(test)]
mod tests {
    use super::{robust_sigma, upper_tail};

    #[test]
    fn robust_sigma_ignores_a_minority_of_outliers() {
        // Evenly spaced normal quantiles have sigma 1; a tenth replaced by -50 barely moves it.
        let mut clean: Vec<f64> = (1..400)
            .map(|i| {
                let p = i as f64 / 400.0;
                // Inverse of the tail by bisection: z with P(Z > z) = 1 - p.
                let (mut lo, mut hi) = (-6.0, 6.0);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if upper_tail(mid) > 1.0 - p {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                0.5 * (lo + hi)
            })
            .collect();
        let mut dirty = clean.clone();
        for v in dirty.iter_mut().step_by(10) {
            *v = -50.0;
        }
        assert!((robust_sigma(&mut clean) - 1.0).abs() < 0.02);
        assert!(robust_sigma(&mut dirty) < 1.25);
    }

    #[test]
    fn normal_tail_matches_tables() {
        for (z, p) in [
            (0.0, 0.5),
            (1.0, 0.158_655_25),
            (2.0, 0.022_750_13),
            (3.0, 0.001_349_90),
            (-1.0, 0.841_344_75),
        ] {
            assert!((upper_tail(z) - p).abs() < 2e-7, "{z}: {}", upper_tail(z));
        }
        assert_eq!(upper_tail(f64::INFINITY), 0.0);
    }
}
