//! The plugin's cost per frame against the same characters in a bare `Crowd`, in one run:
//! `N` characters (default 1,000) spawned from `assets/character.glb` in a headless Bevy app,
//! and `N` clones of them ticked by a `Crowd`, frame after frame in turn, by the same fixed
//! step. Prints the mean time per frame of the plugin's systems (goals, requests, ticks, joint
//! writes, events: start to end of [`BpmgSystems`]) and of `Crowd::tick`, and their ratio.
//!
//! `--lod-distance D` switches foot locking off for the characters farther than `D` world
//! units from the grid's first corner (where a camera might stand): a [`BpmgLod`] on the
//! entity, `set_foot_lock(false)` on its clone in the crowd.
//!
//! ```text
//! cd integrations/bevy && cargo run --release --example overhead -- --characters 1000 --frames 600
//! ```

use std::path::Path;
use std::time::{Duration, Instant};

use bevy::animation::AnimationPlugin;
use bevy::app::AnimationSystems;
use bevy::asset::AssetPlugin;
use bevy::gltf::{GltfAssetLabel, GltfPlugin};
use bevy::mesh::MeshPlugin;
use bevy::prelude::*;
use bevy::tasks::ComputeTaskPool;
use bevy::time::TimeUpdateStrategy;
use bevy::transform::TransformSystems;
use bevy::world_serialization::{WorldAssetRoot, WorldSerializationPlugin};
use bpmg_bevy::bpmg_core::runtime::{CharacterConfig, Crowd};
use bpmg_bevy::{BindStatus, BpmgCharacter, BpmgData, BpmgLod, BpmgPlugin, BpmgSystems, Method};

const DT_S: f32 = 1.0 / 60.0;
/// World units between two characters of the grid.
const SPACING: f32 = 40.0;

/// Time spent in the plugin's systems: the frame's start stamp, and each frame's span.
#[derive(Resource, Default)]
struct Stopwatch {
    started: Option<Instant>,
    frames: Vec<Duration>,
}

fn start(mut watch: ResMut<Stopwatch>) {
    watch.started = Some(Instant::now());
}

fn stop(mut watch: ResMut<Stopwatch>) {
    if let Some(t) = watch.started.take() {
        watch.frames.push(t.elapsed());
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (mut characters, mut frames, mut warmup) = (1000usize, 600usize, 60usize);
    let mut lod_distance = f32::INFINITY;
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--characters" => characters = value()?.parse()?,
            "--frames" => frames = value()?.parse()?,
            "--warmup" => warmup = value()?.parse()?,
            "--lod-distance" => lod_distance = value()?.parse()?,
            other => {
                return Err(format!(
                    "unknown argument {other}; use --characters N --frames N --warmup N --lod-distance D"
                )
                .into());
            }
        }
    }
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let data =
        BpmgData::build_dir(&here.join("../../assets/locomotion"), Method::Bpmg, CharacterConfig::default())?;

    // The same characters for both: clones of one, spread over the clips' frames, on a grid.
    let clips = data.graphs().clips().to_vec();
    let side = (characters as f32).sqrt().ceil() as usize;
    let place = |k: usize| Vec3::new((k % side) as f32 * SPACING, 0.0, (k / side) as f32 * SPACING);
    let lod = |k: usize| if place(k).length() > lod_distance { BpmgLod::LOW } else { BpmgLod::FULL };
    let mut made = Vec::with_capacity(characters);
    for k in 0..characters {
        let mut c = data.character(&data.behaviours()[0])?;
        let clip = k % clips.len();
        let frame = (k as u32 * 37) % clips[clip].frames;
        // Frames outside some part's graph keep the start frame.
        let _ = c.warp(clip, frame);
        made.push(c);
    }
    // The crowd's far clones without foot locking, as the plugin's far entities get.
    let mut far = made.clone();
    for (k, c) in far.iter_mut().enumerate() {
        c.set_foot_lock(lod(k).foot_lock);
    }
    let low = (0..characters).filter(|&k| !lod(k).foot_lock).count();
    let mut crowd = Crowd::new(far);

    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        AssetPlugin { file_path: here.join("assets").display().to_string(), ..default() },
        WorldSerializationPlugin,
        MeshPlugin,
        AnimationPlugin,
        GltfPlugin::default(),
        BpmgPlugin,
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(DT_S)))
    .init_resource::<Stopwatch>()
    .add_systems(
        PostUpdate,
        (
            start.after(AnimationSystems).before(BpmgSystems::Steer),
            stop.after(BpmgSystems::Events).before(TransformSystems::Propagate),
        ),
    );
    app.finish();
    app.cleanup();
    let scene =
        app.world().resource::<AssetServer>().load(GltfAssetLabel::Scene(0).from_asset("character.glb"));
    for (k, c) in made.into_iter().enumerate() {
        let at = Transform::from_translation(place(k));
        app.world_mut().spawn((WorldAssetRoot(scene.clone()), BpmgCharacter::new(c), at, lod(k)));
    }
    let loading = Instant::now();
    loop {
        app.update();
        let mut query = app.world_mut().query::<&BpmgCharacter>();
        let statuses: Vec<BindStatus> = query.iter(app.world()).map(|c| c.status().clone()).collect();
        if let Some(BindStatus::Failed(e)) = statuses.iter().find(|s| matches!(s, BindStatus::Failed(_))) {
            return Err(format!("a character could not be bound: {e}").into());
        }
        if statuses.iter().all(|s| *s == BindStatus::Bound) {
            break;
        }
        if loading.elapsed() > Duration::from_secs(120) {
            return Err("the scenes did not spawn within 120 s".into());
        }
    }
    // Frames timed while loading are not counted (the characters play one frame apart from
    // the crowd's after binding, which costs the same).
    let ahead = app.world().resource::<Stopwatch>().frames.len();
    let mut crowd_times = Vec::with_capacity(frames);
    for f in 0..warmup + frames {
        app.update();
        let t = Instant::now();
        crowd.tick(DT_S);
        if f >= warmup {
            crowd_times.push(t.elapsed());
        }
    }
    let plugin_times = &app.world().resource::<Stopwatch>().frames[ahead + warmup..];
    let mean_ms = |d: &[Duration]| d.iter().sum::<Duration>().as_secs_f64() * 1e3 / d.len().max(1) as f64;
    let (plugin_ms, crowd_ms) = (mean_ms(plugin_times), mean_ms(&crowd_times));
    let joints = characters * data.motion().skeleton().len();
    println!(
        "{{\"characters\": {characters}, \"foot_lock_off\": {low}, \"joints\": {joints}, \"frames\": {frames}, \"plugin_ms_per_frame\": {plugin_ms:.3}, \
         \"crowd_ms_per_frame\": {crowd_ms:.3}, \"ratio\": {:.3}, \"bevy_compute_threads\": {}, \"rayon_threads\": {}}}",
        plugin_ms / crowd_ms,
        ComputeTaskPool::get().thread_num(),
        rayon_threads(),
    );
    Ok(())
}

/// The rayon pool's size (the crowd's), read through the core's dependency-free way: the
/// `RAYON_NUM_THREADS` variable or the machine's parallelism.
fn rayon_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
}
