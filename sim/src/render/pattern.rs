//! The printed calibration board: its [`Target`] (the seed's dot grid, with three larger
//! marker dots in one corner as the orientation cue, a chessboard, or a ChArUco board as
//! OpenCV draws it) on a plate with a border
//! and reflectances, and its exact (analytic) image for reference.

use handeye_solver::target::{Chessboard, Target};
use handeye_solver::{Board, Pose};
use nalgebra::{Point3, Vector3};

use crate::rig::{Camera, TrueRig};

/// A printed board: the solver's [`Target`] layout (point `id = row * cols + col` centred like
/// [`Board::grid`]) in ink on a plate with a border.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrintedBoard {
    /// What is printed and where, target frame, metres.
    pub target: Target,
    /// Plate border beyond the outermost dot centres or the squares' field, metres.
    pub margin_m: f64,
    /// Reflectance of the plate, 0-1.
    pub plate_albedo: f64,
    /// Reflectance of the ink (the dots, the black squares), 0-1.
    pub ink_albedo: f64,
}

impl PrintedBoard {
    /// The reference board: [`Target::reference`] with a 30 mm border, plate 0.9, dots 0.1.
    pub fn reference() -> Self {
        Self {
            target: Target::reference(),
            margin_m: 0.030,
            plate_albedo: 0.9,
            ink_albedo: 0.1,
        }
    }

    /// The board model the solver uses: the points by id.
    pub fn model(&self) -> Board {
        self.target.model()
    }

    /// Half extents of the plate in its plane, metres.
    pub fn half_extents_m(&self) -> (f64, f64) {
        let (hx, hy) = self.target.half_extents_m();
        (hx + self.margin_m, hy + self.margin_m)
    }

    /// Whether the board point `(x, y)` (metres, on the plate) is inked: inside a dot, on a
    /// black square, or on a marker's border or black bit.
    pub fn inked(&self, x: f64, y: f64) -> bool {
        match &self.target {
            Target::Dots(grid) => dot_distance(grid, x, y) < 0.0,
            Target::Chessboard(board) => board
                .square_at(x, y)
                .is_some_and(|(i, j)| Chessboard::is_black(i, j)),
            Target::Charuco(board) => board.inked(x, y),
        }
    }

    /// The analytic reference image of the board alone (no arm) in `camera` of the rig as
    /// built: each pixel's exact plate/ink coverage by `samples` x `samples` rays per pixel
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
                        } else if self.inked(q.x, q.y) {
                            self.ink_albedo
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

/// Signed distance (m) from a point of the board plane to the nearest dot's edge of `grid`
/// (negative inside a dot), the same function the shader evaluates.
fn dot_distance(grid: &handeye_solver::detect::DotGrid, x: f64, y: f64) -> f64 {
    let g = grid;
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
