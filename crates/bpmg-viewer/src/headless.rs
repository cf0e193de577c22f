//! Rendering the whole app without a window: wgpu on whatever adapter exists (Mesa lavapipe on
//! a machine without a GPU), egui run headless, the frame read back to an image.

use std::path::Path;

use anyhow::{Context, Result, anyhow};
use egui_wgpu::wgpu;

use crate::app::{Config, ViewerApp};

/// What to render.
#[derive(Clone, Debug)]
pub struct Shot {
    /// Image size in pixels.
    pub size: [u32; 2],
    /// Simulated time of the frame, seconds.
    pub at_s: f64,
}

/// A headless egui + wgpu renderer.
pub struct Offscreen {
    render_state: egui_wgpu::RenderState,
    ctx: egui::Context,
}

impl std::fmt::Debug for Offscreen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Offscreen").field("adapter", &self.render_state.adapter.get_info().name).finish()
    }
}

impl Offscreen {
    /// Creates a device on the first adapter wgpu finds (no window, no display).
    pub fn new() -> Result<Self> {
        let setup = egui_wgpu::WgpuSetup::CreateNew(egui_wgpu::WgpuSetupCreateNew::without_display_handle());
        let instance = pollster::block_on(setup.new_instance());
        let config = egui_wgpu::WgpuConfiguration { wgpu_setup: setup, ..Default::default() };
        let render_state = pollster::block_on(egui_wgpu::RenderState::create(
            &config,
            &instance,
            None,
            egui_wgpu::RendererOptions::default(),
        ))
        .map_err(|e| anyhow!("no usable wgpu adapter: {e}"))?;
        let info = render_state.adapter.get_info();
        tracing::info!(adapter = %info.name, backend = ?info.backend, "offscreen adapter");
        Ok(Self { render_state, ctx: egui::Context::default() })
    }

    /// The render state (for [`ViewerApp::new`]).
    #[must_use]
    pub fn render_state(&self) -> &egui_wgpu::RenderState {
        &self.render_state
    }

    /// Runs `frames` UI frames of `app` at `size` and renders the last one.
    pub fn render(&mut self, app: &mut ViewerApp, size: [u32; 2], frames: usize) -> Result<image::RgbaImage> {
        let rect = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(size[0] as f32, size[1] as f32));
        let mut output = None;
        let mut delta = egui::TexturesDelta::default();
        for _ in 0..frames.max(1) {
            let input = egui::RawInput { screen_rect: Some(rect), ..Default::default() };
            let mut out = self.ctx.run_ui(input, |ui| app.show(ui));
            delta.append(std::mem::take(&mut out.textures_delta));
            output = Some(out);
        }
        let output = output.ok_or_else(|| anyhow!("no frame was run"))?;
        let rs = &self.render_state;
        let mut renderer = rs.renderer.write();
        for (id, images) in delta.set.drain() {
            for image in &images {
                renderer.update_texture(&rs.device, &rs.queue, id, image);
            }
        }
        let ppp = self.ctx.pixels_per_point();
        let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: size, pixels_per_point: ppp };
        let primitives = self.ctx.tessellate(output.shapes, ppp);
        let mut encoder = rs
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("bpmg offscreen") });
        let user = renderer.update_buffers(&rs.device, &rs.queue, &mut encoder, &primitives, &screen);
        let texture = rs.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("bpmg offscreen frame"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: rs.target_format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("bpmg offscreen egui pass"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                        depth_slice: None,
                    })],
                    ..Default::default()
                })
                .forget_lifetime();
            renderer.render(&mut pass, &primitives, &screen);
        }
        rs.queue.submit(user.into_iter().chain(std::iter::once(encoder.finish())));
        for id in delta.free.drain() {
            renderer.free_texture(&id);
        }
        drop(renderer);
        read_back(&rs.device, &rs.queue, &texture)
    }
}

fn read_back(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<image::RgbaImage> {
    let (w, h) = (texture.width(), texture.height());
    let row = 4 * w;
    let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("bpmg readback"),
        size: u64::from(padded) * u64::from(h),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder =
        device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("bpmg readback") });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: None,
            },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    queue.submit(std::iter::once(encoder.finish()));
    let slice = buffer.slice(..);
    let (send, recv) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| drop(send.send(r)));
    device.poll(wgpu::PollType::wait_indefinitely()).context("waiting for the GPU")?;
    recv.recv().context("readback channel closed")?.context("mapping the readback buffer")?;
    let data = slice.get_mapped_range().map_err(|e| anyhow!("mapping the readback buffer: {e:?}"))?;
    let bgra =
        matches!(texture.format(), wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb);
    let mut pixels = Vec::with_capacity((row * h) as usize);
    for line in data.chunks_exact(padded as usize) {
        for px in line[..row as usize].chunks_exact(4) {
            let [r, g, b, _] = if bgra { [px[2], px[1], px[0], px[3]] } else { [px[0], px[1], px[2], px[3]] };
            pixels.extend_from_slice(&[r, g, b, 255]);
        }
    }
    image::RgbaImage::from_raw(w, h, pixels).ok_or_else(|| anyhow!("readback has the wrong size"))
}

/// Renders `config` at `shot` and returns the image: loads and builds (waiting), runs the
/// script up to the time, then lays out and renders the app.
pub fn render_app(config: Config, shot: &Shot) -> Result<image::RgbaImage> {
    let mut offscreen = Offscreen::new()?;
    let mut app = ViewerApp::new(config, Some(offscreen.render_state()));
    app.use_external_clock();
    app.wait_for_build();
    if let Some(e) = &app.character_error {
        return Err(anyhow!("{e}"));
    }
    app.run_until(shot.at_s);
    // Two frames: the first lays out panels whose sizes the second uses.
    offscreen.render(&mut app, shot.size, 2)
}

/// Renders and writes a PNG.
pub fn screenshot(config: Config, shot: &Shot, out: &Path) -> Result<()> {
    let image = render_app(config, shot)?;
    image.save(out).with_context(|| format!("writing {}", out.display()))?;
    Ok(())
}
