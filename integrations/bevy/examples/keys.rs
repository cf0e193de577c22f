//! A skinned character on a ground plane, steered: WASD or the arrow keys walk it relative to
//! the camera (W away from it), Shift at the fastest gait, Ctrl at the slowest, no key at the
//! slowest keeping its heading; keys 1–9 request the behaviours (a request holds until the
//! steering goal changes), M switches between BPMG and SMG graphs; the camera follows.
//!
//! ```text
//! cd integrations/bevy && cargo run --release --example keys --features example
//! ```
//!
//! Without a display, `--screenshot out.png [--script "run@1"] [--steer "0@0,90@1" | --path
//! circle:3] [--at 1.6]` renders offscreen (no window; Mesa's software Vulkan does) with the
//! script's requests sent at their times after the character is bound, steered by the steering
//! script (headings in degrees from the facing at binding, positive left; `speed=` in metres per
//! second or a gait's name) or along the path (radius in metres) if one is given, saves the
//! frame at `--at` seconds and exits.
//!
//! The motion is the repository's generated turning data (`assets/turning`: the straight gaits
//! and their captured veers and turns); the character is `assets/character.glb`, written by
//! `bpmg synth` from the same generator's clips, whose joint names the motion data shares. It is
//! scaled by the data's metres per unit, so the world is in metres.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use bevy::app::ScheduleRunnerPlugin;
use bevy::camera::RenderTarget;
use bevy::gltf::GltfAssetLabel;
use bevy::prelude::*;
use bevy::render::render_resource::{TextureFormat, TextureUsages};
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured, save_to_disk};
use bevy::time::TimeUpdateStrategy;
use bevy::window::ExitCondition;
use bevy::winit::WinitPlugin;
use bevy::world_serialization::WorldAssetRoot;
use bpmg_bevy::bpmg_core::runtime::{CharacterConfig, Event, SteerScript, parse_script, parse_steer_script};
use bpmg_bevy::{
    BindStatus, BpmgCharacter, BpmgData, BpmgEvent, BpmgPlugin, BpmgRequest, BpmgRequestFailed, BpmgSteer,
    Method, convert,
};

/// Where the camera sits relative to the character, in metres.
const CAMERA_OFFSET: Vec3 = Vec3::new(3.0, 1.4, 2.6);
/// How fast the camera catches up (1/s).
const CAMERA_GAIN: f32 = 8.0;
/// The offscreen image's size.
const SHOT_SIZE: (u32, u32) = (1280, 720);

/// Both graph sets over the same clips, and which one plays.
#[derive(Resource)]
struct Methods {
    bpmg: BpmgData,
    smg: BpmgData,
    smg_on: bool,
}

impl Methods {
    fn name(&self) -> &'static str {
        if self.smg_on { "SMG" } else { "BPMG" }
    }
}

#[derive(Component)]
struct Hero;

/// The offscreen mode: where to save, what to request when (seconds after binding), how to
/// steer, when to take the picture; the clock runs from binding.
#[derive(Resource)]
struct Offscreen {
    path: PathBuf,
    script: Vec<(String, f32)>,
    steer: Option<SteerScript>,
    sent: usize,
    at_s: f32,
    clock_s: f32,
    taken: bool,
    image: Handle<Image>,
    /// When the app started (to give up on a scene that never loads).
    started: Instant,
}

