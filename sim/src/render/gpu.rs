//! The wgpu side: adapter selection, the two pipelines (board, arm links), offscreen targets and
//! readback. A synchronous facade over wgpu's asynchronous calls (`pollster::block_on`).

use handeye_solver::Pose;
use nalgebra::Point3;

use crate::rig::Camera;
use wgpu::util::DeviceExt;

use super::pattern::PrintedBoard;
use super::readback::padded_row_bytes;
use super::sensor::{SensorBuffers, SensorPipelines};
use super::uniforms::{
    MarkerCodes, PatternUniform, ViewUniform, board_from_pixel, clip_from_cam, columns,
    lens_uniform,
};
use super::{LinkBox, RadianceImage, RadianceRows, RenderError, SolidBox, StereoFrame};
use crate::noise::image::{ImageNoise, NoiseKey, SensorScratch};

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct LinkVertex {
    position: [f32; 3],
    normal: [f32; 3],
}

struct Targets {
    width: u32,
    height: u32,
    color: wgpu::Texture,
    depth: wgpu::Texture,
    /// Spare readback buffers, one per view, for frames to come ([`Renderer::submit`] takes a
    /// pair, [`Renderer::recycle`] returns it).
    spare_readback: Vec<[wgpu::Buffer; 2]>,
    /// Bytes per padded row of a readback buffer ([`padded_row_bytes`]).
    bytes_per_row: u32,
    /// Each view's sensor buffers (`None` without the compute sensor or beyond its limits).
    sensor: Option<[SensorBuffers; 2]>,
}

/// A stereo frame submitted to the device and not yet read back ([`Renderer::submit`]): its
/// two readback buffers and the image size.
pub struct PendingFrame {
    readback: [wgpu::Buffer; 2],
    size: (u32, u32),
    /// How many of the buffers hold an image (the left first).
    views: usize,
    /// Its submission: what [`Renderer::wait`] waits for, and no later one.
    submission: wgpu::SubmissionIndex,
}

/// An offscreen stereo renderer on one wgpu device.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// Each [`BoardKind`]'s board through a pinhole lens, and through a distorted one.
    board_pipelines: [[wgpu::RenderPipeline; 2]; 3],
    link_pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    adapter: String,
    /// R32Float where the adapter renders to it, else Rgba8Unorm (8-bit radiance).
    color: wgpu::TextureFormat,
    targets: Option<Targets>,
    /// The image sensor as compute passes, where the adapter has compute shaders.
    sensor: Option<SensorPipelines>,
    /// Whether [`Renderer::render_samples_into`] uses them (by default on a GPU, not on a CPU
    /// adapter such as lavapipe, where the vectorised CPU sensor is faster).
    sensor_on_device: bool,
}

const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

