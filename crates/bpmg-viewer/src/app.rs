//! The application: owns the user's choices, the simulation and the background build, reads
//! input, and lays out the panels around the 3D view.

use std::path::PathBuf;
use std::sync::Arc;

use bpmg_core::runtime::ScriptError;
use glam::Vec3;

use crate::data::Data;
use crate::figure::Figure;
use crate::jobs::{Built, Job, Source};
use crate::render::gpu::SceneCallback;
use crate::render::scene::{self, SceneSnapshot};
use crate::sim::{Method, RequestOutcome, STEP_S, Sim};
use crate::state::{ViewMode, ViewState};

/// Lateral distance between the two characters in side-by-side mode, metres.
const SIDE_BY_SIDE_GAP_M: f32 = 1.6;

/// How the app starts.
#[derive(Clone, Debug)]
pub struct Config {
    /// The data folder, or `None` for the built-in demo figure.
    pub data_dir: Option<PathBuf>,
    /// Requests at simulated times: (behaviour name, time in seconds).
    pub script: Vec<(String, f64)>,
    /// Initial threshold; `None` picks it from the data: the lowest at which both methods'
    /// graphs cover every behaviour (at least half of its frames in every part graph it plays
    /// in; SMG covers last), so either character can reach and play any behaviour and the
    /// difference the user sees is how fast each reacts.
    pub threshold: Option<f32>,
    /// Initial view mode.
    pub mode: ViewMode,
    /// How the characters blend their jumps at start (`B` toggles).
    pub blend: bpmg_core::runtime::BlendMode,
    /// Whether planted feet lock at start (`F` toggles).
    pub foot_lock: bool,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            data_dir: Some(crate::data::default_data_dir()),
            script: Vec::new(),
            threshold: None,
            mode: ViewMode::Bpmg,
            blend: bpmg_core::runtime::BlendMode::default(),
            foot_lock: true,
        }
    }
}

/// Parses `--script run@0.5,walk@2` into (behaviour, seconds) pairs with the rules of `bpmg synth
/// --script` ([`bpmg_core::runtime::parse_script`]: times non-decreasing, errors naming the
/// entry and its position); an empty text is no script.
pub fn parse_script(text: &str) -> Result<Vec<(String, f64)>, ScriptError> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    Ok(bpmg_core::runtime::parse_script(text)?
        .into_iter()
        .map(|e| {
            // A request for some parts is named `behaviour:part+part`; the simulation splits it.
            let name = if e.parts.is_empty() {
                e.behaviour
            } else {
                format!("{}:{}", e.behaviour, e.parts.join("+"))
            };
            (name, f64::from(e.time_s))
        })
        .collect())
}

/// The last request, as the panels show it.
#[derive(Clone, Debug)]
pub struct LastRequest {
    /// Behaviour name.
    pub behaviour: String,
    /// Simulation step of the request.
    pub step: u64,
    /// The answer of each method.
    pub outcomes: Vec<(Method, RequestOutcome)>,
}

/// Loaded data and running characters.
#[derive(Debug)]
pub struct World {
    /// The data.
    pub data: Arc<Data>,
    /// The SMG (index 0) and BPMG (index 1) characters.
    pub sim: Sim,
    /// Part name of each joint (colours).
    pub joint_parts: Vec<&'static str>,
    /// Threshold of the graphs.
    pub threshold: f32,
    /// The threshold slider's top, from the data.
    pub threshold_max: f32,
}

/// Frame timing for the FPS readout.
#[derive(Clone, Debug, Default)]
pub struct FpsMeter {
    smoothed_dt: f32,
}

impl FpsMeter {
    fn update(&mut self, dt: f32) {
        if dt.is_finite() && dt > 0.0 {
            self.smoothed_dt = if self.smoothed_dt == 0.0 { dt } else { self.smoothed_dt * 0.95 + dt * 0.05 };
        }
    }

    /// Frames per second, smoothed.
    #[must_use]
    pub fn fps(&self) -> f32 {
        if self.smoothed_dt > 0.0 { 1.0 / self.smoothed_dt } else { 0.0 }
    }
}