/// How long the offscreen mode waits for the character's scene.
const LOAD_TIMEOUT: Duration = Duration::from_secs(60);

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut screenshot, mut script, mut at_s) = (None::<PathBuf>, Vec::new(), 1.0f32);
    let (mut steer_entries, mut path_text) = (None, None::<String>);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--screenshot" => screenshot = Some(PathBuf::from(value()?)),
            "--script" => {
                // Whole-body requests: `BpmgRequest` names no parts.
                script = parse_script(&value()?)?
                    .into_iter()
                    .map(|e| {
                        if e.parts.is_empty() {
                            Ok((e.behaviour, e.time_s))
                        } else {
                            Err(format!("`{}`: the keys example requests the whole body", e.behaviour))
                        }
                    })
                    .collect::<Result<_, _>>()?;
            }
            "--steer" => steer_entries = Some(parse_steer_script(&value()?)?),
            "--path" => path_text = Some(value()?),
            "--at" => at_s = value()?.parse()?,
            other => {
                return Err(format!(
                    "unknown argument {other}; use --screenshot PNG --script TEXT --steer TEXT --path SPEC \
                     --at SECONDS"
                )
                .into());
            }
        }
    }
    if (steer_entries.is_some() || path_text.is_some()) && screenshot.is_none() {
        return Err("--steer and --path steer the offscreen mode; give --screenshot too".into());
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/turning");
    let bpmg = BpmgData::build_dir(&dir, Method::Bpmg, CharacterConfig::default())?;
    let smg = BpmgData::build_dir(&dir, Method::Smg, CharacterConfig::default())?;
    println!(
        "behaviours (keys 1-9): {}; WASD / arrows steer (Shift fastest, Ctrl slowest); M switches BPMG / SMG",
        bpmg.behaviours().join(", ")
    );
    // An offscreen steering script or path, in the data's units (the character is scaled by
    // its metres per unit, so the script's metres are the world's).
    let steer = {
        let prototype = bpmg.character(&bpmg.behaviours()[0])?;
        let (gaits, metres) = (prototype.gaits(), bpmg.metres_per_unit());
        let start = Gait::Plain.speed(gaits);
        match (steer_entries, path_text) {
            (Some(_), Some(_)) => return Err("give --steer or --path, not both".into()),
            (Some(entries), None) => {
                Some(SteerScript::from_entries(entries, gaits, bpmg.behaviours(), start, metres)?)
            }
            (None, Some(spec)) => Some(SteerScript::parse_path(&spec, metres, start)?),
            (None, None) => None,
        }
    };
    // The crate's `assets/`, wherever the binary runs from.
    let assets =
        AssetPlugin { file_path: concat!(env!("CARGO_MANIFEST_DIR"), "/assets").into(), ..default() };
    let mut app = App::new();
    match screenshot {
        None => {
            app.add_plugins(DefaultPlugins.set(assets).set(WindowPlugin {
                primary_window: Some(Window { title: "bpmg".into(), ..default() }),
                ..default()
            }));
        }
        Some(path) => {
            app.add_plugins((
                DefaultPlugins
                    .set(assets)
                    .set(WindowPlugin {
                        primary_window: None,
                        exit_condition: ExitCondition::DontExit,
                        ..default()
                    })
                    .disable::<WinitPlugin>(),
                ScheduleRunnerPlugin::run_loop(Duration::ZERO),
            ))
            .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(1.0 / 60.0)))
            .insert_resource(Offscreen {
                path,
                script,
                steer,
                sent: 0,
                at_s,
                clock_s: 0.0,
                taken: false,
                image: Handle::default(),
                started: Instant::now(),
            })
            .add_systems(Update, offscreen);
        }
    }
    app.add_plugins(BpmgPlugin)
        .insert_resource(Methods { bpmg, smg, smg_on: false })
        .insert_resource(GlobalAmbientLight { brightness: 300.0, ..default() })
        .add_systems(Startup, setup)
        .add_systems(
            Update,
            (keys, steer_keys.run_if(not(resource_exists::<Offscreen>)), report, title, follow),
        )
        .run();
    Ok(())
}

