//! Ground truth of a rendered exposure: the exact image position of every board point in both
//! images and whether each camera sees it (inside the image, on the board's front face, and not
//! hidden behind a link box or one of the cell's fixed boxes).

use handeye_solver::Pose;
use nalgebra::{Point2, Point3, Vector3};
use serde::Serialize;

use super::pattern::PrintedBoard;
use super::{BoxFrame, LinkBox, SolidBox};
use crate::rig::{Camera, TrueRig};

/// One board point's truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointTruth {
    /// The point's id on the board.
    pub id: usize,
    /// Its position on the board (the target frame, metres), so that any tool can reproject
    /// it with a camera of the truth's `cameras`.
    pub target_m: [f64; 3],
    /// Exact position in the left image, pixels.
    pub left_px: [f64; 2],
    /// Exact position in the right image, pixels.
    pub right_px: [f64; 2],
    /// Whether the left camera sees it.
    pub visible_left: bool,
    /// Whether the right camera sees it.
    pub visible_right: bool,
}

impl PointTruth {
    /// Seen by both cameras.
    pub fn visible(&self) -> bool {
        self.visible_left && self.visible_right
    }

    /// Seen by every camera of `rig`: both of a pair, the left one of one camera.
    pub fn seen_by(&self, rig: &TrueRig) -> bool {
        self.visible_left && (self.visible_right || rig.camera(Camera::Right).is_none())
    }
}

/// Whether the segment from `from` to `to` (camera frame) passes through the box `frame` (camera
/// frame; slab test).
fn blocked(from: &Vector3<f64>, to: &Vector3<f64>, frame: &BoxFrame) -> bool {
    let (centre, half) = (frame.centre, frame.half);
    let d = to - from;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (axis, h) in frame.axes.iter().zip(half) {
        let o = axis.dot(&(from - centre));
        let s = axis.dot(&d);
        if s.abs() < 1e-15 {
            if o.abs() > h {
                return false;
            }
            continue;
        }
        let (mut ta, mut tb) = ((-h - o) / s, (h - o) / s);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
        if t0 > t1 {
            return false;
        }
    }
    // The point itself lies on the board, just behind any box face it touches.
    t0 < 1.0 - 1e-9
}

/// The truth of every board point of `pattern` at `cam_from_target` (left camera) as the rig
/// as built sees it, with the links and the cell's fixed boxes (base frame, placed by
/// `cam_from_base`) as occluders.
pub fn board_truth(
    rig: &TrueRig,
    pattern: &PrintedBoard,
    cam_from_target: &Pose,
    cam_from_base: &Pose,
    links: &[LinkBox],
    solids: &[SolidBox],
) -> Vec<PointTruth> {
    let occluders: Vec<BoxFrame> = links
        .iter()
        .filter_map(|l| l.frame(cam_from_base))
        .chain(solids.iter().map(|s| s.frame(cam_from_base)))
        .collect();
    let normal: Vector3<f64> = cam_from_target.rotation * Vector3::z();
    let right_centre = rig.right_centre();
    pattern
        .model()
        .points
        .iter()
        .enumerate()
        .map(|(id, b)| {
            let p: Point3<f64> = cam_from_target * b;
            let [left, right] = rig.project(&p).map(|px| px.map(|px| [px.x, px.y]));
            let inside = |camera: Camera, px: Option<[f64; 2]>| {
                px.zip(rig.camera(camera))
                    .is_some_and(|([x, y], c)| c.intrinsics.contains(&Point2::new(x, y)))
            };
            let sees = |centre: Option<Vector3<f64>>| {
                centre.is_some_and(|centre| {
                    normal.dot(&(p.coords - centre)) < 0.0
                        && !occluders.iter().any(|o| blocked(&centre, &p.coords, o))
                })
            };
            PointTruth {
                id,
                target_m: [b.x, b.y, b.z],
                left_px: left.unwrap_or([f64::NAN; 2]),
                right_px: right.unwrap_or([f64::NAN; 2]),
                visible_left: inside(Camera::Left, left) && sees(Some(Vector3::zeros())),
                visible_right: inside(Camera::Right, right) && sees(right_centre),
            }
        })
        .collect()
}
