//! What the board shader reads: one view's uniforms (`board.wgsl`'s `View`), the pattern's
//! numbers in them, a ChArUco board's marker codes, and the matrices they are built from.

use handeye_solver::Pose;
use handeye_solver::camera::{Intrinsics, Lens};
use handeye_solver::target::Target;
use nalgebra::Matrix4;

use super::RenderError;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
/// One view's uniforms, as `board.wgsl`'s `View` lays them out (its comments say what each
/// holds).
pub(super) struct ViewUniform {
    pub clip_from_cam: [[f32; 4]; 4],
    pub cam_from_target: [[f32; 4]; 4],
    pub board_from_pixel: [[f32; 4]; 4],
    pub cam_from_base: [[f32; 4]; 4],
    pub intrinsics: [f32; 4],
    pub board: [f32; 4],
    pub board2: [f32; 4],
    pub markers: [f32; 4],
    pub plate: [f32; 4],
    pub lens: [f32; 4],
    pub lens2: [f32; 4],
    pub lens_model: [f32; 4],
}

/// The most marker codes the shader holds (two per `vec4<u32>`): every OpenCV dictionary fits.
pub(super) const MAX_MARKERS: usize = 1024;

/// A ChArUco board's marker codes by id, each as its low and high 32 bits (`board.wgsl`'s
/// `MarkerCodes`); zeros for other targets.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct MarkerCodes {
    codes: [[u32; 4]; MAX_MARKERS / 2],
}

impl MarkerCodes {
    /// The codes of `target`'s markers (none but a ChArUco board's).
    pub(super) fn of(target: &Target) -> Result<Self, RenderError> {
        let mut out = Self {
            codes: [[0; 4]; MAX_MARKERS / 2],
        };
        if let Target::Charuco(board) = target {
            let codes = &board.dictionary.codes()
                [..board.marker_count().min(board.dictionary.codes().len())];
            if codes.len() > MAX_MARKERS {
                return Err(RenderError::InvalidScene(format!(
                    "a ChArUco board of {} markers: the renderer holds {MAX_MARKERS}",
                    codes.len()
                )));
            }
            for (id, code) in codes.iter().enumerate() {
                let slot = &mut out.codes[id / 2][2 * (id % 2)..2 * (id % 2) + 2];
                slot[0] = *code as u32;
                slot[1] = (*code >> 32) as u32;
            }
        }
        Ok(out)
    }
}

/// The pattern's part of a view's uniforms: which pipeline draws it and `View`'s `board`,
/// `board2.x` and `markers`.
pub(super) struct PatternUniform {
    pub kind: BoardKind,
    pub board: [f32; 4],
    pub board2_x: f32,
    pub markers: [f32; 4],
}

impl PatternUniform {
    /// The numbers `board.wgsl` reads for `target`.
    pub(super) fn of(target: &Target) -> Self {
        match target {
            Target::Dots(grid) => {
                let m = grid.markers();
                Self {
                    kind: BoardKind::Dots,
                    board: [
                        grid.pitch_m as f32,
                        grid.dot_radius_m as f32,
                        grid.marker_radius_m as f32,
                        grid.cols as f32,
                    ],
                    board2_x: grid.rows as f32,
                    markers: [m[0] as f32, m[1] as f32, m[2] as f32, -1.0],
                }
            }
            Target::Chessboard(chess) => Self {
                kind: BoardKind::Chessboard,
                board: [chess.square_m as f32, 0.0, 0.0, chess.cols as f32],
                board2_x: chess.rows as f32,
                markers: [-1.0; 4],
            },
            Target::Charuco(charuco) => Self {
                kind: BoardKind::Charuco,
                board: [
                    charuco.square_m as f32,
                    charuco.marker_m as f32,
                    charuco.dictionary.marker_bits() as f32,
                    charuco.squares_x as f32,
                ],
                board2_x: charuco.squares_y as f32,
                markers: [-1.0; 4],
            },
        }
    }
}

pub(super) fn columns(m: &Matrix4<f64>) -> [[f32; 4]; 4] {
    std::array::from_fn(|c| std::array::from_fn(|r| m[(r, c)] as f32))
}

/// Projection from camera coordinates to wgpu clip space for pinhole intrinsics, with the
/// project's pixel convention ((0, 0) = centre of the top-left pixel) and depth in [near, far].
pub(super) fn clip_from_cam(camera: &Intrinsics, near: f64, far: f64) -> Matrix4<f64> {
    let (w, h) = (camera.width_px as f64, camera.height_px as f64);
    let (fx, fy, cx) = (camera.fx_px, camera.fy_px, camera.cx_px);
    let zs = far / (far - near);
    Matrix4::new(
        2.0 * fx / w,
        0.0,
        2.0 * (cx + 0.5) / w - 1.0,
        0.0,
        0.0,
        -2.0 * fy / h,
        1.0 - 2.0 * (camera.cy_px + 0.5) / h,
        0.0,
        0.0,
        0.0,
        zs,
        -near * zs,
        0.0,
        0.0,
        1.0,
        0.0,
    )
}

/// The shader's lens model (0 none, 1 `plumb_bob` or `rational_polynomial`, 2 `equidistant`)
/// and its eight coefficients in OpenCV's order (`plumb_bob` as a rational lens with k4-k6
/// zero, `equidistant` k1-k4 then zeros).
pub(super) fn lens_uniform(lens: &Lens) -> (f32, [f64; 8]) {
    let mut coefficients = [0.0; 8];
    let given = lens.coefficients();
    coefficients[..given.len()].copy_from_slice(&given);
    let model = match lens {
        Lens::None => 0.0,
        Lens::PlumbBob(_) | Lens::RationalPolynomial(_) => 1.0,
        Lens::Equidistant(_) => 2.0,
    };
    (model, coefficients)
}

/// The homography taking project pixel coordinates `(u, v, 1)` to board-plane coordinates
/// `(x, y, w)`: the inverse of `K [r1 r2 t]` for the board pose in the camera (f64, then f32).
pub(super) fn board_from_pixel(
    cam_from_target: &Pose,
    camera: &Intrinsics,
) -> Result<[[f32; 4]; 4], RenderError> {
    let r = cam_from_target.rotation.to_rotation_matrix().into_inner();
    let t = cam_from_target.translation.vector;
    let c = camera;
    let k = nalgebra::Matrix3::new(c.fx_px, 0.0, c.cx_px, 0.0, c.fy_px, c.cy_px, 0.0, 0.0, 1.0);
    let h = k * nalgebra::Matrix3::from_columns(&[
        r.column(0).into_owned(),
        r.column(1).into_owned(),
        t,
    ]);
    let inv = h
        .try_inverse()
        .ok_or_else(|| RenderError::InvalidScene("the board is seen edge-on".into()))?;
    let mut out = [[0.0f32; 4]; 4];
    for (c, column) in out.iter_mut().enumerate().take(3) {
        for (r, value) in column.iter_mut().enumerate().take(3) {
            *value = inv[(r, c)] as f32;
        }
    }
    Ok(out)
}

/// Which pattern a board pipeline draws (the index of its pipelines).
#[derive(Clone, Copy)]
pub(super) enum BoardKind {
    Dots = 0,
    Chessboard = 1,
    Charuco = 2,
}
