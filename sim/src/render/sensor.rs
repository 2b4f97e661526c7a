//! The image sensor on the device: [`crate::noise::image`]'s model as two compute passes after
//! each view's draw (the blur along rows into a buffer, then down columns with exposure,
//! vignetting, contrast, shot and read noise and quantisation, `sensor.wgsl`), so that only the
//! samples, two to a word, come back. The CPU model stays the reference the tests compare with.

use wgpu::util::DeviceExt;

use crate::noise::image::{ImageNoise, Kernel, NoiseKey};

/// Samples per 32-bit word of the read-back buffer.
const SAMPLES_PER_WORD: u32 = 2;

/// Invocations per workgroup along a row (`@workgroup_size(64, 1, 1)` in the shader).
const WORKGROUP: u32 = 64;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct SensorUniform {
    size: [u32; 2],
    key: [u32; 2],
    blur: [u32; 4],
    levels: [f32; 4],
    noise: [f32; 4],
    extra: [f32; 4],
    layout: [u32; 4],
}

/// The sensor's two compute pipelines and their bind group layout.
pub(super) struct SensorPipelines {
    layout: wgpu::BindGroupLayout,
    blur_rows: wgpu::ComputePipeline,
    expose: wgpu::ComputePipeline,
}

impl SensorPipelines {
    /// Compiles `sensor.wgsl` on `device`.
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("sensor"),
            source: wgpu::ShaderSource::Wgsl(include_str!("sensor.wgsl").into()),
        });
        let buffer = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let storage = |read_only| wgpu::BufferBindingType::Storage { read_only };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sensor"),
            entries: &[
                buffer(0, wgpu::BufferBindingType::Uniform),
                buffer(1, storage(true)),
                buffer(2, storage(true)),
                buffer(3, storage(false)),
                buffer(4, storage(false)),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sensor"),
            bind_group_layouts: &[Some(&layout)],
            ..Default::default()
        });
        let pipeline = |entry| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &shader,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Self {
            blur_rows: pipeline("blur_rows"),
            expose: pipeline("expose"),
            layout,
        }
    }
}

/// One view's sensor buffers at one image size: the radiance as the passes read it, the blur's
/// horizontal pass, the samples, and the buffer they are read back through.
pub(super) struct SensorBuffers {
    /// The view's radiance, copied from the colour target (rows padded to the copy alignment).
    pub(super) radiance: wgpu::Buffer,
    /// Radiance values per padded row.
    row_stride: u32,
    horizontal: wgpu::Buffer,
    samples: wgpu::Buffer,
    /// Mapped to read the samples back.
    pub(super) readback: wgpu::Buffer,
    words_per_row: u32,
}

impl SensorBuffers {
    /// Buffers for `width` x `height` images, or `None` where they exceed the device's storage
    /// buffer limit (the caller then applies the sensor on the CPU).
    pub(super) fn new(device: &wgpu::Device, width: u32, height: u32) -> Option<Self> {
        let words_per_row = width.div_ceil(SAMPLES_PER_WORD);
        let row_bytes = super::readback::padded_row_bytes(width);
        let pixels = u64::from(width) * u64::from(height);
        let limit = device.limits().max_storage_buffer_binding_size;
        if pixels * 4 > limit {
            return None;
        }
        let sample_bytes = u64::from(words_per_row) * u64::from(height) * 4;
        let buffer = |label, size, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        Some(Self {
            radiance: buffer(
                "radiance",
                u64::from(row_bytes) * u64::from(height),
                wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::STORAGE,
            ),
            row_stride: row_bytes / 4,
            horizontal: buffer("blurred rows", pixels * 4, wgpu::BufferUsages::STORAGE),
            samples: buffer(
                "samples",
                sample_bytes,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            ),
            readback: buffer(
                "samples readback",
                sample_bytes,
                wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            ),
            words_per_row,
        })
    }

    /// Records the sensor `noise` with `key` on the `width` x `height` radiance in
    /// [`SensorBuffers::radiance`] and the copy of its samples into the readback buffer.
    /// Returns the resources to keep until the submission.
    pub(super) fn encode(
        &self,
        device: &wgpu::Device,
        pipelines: &SensorPipelines,
        (width, height): (u32, u32),
        noise: &ImageNoise,
        key: NoiseKey,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Vec<wgpu::Buffer> {
        let (mode, taps, row_taps) = match noise.blur.as_ref().map(Kernel::of) {
            None => (0, vec![0.0], 1),
            Some(Kernel::Separable(taps)) => {
                let n = taps.len();
                (1, taps, n)
            }
            Some(Kernel::Square(rows)) => {
                let n = rows.len();
                (2, rows.concat(), n)
            }
        };
        let (w, h) = (width as f32, height as f32);
        let (cx, cy) = (0.5 * (w - 1.0), 0.5 * (h - 1.0));
        let uniform = SensorUniform {
            size: [width, height],
            key: key.0,
            blur: [
                mode,
                row_taps as u32,
                (row_taps / 2) as u32,
                self.words_per_row,
            ],
            levels: [
                noise.bit_depth.full_scale() as f32,
                noise.contrast as f32,
                noise.exposure as f32,
                noise.vignetting as f32,
            ],
            noise: [
                noise.read_noise_dn as f32,
                noise.full_well_e.map_or(0.0, |e| e as f32),
                cx,
                cy,
            ],
            extra: [
                1.0 / (cx * cx + cy * cy).max(f32::MIN_POSITIVE),
                0.0,
                0.0,
                0.0,
            ],
            layout: [self.row_stride, 0, 0, 0],
        };
        let uniform_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sensor"),
            contents: bytemuck::bytes_of(&uniform),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let taps_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("blur taps"),
            contents: bytemuck::cast_slice(&taps),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sensor"),
            layout: &pipelines.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.radiance.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: taps_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: self.horizontal.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: self.samples.as_entire_binding(),
                },
            ],
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("sensor"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &bind_group, &[]);
            if mode == 1 {
                pass.set_pipeline(&pipelines.blur_rows);
                pass.dispatch_workgroups(width.div_ceil(WORKGROUP), height, 1);
            }
            pass.set_pipeline(&pipelines.expose);
            pass.dispatch_workgroups(self.words_per_row.div_ceil(WORKGROUP), height, 1);
        }
        encoder.copy_buffer_to_buffer(&self.samples, 0, &self.readback, 0, None);
        vec![uniform_buffer, taps_buffer]
    }

    /// Unpacks the mapped readback buffer into `samples` (`width` x `height`, row by row),
    /// reusing its allocation, and unmaps the buffer.
    pub(super) fn read(&self, width: u32, samples: &mut Vec<u16>) -> Result<(), String> {
        let mapped = self
            .readback
            .slice(..)
            .get_mapped_range()
            .map_err(|e| e.to_string())?;
        samples.clear();
        let row_words = self.words_per_row as usize;
        samples.reserve(mapped.len() / 2);
        for row in mapped.chunks_exact(row_words * 4) {
            let start = samples.len();
            samples.extend(row.chunks_exact(4).flat_map(|b| {
                [
                    u16::from_le_bytes([b[0], b[1]]),
                    u16::from_le_bytes([b[2], b[3]]),
                ]
            }));
            samples.truncate(start + width as usize);
        }
        drop(mapped);
        self.readback.unmap();
        Ok(())
    }
}
