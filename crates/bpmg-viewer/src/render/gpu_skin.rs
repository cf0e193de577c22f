//! The skinned characters' part of the scene pass: each character's meshes uploaded once (by
//! [`SkinMesh::id`]), its joint matrices written every frame into its own slot of one uniform
//! buffer, and one draw per character through `scene.wgsl`'s `vs_skin` with the figure's
//! shading (`fs_mesh`).

use std::collections::HashMap;

use egui_wgpu::wgpu;
use wgpu::util::DeviceExt;

use super::gpu::{DEPTH_FORMAT, SAMPLES, SCENE_FORMAT};
use super::skin::{MAX_SKIN_JOINTS, SkinMesh, SkinVertex, SkinnedDraw};

/// Bytes of one character's block: the model matrix, then the joint matrices.
const SLOT_BYTES: u64 = 64 * (1 + MAX_SKIN_JOINTS as u64);

struct GpuSkinMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

impl GpuSkinMesh {
    fn new(device: &wgpu::Device, mesh: &SkinMesh) -> Self {
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("bpmg skin vertices"),
            contents: bytemuck::cast_slice(&mesh.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("bpmg skin indices"),
            contents: bytemuck::cast_slice(&mesh.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        Self { vertices, indices, index_count: mesh.indices.len() as u32 }
    }
}

/// GPU resources of the skinned characters.
pub(super) struct SkinRenderer {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    /// Distance between two characters' blocks: [`SLOT_BYTES`] rounded up to the adapter's
    /// uniform offset alignment.
    stride: u64,
    slots: u64,
    uniforms: wgpu::Buffer,
    group: wgpu::BindGroup,
    meshes: HashMap<u64, GpuSkinMesh>,
    /// This frame's draws: the mesh id of each slot.
    draws: Vec<u64>,
    scratch: Vec<u8>,
}

impl SkinRenderer {
    pub(super) fn new(
        device: &wgpu::Device,
        globals_layout: &wgpu::BindGroupLayout,
        shader: &wgpu::ShaderModule,
    ) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bpmg skin layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(SLOT_BYTES),
                },
                count: None,
            }],
        });
        let align = u64::from(device.limits().min_uniform_buffer_offset_alignment).max(1);
        let stride = SLOT_BYTES.div_ceil(align) * align;
        let (uniforms, group) = create_slots(device, &layout, stride, 4);
        let pipeline = create_pipeline(device, globals_layout, &layout, shader);
        Self {
            pipeline,
            layout,
            stride,
            slots: 4,
            uniforms,
            group,
            meshes: HashMap::new(),
            draws: Vec::new(),
            scratch: Vec::new(),
        }
    }

    /// Uploads what `draws` need: meshes not seen before (meshes no longer drawn are freed)
    /// and every character's matrices.
    pub(super) fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, draws: &[SkinnedDraw]) {
        self.meshes.retain(|id, _| draws.iter().any(|d| d.mesh.id == *id));
        self.draws.clear();
        if draws.is_empty() {
            return;
        }
        let count = draws.len() as u64;
        if count > self.slots {
            self.slots = count.next_power_of_two();
            (self.uniforms, self.group) = create_slots(device, &self.layout, self.stride, self.slots);
        }
        self.scratch.clear();
        self.scratch.resize((self.stride * count) as usize, 0);
        for (k, draw) in draws.iter().enumerate() {
            self.meshes.entry(draw.mesh.id).or_insert_with(|| GpuSkinMesh::new(device, &draw.mesh));
            let slot = &mut self.scratch[k * self.stride as usize..][..SLOT_BYTES as usize];
            slot[..64].copy_from_slice(bytemuck::cast_slice(&draw.model.to_cols_array()));
            for (j, m) in draw.joints.iter().take(MAX_SKIN_JOINTS).enumerate() {
                slot[64 * (j + 1)..64 * (j + 2)].copy_from_slice(bytemuck::cast_slice(&m.to_cols_array()));
            }
            self.draws.push(draw.mesh.id);
        }
        queue.write_buffer(&self.uniforms, 0, &self.scratch);
    }

    /// Draws the characters of the last [`prepare`](Self::prepare) (the globals are bound at
    /// group 0 by the caller).
    pub(super) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, globals: &wgpu::BindGroup) {
        if self.draws.is_empty() {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, globals, &[]);
        for (k, id) in self.draws.iter().enumerate() {
            let Some(mesh) = self.meshes.get(id) else { continue };
            pass.set_bind_group(1, &self.group, &[(k as u64 * self.stride) as u32]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, 0..1);
        }
    }
}

/// A uniform buffer of `slots` character blocks `stride` apart, and its bind group (one block
/// in view, moved by the dynamic offset).
fn create_slots(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    stride: u64,
    slots: u64,
) -> (wgpu::Buffer, wgpu::BindGroup) {
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("bpmg skin matrices"),
        size: stride * slots,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("bpmg skin group"),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &buffer,
                offset: 0,
                size: wgpu::BufferSize::new(SLOT_BYTES),
            }),
        }],
    });
    (buffer, group)
}

/// The skinned mesh pipeline: the figure's depth test, multisampling and shading, the skin's
/// vertex layout.
fn create_pipeline(
    device: &wgpu::Device,
    globals_layout: &wgpu::BindGroupLayout,
    skin_layout: &wgpu::BindGroupLayout,
    shader: &wgpu::ShaderModule,
) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("bpmg skin pipeline layout"),
        bind_group_layouts: &[Some(globals_layout), Some(skin_layout)],
        immediate_size: 0,
    });
    let buffers = [Some(wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<SkinVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Uint16x4, 3 => Float32x4, 4 => Float32x4
        ],
    })];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("bpmg skin pipeline"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_skin"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            buffers: &buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: Some(wgpu::Face::Back),
            ..wgpu::PrimitiveState::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState { count: SAMPLES, mask: !0, alpha_to_coverage_enabled: false },
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some("fs_mesh"),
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
}