fn setup(
    mut commands: Commands,
    assets: Res<AssetServer>,
    methods: Res<Methods>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut images: ResMut<Assets<Image>>,
    offscreen: Option<ResMut<Offscreen>>,
) -> Result {
    let first = methods.bpmg.behaviours()[0].clone();
    let hero = commands
        .spawn((
            Hero,
            WorldAssetRoot(assets.load(GltfAssetLabel::Scene(0).from_asset("character.glb"))),
            BpmgCharacter::from_data(&methods.bpmg, &first)?,
            // File units to metres: the world is in metres, and so are the steering speeds.
            Transform::from_scale(Vec3::splat(methods.bpmg.metres_per_unit())),
        ))
        .id();
    // Steered from the start by the keys (or the offscreen script); offscreen without one, the
    // character only plays what the requests ask.
    if offscreen.as_ref().is_none_or(|o| o.steer.is_some()) {
        commands.entity(hero).insert(BpmgSteer::SLOWEST);
    }
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(400.0, 400.0))),
        MeshMaterial3d(materials.add(Color::srgb(0.35, 0.45, 0.35))),
    ));
    commands.spawn((
        DirectionalLight { illuminance: 8_000.0, shadow_maps_enabled: true, ..default() },
        Transform::from_xyz(3.0, 8.0, 4.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    let camera = commands
        .spawn((Camera3d::default(), Transform::from_translation(CAMERA_OFFSET).looking_at(Vec3::Y, Vec3::Y)))
        .id();
    if let Some(mut offscreen) = offscreen {
        let mut target =
            Image::new_target_texture(SHOT_SIZE.0, SHOT_SIZE.1, TextureFormat::Rgba8UnormSrgb, None);
        target.texture_descriptor.usage |= TextureUsages::COPY_SRC;
        offscreen.image = images.add(target);
        commands.entity(camera).insert(RenderTarget::Image(offscreen.image.clone().into()));
    }
    Ok(())
}

const DIGITS: [KeyCode; 9] = [
    KeyCode::Digit1,
    KeyCode::Digit2,
    KeyCode::Digit3,
    KeyCode::Digit4,
    KeyCode::Digit5,
    KeyCode::Digit6,
    KeyCode::Digit7,
    KeyCode::Digit8,
    KeyCode::Digit9,
];

/// 1–9: request a behaviour; M: the same character on the other graphs, where it stands.
fn keys(
    input: Res<ButtonInput<KeyCode>>,
    mut methods: ResMut<Methods>,
    mut heroes: Query<(Entity, &mut BpmgCharacter, &mut Transform), With<Hero>>,
    mut requests: MessageWriter<BpmgRequest>,
) {
    for (entity, mut hero, mut place) in &mut heroes {
        let behaviours = hero.character().graphs().behaviours().to_vec();
        for (key, behaviour) in DIGITS.iter().zip(&behaviours) {
            if input.just_pressed(*key) {
                requests.write(BpmgRequest { entity, behaviour: behaviour.clone() });
            }
        }
        if input.just_pressed(KeyCode::KeyM) {
            methods.smg_on = !methods.smg_on;
            let data = if methods.smg_on { &methods.smg } else { &methods.bpmg };
            let old = hero.character().pose().root_transform();
            let mut next = match data.character(hero.character().behaviour()) {
                Ok(next) => next,
                Err(e) => {
                    warn!("cannot switch to {}: {e}", methods.name());
                    continue;
                }
            };
            let cursor = hero.character().cursors()[hero.character().root_part()];
            // Keep the phase where the other graphs have the frame (else their start frame).
            let _ = next.warp(cursor.clip as usize, cursor.frame as u32);
            // The new character starts at its own place: move its world so that it stands
            // where the old one stood, facing the same way.
            let offset = ground_offset(convert::affine(old), convert::affine(next.pose().root_transform()));
            *place = Transform::from_matrix(place.to_matrix() * Mat4::from(offset));
            if let Err(e) = hero.replace(next) {
                warn!("{e}");
            }
        }
    }
}

/// The gaits the keys pick: Ctrl the slowest, none the middle one (the walk of the generated
/// data), Shift the fastest.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Gait {
    Slowest,
    Plain,
    Fastest,
}

impl Gait {
    /// The gait's measured speed, file units per second (0 without gaits).
    fn speed(self, gaits: &bpmg_bevy::bpmg_core::runtime::Gaits) -> f32 {
        let all = gaits.all();
        let k = match self {
            Gait::Slowest => 0,
            Gait::Plain => all.len().saturating_sub(1) / 2,
            Gait::Fastest => all.len().saturating_sub(1),
        };
        all.get(k).map_or(0.0, |g| g.1)
    }
}

/// WASD / arrows: a steering goal on the ground relative to the camera (W away from it), at the
/// gait Shift or Ctrl picks; no direction key: the slowest gait, keeping the heading. The
/// component is written only when the goal changes, so a request (1–9) holds until then.
fn steer_keys(
    input: Res<ButtonInput<KeyCode>>,
    cameras: Query<&GlobalTransform, With<Camera3d>>,
    mut heroes: Query<(&BpmgCharacter, &GlobalTransform, &mut BpmgSteer), With<Hero>>,
) {
    let Some(camera) = cameras.iter().next() else { return };
    let pressed = |keys: [KeyCode; 2]| if input.any_pressed(keys) { 1.0 } else { 0.0 };
    let ahead = pressed([KeyCode::KeyW, KeyCode::ArrowUp]) - pressed([KeyCode::KeyS, KeyCode::ArrowDown]);
    let right = pressed([KeyCode::KeyD, KeyCode::ArrowRight]) - pressed([KeyCode::KeyA, KeyCode::ArrowLeft]);
    let forward = (camera.forward().as_vec3() * Vec3::new(1.0, 0.0, 1.0)).normalize_or_zero();
    let direction = (forward * ahead + forward.cross(Vec3::Y) * right).normalize_or_zero();
    let gait = if input.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]) {
        Gait::Fastest
    } else if input.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]) {
        Gait::Slowest
    } else {
        Gait::Plain
    };
    for (hero, place, mut steer) in &mut heroes {
        // The gait's speed in the world: file units per second times the entity's scale.
        let speed = gait.speed(hero.character().gaits()) * place.scale().x;
        let goal = BpmgSteer::new(direction * speed);
        steer.set_if_neq(goal);
    }
}