impl Renderer {
    /// Opens the first adapter of the backends in `WGPU_BACKEND` (default: Vulkan, Metal,
    /// DX12, then GL), preferring a GPU and accepting a CPU adapter such as lavapipe.
    pub fn new() -> Result<Self, RenderError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let backends =
            wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY | wgpu::Backends::GL);
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| RenderError::NoAdapter {
            tried: format!("{backends:?}: {e}"),
        })?;
        let info = adapter.get_info();
        // Full-precision radiance where the adapter can render it (not GLES without
        // EXT_color_buffer_float), 8-bit otherwise.
        let color = if adapter
            .get_texture_format_features(wgpu::TextureFormat::R32Float)
            .allowed_usages
            .contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
        {
            wgpu::TextureFormat::R32Float
        } else {
            wgpu::TextureFormat::Rgba8Unorm
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("handeye renderer"),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        // Collect validation errors of the set-up instead of wgpu's default panic.
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("board"),
            source: wgpu::ShaderSource::Wgsl(include_str!("board.wgsl").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("view"),
            // The view's uniforms, and a ChArUco board's marker codes.
            entries: &[0, 1].map(|binding| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: if binding == 0 {
                    wgpu::ShaderStages::VERTEX_FRAGMENT
                } else {
                    wgpu::ShaderStages::FRAGMENT
                },
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("view"),
            bind_group_layouts: &[Some(&layout)],
            ..Default::default()
        });
        let pipeline = |label, vs, fs, attributes: &[wgpu::VertexAttribute], stride| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: stride,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: color,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let board_pipelines = [
            [
                ("dot board", "board_fs"),
                ("distorted dot board", "board_distorted_fs"),
            ],
            [
                ("chessboard", "chessboard_fs"),
                ("distorted chessboard", "chessboard_distorted_fs"),
            ],
            [
                ("ChArUco board", "charuco_fs"),
                ("distorted ChArUco board", "charuco_distorted_fs"),
            ],
        ]
        .map(|kind| {
            kind.map(|(label, fs)| {
                pipeline(
                    label,
                    "board_vs",
                    fs,
                    &wgpu::vertex_attr_array![0 => Float32x3],
                    12,
                )
            })
        });
        let link_pipeline = pipeline(
            "links",
            "link_vs",
            "link_fs",
            &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
            24,
        );
        let sensor = adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
            .then(|| SensorPipelines::new(&device));
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Device(format!(
                "{} ({:?}): {e}",
                info.name, info.backend
            )));
        }
        Ok(Self {
            device,
            queue,
            board_pipelines,
            link_pipeline,
            layout,
            adapter: format!(
                "{} ({:?}, {:?}, {:?} target)",
                info.name, info.backend, info.device_type, color
            ),
            color,
            targets: None,
            sensor_on_device: sensor.is_some()
                && color == wgpu::TextureFormat::R32Float
                && info.device_type != wgpu::DeviceType::Cpu,
            sensor,
        })
    }

    /// The adapter in use, in words.
    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    /// Whether [`Renderer::render_samples_into`] runs the sensor on the device rather than on
    /// the CPU: by default on a GPU with compute shaders and float targets, not on a CPU
    /// adapter (on lavapipe the device's passes take 108 ms a pair with blur and read noise, the
    /// CPU's 24 ms: `cargo bench -p handeye-benches --bench render`).
    pub fn sensor_on_device(&self) -> bool {
        self.sensor_on_device
    }

    /// Runs the sensor on the device (`true`) or the CPU; `true` is an error on an adapter
    /// without compute shaders or float targets.
    pub fn set_sensor_on_device(&mut self, on: bool) -> Result<(), RenderError> {
        if on && (self.sensor.is_none() || self.color != wgpu::TextureFormat::R32Float) {
            return Err(RenderError::Device(format!(
                "{} cannot run the sensor: it lacks compute shaders or float render targets",
                self.adapter
            )));
        }
        self.sensor_on_device = on;
        Ok(())
    }

    fn ensure_targets(&mut self, width: u32, height: u32) {
        if !self
            .targets
            .as_ref()
            .is_some_and(|t| t.width == width && t.height == height)
        {
            let size = wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            };
            let texture = |format, usage| {
                self.device.create_texture(&wgpu::TextureDescriptor {
                    label: None,
                    size,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
            };
            let bytes_per_row = padded_row_bytes(width);
            self.targets = Some(Targets {
                width,
                height,
                color: texture(
                    self.color,
                    wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                ),
                depth: texture(DEPTH, wgpu::TextureUsages::RENDER_ATTACHMENT),
                spare_readback: Vec::new(),
                bytes_per_row,
                sensor: self.sensor.as_ref().and_then(|_| {
                    let left = SensorBuffers::new(&self.device, width, height)?;
                    let right = SensorBuffers::new(&self.device, width, height)?;
                    Some([left, right])
                }),
            });
        }
    }

    /// Renders the images of `scene` (both, or the left alone with [`super::Views::Left`],
    /// the right then empty): linear radiance in [0, 1] per pixel.
    pub fn render(&mut self, scene: &super::Scene<'_>) -> Result<StereoFrame, RenderError> {
        let empty = || RadianceImage {
            width: 0,
            height: 0,
            data: Vec::new(),
        };
        let mut frame = StereoFrame {
            left: empty(),
            right: empty(),
        };
        self.render_into(scene, &mut frame)?;
        Ok(frame)
    }

    /// Like [`Renderer::render`], reusing `frame`'s pixel buffers (for loops over many frames).
    pub fn render_into(
        &mut self,
        scene: &super::Scene<'_>,
        frame: &mut StereoFrame,
    ) -> Result<(), RenderError> {
        let pending = self.submit(scene)?;
        self.finish(pending, frame)
    }

    /// Starts rendering both images of `scene` and returns at once: the device works while the
    /// caller does (on lavapipe, its own threads render while the caller's thread detects the
    /// previous frame). [`Renderer::finish`] waits for the frame and reads it back, or
    /// [`Renderer::wait`] maps it to be read in place; frames finish in any order, each with
    /// its own readback buffers.
    pub fn submit(&mut self, scene: &super::Scene<'_>) -> Result<PendingFrame, RenderError> {
        let size = self.prepare(scene)?;
        let readback = self.take_readback()?;
        let views = scene.views.count();
        let mut encoder = self.device.create_command_encoder(&Default::default());
        // The views' uniforms and meshes, kept until the submission.
        let mut resources = Vec::new();
        for (view, buffer) in readback.iter().take(views).enumerate() {
            resources.extend(self.encode_view(scene, view == 1, &mut encoder)?);
            self.encode_radiance_copy(buffer, size, &mut encoder)?;
        }
        let submission = self.queue.submit([encoder.finish()]);
        drop(resources);
        Ok(PendingFrame {
            readback,
            size,
            views,
            submission,
        })
    }

    /// Waits for `pending` and reads its radiance into `frame` (reusing its buffers).
    pub fn finish(
        &mut self,
        pending: PendingFrame,
        frame: &mut StereoFrame,
    ) -> Result<(), RenderError> {
        let mapped = self.wait(pending)?;
        let read = mapped.read_into(frame);
        self.recycle(mapped);
        read
    }

    /// Waits for `pending` and maps its readback buffers: its radiance is then read in place
    /// ([`MappedFrame::sense_into`]), with no renderer needed, so a shared renderer's lock need
    /// not be held meanwhile. [`Renderer::recycle`] takes the buffers back.
    pub fn wait(&mut self, pending: PendingFrame) -> Result<MappedFrame, RenderError> {
        let PendingFrame {
            readback,
            size,
            views,
            submission,
        } = pending;
        let [left, right] = readback.each_ref();
        self.map_views(&[left, right][..views], Some(submission))?;
        Ok(MappedFrame {
            readback,
            size,
            views,
            format: self.color,
        })
    }

    /// Unmaps `frame`'s readback buffers and keeps them for frames to come (while the targets
    /// are still its size).
    pub fn recycle(&mut self, frame: MappedFrame) {
        let MappedFrame {
            readback,
            size,
            views,
            ..
        } = frame;
        for buffer in &readback[..views] {
            buffer.unmap();
        }
        if let Some(targets) = self.targets.as_mut()
            && (targets.width, targets.height) == size
        {
            targets.spare_readback.push(readback);
        }
    }

    /// A spare pair of readback buffers for the targets' image size, or a new one.
    fn take_readback(&mut self) -> Result<[wgpu::Buffer; 2], RenderError> {
        let Some(targets) = self.targets.as_mut() else {
            return Err(RenderError::Device("no render target".into()));
        };
        if let Some(pair) = targets.spare_readback.pop() {
            return Ok(pair);
        }
        let size = u64::from(targets.bytes_per_row) * u64::from(targets.height);
        Ok(std::array::from_fn(|_| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            })
        }))
    }

    /// Renders the images of `scene` and applies the sensor `noise` to each (`keys`: left,
    /// right) on the device, where it has compute shaders: only the samples (DN, row by row,
    /// `width * height` each, 8-bit depth in 0-255) come back; with [`super::Views::Left`] the
    /// right samples come back empty. Elsewhere the radiance comes
    /// back and [`ImageNoise::apply_into`], the reference of the device's passes, runs here.
    pub fn render_samples_into(
        &mut self,
        scene: &super::Scene<'_>,
        noise: &ImageNoise,
        keys: [NoiseKey; 2],
        [left, right]: [&mut Vec<u16>; 2],
    ) -> Result<(), RenderError> {
        noise
            .validate()
            .map_err(|e| RenderError::InvalidScene(e.to_string()))?;
        let (width, height) = self.prepare(scene)?;
        let sensor = self.sensor.as_ref().filter(|_| self.sensor_on_device);
        let buffers = self.targets.as_ref().and_then(|t| t.sensor.as_ref());
        let (Some(pipelines), Some(buffers)) = (sensor, buffers) else {
            let pending = self.submit(scene)?;
            let mapped = self.wait(pending)?;
            let sensed =
                mapped.sense_into(noise, keys, &mut SensorScratch::default(), [left, right]);
            self.recycle(mapped);
            return sensed;
        };
        let views = scene.views.count();
        let mut encoder = self.device.create_command_encoder(&Default::default());
        let mut resources = Vec::new();
        for (view, buffers) in buffers.iter().take(views).enumerate() {
            resources.extend(self.encode_view(scene, view == 1, &mut encoder)?);
            self.encode_radiance_copy(&buffers.radiance, (width, height), &mut encoder)?;
            resources.extend(buffers.encode(
                &self.device,
                pipelines,
                (width, height),
                noise,
                keys[view],
                &mut encoder,
            ));
        }
        self.queue.submit([encoder.finish()]);
        drop(resources);
        let readback = [&buffers[0].readback, &buffers[1].readback];
        self.map_views(&readback[..views], None)?;
        buffers[0]
            .read(width, left)
            .map_err(RenderError::Readback)?;
        if views < 2 {
            right.clear();
            return Ok(());
        }
        buffers[1].read(width, right).map_err(RenderError::Readback)
    }

    /// Checks `scene`'s rig and makes the targets its size; returns the size.
    fn prepare(&mut self, scene: &super::Scene<'_>) -> Result<(u32, u32), RenderError> {
        let left = scene
            .rig
            .drawn(Camera::Left)
            .map_err(RenderError::InvalidScene)?;
        let (width, height) = (
            left.camera.intrinsics.width_px,
            left.camera.intrinsics.height_px,
        );
        self.ensure_targets(width, height);
        Ok((width, height))
    }

    /// Maps `buffers` for reading, waiting for `submission` (or all work submitted).
    fn map_views(
        &self,
        buffers: &[&wgpu::Buffer],
        submission: Option<wgpu::SubmissionIndex>,
    ) -> Result<(), RenderError> {
        let (tx, rx) = std::sync::mpsc::channel();
        for (k, buffer) in buffers.iter().enumerate() {
            let tx = tx.clone();
            buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send((k, r));
            });
        }
        drop(tx);
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: submission,
                timeout: None,
            })
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        for (_, result) in rx.iter() {
            result.map_err(|e| RenderError::Readback(e.to_string()))?;
        }
        Ok(())
    }

    /// Records the copy of the radiance target into `buffer` (rows padded to the copy
    /// alignment).
    fn encode_radiance_copy(
        &self,
        buffer: &wgpu::Buffer,
        (width, height): (u32, u32),
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<(), RenderError> {
        let Some(targets) = self.targets.as_ref() else {
            return Err(RenderError::Device("no render target".into()));
        };
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &targets.color,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(targets.bytes_per_row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        Ok(())
    }

    /// Records one view's draw into `encoder` (into the colour target). Returns the per-view
    /// resources, to be kept until the submission.
    fn encode_view(
        &self,
        scene: &super::Scene<'_>,
        right: bool,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<Vec<wgpu::Buffer>, RenderError> {
        let which = if right { Camera::Right } else { Camera::Left };
        let drawn = scene.rig.drawn(which).map_err(RenderError::InvalidScene)?;
        let (shift, camera) = (drawn.camera_from_left, drawn.camera.intrinsics);
        let (model, coefficients) = lens_uniform(&drawn.camera.lens);
        let distorted = model > 0.0;
        let cam_from_target = shift * scene.cam_from_target;
        let cam_from_base = shift * scene.cam_from_base;
        let pattern: &PrintedBoard = scene.pattern;
        let (hx, hy) = pattern.half_extents_m();
        let PatternUniform {
            kind,
            board,
            board2_x,
            markers,
        } = PatternUniform::of(&pattern.target);
        let uniform = ViewUniform {
            clip_from_cam: columns(&clip_from_cam(&camera, 0.01, 20.0)),
            cam_from_target: columns(&cam_from_target.to_homogeneous()),
            board_from_pixel: board_from_pixel(&cam_from_target, &camera)?,
            cam_from_base: columns(&cam_from_base.to_homogeneous()),
            intrinsics: [
                camera.fx_px as f32,
                camera.fy_px as f32,
                camera.cx_px as f32,
                camera.cy_px as f32,
            ],
            board,
            board2: [
                board2_x,
                pattern.plate_albedo as f32,
                pattern.ink_albedo as f32,
                scene.link_albedo as f32,
            ],
            markers,
            plate: [hx as f32, hy as f32, scene.background as f32, 0.0],
            lens: [0, 1, 2, 3].map(|k| coefficients[k] as f32),
            lens2: [4, 5, 6, 7].map(|k| coefficients[k] as f32),
            // Vertices are distorted up to 1.2 times the corner radius (where the rig checked
            // a radial lens is one to one), and keep that radius's scale beyond.
            lens_model: [model, (1.44 * drawn.corner_radius2) as f32, 0.0, 0.0],
        };
        // The board reaches 5 % beyond the plate so its edge is antialiased in the shader; a
        // distorted view bends its straight lines, so it is drawn as a fine grid then.
        let (qx, qy) = (hx as f32 * 1.05, hy as f32 * 1.05);
        let quad = board_mesh(qx, qy, if distorted { BENT_CELLS } else { 1 });
        let links = link_mesh(
            scene.links,
            scene.solids,
            if distorted { BENT_CELLS / 2 } else { 1 },
        );
        let device = &self.device;
        let uniform_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("view"),
            contents: bytemuck::bytes_of(&uniform),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let codes_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("marker codes"),
            contents: bytemuck::bytes_of(&MarkerCodes::of(&pattern.target)?),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("view"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: codes_buffer.as_entire_binding(),
                },
            ],
        });
        let quad_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("board"),
            contents: bytemuck::cast_slice(&quad),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let link_buffer = (!links.is_empty()).then(|| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("links"),
                contents: bytemuck::cast_slice(&links),
                usage: wgpu::BufferUsages::VERTEX,
            })
        });
        let Some(targets) = self.targets.as_ref() else {
            return Err(RenderError::Device("no render target".into()));
        };
        let color_view = targets.color.create_view(&Default::default());
        let depth_view = targets.depth.create_view(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("stereo view"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &color_view,
                    resolve_target: None,
                    depth_slice: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: scene.background,
                            g: 0.0,
                            b: 0.0,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &bind_group, &[]);
            // The board first: links behind it then fail the depth test early.
            pass.set_pipeline(&self.board_pipelines[kind as usize][usize::from(distorted)]);
            pass.set_vertex_buffer(0, quad_buffer.slice(..));
            pass.draw(0..quad.len() as u32, 0..1);
            if let Some(buffer) = &link_buffer {
                pass.set_pipeline(&self.link_pipeline);
                pass.set_vertex_buffer(0, buffer.slice(..));
                pass.draw(0..links.len() as u32, 0..1);
            }
        }
        let mut resources = vec![uniform_buffer, codes_buffer, quad_buffer];
        resources.extend(link_buffer);
        Ok(resources)
    }
}

