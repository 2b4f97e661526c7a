//! Offscreen wgpu rendering of the stereo rig's view: the printed board, the arm's
//! links as shaded boxes that can occlude it, and a background (radiance; the sensor is
//! [`crate::noise::image`]); and the exact ground truth of every board point.

#[cfg(feature = "render")]
mod gpu;
#[cfg(not(feature = "render"))]
mod no_gpu;
pub mod pattern;
#[cfg(feature = "render")]
mod readback;
#[cfg(feature = "render")]
mod sensor;
pub mod truth;
#[cfg(feature = "render")]
mod uniforms;

#[cfg(feature = "render")]
pub use gpu::{MappedFrame, PendingFrame, Renderer};
#[cfg(not(feature = "render"))]
pub use no_gpu::{MappedFrame, PendingFrame, Renderer};

use handeye_solver::Pose;
use nalgebra::Point3;

use pattern::PrintedBoard;

/// Why rendering failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// No graphics adapter could be opened.
    #[error(
        "no graphics adapter found (tried {tried}). On Debian/Ubuntu install the CPU Vulkan \
         driver with `apt-get install mesa-vulkan-drivers` (lavapipe), or set WGPU_BACKEND=gl \
         for Mesa's llvmpipe; the analytic observer needs no GPU"
    )]
    NoAdapter {
        /// The backends asked for and the adapter request's error.
        tried: String,
    },
    /// The adapter would not give a device.
    #[error("cannot open the graphics device: {0}")]
    Device(String),
    /// Copying the image back failed.
    #[error("cannot read the rendered image back: {0}")]
    Readback(String),
    /// The scene cannot be rendered.
    #[error("invalid scene: {0}")]
    InvalidScene(String),
    /// This build has no renderer.
    #[error(
        "this handeye was built without the `render` feature (wgpu): rebuild with it, or use \
         the analytic observer"
    )]
    NotBuilt,
}

/// One link of the arm as a box around the segment from `a` to `b` (base frame, metres),
/// `half_width_m` across, reaching `half_width_m` beyond both ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkBox {
    /// One end of the link's axis, base frame.
    pub a: Point3<f64>,
    /// The other end, base frame.
    pub b: Point3<f64>,
    /// Half the box's width, metres.
    pub half_width_m: f64,
}

/// An oriented box: centre, unit axes (the first along the link) and half extents along them.
pub(crate) struct BoxFrame {
    pub(crate) centre: nalgebra::Vector3<f64>,
    pub(crate) axes: [nalgebra::Vector3<f64>; 3],
    pub(crate) half: [f64; 3],
}

impl LinkBox {
    /// The box in the frame of `a_from_base` (identity for the base frame); `None` for a link of
    /// zero length.
    pub(crate) fn frame(&self, a_from_base: &Pose) -> Option<BoxFrame> {
        let (a, b) = (a_from_base * self.a, a_from_base * self.b);
        let axis = b - a;
        let length = axis.norm();
        if length < 1e-9 {
            return None;
        }
        let u = axis / length;
        let helper = if u.x.abs() < 0.9 {
            nalgebra::Vector3::x()
        } else {
            nalgebra::Vector3::y()
        };
        let v = u.cross(&helper).normalize();
        Some(BoxFrame {
            centre: (a.coords + b.coords) * 0.5,
            axes: [u, v, u.cross(&v)],
            half: [
                0.5 * length + self.half_width_m,
                self.half_width_m,
                self.half_width_m,
            ],
        })
    }
}

/// A fixed box of the cell the rig can see (the table, a stand, an obstacle): its centre's pose
/// in the base frame and its half extents along its axes, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolidBox {
    /// Pose of the box centre in the base frame.
    pub base_from_box: Pose,
    /// Half extents along the box axes, metres.
    pub half_extents_m: nalgebra::Vector3<f64>,
}

impl SolidBox {
    /// The box in the frame of `a_from_base` (identity for the base frame).
    pub(crate) fn frame(&self, a_from_base: &Pose) -> BoxFrame {
        let a_from_box = a_from_base * self.base_from_box;
        let r = a_from_box.rotation.to_rotation_matrix();
        BoxFrame {
            centre: a_from_box.translation.vector,
            axes: [0, 1, 2].map(|k| r.matrix().column(k).into_owned()),
            half: [0, 1, 2].map(|k| self.half_extents_m[k]),
        }
    }
}