/// The viewer.
#[derive(Debug)]
pub struct ViewerApp {
    /// The user's choices.
    pub state: ViewState,
    /// Data and characters, once built.
    pub world: Option<World>,
    /// The running build, if any.
    pub job: Option<Job>,
    /// Errors to show (file and reason).
    pub errors: Vec<String>,
    /// The last request.
    pub last_request: Option<LastRequest>,
    /// FPS readout.
    pub fps: FpsMeter,
    /// Whether the 3D view can draw (a wgpu render state was given).
    pub has_gpu: bool,
    script: Vec<(String, f64)>,
    next_script: usize,
    /// When set, the simulation does not follow real time (offscreen rendering drives it).
    external_clock: bool,
    camera_snapped: bool,
    /// Whether the camera yaw was set from the direction of travel (or by the user).
    camera_aimed: bool,
    /// Side-by-side characters stand apart along this ground axis: across the direction of
    /// travel, so they walk abreast.
    side_axis: Vec3,
    /// Where the 3D view was drawn in the last frame (points), for tests that read the image.
    pub last_view_rect: Option<egui::Rect>,
}

impl ViewerApp {
    /// Creates the app; `render_state` (when drawing through wgpu) receives the 3D view's GPU
    /// resources. Loading and graph building start in the background.
    #[must_use]
    pub fn new(config: Config, render_state: Option<&egui_wgpu::RenderState>) -> Self {
        if let Some(rs) = render_state {
            crate::render::gpu::install(rs);
        }
        let source = match config.data_dir {
            Some(dir) => Source::Dir(dir),
            None => Source::Demo,
        };
        let state = ViewState {
            mode: config.mode,
            blend: config.blend,
            foot_lock: config.foot_lock,
            threshold: config.threshold.unwrap_or(crate::state::DEFAULT_THRESHOLD),
            ..ViewState::default()
        };
        Self {
            job: Some(Job::start(source, config.threshold)),
            state,
            world: None,
            errors: Vec::new(),
            last_request: None,
            fps: FpsMeter::default(),
            has_gpu: render_state.is_some(),
            script: config.script,
            next_script: 0,
            external_clock: false,
            camera_snapped: false,
            camera_aimed: false,
            side_axis: Vec3::X,
            last_view_rect: None,
        }
    }

    /// Creates the app inside eframe.
    #[must_use]
    pub fn from_eframe(cc: &eframe::CreationContext<'_>, config: Config) -> Self {
        Self::new(config, cc.wgpu_render_state.as_ref())
    }

    /// Blocks until the running build (if any) finishes and takes its result.
    pub fn wait_for_build(&mut self) {
        if let Some(job) = self.job.take() {
            let result = job.wait();
            self.accept(result);
        }
    }

    /// Stops following real time: the simulation moves only through [`run_until`].
    ///
    /// [`run_until`]: Self::run_until
    pub fn use_external_clock(&mut self) {
        self.external_clock = true;
    }

    /// Steps the simulation until `time_s`, firing scripted requests on the way.
    pub fn run_until(&mut self, time_s: f64) {
        while let Some(world) = &self.world
            && world.sim.time_s() + f64::from(STEP_S) * 0.5 < time_s
        {
            self.fire_script();
            if let Some(world) = &mut self.world {
                world.sim.step_forward();
            }
        }
        self.fire_script();
    }

    fn accept(&mut self, result: Result<Built, String>) {
        match result {
            Ok(built) => {
                // The loader already logged its warnings; the build's are new.
                for w in &built.drivers.warnings {
                    tracing::warn!("{w}");
                }
                for w in built.data.warnings.iter().chain(&built.drivers.warnings) {
                    self.errors.push(format!("warning: {w}"));
                }
                let drivers = built.drivers;
                self.state.threshold = built.threshold;
                let root = built.data.set.skeleton().root();
                let mut sim = Sim::new(drivers.make_all(), root);
                sim.set_blend(self.state.blend);
                sim.set_foot_lock(self.state.foot_lock);
                self.world = Some(World {
                    joint_parts: drivers.joint_parts(),
                    data: built.data,
                    sim,
                    threshold: built.threshold,
                    threshold_max: built.threshold_max,
                });
                self.last_request = None;
                self.next_script = 0;
                self.camera_snapped = false;
            }
            Err(e) => {
                eprintln!("bpmg-viewer: {e}");
                self.errors.push(e);
            }
        }
    }

    fn poll_job(&mut self) {
        let Some(job) = &self.job else { return };
        if let Some(result) = job.poll() {
            self.job = None;
            self.accept(result);
        }
    }

    /// Rebuilds the graphs at the slider's threshold in the background.
    pub fn rebuild(&mut self) {
        let Some(world) = &self.world else { return };
        self.job = Some(Job::start(Source::Loaded(world.data.clone()), Some(self.state.threshold)));
    }

    /// Behaviour names in key order (key 1 is the first).
    #[must_use]
    pub fn behaviours(&self) -> &[String] {
        self.world.as_ref().map_or(&[], |w| w.data.set.behaviours())
    }

    /// Requests behaviour `index` from every character at the same instant.
    pub fn request(&mut self, index: usize) {
        self.request_for(index, &[]);
    }

