//! The wgpu side of the 3D view: pipelines and buffers created once and kept in egui-wgpu's
//! callback resources, and the paint callback that uploads a [`SceneSnapshot`] and draws it.
//!
//! The scene is drawn into an offscreen multisampled colour + depth target in `prepare` and
//! copied into egui's pass in `paint`. egui's own pass has no depth buffer (neither under
//! eframe's defaults nor in egui_kittest), so drawing there directly would get occlusion wrong.
//! A skeleton overlay (over skinned characters) is drawn in a second pass on a cleared depth
//! buffer, so that it shows through the meshes yet occludes itself.

use bytemuck::{Pod, Zeroable};
use egui_wgpu::wgpu;
use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use super::gpu_skin::SkinRenderer;
use super::mesh::{self, MeshVertex};
use super::scene::SceneSnapshot;

/// Colour format of the offscreen scene target.
pub(super) const SCENE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
pub(super) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// 4× is guaranteed by WebGPU for these formats, so it works on every adapter (lavapipe too).
pub(super) const SAMPLES: u32 = 4;
/// Background (linear RGB).
pub const BACKGROUND: [f64; 3] = [0.030, 0.034, 0.045];
/// The largest offscreen target; bigger views are rendered at this size and stretched.
const MAX_SIZE: u32 = 4096;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Instance {
    model: [[f32; 4]; 4],
    colour: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct LineVertex {
    position: [f32; 3],
    colour: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

impl GpuMesh {
    fn new(device: &wgpu::Device, label: &str, mesh: &mesh::Mesh) -> Self {
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(&format!("{label} vertices")),
            contents: bytemuck::cast_slice(&mesh.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(&format!("{label} indices")),
            contents: bytemuck::cast_slice(&mesh.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        Self { vertices, indices, index_count: mesh.indices.len() as u32 }
    }
}

/// A vertex buffer that grows (doubling) when a frame needs more room.
struct GrowBuffer {
    label: &'static str,
    buffer: wgpu::Buffer,
    capacity: u64,
}

impl GrowBuffer {
    fn new(device: &wgpu::Device, label: &'static str, capacity: u64) -> Self {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: capacity,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self { label, buffer, capacity }
    }

    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        if bytes.len() as u64 > self.capacity {
            *self = Self::new(device, self.label, (bytes.len() as u64).next_power_of_two());
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
    }
}

struct Target {
    size: [u32; 2],
    msaa_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    resolve_view: wgpu::TextureView,
    blit_group: wgpu::BindGroup,
}

/// GPU resources of the 3D view, created once per render state and stored in
/// `egui_wgpu::Renderer::callback_resources`.
pub struct SceneRenderer {
    mesh_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    blit_pipeline: wgpu::RenderPipeline,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    globals: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    sphere: GpuMesh,
    cylinder: GpuMesh,
    sphere_instances: GrowBuffer,
    cylinder_instances: GrowBuffer,
    lines: GrowBuffer,
    skin: SkinRenderer,
    target: Option<Target>,
    // Scratch reused every frame so that a steady scene does not allocate.
    scratch_spheres: Vec<Instance>,
    scratch_cylinders: Vec<Instance>,
    scratch_lines: Vec<LineVertex>,
    /// Spheres, cylinders and line vertices of the scene pass, then the overlay's spheres and
    /// cylinders (after the scene's in the same instance buffers).
    counts: [u32; 5],
}

impl std::fmt::Debug for SceneRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneRenderer").field("target_size", &self.target.as_ref().map(|t| t.size)).finish()
    }
}

impl SceneRenderer {
    /// Creates the pipelines for a render pass whose colour target has `target_format`.
    #[must_use]
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> Self {
        let (globals_layout, globals, globals_group) = create_globals(device);
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("bpmg scene shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("scene.wgsl").into()),
        });
        let (mesh_pipeline, line_pipeline) = create_scene_pipelines(device, &globals_layout, &shader);
        let skin = SkinRenderer::new(device, &globals_layout, &shader);
        let (blit_layout, blit_pipeline) = create_blit(device, target_format);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("bpmg blit sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..wgpu::SamplerDescriptor::default()
        });
        Self {
            mesh_pipeline,
            line_pipeline,
            blit_pipeline,
            blit_layout,
            sampler,
            globals,
            globals_group,
            sphere: GpuMesh::new(device, "bpmg sphere", &mesh::sphere(12, 20)),
            cylinder: GpuMesh::new(device, "bpmg cylinder", &mesh::cylinder(16)),
            sphere_instances: GrowBuffer::new(device, "bpmg sphere instances", 1 << 14),
            cylinder_instances: GrowBuffer::new(device, "bpmg cylinder instances", 1 << 14),
            lines: GrowBuffer::new(device, "bpmg lines", 1 << 16),
            skin,
            target: None,
            scratch_spheres: Vec::new(),
            scratch_cylinders: Vec::new(),
            scratch_lines: Vec::new(),
            counts: [0; 5],
        }
    }

    fn ensure_target(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        let size = [size[0].clamp(1, MAX_SIZE), size[1].clamp(1, MAX_SIZE)];
        if self.target.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let extent = wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 };
        let texture = |label, format, samples, usage| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: extent,
                    mip_level_count: 1,
                    sample_count: samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor::default())
        };
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let msaa_view = texture("bpmg scene msaa", SCENE_FORMAT, SAMPLES, attach);
        let depth_view = texture("bpmg scene depth", DEPTH_FORMAT, SAMPLES, attach);
        let resolve_view =
            texture("bpmg scene resolve", SCENE_FORMAT, 1, attach | wgpu::TextureUsages::TEXTURE_BINDING);
        let blit_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("bpmg blit group"),
            layout: &self.blit_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&resolve_view),
                },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.sampler) },
            ],
        });
        self.target = Some(Target { size, msaa_view, depth_view, resolve_view, blit_group });
    }

    /// Uploads `scene` and records its pass into `encoder`.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &SceneSnapshot,
    ) {
        self.ensure_target(device, scene.size_px);
        self.fill_scratch(scene);
        if let Some(camera) = scene.camera {
            let globals = Globals {
                view_proj: camera.view_proj.to_cols_array_2d(),
                eye: camera.eye.extend(1.0).to_array(),
                light_dir: Vec3::new(0.4, 1.0, 0.6).normalize().extend(0.0).to_array(),
            };
            queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        }
        self.sphere_instances.write(device, queue, bytemuck::cast_slice(&self.scratch_spheres));
        self.cylinder_instances.write(device, queue, bytemuck::cast_slice(&self.scratch_cylinders));
        self.lines.write(device, queue, bytemuck::cast_slice(&self.scratch_lines));
        self.skin.prepare(device, queue, &scene.skinned);
        let Some(target) = &self.target else { return };
        let [r, g, b] = BACKGROUND;
        let overlay = self.counts[3] + self.counts[4] > 0 && scene.camera.is_some();
        // With an overlay the scene pass keeps its samples for the overlay pass, which resolves.
        let resolve = |last: bool| if last { Some(&target.resolve_view) } else { None };
        let store = |last: bool| if last { wgpu::StoreOp::Discard } else { wgpu::StoreOp::Store };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("bpmg scene pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target.msaa_view,
                resolve_target: resolve(!overlay),
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 }),
                    store: store(!overlay),
                },
                depth_slice: None,
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &target.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if scene.camera.is_none() {
            return;
        }
        let [spheres, cylinders, lines, overlay_spheres, overlay_cylinders] = self.counts;
        pass.set_bind_group(0, &self.globals_group, &[]);
        if lines > 0 {
            pass.set_pipeline(&self.line_pipeline);
            pass.set_vertex_buffer(0, self.lines.buffer.slice(..));
            pass.draw(0..lines, 0..1);
        }
        self.draw_instances(&mut pass, [cylinders, spheres], [0, 0]);
        self.skin.draw(&mut pass, &self.globals_group);
        drop(pass);
        if !overlay {
            return;
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("bpmg overlay pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target.msaa_view,
                resolve_target: resolve(true),
                ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: store(true) },
                depth_slice: None,
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &target.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.globals_group, &[]);
        self.draw_instances(&mut pass, [overlay_cylinders, overlay_spheres], [cylinders, spheres]);
    }

    /// Draws `counts` cylinders and spheres from `first` on in their instance buffers.
    fn draw_instances(&self, pass: &mut wgpu::RenderPass<'_>, counts: [u32; 2], first: [u32; 2]) {
        pass.set_pipeline(&self.mesh_pipeline);
        for ((mesh, instances), (count, first)) in
            [(&self.cylinder, &self.cylinder_instances), (&self.sphere, &self.sphere_instances)]
                .into_iter()
                .zip(counts.into_iter().zip(first))
        {
            if count == 0 {
                continue;
            }
            // The range starts at an offset in the buffer rather than at a first instance, which
            // not every backend supports.
            let start = u64::from(first) * std::mem::size_of::<Instance>() as u64;
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_vertex_buffer(1, instances.buffer.slice(start..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, 0..count);
        }
    }

    fn fill_scratch(&mut self, scene: &SceneSnapshot) {
        self.scratch_spheres.clear();
        self.scratch_cylinders.clear();
        self.scratch_lines.clear();
        // The scene's spheres and cylinders first, then the overlay's.
        let mut split = [0u32; 2];
        for (k, (balls, bones)) in
            [(&scene.balls, &scene.bones), (&scene.overlay_balls, &scene.overlay_bones)]
                .into_iter()
                .enumerate()
        {
            if k == 1 {
                split = [self.scratch_spheres.len() as u32, self.scratch_cylinders.len() as u32];
            }
            for ball in balls {
                let model = Mat4::from_scale_rotation_translation(
                    Vec3::splat(ball.radius),
                    glam::Quat::IDENTITY,
                    ball.centre,
                );
                self.scratch_spheres
                    .push(Instance { model: model.to_cols_array_2d(), colour: rgba(ball.colour) });
            }
            for bone in bones {
                let Some(model) = cylinder_model(bone.a, bone.b, bone.radius) else { continue };
                self.scratch_cylinders
                    .push(Instance { model: model.to_cols_array_2d(), colour: rgba(bone.colour) });
            }
        }
        for s in &scene.segments {
            self.scratch_lines.push(LineVertex { position: s.a.to_array(), colour: s.colour });
            self.scratch_lines.push(LineVertex { position: s.b.to_array(), colour: s.colour });
        }
        self.counts = [
            split[0],
            split[1],
            self.scratch_lines.len() as u32,
            self.scratch_spheres.len() as u32 - split[0],
            self.scratch_cylinders.len() as u32 - split[1],
        ];
    }

    /// Draws the scene rendered by the last [`prepare`](Self::prepare) into `pass` (egui's),
    /// filling the current viewport.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'static>) {
        let Some(target) = &self.target else { return };
        pass.set_pipeline(&self.blit_pipeline);
        pass.set_bind_group(0, &target.blit_group, &[]);
        pass.draw(0..3, 0..1);
    }
}

