//! The renderer of a build without the `render` feature: it cannot be made, so the analytic
//! path builds and runs without wgpu and the rendered observer says why it cannot run.

use super::{RenderError, Scene, StereoFrame};

/// No renderer: this build has no wgpu. The type has no values; [`Renderer::new`] is always
/// [`RenderError::NotBuilt`].
pub enum Renderer {}

impl Renderer {
    /// Always [`RenderError::NotBuilt`].
    pub fn new() -> Result<Self, RenderError> {
        Err(RenderError::NotBuilt)
    }

    /// The adapter's name (there is none: no value of this type exists).
    pub fn adapter(&self) -> &str {
        match *self {}
    }

    /// Renders `scene` (unreachable: no value of this type exists).
    pub fn render(&mut self, _scene: &Scene<'_>) -> Result<StereoFrame, RenderError> {
        match *self {}
    }

    /// Renders `scene` into `frame` (unreachable: no value of this type exists).
    pub fn render_into(
        &mut self,
        _scene: &Scene<'_>,
        _frame: &mut StereoFrame,
    ) -> Result<(), RenderError> {
        match *self {}
    }
}