/// Offscreen: sends the script's requests on time, steers by the steering script, takes the
/// picture at `--at` and exits once it is saved.
fn offscreen(
    mut commands: Commands,
    time: Res<Time>,
    mut offscreen: ResMut<Offscreen>,
    mut heroes: Query<(Entity, &BpmgCharacter, &GlobalTransform, Option<&mut BpmgSteer>), With<Hero>>,
    mut requests: MessageWriter<BpmgRequest>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some((entity, hero, place, steer)) = heroes.iter_mut().next() else { return };
    match hero.status() {
        BindStatus::Waiting if offscreen.started.elapsed() > LOAD_TIMEOUT => {
            error!("the character's scene did not load within {LOAD_TIMEOUT:?}");
            exit.write(AppExit::error());
            return;
        }
        BindStatus::Waiting => return,
        BindStatus::Failed(e) => {
            error!("{e}");
            exit.write(AppExit::error());
            return;
        }
        BindStatus::Bound => {}
    }
    offscreen.clock_s += time.delta_secs();
    while let Some((behaviour, at_s)) = offscreen.script.get(offscreen.sent).cloned()
        && at_s <= offscreen.clock_s
    {
        requests.write(BpmgRequest { entity, behaviour });
        offscreen.sent += 1;
    }
    // The script steers in the character's frame (file units); the component is the world's.
    let clock_s = offscreen.clock_s;
    if let (Some(script), Some(mut steer)) = (offscreen.steer.as_mut(), steer) {
        let c = hero.character();
        let root = c.pose().root_transform().translation;
        if let Some(goal) = script.goal(clock_s, glam::Vec2::new(root.x, root.z), c.facing()) {
            steer.set_if_neq(BpmgSteer::from_character(goal, place));
        }
    }
    if !offscreen.taken && offscreen.clock_s >= offscreen.at_s {
        offscreen.taken = true;
        let path = offscreen.path.clone();
        commands.spawn(Screenshot::image(offscreen.image.clone())).observe(save_to_disk(path)).observe(
            |_: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| {
                exit.write(AppExit::Success);
            },
        );
    }
}