fn rgba(c: [f32; 3]) -> [f32; 4] {
    [c[0], c[1], c[2], 1.0]
}

/// Maps the unit cylinder (radius 1, y in 0..1) onto the segment `a`–`b` with `radius`.
fn cylinder_model(a: Vec3, b: Vec3, radius: f32) -> Option<Mat4> {
    let axis = b - a;
    if axis.length_squared() <= 1e-12 || !axis.is_finite() || !a.is_finite() {
        return None;
    }
    let dir = axis.normalize();
    let (x, z) = dir.any_orthonormal_pair();
    // Columns x, y, z of the basis: y along the bone (full length), x and z scaled by the radius.
    // (x, dir, z) must be right-handed so that triangles keep their winding.
    let (x, z) = if x.cross(dir).dot(z) > 0.0 { (x, z) } else { (z, x) };
    Some(Mat4::from_cols((x * radius).extend(0.0), axis.extend(0.0), (z * radius).extend(0.0), a.extend(1.0)))
}

/// The egui-wgpu paint callback: moves one frame's snapshot to the GPU side.
#[derive(Debug)]
pub struct SceneCallback {
    /// What to draw.
    pub scene: SceneSnapshot,
}

impl egui_wgpu::CallbackTrait for SceneCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(renderer) = resources.get_mut::<SceneRenderer>() {
            renderer.prepare(device, queue, encoder, &self.scene);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = resources.get::<SceneRenderer>() {
            renderer.paint(pass);
        }
    }
}

