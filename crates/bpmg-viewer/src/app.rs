//! The application: owns the user's choices, the simulation and the background build, reads
//! input, and lays out the panels around the 3D view.

use std::path::PathBuf;
use std::sync::Arc;

use bpmg_core::runtime::ScriptError;
use glam::Vec3;

use crate::character::CharacterModel;
use crate::data::Data;
use crate::figure::Figure;
use crate::jobs::{Built, Job, Source};
use crate::render::gpu::SceneCallback;
use crate::render::scene::{self, SceneSnapshot};
use crate::sim::{Method, RequestOutcome, STEP_S, Sim};
use crate::state::{CameraView, ViewMode, ViewState};
use crate::steer::{SteerCommand, SteerControl, SteerInput, SteerKeys};

/// Lateral distance between the two characters in side-by-side mode, metres.
const SIDE_BY_SIDE_GAP_M: f32 = 1.6;
/// How fast the follow camera catches up with the characters: the share of the distance left
/// that remains after a simulated second is `exp(−FOLLOW_RATE)`.
const FOLLOW_RATE: f32 = 5.0;
/// Seconds of the coming trajectory drawn ahead of a steered character.
const COMING_S: f32 = 1.0;
/// The top view's pitch (radians; straight down is π/2, which the look-at cannot take).
const TOP_PITCH: f32 = 1.5;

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
    /// A steering script every character plays, in `bpmg synth --steer`'s syntax
    /// (`0@0,90@2,speed=run@4`: headings in degrees from the facing at the start, speeds in
    /// m/s or gait names).
    pub steer: Option<String>,
    /// A path every character follows, `circle:R` or `eight:R` (metres), drawn on the ground.
    pub path: Option<String>,
    /// How the camera looks at start.
    pub view: CameraView,
    /// A skinned glTF character (`--character X.glb`) every method's character is retargeted
    /// onto and drawn as, in place of the capsule figure (`K` shows the figure over it).
    pub character: Option<PathBuf>,
    /// Whether the capsule figure is drawn over the character at start (`K` toggles).
    pub skeleton_overlay: bool,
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
            steer: None,
            path: None,
            view: CameraView::Orbit,
            character: None,
            skeleton_overlay: false,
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
    /// Where the 3D view was drawn in the last frame (points), for tests that read the image.
    pub last_view_rect: Option<egui::Rect>,
    /// Turns held steering keys (or a stick) into goals.
    steer_control: SteerControl,
    /// The last goal sent by hand, for the panel.
    pub last_steer: Option<SteerCommand>,
    steer_text: Option<String>,
    path_text: Option<String>,
    /// Simulated time the camera last followed at (its smoothing runs on simulated time, so
    /// offscreen renders see what a person sees live).
    camera_clock: Option<f64>,
    /// A gamepad's stick, as the last [`ViewerApp::set_stick`] gave it.
    stick: Option<crate::steer::Stick>,
    /// The character file asked for (`--character`), loaded with the first build.
    character_path: Option<PathBuf>,
    /// The loaded character, drawn in place of the capsule figures.
    pub character: Option<CharacterModel>,
    /// Why the character could not be loaded (the figures are drawn instead).
    pub character_error: Option<String>,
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
            view: config.view,
            skeleton_overlay: config.skeleton_overlay,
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
            last_view_rect: None,
            steer_control: SteerControl::default(),
            last_steer: None,
            steer_text: config.steer,
            path_text: config.path,
            camera_clock: None,
            stick: None,
            character_path: config.character,
            character: None,
            character_error: None,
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
                self.retarget(&built.data, &mut sim);
                match self.steer_script(&built.data, &sim) {
                    Ok(Some(script)) => sim.set_script(&script),
                    Ok(None) => {}
                    Err(e) => {
                        eprintln!("bpmg-viewer: {e}");
                        self.errors.push(e);
                    }
                }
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

    /// Loads the `--character` file the first time data arrives, and retargets every character
    /// of `sim` onto it. A character that cannot be loaded is reported once (errors panel and
    /// stderr) and the figures are drawn.
    fn retarget(&mut self, data: &Data, sim: &mut Sim) {
        if self.character.as_ref().is_some_and(|c| !c.map.fits_source(data.set.skeleton())) {
            self.character = None;
        }
        if self.character.is_none()
            && self.character_error.is_none()
            && let Some(path) = &self.character_path
        {
            match CharacterModel::load(path, &data.set) {
                Ok(c) => self.character = Some(c),
                Err(e) => {
                    eprintln!("bpmg-viewer: {e}");
                    self.errors.push(e.clone());
                    self.character_error = Some(e);
                }
            }
        }
        sim.set_retarget(self.character.as_ref().map(|c| &c.map));
    }

    /// The `--steer` script or `--path` of the config for `data`, starting at the speed of the
    /// behaviour the characters start in (or the slowest gait's).
    fn steer_script(
        &self,
        data: &Data,
        sim: &Sim,
    ) -> Result<Option<bpmg_core::runtime::SteerScript>, String> {
        use bpmg_core::runtime::{SteerScript, parse_steer_script};
        let Some(actor) = sim.reference() else { return Ok(None) };
        let gaits = actor.player.gaits();
        let speed = gaits
            .speed_of(actor.player.behaviour())
            .or_else(|| gaits.all().first().map(|g| g.1))
            .unwrap_or(0.0);
        let (metres_per_unit, _) = data.set.metres_per_unit_or_assumed();
        match (&self.steer_text, &self.path_text) {
            (Some(text), _) => {
                let entries = parse_steer_script(text).map_err(|e| format!("--steer: {e}"))?;
                SteerScript::from_entries(entries, gaits, data.set.behaviours(), speed, metres_per_unit)
                    .map(Some)
                    .map_err(|e| format!("--steer: {e}"))
            }
            (None, Some(spec)) => SteerScript::parse_path(spec, metres_per_unit, speed)
                .map(Some)
                .map_err(|e| format!("--path: {e}")),
            (None, None) => Ok(None),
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
        // Across the view (the camera's right), so that the characters stand abreast on the
        // screen whichever way they are steered; the offsets are for drawing only.
        let yaw = self.state.camera.yaw;
        let gap = Vec3::new(yaw.cos(), 0.0, -yaw.sin()) * SIDE_BY_SIDE_GAP_M;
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
                Key::C => self.state.follow = !self.state.follow,
                Key::K => self.state.skeleton_overlay = !self.state.skeleton_overlay,
                _ => {}
            }
        }
    }

    /// Steering from the held keys (or the stick given by [`set_stick`](Self::set_stick)).
    fn handle_steering(&mut self, ui: &egui::Ui) {
        let input =
            if ui.ctx().text_edit_focused() { None } else { ui.input(|i| SteerKeys::from_input(i).input()) };
        self.steer_by(input.or_else(|| self.stick.and_then(|s| s.input())));
    }

    /// Gives the characters what `input` asks for this frame (`None`: no key held and the stick
    /// at rest). A goal is sent only when the input changed (see [`crate::steer`]).
    pub fn steer_by(&mut self, input: Option<SteerInput>) {
        let Some(world) = &mut self.world else { return };
        let speeds = world.sim.gait_speeds();
        let Some(command) = self.steer_control.update(input, self.state.camera.yaw, &speeds) else { return };
        world.sim.steer(command);
        self.last_steer = Some(command);
        match command {
            SteerCommand::Go { yaw, speed } => {
                tracing::debug!(heading_deg = yaw.to_degrees(), speed, "steer");
            }
            // Let go on data with a standing behaviour: stand (a request wins over the slowest
            // gait's goal until the keys steer again).
            SteerCommand::Ease { .. } => {
                if let Some(rest) = crate::steer::rest_behaviour(world.data.set.behaviours()) {
                    self.request(rest);
                }
            }
        }
    }

    /// The gamepad's left stick (`None`: no pad), read with the keys each frame.
    pub fn set_stick(&mut self, stick: Option<crate::steer::Stick>) {
        self.stick = stick;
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
        self.steer_control = SteerControl::default();
        self.last_steer = None;
    }

    /// Runs one UI frame: input, simulation, panels and the 3D view.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let (dt, raw_dt) = ui.input(|i| (i.stable_dt.clamp(0.0, 0.25), i.unstable_dt));
        self.fps.update(raw_dt);
        self.poll_job();
        self.handle_keys(ui);
        self.handle_steering(ui);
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
        self.follow_camera();
        crate::ui::panels(self, ui);
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| self.view_3d(ui));
        if (!self.state.paused && !self.external_clock) || self.job.is_some() {
            ui.ctx().request_repaint();
        }
    }

    /// Where the root of actor `actor` is drawn (world metres), placed by `offset`.
    #[must_use]
    pub fn root_world(&self, actor: usize, offset: Vec3) -> Option<Vec3> {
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

    /// Moves the camera after the characters (every frame of [`show`](Self::show); offscreen
    /// drivers call it between steps): smoothed on simulated time, or framing the path from
    /// above in the top view.
    pub fn follow_camera(&mut self) {
        let points: Vec<Vec3> = self.shown().into_iter().filter_map(|(a, o)| self.root_world(a, o)).collect();
        if points.is_empty() {
            return;
        }
        let now = self.world.as_ref().map_or(0.0, |w| w.sim.time_s());
        // Simulated seconds since the camera last followed (a step back or a reset snaps).
        let elapsed = self.camera_clock.map_or(f64::INFINITY, |t| now - t);
        self.camera_clock = Some(now);
        let centre = points.iter().copied().sum::<Vec3>() / points.len() as f32;
        if self.state.view == CameraView::Top {
            self.frame_from_above(centre);
            return;
        }
        // Half way up what is drawn: a skinned character may stand taller than the figure.
        let height = match (&self.character, &self.world) {
            (Some(c), Some(w)) => {
                let scale = crate::figure::DISPLAY_HEIGHT_M / w.data.set.skeleton().rest_height();
                c.view_height(scale).max(crate::figure::DISPLAY_HEIGHT_M)
            }
            _ => crate::figure::DISPLAY_HEIGHT_M,
        };
        let goal = Vec3::new(centre.x, 0.9 * height / crate::figure::DISPLAY_HEIGHT_M, centre.z);
        if !self.camera_aimed
            && let Some(h) = self.travel_heading()
        {
            // A three-quarter view from the front-left of the way the character travels,
            // whatever way the data faces; the user orbits from there.
            self.state.camera.yaw = h + 0.9;
            self.camera_aimed = true;
        }
        let cam = &mut self.state.camera;
        if !self.camera_snapped || !elapsed.is_finite() || elapsed < 0.0 {
            cam.target = goal;
            self.camera_snapped = true;
        } else if self.state.follow {
            // Exponential follow on simulated time: smooth, and the same at any display rate.
            let k = 1.0 - (-(elapsed as f32) * FOLLOW_RATE).exp();
            cam.target = cam.target.lerp(goal, k);
        }
    }

    /// The top view: straight down on the followed path of the first shown character (all of
    /// it in the frame), or on the characters when none is followed.
    fn frame_from_above(&mut self, centre: Vec3) {
        let mut target = Vec3::new(centre.x, 0.0, centre.z);
        let mut reach = 4.0f32;
        if let Some(world) = &self.world
            && let Some((index, offset)) = self.shown().first().copied()
            && let Some(path) = world.sim.actors().get(index).and_then(|a| a.script.as_ref()?.placed_path())
        {
            let scale = crate::figure::DISPLAY_HEIGHT_M / world.data.set.skeleton().rest_height();
            let points: Vec<Vec3> =
                path.points().iter().map(|p| Vec3::new(p.x, 0.0, p.y) * scale + offset).collect();
            let (lo, hi) = points
                .iter()
                .fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
            target = 0.5 * (lo + hi);
            reach = points.iter().map(|p| p.distance(target)).fold(1.0, f32::max) + 1.0;
        }
        let cam = &mut self.state.camera;
        cam.pitch = TOP_PITCH;
        cam.yaw = 0.0;
        cam.target = target;
        // The whole reach within the frame's height (the narrower side).
        cam.distance = (reach / (0.5 * cam.fov_y).tan()).clamp(0.5, 100.0);
        self.camera_snapped = true;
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
        if self.state.view == CameraView::Orbit {
            // Characters side by side play their own motion and drift apart (on data that
            // veers, by metres): back off until every one of them is in the frame.
            let points: Vec<Vec3> =
                self.shown().into_iter().filter_map(|(a, o)| self.root_world(a, o)).collect();
            let spread = points
                .iter()
                .map(|p| Vec3::new(p.x - camera.target.x, 0.0, p.z - camera.target.z).length())
                .fold(0.0f32, f32::max);
            let need = (spread + 1.2) / (0.5 * camera.fov_y).tan();
            camera.distance = camera.distance.max(need.min(100.0));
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
            // Above the head of what is drawn: the skinned character's when there is one (its
            // proportions are its own; its top joint is usually the skull's top, where the
            // figure's is the head's centre), else the figure's.
            let (joints, lift) = match (&self.character, &actor.retarget) {
                (Some(character), Some(retargeter)) => {
                    let place = character.placement(scale, offset);
                    let joints =
                        retargeter.world().iter().map(|m| place.transform_point3(Vec3::from(m.translation)));
                    (joints.collect(), 0.12)
                }
                _ => (
                    actor
                        .player
                        .pose()
                        .model_transforms()
                        .iter()
                        .map(|m| Vec3::from(m.translation) * scale + offset)
                        .collect::<Vec<_>>(),
                    0.25,
                ),
            };
            let Some(top) = joints.into_iter().max_by(|a, b| a.y.total_cmp(&b.y)) else { continue };
            let p = camera.view_proj.project_point3(top + Vec3::Y * lift);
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
            let transforms = actor.player.pose().model_transforms();
            match (&self.character, &actor.retarget) {
                (Some(character), Some(retargeter)) => {
                    snap.skinned.push(character.draw(retargeter, figure.scale, offset));
                    if self.state.skeleton_overlay {
                        figure.push_pose(
                            skeleton,
                            transforms,
                            &mut snap.overlay_bones,
                            &mut snap.overlay_balls,
                        );
                    }
                }
                _ => figure.push_pose(skeleton, transforms, &mut snap.bones, &mut snap.balls),
            }
            figure.push_trail(&actor.trail, &mut snap.bones);
            if let Some(path) = actor.script.as_ref().and_then(|s| s.placed_path()) {
                figure.push_path(path.points(), path.is_closed(), &mut snap.bones);
            }
            if let Some(goal) = actor.player.steer() {
                let root = actor.player.pose().root_transform().translation;
                let root = Vec3::new(root.x, 0.0, root.z);
                let top = actor.player.gaits().all().last().map_or(1.0, |g| g.1);
                figure.push_goal(root, goal.velocity, top, &mut snap.bones);
                let ground = actor.player.ground();
                let coming = crate::steer::coming_path(ground, actor.player.facing(), goal, COMING_S, 16);
                let coming: Vec<Vec3> = coming.iter().map(|p| Vec3::new(p.x, 0.0, p.y)).collect();
                figure.push_coming(&coming, &mut snap.segments);
            }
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