/// The turn about Y and the move on the ground that carry root `to` onto root `from`.
fn ground_offset(from: bevy::math::Affine3A, to: bevy::math::Affine3A) -> bevy::math::Affine3A {
    let yaw = |a: &bevy::math::Affine3A| {
        let forward = a.transform_vector3(Vec3::Z);
        forward.x.atan2(forward.z)
    };
    let turn = Quat::from_rotation_y(yaw(&from) - yaw(&to));
    let moved = turn * Vec3::from(to.translation);
    let shift = Vec3::new(from.translation.x - moved.x, 0.0, from.translation.z - moved.z);
    bevy::math::Affine3A::from_rotation_translation(turn, shift)
}

/// Prints what the plugin reports.
fn report(
    mut events: MessageReader<BpmgEvent>,
    mut failed: MessageReader<BpmgRequestFailed>,
    heroes: Query<&BpmgCharacter>,
) {
    for e in events.read() {
        let Ok(hero) = heroes.get(e.entity) else { continue };
        let graphs = hero.character().graphs();
        match e.event {
            Event::PartStarted { part } => {
                info!("{} starts", graphs.segmentation().parts()[part as usize].name)
            }
            Event::PartFinished { part } => {
                info!("{} is in", graphs.segmentation().parts()[part as usize].name)
            }
            Event::Arrived { behaviour } => info!("now {}", graphs.behaviours()[behaviour as usize]),
            Event::PartsArrived { behaviour, .. } => {
                info!("some parts now {}", graphs.behaviours()[behaviour as usize])
            }
        }
    }
    for f in failed.read() {
        warn!("request {}: {}", f.behaviour, f.failure);
    }
}

/// The window title says what plays and the keys.
fn title(methods: Res<Methods>, heroes: Query<&BpmgCharacter, With<Hero>>, mut windows: Query<&mut Window>) {
    let Some(hero) = heroes.iter().next() else { return };
    let keys: Vec<String> = hero
        .character()
        .graphs()
        .behaviours()
        .iter()
        .take(9)
        .enumerate()
        .map(|(k, b)| format!("{} {b}", k + 1))
        .collect();
    let text = format!(
        "bpmg: {} ({}) | WASD / arrows steer, Shift fastest, Ctrl slowest | {} | M method",
        hero.character().behaviour(),
        methods.name(),
        keys.join(", ")
    );
    for mut window in &mut windows {
        if window.title != text {
            window.title.clone_from(&text);
        }
    }
}

/// The camera keeps behind the character's hips, easing towards them.
fn follow(
    time: Res<Time>,
    heroes: Query<&BpmgCharacter, With<Hero>>,
    places: Query<&GlobalTransform>,
    mut cameras: Query<&mut Transform, With<Camera3d>>,
    mut placed: Local<bool>,
) {
    let Some(hero) = heroes.iter().next() else { return };
    let root = hero.character().motion().skeleton().root();
    let Some(hips) = hero.joints().get(root).and_then(|&e| places.get(e).ok()) else { return };
    let target = hips.translation() * Vec3::new(1.0, 0.0, 1.0) + Vec3::Y;
    // The first frame with a target puts the camera in place; then it eases.
    let blend = if *placed { 1.0 - (-CAMERA_GAIN * time.delta_secs()).exp() } else { 1.0 };
    *placed = true;
    for mut camera in &mut cameras {
        let wanted = target + CAMERA_OFFSET;
        camera.translation = camera.translation.lerp(wanted, blend);
        camera.look_at(target, Vec3::Y);
    }
}