/// Installs the scene renderer into a render state's callback resources (once).
pub fn install(render_state: &egui_wgpu::RenderState) {
    let renderer = SceneRenderer::new(&render_state.device, render_state.target_format);
    render_state.renderer.write().callback_resources.insert(renderer);
}

/// The uniform buffer of [`Globals`] (camera, light) with its layout and bind group.
fn create_globals(device: &wgpu::Device) -> (wgpu::BindGroupLayout, wgpu::Buffer, wgpu::BindGroup) {
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("bpmg globals layout"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let globals = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("bpmg globals"),
        size: std::mem::size_of::<Globals>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("bpmg globals group"),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: globals.as_entire_binding() }],
    });
    (layout, globals, group)
}

/// The mesh pipeline (instanced spheres and cylinders) and the line pipeline of the scene
/// pass: multisampled, depth-tested, drawing into [`SCENE_FORMAT`].
fn create_scene_pipelines(
    device: &wgpu::Device,
    globals_layout: &wgpu::BindGroupLayout,
    shader: &wgpu::ShaderModule,
) -> (wgpu::RenderPipeline, wgpu::RenderPipeline) {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("bpmg scene pipeline layout"),
        bind_group_layouts: &[Some(globals_layout)],
        immediate_size: 0,
    });
    let mesh_buffers = [
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<MeshVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Instance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &wgpu::vertex_attr_array![
                2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
            ],
        }),
    ];
    let mesh_primitive = wgpu::PrimitiveState {
        topology: wgpu::PrimitiveTopology::TriangleList,
        cull_mode: Some(wgpu::Face::Back),
        ..wgpu::PrimitiveState::default()
    };
    let line_buffers = [Some(wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<LineVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4],
    })];
    let line_primitive = wgpu::PrimitiveState {
        topology: wgpu::PrimitiveTopology::LineList,
        ..wgpu::PrimitiveState::default()
    };
    let pipeline = |label, vs, fs, buffers: &[Option<wgpu::VertexBufferLayout<'_>>], primitive| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: shader,
                entry_point: Some(vs),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers,
            },
            primitive,
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: SAMPLES,
                mask: !0,
                alpha_to_coverage_enabled: false,
            },
            fragment: Some(wgpu::FragmentState {
                module: shader,
                entry_point: Some(fs),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: SCENE_FORMAT,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    (
        pipeline("bpmg mesh pipeline", "vs_mesh", "fs_mesh", &mesh_buffers, mesh_primitive),
        pipeline("bpmg line pipeline", "vs_line", "fs_line", &line_buffers, line_primitive),
    )
}

/// The blit that resolves the scene texture into the pass's colour target (`target_format`,
/// converting to sRGB where the target is not), with its bind group layout.
fn create_blit(
    device: &wgpu::Device,
    target_format: wgpu::TextureFormat,
) -> (wgpu::BindGroupLayout, wgpu::RenderPipeline) {
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("bpmg blit shader"),
        source: wgpu::ShaderSource::Wgsl(include_str!("blit.wgsl").into()),
    });
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("bpmg blit layout"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("bpmg blit pipeline layout"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let entry = if target_format.is_srgb() { "fs_srgb_target" } else { "fs_linear_target" };
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("bpmg blit pipeline"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &shader,
            entry_point: Some("vs_main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &shader,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: target_format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });
    (layout, pipeline)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylinder_model_spans_the_bone() {
        let (a, b) = (Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.5, 0.5, 2.0));
        let m = cylinder_model(a, b, 0.1).unwrap();
        assert!((m.transform_point3(Vec3::ZERO) - a).length() < 1e-5);
        assert!((m.transform_point3(Vec3::Y) - b).length() < 1e-5);
        // A rim point lies at the radius from the axis.
        let rim = m.transform_point3(Vec3::X);
        assert!(((rim - a).length() - 0.1).abs() < 1e-5);
        assert!(m.determinant() > 0.0, "keeps handedness");
        assert!(cylinder_model(a, a, 0.1).is_none());
    }
}
