//! The calibration board's pattern: a grid of circular dots with three larger marker dots in one
//! corner as the orientation cue, and its exact (analytic) image for reference.

use handeye_solver::{Board, Pose, StereoRig};
use nalgebra::{Point3, Vector3};

/// A planar grid of dark dots on a light plate, in the target frame (z = 0 plane, metres).
/// Dot `id = row * cols + col` is centred like [`Board::grid`]; three larger dots at ids 0, 1
/// and `cols` (an L in the corner at the most negative x and y) tell the board's orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DotBoard {
    /// Dots per row.
    pub cols: usize,
    /// Rows of dots.
    pub rows: usize,
    /// Centre-to-centre spacing, metres.
    pub pitch_m: f64,
    /// Radius of an ordinary dot, metres.
    pub dot_radius_m: f64,
    /// Radius of the three marker dots, metres.
    pub marker_radius_m: f64,
    /// Plate border beyond the outer dot centres, metres.
    pub margin_m: f64,
    /// Reflectance of the plate, 0-1.
    pub plate_albedo: f64,
    /// Reflectance of the dots, 0-1.
    pub dot_albedo: f64,
}

impl DotBoard {
    /// The reference board: 11 x 8 dots at 30 mm pitch, 7.5 mm dots, 10.5 mm markers, 30 mm border.
    pub fn reference() -> Self {
        Self {
            cols: 11,
            rows: 8,
            pitch_m: 0.030,
            dot_radius_m: 0.0075,
            marker_radius_m: 0.0105,
            margin_m: 0.030,
            plate_albedo: 0.9,
            dot_albedo: 0.1,
        }
    }

    /// The marker dot ids.
    pub fn markers(&self) -> [usize; 3] {
        [0, 1, self.cols]
    }

    /// The board model the solver uses: the dot centres by id.
    pub fn model(&self) -> Board {
        Board::grid(self.cols, self.rows, self.pitch_m)
    }

    /// Half extents of the plate in its plane, metres.
    pub fn half_extents_m(&self) -> (f64, f64) {
        (
            0.5 * (self.cols as f64 - 1.0) * self.pitch_m + self.margin_m,
            0.5 * (self.rows as f64 - 1.0) * self.pitch_m + self.margin_m,
        )
    }

    /// Signed distance (m) from a point of the board plane to the nearest dot's edge (negative
    /// inside a dot), the same function the shader evaluates.
    pub fn dot_distance(&self, x: f64, y: f64) -> f64 {
        let ox = -0.5 * (self.cols as f64 - 1.0) * self.pitch_m;
        let oy = -0.5 * (self.rows as f64 - 1.0) * self.pitch_m;
        let c = ((x - ox) / self.pitch_m)
            .round()
            .clamp(0.0, self.cols as f64 - 1.0);
        let r = ((y - oy) / self.pitch_m)
            .round()
            .clamp(0.0, self.rows as f64 - 1.0);
        let id = r as usize * self.cols + c as usize;
        let radius = if self.markers().contains(&id) {
            self.marker_radius_m
        } else {
            self.dot_radius_m
        };
        (x - (ox + c * self.pitch_m)).hypot(y - (oy + r * self.pitch_m)) - radius
    }

    /// The analytic reference image of the board alone (no arm) in one camera of `rig`
    /// (`right` selects the right camera): each pixel's exact plate/dot coverage by `samples` x
    /// `samples` rays per pixel, in f64; `background` where no ray hits the plate.
    pub fn reference_image(
        &self,
        rig: &StereoRig,
        left_cam_from_target: &Pose,
        right: bool,
        samples: usize,
        background: f64,
    ) -> Vec<f64> {
        let (cam_from_target, cx) = if right {
            (
                Pose::translation(-rig.baseline_m, 0.0, 0.0) * left_cam_from_target,
                rig.right_cx_px,
            )
        } else {
            (*left_cam_from_target, rig.left_cx_px)
        };
        let target_from_cam = cam_from_target.inverse();
        let o = cam_from_target.translation.vector;
        let n: Vector3<f64> = cam_from_target.rotation * Vector3::z();
        let (hx, hy) = self.half_extents_m();
        let (w, h) = (rig.width_px as usize, rig.height_px as usize);
        let mut out = vec![background; w * h];
        for v in 0..h {
            for u in 0..w {
                let mut sum = 0.0;
                for i in 0..samples {
                    for j in 0..samples {
                        let su = u as f64 + (i as f64 + 0.5) / samples as f64 - 0.5;
                        let sv = v as f64 + (j as f64 + 0.5) / samples as f64 - 0.5;
                        let dir = Vector3::new(
                            (su - cx) / rig.focal_px,
                            (sv - rig.cy_px) / rig.focal_px,
                            1.0,
                        );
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