    /// Requests behaviour `index` for the parts named (part names, `arms`, `upper`; none: the
    /// whole body) from every character at the same instant: Shift + a number key requests it
    /// for the arms.
    pub fn request_for(&mut self, index: usize, parts: &[String]) {
        let Some(world) = &mut self.world else { return };
        let Some(behaviour) = world.data.set.behaviours().get(index).cloned() else { return };
        let name = if parts.is_empty() { behaviour } else { format!("{behaviour}:{}", parts.join("+")) };
        if parts.is_empty() {
            world.sim.request(index);
        } else {
            world.sim.request_parts(index, parts);
        }
        let outcomes = world
            .sim
            .actors()
            .iter()
            .filter_map(|a| Some((a.player.method(), a.last_outcome.clone()?)))
            .collect();
        let outcomes: Vec<(Method, RequestOutcome)> = outcomes;
        for (method, o) in &outcomes {
            match &o.refused {
                None => tracing::info!(
                    method = method.label(),
                    behaviour = %name,
                    frame = world.sim.step_count(),
                    response_frames = o.response_frames,
                    transition_frames = o.transition_frames,
                    "request"
                ),
                Some(why) => {
                    tracing::info!(method = method.label(), behaviour = %name, "request refused: {why}")
                }
            }
        }
        self.last_request = Some(LastRequest { behaviour: name, step: world.sim.step_count(), outcomes });
    }

    fn fire_script(&mut self) {
        let Some(world) = &self.world else { return };
        let now = world.sim.time_s() + 1e-9;
        while let Some((name, at)) = self.script.get(self.next_script).cloned() {
            if at > now {
                break;
            }
            self.next_script += 1;
            // `behaviour:part+part` requests some parts (see `parse_script`).
            let (name, parts) = match name.split_once(':') {
                Some((b, p)) => (b.to_owned(), p.split('+').map(str::to_owned).collect::<Vec<_>>()),
                None => (name, Vec::new()),
            };
            match self.behaviours().iter().position(|b| *b == name) {
                Some(index) => self.request_for(index, &parts),
                None => {
                    let known = self.behaviours().join(", ");
                    let e = format!("script: no behaviour `{name}` (known: {known})");
                    eprintln!("bpmg-viewer: {e}");
                    self.errors.push(e);
                }
            }
        }
    }

    /// The indices of the shown characters (into the sim's actors) and their lateral offsets.
    #[must_use]
    pub fn shown(&self) -> Vec<(usize, Vec3)> {
        let gap = self.side_axis * SIDE_BY_SIDE_GAP_M;
        // Motion matching is the third actor when its database could be built.
        let mm = self
            .world
            .as_ref()
            .and_then(|w| w.sim.actors().iter().position(|a| a.player.method() == crate::sim::Method::Mm));
        match (self.state.mode, mm) {
            (ViewMode::Smg, _) => vec![(0, Vec3::ZERO)],
            (ViewMode::Bpmg, _) | (ViewMode::Mm, None) => vec![(1, Vec3::ZERO)],
            (ViewMode::SideBySide, _) | (ViewMode::ThreeWay, None) => vec![(0, gap * -0.5), (1, gap * 0.5)],
            (ViewMode::Mm, Some(m)) => vec![(m, Vec3::ZERO)],
            (ViewMode::ThreeWay, Some(m)) => vec![(0, -gap), (1, Vec3::ZERO), (m, gap)],
        }
    }

    fn handle_keys(&mut self, ui: &egui::Ui) {
        let arms = ["arms".to_owned()];
        use egui::Key;
        let digits = [
            Key::Num1,
            Key::Num2,
            Key::Num3,
            Key::Num4,
            Key::Num5,
            Key::Num6,
            Key::Num7,
            Key::Num8,
            Key::Num9,
        ];
        let pressed: Vec<(Key, bool)> = ui.input(|i| {
            i.events
                .iter()
                .filter_map(|e| match e {
                    egui::Event::Key { key, pressed: true, repeat: false, modifiers, .. } => {
                        Some((*key, modifiers.shift))
                    }
                    _ => None,
                })
                .collect()
        });
        // A text field with focus keeps its keys.
        if ui.ctx().text_edit_focused() {
            return;
        }
        for (key, shift) in pressed {
            if let Some(index) = digits.iter().position(|k| *k == key) {
                // Shift: the arms only (a layer over what the rest of the body plays).
                self.request_for(index, if shift { &arms } else { &[] });
                continue;
            }
            match key {
                Key::Space => self.state.paused = !self.state.paused,
                Key::Period => self.step(true),
                Key::Comma => self.step(false),
                Key::Plus | Key::Equals => self.state.change_speed(true),
                Key::Minus => self.state.change_speed(false),
                Key::M => self.state.mode = self.state.mode.next(),
                Key::B => self.toggle_blend(),
                Key::F => self.toggle_foot_lock(),
                Key::R => self.reset(),
                _ => {}
            }
        }
    }

