//! Identifying the candidates: the marker L, growth over grid neighbours, sub-pixel measurement
//! and perspective correction, with a homography refitted as the board fills in.

use nalgebra::{Matrix3, Point2, Point3};

use super::blobs::{self, Candidate, DotWindow, MAX_CANDIDATES};
use super::homography::{apply, circle_image_centre, fit_affine, fit_homography, jacobian};
use super::{BoardDetection, DetectError, DetectedPoint, DetectorOptions, DotGrid, GrayImage};
use crate::camera::Camera;

/// A candidate whose area exceeds this multiple of the median of its 8 nearest neighbours' is
/// marker-sized (markers have twice a dot's area; perspective across a steep board shrinks that).
const MARKER_AREA_RATIO: f64 = 1.4;

/// Farthest jump, in grid steps, from identified dots to a predicted one across a gap.
const MAX_REACH: usize = 3;

/// Board position (metres, target frame) of dot `id`.
fn board_xy(grid: &DotGrid, id: usize) -> Point2<f64> {
    let (col, row) = ((id % grid.cols) as f64, (id / grid.cols) as f64);
    Point2::new(
        (col - 0.5 * (grid.cols as f64 - 1.0)) * grid.pitch_m,
        (row - 0.5 * (grid.rows as f64 - 1.0)) * grid.pitch_m,
    )
}

/// Whether some dot within `reach` grid steps (Chebyshev distance) of `id` is assigned.
fn near_assigned(grid: &DotGrid, owner: &[Option<usize>], id: usize, reach: usize) -> bool {
    let (col, row) = (id % grid.cols, id / grid.cols);
    let cols = col.saturating_sub(reach)..(col + reach + 1).min(grid.cols);
    let rows = row.saturating_sub(reach)..(row + reach + 1).min(grid.rows);
    rows.flat_map(|r| cols.clone().map(move |c| r * grid.cols + c))
        .any(|n| n != id && owner[n].is_some())
}

/// Distance from the centre of dot `id` to the nearest edge of a 4-neighbour, metres.
fn clearance(grid: &DotGrid, id: usize) -> f64 {
    let (col, row) = (id % grid.cols, id / grid.cols);
    let mut nearest = f64::INFINITY;
    let mut consider = |c: usize, r: usize| {
        nearest = nearest.min(grid.pitch_m - grid.radius_m(r * grid.cols + c));
    };
    if col > 0 {
        consider(col - 1, row);
    }
    if col + 1 < grid.cols {
        consider(col + 1, row);
    }
    if row > 0 {
        consider(col, row - 1);
    }
    if row + 1 < grid.rows {
        consider(col, row + 1);
    }
    nearest
}