/// A rendered frame in its mapped readback buffers ([`Renderer::wait`]).
pub struct MappedFrame {
    readback: [wgpu::Buffer; 2],
    size: (u32, u32),
    /// How many of the buffers hold an image (the left first).
    views: usize,
    /// The format the radiance was rendered in.
    format: wgpu::TextureFormat,
}

impl MappedFrame {
    /// Applies the sensor `noise` to the frame's images (`keys`: left, right) into `samples`,
    /// reading the radiance in place: float rows straight from mapped memory, 8-bit ones
    /// through a converted copy. A left-only frame leaves the right samples empty.
    pub fn sense_into(
        &self,
        noise: &ImageNoise,
        keys: [NoiseKey; 2],
        scratch: &mut SensorScratch,
        mut samples: [&mut Vec<u16>; 2],
    ) -> Result<(), RenderError> {
        let invalid =
            |e: crate::noise::image::NoiseSettingError| RenderError::InvalidScene(e.to_string());
        for sensed in samples.iter_mut().skip(self.views) {
            sensed.clear();
        }
        let images = self.readback.iter().zip(keys).zip(samples);
        for ((buffer, key), samples) in images.take(self.views) {
            let mapped = mapped_bytes(buffer)?;
            if let Some(rows) = self.float_rows(&mapped) {
                noise
                    .apply_rows_into(rows, key, scratch, samples)
                    .map_err(invalid)?;
            } else {
                let mut image = RadianceImage {
                    width: 0,
                    height: 0,
                    data: Vec::new(),
                };
                self.copy_into(&mapped, &mut image);
                noise
                    .apply_into(&image, key, scratch, samples)
                    .map_err(invalid)?;
            }
        }
        Ok(())
    }