    /// Switches between inertialized blending and the paper's crossfade (`B`).
    pub fn toggle_blend(&mut self) {
        use bpmg_core::runtime::BlendMode;
        self.state.blend = match self.state.blend {
            BlendMode::Crossfade => BlendMode::Inertialize,
            _ => BlendMode::Crossfade,
        };
        if let Some(world) = &mut self.world {
            world.sim.set_blend(self.state.blend);
        }
    }

    /// Switches foot locking on or off (`F`): the locks let go over a few frames, or engage at
    /// each foot's next touch-down.
    pub fn toggle_foot_lock(&mut self) {
        self.state.foot_lock = !self.state.foot_lock;
        if let Some(world) = &mut self.world {
            world.sim.set_foot_lock(self.state.foot_lock);
        }
    }

    /// Single-steps one frame forwards or backwards (pausing).
    pub fn step(&mut self, forward: bool) {
        self.state.paused = true;
        if forward {
            self.fire_script();
        }
        if let Some(world) = &mut self.world {
            if forward {
                world.sim.step_forward();
            } else {
                world.sim.step_back();
            }
        }
    }

    /// Back to the start.
    pub fn reset(&mut self) {
        if let Some(world) = &mut self.world {
            world.sim.reset();
        }
        self.last_request = None;
        self.next_script = 0;
        self.camera_snapped = false;
        self.camera_aimed = false;
    }

