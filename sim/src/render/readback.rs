//! The layout of images copied out of a texture into a readback buffer, which the renderer
//! and the device sensor share.

/// Bytes per row of a `width`-pixel image of 4-byte samples copied out of a texture, padded
/// to wgpu's 256-byte alignment.
pub(super) fn padded_row_bytes(width: u32) -> u32 {
    (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}