    /// Copies the images' radiance into `frame` (reusing its buffers), without the row
    /// padding; a left-only frame's right image comes back empty (0 x 0).
    pub fn read_into(&self, frame: &mut StereoFrame) -> Result<(), RenderError> {
        self.copy_into(&mapped_bytes(&self.readback[0])?, &mut frame.left);
        if self.views > 1 {
            self.copy_into(&mapped_bytes(&self.readback[1])?, &mut frame.right);
        } else {
            frame.right.width = 0;
            frame.right.height = 0;
            frame.right.data.clear();
        }
        Ok(())
    }

    /// The radiance rows of one mapped buffer, in place: `None` for an 8-bit target (or
    /// memory not aligned for `f32`).
    fn float_rows<'a>(&self, mapped: &'a [u8]) -> Option<RadianceRows<'a>> {
        if self.format != wgpu::TextureFormat::R32Float {
            return None;
        }
        let values = bytemuck::try_cast_slice::<u8, f32>(mapped).ok()?;
        let (width, height) = (self.size.0 as usize, self.size.1 as usize);
        RadianceRows::new(
            values,
            width,
            height,
            padded_row_bytes(self.size.0) as usize / 4,
        )
    }

    /// Copies one mapped buffer into `image` (reusing its allocation), stripping the row
    /// padding.
    fn copy_into(&self, mapped: &[u8], image: &mut RadianceImage) {
        let (width, height) = self.size;
        image.width = width;
        image.height = height;
        let data = &mut image.data;
        data.clear();
        data.reserve(width as usize * height as usize);
        if let Some(rows) = self.float_rows(mapped) {
            for row in rows.iter() {
                data.extend_from_slice(row);
            }
            return;
        }
        let row_bytes = width as usize * 4;
        for row in mapped
            .chunks(padded_row_bytes(width) as usize)
            .take(height as usize)
        {
            let row = &row[..row_bytes];
            if self.format == wgpu::TextureFormat::Rgba8Unorm {
                data.extend(row.chunks_exact(4).map(|b| f32::from(b[0]) / 255.0));
            } else {
                data.extend(
                    row.chunks_exact(4)
                        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                );
            }
        }
    }
}