fn cross(a: &nalgebra::Vector2<f64>, b: &nalgebra::Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The candidates `[corner, +x, +y]` that form the marker L.
fn find_markers(candidates: &[Candidate]) -> Result<[usize; 3], DetectError> {
    let n = candidates.len();
    // Each candidate's 8 nearest others (brute force; n is bounded).
    let nearest: Vec<Vec<usize>> = (0..n)
        .map(|i| {
            let mut others: Vec<(f64, usize)> = (0..n)
                .filter(|&k| k != i)
                .map(|k| {
                    (
                        (candidates[k].centre - candidates[i].centre).norm_squared(),
                        k,
                    )
                })
                .collect();
            let keep = others.len().min(8);
            if keep > 0 {
                others.select_nth_unstable_by(keep - 1, |a, b| a.0.total_cmp(&b.0));
            }
            others.truncate(keep);
            others.sort_by(|a, b| a.0.total_cmp(&b.0));
            others.into_iter().map(|(_, k)| k).collect()
        })
        .collect();
    let is_marker: Vec<bool> = (0..n)
        .map(|i| {
            let mut areas: Vec<f64> = nearest[i].iter().map(|&k| candidates[k].area_px).collect();
            if areas.len() < 4 {
                return false;
            }
            areas.sort_by(f64::total_cmp);
            candidates[i].area_px > MARKER_AREA_RATIO * areas[areas.len() / 2]
        })
        .collect();
    let markers = is_marker.iter().filter(|m| **m).count();
    let mut found = Vec::new();
    for corner in (0..n).filter(|&i| is_marker[i]) {
        let c = candidates[corner].centre;
        let close: Vec<usize> = nearest[corner]
            .iter()
            .take(5)
            .copied()
            .filter(|&k| is_marker[k])
            .collect();
        for (ia, &a) in close.iter().enumerate() {
            for &b in &close[ia + 1..] {
                let (va, vb) = (candidates[a].centre - c, candidates[b].centre - c);
                let (la, lb) = (va.norm(), vb.norm());
                let angle = (va.dot(&vb) / (la * lb))
                    .clamp(-1.0, 1.0)
                    .acos()
                    .to_degrees();
                let sizes = [a, b].map(|k| candidates[k].area_px / candidates[corner].area_px);
                if !(la / lb > 0.3 && la / lb < 3.3 && angle > 25.0 && angle < 155.0)
                    || sizes.iter().any(|s| !(*s > 0.5 && *s < 2.0))
                {
                    continue;
                }
                // The board's front face is seen, so +x, +y keep their image handedness.
                let (x, y) = if cross(&va, &vb) < 0.0 {
                    (a, b)
                } else {
                    (b, a)
                };
                // The ordinary dot completing the parallelogram must be there.
                let fourth = candidates[x].centre + (candidates[y].centre - c);
                let tolerance = 0.25 * la.min(lb);
                let completed = (0..n)
                    .any(|k| !is_marker[k] && (candidates[k].centre - fourth).norm() < tolerance);
                if completed {
                    found.push([corner, x, y]);
                }
            }
        }
    }
    match found.len() {
        1 => Ok(found[0]),
        0 => Err(DetectError::NoMarkers {
            candidates: n,
            markers,
        }),
        count => Err(DetectError::AmbiguousMarkers { count }),
    }
}

/// The board map from the identified points: affine until enough spread, then a homography.
fn fit_map(board: &[Point2<f64>], image: &[Point2<f64>]) -> Option<Matrix3<f64>> {
    if board.len() >= 6 {
        fit_homography(board, image).or_else(|| fit_affine(board, image))
    } else {
        fit_affine(board, image)
    }
}

fn pairs(
    assigned: &[(usize, Point2<f64>)],
    grid: &DotGrid,
) -> (Vec<Point2<f64>>, Vec<Point2<f64>>) {
    assigned
        .iter()
        .map(|(id, p)| (board_xy(grid, *id), *p))
        .unzip()
}

/// Identifies `candidates` as dots of `grid` and measures each identified dot. Through a
/// `camera` with a lens, the homography is fitted in the undistorted (pinhole) image, where the
/// board's image is one, and each dot's centroid is corrected by the difference between the
/// image of its centre and the area centroid of its image through the lens.
pub(super) fn identify(
    image: &GrayImage,
    candidates: &[Candidate],
    grid: &DotGrid,
    options: &DetectorOptions,
    camera: Option<&Camera>,
) -> Result<BoardDetection, DetectError> {
    if candidates.len() > MAX_CANDIDATES {
        return Err(DetectError::NoMarkers {
            candidates: candidates.len(),
            markers: 0,
        });
    }
    let markers = find_markers(candidates)?;
    let count = grid.cols * grid.rows;
    let mut owner: Vec<Option<usize>> = vec![None; count];
    let mut used = vec![false; candidates.len()];
    for (id, &k) in grid.markers().iter().zip(&markers) {
        owner[*id] = Some(k);
        used[k] = true;
    }
    let assigned_points = |owner: &[Option<usize>]| -> Vec<(usize, Point2<f64>)> {
        owner
            .iter()
            .enumerate()
            .filter_map(|(id, k)| k.map(|k| (id, candidates[k].centre)))
            .collect()
    };
    let too_few = |found: usize| DetectError::TooFewPoints {
        image: "the image",
        found,
        need: options.min_points,
    };
    // Growth: ring by ring over unassigned neighbours of assigned dots; where a ring adds
    // nothing (an occluder across the board), reach up to `MAX_REACH` steps across the gap.
    let mut reach = 1;
    loop {
        let (board, pixels) = pairs(&assigned_points(&owner), grid);
        let h = fit_map(&board, &pixels).ok_or_else(|| too_few(board.len()))?;
        let frontier: Vec<usize> = (0..count)
            .filter(|&id| owner[id].is_none() && near_assigned(grid, &owner, id, reach))
            .collect();
        let mut accepted = Vec::new();
        for id in frontier {
            let xy = board_xy(grid, id);
            let (Some(predicted), Some(j)) = (apply(&h, &xy), jacobian(&h, &xy)) else {
                continue;
            };
            let pitch_px = grid.pitch_m * j.column(0).norm().min(j.column(1).norm());
            let mut best = (f64::INFINITY, usize::MAX);
            let mut second = f64::INFINITY;
            for (k, c) in candidates.iter().enumerate() {
                let d = (c.centre - predicted).norm();
                if d < best.0 {
                    second = best.0;
                    best = (d, k);
                } else if d < second {
                    second = d;
                }
            }
            let (d, k) = best;
            if k == usize::MAX || used[k] || d > options.match_fraction * pitch_px {
                continue;
            }
            if second < 0.5 * pitch_px {
                continue;
            }
            let r = grid.radius_m(id);
            let predicted_area = std::f64::consts::PI * r * r * j.determinant().abs();
            let ratio = candidates[k].area_px / predicted_area;
            if ratio > 0.6 && ratio < 1.6 {
                accepted.push((id, k));
            }
        }
        // A candidate claimed by two cells in one ring goes to neither.
        let mut claimed = vec![0u8; candidates.len()];
        for &(_, k) in &accepted {
            claimed[k] = claimed[k].saturating_add(1);
        }
        let mut grew = false;
        for (id, k) in accepted {
            if claimed[k] == 1 {
                owner[id] = Some(k);
                used[k] = true;
                grew = true;
            }
        }
        if grew {
            reach = 1;
        } else if reach < MAX_REACH && board.len() >= 6 {
            reach += 1;
        } else {
            break;
        }
    }
    let identified = owner.iter().filter(|o| o.is_some()).count();
    let coarse = assigned_points(&owner);
    let (board, pixels) = pairs(&coarse, grid);
    let mut h = fit_map(&board, &pixels).ok_or_else(|| too_few(identified))?;
    // Sub-pixel measurement, then perspective correction with a refitted homography.
    let mut measured = Vec::new();
    for &(id, coarse_px) in &coarse {
        let xy = board_xy(grid, id);
        let Some(j) = jacobian(&h, &xy) else { continue };
        let window = DotWindow {
            centre: coarse_px,
            jacobian: j,
            radius_m: grid.radius_m(id),
            clearance_m: clearance(grid, id),
        };
        if let Some(m) = blobs::measure(image, &window) {
            measured.push((id, m.centroid, m.area_px, m.covariance_px));
        }
    }
    // `corrected[i]` is `measured[i]`'s centroid moved by the current perspective correction.
    let mut corrected: Vec<Point2<f64>> = measured.iter().map(|m| m.1).collect();
    let mut rms = f64::INFINITY;
    for pass in 0..4 {
        let board: Vec<Point2<f64>> = measured.iter().map(|m| board_xy(grid, m.0)).collect();
        if board.len() < options.min_points.max(6) {
            return Err(too_few(board.len()));
        }
        // Through a lens the board's image is a homography of it in the undistorted image.
        let pinhole: std::borrow::Cow<[Point2<f64>]> = match camera {
            None => (&corrected[..]).into(),
            Some(camera) => corrected
                .iter()
                .map(|p| to_pinhole(camera, p).unwrap_or(Point2::new(f64::NAN, f64::NAN)))
                .collect::<Vec<_>>()
                .into(),
        };
        h = fit_homography(&board, &pinhole).ok_or_else(|| too_few(board.len()))?;
        let residuals: Vec<f64> = board
            .iter()
            .zip(pinhole.iter())
            .map(|(b, p)| apply(&h, b).map_or(f64::INFINITY, |q| (q - p).norm()))
            .map(|r| if r.is_nan() { f64::INFINITY } else { r })
            .collect();
        rms = (residuals.iter().map(|r| r * r).sum::<f64>() / residuals.len() as f64).sqrt();
        // Drop outliers (a dot measured wrongly is left out, never kept under a wrong id).
        let mut sorted = residuals.clone();
        sorted.sort_by(f64::total_cmp);
        let tolerance = (6.0 * 1.4826 * sorted[sorted.len() / 2]).max(0.5);
        let before = measured.len();
        let mut keep = residuals.iter().map(|r| *r <= tolerance);
        measured.retain(|_| keep.next().unwrap_or(false));
        corrected = measured
            .iter()
            .filter_map(|&(id, centroid, _, _)| {
                if !options.correct_perspective {
                    return Some(centroid);
                }
                let xy = board_xy(grid, id);
                let radius = grid.radius_m(id);
                match camera {
                    None => {
                        let centre = circle_image_centre(&h, &xy, radius)?;
                        Some(centroid + (apply(&h, &xy)? - centre))
                    }
                    Some(camera) => {
                        let image = through_lens(camera, &apply(&h, &xy)?)?;
                        Some(centroid + (image - dot_area_centroid(camera, &h, &xy, radius)?))
                    }
                }
            })
            .collect();
        if corrected.len() != measured.len() {
            return Err(DetectError::Geometry(crate::HandEyeError::Geometry {
                reason: "the board's homography is singular".into(),
            }));
        }
        if pass >= 1 && measured.len() == before {
            break;
        }
    }
    if measured.len() < options.min_points {
        return Err(too_few(measured.len()));
    }
    let points: Vec<DetectedPoint> = measured
        .iter()
        .zip(&corrected)
        .map(|(&(id, _, _, covariance_px), &pixel)| DetectedPoint {
            id,
            pixel,
            covariance_px,
        })
        .collect();
    Ok(BoardDetection {
        unidentified: candidates.len().saturating_sub(points.len()),
        points,
        image_from_board: h,
        homography_rms_px: rms,
    })
}

/// Rings and spokes of the quadrature of [`dot_area_centroid`].
const CENTROID_RINGS: usize = 6;
const CENTROID_SPOKES: usize = 16;

/// The area centroid of the image through `camera`'s lens of the disk of `radius` about board
/// point `c`, the board imaged into the undistorted image by `h`: what the detector's centroid
/// measures there (midpoint rule over rings and spokes of the disk, each cell weighed by its
/// image's area from the map's Jacobian by central differences).
fn dot_area_centroid(
    camera: &Camera,
    h: &Matrix3<f64>,
    c: &Point2<f64>,
    radius: f64,
) -> Option<Point2<f64>> {
    let image = |b: Point2<f64>| through_lens(camera, &apply(h, &b)?);
    let step = 1e-3 * radius;
    let (mut sum, mut weight) = (nalgebra::Vector2::zeros(), 0.0);
    for i in 0..CENTROID_RINGS {
        let rho = radius * (i as f64 + 0.5) / CENTROID_RINGS as f64;
        for k in 0..CENTROID_SPOKES {
            let theta = std::f64::consts::TAU * (k as f64 + 0.5) / CENTROID_SPOKES as f64;
            let b = c + nalgebra::Vector2::new(theta.cos(), theta.sin()) * rho;
            let dx = image(b + nalgebra::Vector2::new(step, 0.0))?
                - image(b - nalgebra::Vector2::new(step, 0.0))?;
            let dy = image(b + nalgebra::Vector2::new(0.0, step))?
                - image(b - nalgebra::Vector2::new(0.0, step))?;
            // The cell's board area is rho d(rho) d(theta), its image's that times |det J|.
            let w = rho * (dx.x * dy.y - dx.y * dy.x).abs();
            sum += image(b)?.coords * w;
            weight += w;
        }
    }
    (weight > 0.0).then(|| Point2::from(sum / weight))
}

/// The pixel an ideal pinhole of `camera`'s intrinsics would see where the lens put `pixel`.
fn to_pinhole(camera: &Camera, pixel: &Point2<f64>) -> Option<Point2<f64>> {
    let x = camera.undistort(pixel).ok()?;
    Some(camera.intrinsics.pixel_of(&x.coords))
}

/// The pixel the lens puts where an ideal pinhole of `camera`'s intrinsics sees `pinhole`.
fn through_lens(camera: &Camera, pinhole: &Point2<f64>) -> Option<Point2<f64>> {
    let x = camera.intrinsics.distorted_of(pinhole);
    camera.project(&Point3::new(x.x, x.y, 1.0)).ok()
}
