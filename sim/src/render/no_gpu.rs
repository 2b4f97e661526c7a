//! The renderer of a build without the `render` feature: it cannot be made, so the analytic
//! path builds and runs without wgpu and the rendered observer says why it cannot run.

use super::{RenderError, Scene, StereoFrame};
use crate::noise::image::{ImageNoise, NoiseKey, SensorScratch};

/// No frame is ever pending: this build has no wgpu.
pub enum PendingFrame {}

/// No frame is ever mapped: this build has no wgpu.
pub enum MappedFrame {}

impl MappedFrame {
    /// Senses a mapped frame (unreachable: no value of this type exists).
    pub fn sense_into(
        &self,
        _noise: &ImageNoise,
        _keys: [NoiseKey; 2],
        _scratch: &mut SensorScratch,
        _samples: [&mut Vec<u16>; 2],
    ) -> Result<(), RenderError> {
        match *self {}
    }

    /// Copies a mapped frame (unreachable: no value of this type exists).
    pub fn read_into(&self, _frame: &mut StereoFrame) -> Result<(), RenderError> {
        match *self {}
    }
}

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

    /// Submits `scene` (unreachable: no value of this type exists).
    pub fn submit(&mut self, _scene: &Scene<'_>) -> Result<PendingFrame, RenderError> {
        match *self {}
    }

    /// Reads a pending frame back (unreachable: no value of this type exists).
    pub fn finish(
        &mut self,
        _pending: PendingFrame,
        _frame: &mut StereoFrame,
    ) -> Result<(), RenderError> {
        match *self {}
    }

    /// Maps a pending frame (unreachable: no value of this type exists).
    pub fn wait(&mut self, _pending: PendingFrame) -> Result<MappedFrame, RenderError> {
        match *self {}
    }

    /// Takes a mapped frame's buffers back (unreachable: no value of this type exists).
    pub fn recycle(&mut self, _frame: MappedFrame) {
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

    /// Whether the sensor runs on the device (unreachable: no value of this type exists).
    pub fn sensor_on_device(&self) -> bool {
        match *self {}
    }

    /// Chooses where the sensor runs (unreachable: no value of this type exists).
    pub fn set_sensor_on_device(&mut self, _on: bool) -> Result<(), RenderError> {
        match *self {}
    }

    /// Renders `scene` through the sensor (unreachable: no value of this type exists).
    pub fn render_samples_into(
        &mut self,
        _scene: &Scene<'_>,
        _noise: &ImageNoise,
        _keys: [NoiseKey; 2],
        _samples: [&mut Vec<u16>; 2],
    ) -> Result<(), RenderError> {
        match *self {}
    }
}