    /// Runs one UI frame: input, simulation, panels and the 3D view.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let (dt, raw_dt) = ui.input(|i| (i.stable_dt.clamp(0.0, 0.25), i.unstable_dt));
        self.fps.update(raw_dt);
        self.poll_job();
        self.handle_keys(ui);
        if !self.state.paused && !self.external_clock {
            let speed = self.state.speed();
            if let Some(world) = &mut self.world {
                let steps = world.sim.steps_due(dt, speed);
                for _ in 0..steps {
                    self.fire_script();
                    if let Some(world) = &mut self.world {
                        world.sim.step_forward();
                    }
                }
            }
        }
        self.follow_camera(dt);
        crate::ui::panels(self, ui);
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| self.view_3d(ui));
        if (!self.state.paused && !self.external_clock) || self.job.is_some() {
            ui.ctx().request_repaint();
        }
    }

    fn root_world(&self, actor: usize, offset: Vec3) -> Option<Vec3> {
        let world = self.world.as_ref()?;
        let skeleton = world.data.set.skeleton();
        let m = world.sim.actors().get(actor)?.player.pose().model_transforms().get(skeleton.root())?;
        let scale = crate::figure::DISPLAY_HEIGHT_M / skeleton.rest_height();
        Some(Vec3::from(m.translation) * scale + offset)
    }

    /// Direction of travel (yaw about +Y, radians) of the first shown character, from its
    /// trail, once it has moved far enough to tell.
    fn travel_heading(&self) -> Option<f32> {
        let world = self.world.as_ref()?;
        let (index, _) = *self.shown().first()?;
        let trail = &world.sim.actors().get(index)?.trail;
        let d = (*trail.back()? - *trail.front()?) * crate::figure::DISPLAY_HEIGHT_M
            / world.data.set.skeleton().rest_height();
        (d.x.hypot(d.z) > 0.2).then(|| d.x.atan2(d.z))
    }

    fn follow_camera(&mut self, dt: f32) {
        let points: Vec<Vec3> = self.shown().into_iter().filter_map(|(a, o)| self.root_world(a, o)).collect();
        if points.is_empty() {
            return;
        }
        let centre = points.iter().copied().sum::<Vec3>() / points.len() as f32;
        let goal = Vec3::new(centre.x, 0.9, centre.z);
        if !self.camera_aimed
            && let Some(h) = self.travel_heading()
        {
            // A three-quarter view from the front-left of the way the character travels,
            // whatever way the data faces; the user orbits from there.
            self.state.camera.yaw = h + 0.9;
            self.side_axis = Vec3::new(h.cos(), 0.0, -h.sin());
            self.camera_aimed = true;
        }
        let cam = &mut self.state.camera;
        if !self.camera_snapped {
            cam.target = goal;
            self.camera_snapped = true;
        } else if self.external_clock {
            cam.target = goal;
        } else {
            // Exponential follow: smooth and frame-rate independent.
            let k = 1.0 - (-dt * 5.0).exp();
            cam.target = cam.target.lerp(goal, k);
        }
    }

    fn view_3d(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        self.last_view_rect = Some(rect);
        if response.dragged() {
            self.camera_aimed = true;
            let d = response.drag_delta();
            self.state.camera.orbit(d.x * 0.008, d.y * 0.008);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.state.camera.zoom((-scroll * 0.002).exp());
            }
        }
        if !self.has_gpu {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no wgpu render state: the 3D view needs the wgpu backend",
                egui::FontId::proportional(16.0),
                egui::Color32::LIGHT_RED,
            );
            return;
        }
        let ppp = ui.ctx().pixels_per_point();
        let size_px =
            [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
        let snapshot = self.snapshot(size_px, rect.width() / rect.height().max(1.0));
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(rect, SceneCallback { scene: snapshot }));
        self.paint_labels(ui, rect);
        if self.world.is_none() {
            let text = if self.job.is_some() { "loading…" } else { "no data: see the errors panel" };
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                text,
                egui::FontId::proportional(20.0),
                egui::Color32::GRAY,
            );
        }
    }

    /// The user's camera, backed off in side-by-side mode so that both characters fit.
    #[must_use]
    pub fn view_camera(&self) -> scene::OrbitCamera {
        let mut camera = self.state.camera;
        match self.state.mode {
            ViewMode::SideBySide => camera.zoom(1.4),
            ViewMode::ThreeWay => camera.zoom(1.9),
            _ => {}
        }
        camera
    }

    /// Writes each shown character's method above its head.
    fn paint_labels(&self, ui: &egui::Ui, rect: egui::Rect) {
        let Some(world) = &self.world else { return };
        let camera = self.view_camera().matrices(rect.width() / rect.height().max(1.0));
        let scale = crate::figure::DISPLAY_HEIGHT_M / world.data.set.skeleton().rest_height();
        for (index, offset) in self.shown() {
            let Some(actor) = world.sim.actors().get(index) else { continue };
            let transforms = actor.player.pose().model_transforms();
            let Some(top) =
                transforms.iter().map(|m| Vec3::from(m.translation)).max_by(|a, b| a.y.total_cmp(&b.y))
            else {
                continue;
            };
            let p = camera.view_proj.project_point3(top * scale + offset + Vec3::Y * 0.25);
            if !(p.is_finite() && p.z > 0.0 && p.z < 1.0) {
                continue;
            }
            let pos = egui::pos2(
                rect.left() + (p.x * 0.5 + 0.5) * rect.width(),
                rect.top() + (0.5 - p.y * 0.5) * rect.height(),
            );
            ui.painter().text(
                pos,
                egui::Align2::CENTER_BOTTOM,
                actor.player.method().label(),
                egui::FontId::proportional(18.0),
                egui::Color32::from_gray(230),
            );
        }
    }

    /// The owned scene of this frame.
    #[must_use]
    pub fn snapshot(&self, size_px: [u32; 2], aspect: f32) -> SceneSnapshot {
        let mut snap = SceneSnapshot {
            size_px,
            camera: Some(self.view_camera().matrices(aspect)),
            ..Default::default()
        };
        scene::push_grid(&mut snap.segments, self.state.camera.target, 12);
        let Some(world) = &self.world else { return snap };
        let skeleton = world.data.set.skeleton();
        for (index, offset) in self.shown() {
            let Some(actor) = world.sim.actors().get(index) else { continue };
            let figure = Figure::new(skeleton, &world.joint_parts, offset);
            figure.push_pose(
                skeleton,
                actor.player.pose().model_transforms(),
                &mut snap.bones,
                &mut snap.balls,
            );
            figure.push_trail(&actor.trail, &mut snap.bones);
        }
        snap
    }
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_scripts() {
        // The same syntax as `bpmg synth --script`.
        let s = parse_script("run@0.5, slow walk@1,walk@2").unwrap();
        assert_eq!(s, vec![("run".into(), 0.5), ("slow walk".into(), 1.0), ("walk".into(), 2.0)]);
        assert!(parse_script("run").unwrap_err().to_string().contains("behaviour@seconds"));
        assert!(parse_script("run@x").unwrap_err().to_string().contains("is not a time"));
        assert!(parse_script("run@-1").is_err());
        assert!(matches!(parse_script("walk@2,run@1"), Err(ScriptError::OutOfOrder { index: 1, .. })));
        assert!(parse_script("").unwrap().is_empty());
        assert!(parse_script("  ").unwrap().is_empty());
    }
}