/// The mapped contents of a readback buffer.
fn mapped_bytes(buffer: &wgpu::Buffer) -> Result<wgpu::BufferView, RenderError> {
    buffer
        .slice(..)
        .get_mapped_range()
        .map_err(|e| RenderError::Readback(e.to_string()))
}

/// Cells per side of the board grid in a distorted view (the link faces get half as many).
const BENT_CELLS: usize = 16;

/// Triangles of the board rectangle `[-qx, qx] x [-qy, qy]` (target frame) in `cells` x
/// `cells` cells.
fn board_mesh(qx: f32, qy: f32, cells: usize) -> Vec<[f32; 3]> {
    let at = |i: usize, j: usize| {
        let (s, t) = (i as f32 / cells as f32, j as f32 / cells as f32);
        [qx * (2.0 * s - 1.0), qy * (2.0 * t - 1.0), 0.0]
    };
    let mut out = Vec::with_capacity(6 * cells * cells);
    for j in 0..cells {
        for i in 0..cells {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            out.extend([a, b, c, a, c, d]);
        }
    }
    out
}

/// Triangles of the link boxes and the cell's fixed boxes (base frame) with outward normals,
/// each face in `cells` x `cells` cells.
fn link_mesh(links: &[LinkBox], solids: &[SolidBox], cells: usize) -> Vec<LinkVertex> {
    let mut out = Vec::with_capacity((links.len() + solids.len()) * 36 * cells * cells);
    let step = 2.0 / cells as f64;
    let frames = links
        .iter()
        .filter_map(|l| l.frame(&Pose::identity()))
        .chain(solids.iter().map(|s| s.frame(&Pose::identity())));
    for frame in frames {
        let (centre, axes, half) = (Point3::from(frame.centre), frame.axes, frame.half);
        for (k, axis) in axes.iter().enumerate() {
            for sign in [-1.0, 1.0] {
                let n = axis * sign;
                let (a1, a2) = (axes[(k + 1) % 3], axes[(k + 2) % 3]);
                let (h1, h2) = (half[(k + 1) % 3], half[(k + 2) % 3]);
                let face = centre + n * half[k];
                let corner = |s1: f64, s2: f64| {
                    let p = face + a1 * (s1 * h1) + a2 * (s2 * h2);
                    LinkVertex {
                        position: [p.x as f32, p.y as f32, p.z as f32],
                        normal: [n.x as f32, n.y as f32, n.z as f32],
                    }
                };
                for j in 0..cells {
                    for i in 0..cells {
                        let (s0, t0) = (-1.0 + i as f64 * step, -1.0 + j as f64 * step);
                        let (s1, t1) = (s0 + step, t0 + step);
                        out.extend([corner(s0, t0), corner(s1, t0), corner(s1, t1)]);
                        out.extend([corner(s0, t0), corner(s1, t1), corner(s0, t1)]);
                    }
                }
            }
        }
    }
    out
}