/// Which of the rig's cameras an exposure renders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Views {
    /// Both cameras: a stereo pair.
    #[default]
    Pair,
    /// The left camera alone (a one-camera rig, `[rig] cameras = 1`): the right image is
    /// neither drawn nor read back, and comes back empty.
    Left,
}

impl Views {
    /// How many images the exposure renders (2 or 1).
    pub fn count(self) -> usize {
        match self {
            Self::Pair => 2,
            Self::Left => 1,
        }
    }
}

/// Everything in one exposure of the rig (both cameras, or the left alone).
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// The rig as built (the renderer draws through its lenses and its right camera's
    /// rotation).
    pub rig: &'a crate::rig::TrueRig,
    /// The board's pattern.
    pub pattern: &'a PrintedBoard,
    /// True pose of the board in the left camera.
    pub cam_from_target: Pose,
    /// Pose of the robot base in the left camera (for the links).
    pub cam_from_base: Pose,
    /// The arm's links, base frame.
    pub links: &'a [LinkBox],
    /// The fixed boxes of the cell the rig sees (base frame), drawn as the links are.
    pub solids: &'a [SolidBox],
    /// Radiance of the background, 0-1.
    pub background: f64,
    /// Reflectance of the links, 0-1 (shaded by the angle to the camera).
    pub link_albedo: f64,
    /// Which cameras' images to render.
    pub views: Views,
}

/// A linear radiance image, row-major, values in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct RadianceImage {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `width * height` values, row by row from the top.
    pub data: Vec<f32>,
}

impl RadianceImage {
    /// The value at column `x`, row `y`.
    pub fn at(&self, x: u32, y: u32) -> f32 {
        self.data[(y * self.width + x) as usize]
    }

    /// The image as rows; `None` where `data` holds fewer than `width * height` values.
    pub fn rows(&self) -> Option<RadianceRows<'_>> {
        let width = self.width as usize;
        RadianceRows::new(&self.data, width, self.height as usize, width)
    }
}

/// A borrowed radiance image whose rows may be padded, as a readback buffer's are: row `y` is
/// `data[y * stride..y * stride + width]`; values linear in [0, 1].
#[derive(Debug, Clone, Copy)]
pub struct RadianceRows<'a> {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) stride: usize,
    pub(crate) data: &'a [f32],
}

impl<'a> RadianceRows<'a> {
    /// `height` rows of `width` values, each `stride` values after the last, in `data`; `None`
    /// where the stride is shorter than a row or `data` ends before the last row does.
    pub fn new(data: &'a [f32], width: usize, height: usize, stride: usize) -> Option<Self> {
        let needed = match height {
            0 => 0,
            h => (h - 1).checked_mul(stride)?.checked_add(width)?,
        };
        (stride >= width && data.len() >= needed).then_some(Self {
            width,
            height,
            stride,
            data,
        })
    }

    /// Width, pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height, pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Row `y` (`y < height`).
    pub fn row(&self, y: usize) -> &'a [f32] {
        &self.data[y * self.stride..y * self.stride + self.width]
    }

    /// The rows from the top.
    pub fn iter(&self) -> impl Iterator<Item = &'a [f32]> + use<'a> {
        let rows = *self;
        (0..self.height).map(move |y| rows.row(y))
    }
}

/// The two images of one exposure.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoFrame {
    /// Left camera image.
    pub left: RadianceImage,
    /// Right camera image.
    pub right: RadianceImage,
}

/// Link boxes of an arm at joints `q`: one per segment between consecutive joint frames longer
/// than 1 cm.
pub fn arm_links(arm: &crate::arm::Arm, q: &crate::arm::Joints, half_width_m: f64) -> Vec<LinkBox> {
    let frames = arm.frames(q);
    frames
        .windows(2)
        .filter_map(|w| {
            let (a, b) = (w[0].translation.vector, w[1].translation.vector);
            ((b - a).norm() > 0.01).then(|| LinkBox {
                a: Point3::from(a),
                b: Point3::from(b),
                half_width_m,
            })
        })
        .collect()
}
