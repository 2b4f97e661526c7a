//! The calibration board's pattern: a grid of circular dots with three larger marker dots in one
//! corner as the orientation cue, and its exact (analytic) image for reference.

use handeye_solver::detect::DotGrid;
use handeye_solver::{Board, Pose};
use nalgebra::{Point3, Vector3};

use crate::rig::{Camera, TrueRig};

/// A printed dot board: the solver's [`DotGrid`] layout (dot `id = row * cols + col` centred like
/// [`Board::grid`], three larger marker dots at ids 0, 1 and `cols`) on a plate with a border and
/// reflectances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DotBoard {
    /// Where the dots are and how large, target frame, metres.
    pub grid: DotGrid,
    /// Plate border beyond the outer dot centres, metres.
    pub margin_m: f64,
    /// Reflectance of the plate, 0-1.
    pub plate_albedo: f64,
    /// Reflectance of the dots, 0-1.
    pub dot_albedo: f64,
}

impl DotBoard {
    /// The reference board: [`DotGrid::reference`] with a 30 mm border, plate 0.9, dots 0.1.
    pub fn reference() -> Self {
        Self {
            grid: DotGrid::reference(),
            margin_m: 0.030,
            plate_albedo: 0.9,
            dot_albedo: 0.1,
        }
    }

    /// The board model the solver uses: the dot centres by id.
    pub fn model(&self) -> Board {
        self.grid.model()
    }

    /// Half extents of the plate in its plane, metres.
    pub fn half_extents_m(&self) -> (f64, f64) {
        let g = &self.grid;
        (
            0.5 * (g.cols as f64 - 1.0) * g.pitch_m + self.margin_m,
            0.5 * (g.rows as f64 - 1.0) * g.pitch_m + self.margin_m,
        )
    }

    /// Signed distance (m) from a point of the board plane to the nearest dot's edge (negative
    /// inside a dot), the same function the shader evaluates.
    pub fn dot_distance(&self, x: f64, y: f64) -> f64 {
        let g = &self.grid;
        let ox = -0.5 * (g.cols as f64 - 1.0) * g.pitch_m;
        let oy = -0.5 * (g.rows as f64 - 1.0) * g.pitch_m;
        let c = ((x - ox) / g.pitch_m)
            .round()
            .clamp(0.0, g.cols as f64 - 1.0);
        let r = ((y - oy) / g.pitch_m)
            .round()
            .clamp(0.0, g.rows as f64 - 1.0);
        let id = r as usize * g.cols + c as usize;
        (x - (ox + c * g.pitch_m)).hypot(y - (oy + r * g.pitch_m)) - g.radius_m(id)
    }

    /// The analytic reference image of the board alone (no arm) in `camera` of the rig as
    /// built: each pixel's exact plate/dot coverage by `samples` x `samples` rays per pixel
    /// (through the lens's distortion), in f64; `background` where no ray hits the plate.
    pub fn reference_image(
        &self,
        rig: &TrueRig,
        left_cam_from_target: &Pose,
        camera: Camera,
        samples: usize,
        background: f64,
    ) -> Vec<f64> {
        let Some(camera_from_left) = rig.camera_from_left(camera) else {
            return Vec::new();
        };
        let cam_from_target = camera_from_left * left_cam_from_target;
        let target_from_cam = cam_from_target.inverse();
        let o = cam_from_target.translation.vector;
        let n: Vector3<f64> = cam_from_target.rotation * Vector3::z();
        let (hx, hy) = self.half_extents_m();
        let (w, h) = rig.image_size();
        let (w, h) = (w as usize, h as usize);
        let mut out = vec![background; w * h];
        for v in 0..h {
            for u in 0..w {
                let mut sum = 0.0;
                for i in 0..samples {
                    for j in 0..samples {
                        let su = u as f64 + (i as f64 + 0.5) / samples as f64 - 0.5;
                        let sv = v as f64 + (j as f64 + 0.5) / samples as f64 - 0.5;
                        let Some(dir) = rig.ray(camera, su, sv) else {
                            sum += background;
                            continue;
                        };
                        let denom = dir.dot(&n);
                        let t = o.dot(&n) / denom;
                        let q = target_from_cam * Point3::from(dir * t);
                        sum += if !(t > 0.0) || q.x.abs() > hx || q.y.abs() > hy {
                            background
                        } else if self.dot_distance(q.x, q.y) < 0.0 {
                            self.dot_albedo
                        } else {
                            self.plate_albedo
                        };
                    }
                }
                out[v * w + u] = sum / (samples * samples) as f64;
            }
        }
        out
    }
}
