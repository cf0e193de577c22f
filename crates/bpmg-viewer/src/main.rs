//! `bpmg-viewer`: steer with WASD, press number keys and watch body part motion graph transitions.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use bpmg_viewer::app::{Config, parse_script};
use bpmg_viewer::gamepad::Gamepad;
use bpmg_viewer::headless::{Shot, screenshot};
use bpmg_viewer::state::{CameraView, ViewMode};
use clap::Parser;

/// Interactive viewer for body part motion graphs.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Folder of BVH / glTF clips (default: the workspace's assets/turning, the generated gaits
    /// with their captured turns, ready to steer).
    #[arg(long)]
    data: Option<PathBuf>,
    /// Use the built-in procedural demo figure instead of a data folder.
    #[arg(long, conflicts_with = "data")]
    demo: bool,
    /// Render one frame offscreen (no window) to this PNG and exit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Requests at simulated times, e.g. "run@0.5,walk@2".
    #[arg(long, default_value = "")]
    script: String,
    /// Simulated time of the screenshot, seconds.
    #[arg(long, default_value_t = 3.0)]
    at: f64,
    /// Screenshot size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720")]
    size: String,
    /// View mode at start: smg, bpmg, side (SMG | BPMG), mm or three (SMG | BPMG | MM).
    #[arg(long, default_value = "bpmg")]
    mode: String,
    /// Graph threshold at start, fraction of rest height. Default: the lowest at which both
    /// methods cover every behaviour of the data (at least half of its frames in every part
    /// graph it plays in).
    #[arg(long)]
    threshold: Option<f32>,
    /// How jumps are blended: inertialize (default) or crossfade (the paper's).
    #[arg(long, default_value = "inertialize")]
    blend: String,
    /// Start with foot locking off (`F` switches it in the window).
    #[arg(long)]
    no_foot_lock: bool,
    /// Steer every character by a script, as `bpmg synth --steer`: comma-separated
    /// `DEGREES@SECONDS` (a heading from the facing at the start, positive left) and
    /// `speed=VALUE@SECONDS` (m/s, or a gait's name), e.g. "0@0,90@2,speed=run@4".
    #[arg(long, conflicts_with = "path")]
    steer: Option<String>,
    /// Follow a path, drawn on the ground: `circle:R` (R metres' radius, turning left) or
    /// `eight:R` (a figure eight of two R-metre loops).
    #[arg(long)]
    path: Option<String>,
    /// Camera at start: orbit (third person, following) or top (straight down, framing the
    /// path).
    #[arg(long, default_value = "orbit")]
    view: String,
    /// Draw every character as this skinned character (`.glb`/`.gltf`/`.fbx`, e.g. Mixamo's
    /// Y Bot), the data's motion retargeted onto it; `K` shows the capsule skeleton over it.
    #[arg(long)]
    character: Option<PathBuf>,
    /// With --character: start with the capsule skeleton drawn over the mesh (`K` toggles).
    #[arg(long, requires = "character")]
    skeleton: bool,
}

fn parse_size(text: &str) -> Result<[u32; 2]> {
    let (w, h) = text.split_once('x').context("--size must look like 1280x720")?;
    let w: u32 = w.trim().parse().context("--size width")?;
    let h: u32 = h.trim().parse().context("--size height")?;
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        bail!("--size must be between 16x16 and 8192x8192");
    }
    Ok([w, h])
}

fn main() -> Result<()> {
    // wgpu probes every backend; on a machine without /dev/dri its GL probe logs an EGL
    // error even though Vulkan (lavapipe) then works, so the GL backend's log is off unless
    // RUST_LOG asks for it.
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
            "info,wgpu=warn,wgpu_core=warn,wgpu_hal=warn,wgpu_hal::gles=off,naga=warn,eframe=warn,egui_wgpu=warn".into()
        }))
        .with_writer(std::io::stderr)
        .init();
    let args = Args::parse();
    let mode = match args.mode.as_str() {
        "smg" => ViewMode::Smg,
        "bpmg" => ViewMode::Bpmg,
        "side" | "side-by-side" => ViewMode::SideBySide,
        "mm" => ViewMode::Mm,
        "three" | "three-way" => ViewMode::ThreeWay,
        other => bail!("--mode `{other}`: expected smg, bpmg, side, mm or three"),
    };
    if args.threshold.is_some_and(|t| !(t.is_finite() && t > 0.0)) {
        bail!("--threshold must be a positive number");
    }
    let config = Config {
        data_dir: if args.demo {
            None
        } else {
            Some(args.data.unwrap_or_else(bpmg_viewer::data::default_data_dir))
        },
        script: parse_script(&args.script).context("--script")?,
        threshold: args.threshold,
        mode,
        blend: bpmg_core::runtime::BlendMode::from_key(&args.blend)
            .with_context(|| format!("--blend `{}`: expected inertialize or crossfade", args.blend))?,
        foot_lock: !args.no_foot_lock,
        steer: args.steer,
        path: args.path,
        view: match args.view.as_str() {
            "orbit" => CameraView::Orbit,
            "top" => CameraView::Top,
            other => bail!("--view `{other}`: expected orbit or top"),
        },
        character: args.character,
        skeleton_overlay: args.skeleton,
    };
    if let Some(out) = args.screenshot {
        let shot = Shot { size: parse_size(&args.size)?, at_s: args.at.max(0.0) };
        return screenshot(config, &shot, &out);
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]).with_title("bpmg viewer"),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "bpmg viewer",
        options,
        Box::new(move |cc| {
            Ok(Box::new(Window {
                app: bpmg_viewer::ViewerApp::from_eframe(cc, config),
                pad: Gamepad::open(),
            }))
        }),
    )
    .map_err(|e| anyhow::anyhow!("{e}"))
}

/// The windowed viewer: the app, and the gamepad whose left stick it reads each frame.
struct Window {
    app: bpmg_viewer::ViewerApp,
    pad: Option<Gamepad>,
}

impl eframe::App for Window {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let stick = self.pad.as_mut().and_then(Gamepad::stick);
        self.app.set_stick(stick);
        self.app.show(ui);
    }
}
