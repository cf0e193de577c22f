//! The plugin in a headless Bevy app (no window, no GPU): a glb of the project's own making
//! (recorded from a character and written by `bpmg_core::io::gltf`) is loaded and spawned
//! with a `BpmgCharacter`, ticked at fixed steps, and compared with a character driven the
//! same way outside Bevy. Steering (`BpmgSteer`) and the level of detail (`BpmgLod`) are
//! checked on the shipped character. Scenes of another skeleton (the data's renamed Mixamo-style
//! under a turned, centimetre armature, built as in-memory worlds) are bound through a retarget
//! map.

use std::f32::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use bevy::animation::{AnimatedBy, AnimationPlugin, AnimationTargetId};
use bevy::asset::AssetPlugin;
use bevy::ecs::message::{Message, MessageCursor, Messages};
use bevy::gltf::convert_coordinates::GltfConvertCoordinates;
use bevy::gltf::{GltfAssetLabel, GltfLoaderSettings, GltfPlugin};
use bevy::math::Quat;
use bevy::mesh::MeshPlugin;
use bevy::mesh::skinning::SkinnedMesh;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy::world_serialization::{WorldAsset, WorldAssetRoot, WorldSerializationPlugin};
use bpmg_bevy::bpmg_core::io::gltf::write_glb_file;
use bpmg_bevy::bpmg_core::io::record::Recorder;
use bpmg_bevy::bpmg_core::retarget::{RetargetError, RoleNames, RoleTable};
use bpmg_bevy::bpmg_core::runtime::steer::wrap;
use bpmg_bevy::bpmg_core::runtime::{Character, Event};
use bpmg_bevy::bpmg_core::{Joint, Skeleton};
use bpmg_bevy::{
    BindError, BindStatus, BpmgBindFailed, BpmgCharacter, BpmgData, BpmgEvent, BpmgJoint, BpmgLod,
    BpmgPlugin, BpmgRequest, BpmgRequestFailed, BpmgSteer, Method, RequestFailure, convert,
};
use bpmg_testing::ScratchDir;

const DT_S: f32 = 1.0 / 60.0;
/// Largest difference allowed between a joint's `GlobalTransform` and the reference.
const TOLERANCE: f32 = 1e-4;
/// Updates allowed for a glb to load and its scene to spawn.
const LOAD_TIMEOUT: Duration = Duration::from_secs(30);

/// The repository's generated data set.
fn data() -> &'static BpmgData {
    static DATA: OnceLock<BpmgData> = OnceLock::new();
    DATA.get_or_init(|| build("locomotion"))
}

/// The generated data with turning clips (the same gaits and skeleton, veering and turning).
fn turning() -> &'static BpmgData {
    static DATA: OnceLock<BpmgData> = OnceLock::new();
    DATA.get_or_init(|| build("turning"))
}

fn build(folder: &str) -> BpmgData {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets").join(folder);
    let start = Instant::now();
    match BpmgData::build_dir(&dir, Method::Bpmg, Default::default()) {
        Ok(data) => {
            eprintln!("built the graphs of {folder} in {:.1} s", start.elapsed().as_secs_f32());
            data
        }
        Err(e) => panic!("cannot build the graphs of {}: {e}", dir.display()),
    }
}

/// Writes `name.glb` into `dir`: one second of `walk` recorded from a character of `data`,
/// on `skeleton` (the data's own, or one with renamed or re-parented joints).
fn write_glb(dir: &Path, name: &str, skeleton: &Skeleton) -> String {
    let mut character = data().character("walk").expect("walk starts");
    let mut recorder = Recorder::new(data().motion().skeleton(), 60.0);
    for _ in 0..60 {
        character.tick(DT_S);
        recorder.push(character.pose());
    }
    let clip = recorder.finish("walk").expect("a recorded clip");
    let file = format!("{name}.glb");
    write_glb_file(&dir.join(&file), skeleton, &clip).expect("the glb is written");
    file
}

/// A headless app with the plugins a glb scene needs, stepping time by [`DT_S`] per update.
fn app(assets: &Path) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        AssetPlugin { file_path: assets.display().to_string(), ..default() },
        WorldSerializationPlugin,
        MeshPlugin,
        AnimationPlugin,
        GltfPlugin::default(),
        BpmgPlugin,
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(DT_S)));
    app.finish();
    app.cleanup();
    app
}

/// Spawns the scene of `file` with a character of `data` playing `walk`, placed at `place`.
fn spawn(app: &mut App, file: &str, place: Transform) -> Entity {
    let scene =
        app.world().resource::<AssetServer>().load(GltfAssetLabel::Scene(0).from_asset(file.to_owned()));
    spawn_scene(app, scene, place)
}

/// Spawns `file` with the glTF loader turning the scene's root entity (Bevy's glTF coordinate
/// conversion): a node between the character entity and the skeleton that is not the identity.
fn spawn_turned(app: &mut App, file: &str, place: Transform) -> Entity {
    let scene = app
        .world()
        .resource::<AssetServer>()
        .load_builder()
        .with_settings(|s: &mut GltfLoaderSettings| {
            s.convert_coordinates =
                Some(GltfConvertCoordinates { rotate_scene_entity: true, rotate_meshes: false });
        })
        .load(GltfAssetLabel::Scene(0).from_asset(file.to_owned()));
    spawn_scene(app, scene, place)
}

fn spawn_scene(app: &mut App, scene: Handle<WorldAsset>, place: Transform) -> Entity {
    let character = BpmgCharacter::from_data(data(), "walk").expect("walk starts");
    app.world_mut().spawn((WorldAssetRoot(scene), character, place)).id()
}

/// Spawns the shipped `character.glb` with a character of `data` playing `walk` and `extra`
/// components, placed at `place`.
fn spawn_shipped(app: &mut App, data: &BpmgData, place: Transform, extra: impl Bundle) -> Entity {
    let scene =
        app.world().resource::<AssetServer>().load(GltfAssetLabel::Scene(0).from_asset("character.glb"));
    let character = BpmgCharacter::from_data(data, "walk").expect("walk starts");
    app.world_mut().spawn((WorldAssetRoot(scene), character, place, extra)).id()
}

/// The crate's `assets/`, where the shipped character is.
fn shipped_assets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// Updates until every character of `entities` has left `BindStatus::Waiting`.
fn update_until_bound(app: &mut App, entities: &[Entity]) {
    let start = Instant::now();
    while entities.iter().any(|&e| character(app, e).status() == &BindStatus::Waiting) {
        assert!(start.elapsed() < LOAD_TIMEOUT, "the scenes did not spawn within {LOAD_TIMEOUT:?}");
        app.update();
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn character(app: &App, entity: Entity) -> &BpmgCharacter {
    app.world().get::<BpmgCharacter>(entity).expect("the entity has a BpmgCharacter")
}

/// The messages of type `M` sent since `cursor` last read.
fn read<M: Message + Clone>(app: &App, cursor: &mut MessageCursor<M>) -> Vec<M> {
    cursor.read(app.world().resource::<Messages<M>>()).cloned().collect()
}

/// The largest difference between a joint's world transform in the app and `entity`'s
/// `GlobalTransform` times the reference's model transform, over every joint.
fn largest_difference(app: &App, entity: Entity, reference: &Character) -> f32 {
    let world = app.world();
    let place = world.get::<GlobalTransform>(entity).expect("the character has a GlobalTransform").affine();
    let joints = character(app, entity).joints();
    assert_eq!(joints.len(), reference.pose().model_transforms().len());
    let mut worst = 0.0f32;
    for (&joint, &model) in joints.iter().zip(reference.pose().model_transforms()) {
        let shown = world.get::<GlobalTransform>(joint).expect("a joint has a GlobalTransform").affine();
        let expected = place * convert::affine(model);
        let d = (shown.to_cols_array().iter().zip(expected.to_cols_array()))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        worst = worst.max(d);
    }
    worst
}

#[test]
fn joints_follow_the_character_and_requests_emit_events() {
    let dir = ScratchDir::new("bevy-follow");
    let file = write_glb(&dir, "walker", data().motion().skeleton());
    let turned = write_glb(&dir, "turned", data().motion().skeleton());
    let mut app = app(&dir);
    let heroes = vec![
        spawn(&mut app, &file, Transform::from_xyz(1.5, 0.0, -2.0).with_rotation(Quat::from_rotation_y(0.7))),
        spawn(&mut app, &file, Transform::IDENTITY),
        // Another file: the asset server loads one path once, with the first load's settings.
        spawn_turned(&mut app, &turned, Transform::from_xyz(-3.0, 0.0, 1.0)),
    ];
    let mut events = app.world().resource::<Messages<BpmgEvent>>().get_cursor();
    update_until_bound(&mut app, &heroes);
    read(&app, &mut events);

    let skeleton = data().motion().skeleton();
    let scene_root = |hero: Entity| app.world().get::<Children>(hero).and_then(|c| c.first().copied());
    let turn = scene_root(heroes[2]).and_then(|e| app.world().get::<Transform>(e)).map(|t| t.rotation);
    assert!(
        turn.is_some_and(|q| q.angle_between(Quat::IDENTITY) > 1.0),
        "the scene root is not turned: {turn:?}"
    );
    for &hero in &heroes {
        let c = character(&app, hero);
        assert_eq!(c.status(), &BindStatus::Bound);
        assert_eq!(c.joints().len(), skeleton.len());
        for (j, &joint) in c.joints().iter().enumerate() {
            let e = app.world().entity(joint);
            assert_eq!(e.get::<Name>().map(Name::as_str), Some(skeleton.joint(j).name.as_str()));
            assert_eq!(e.get::<BpmgJoint>(), Some(&BpmgJoint { character: hero, joint: j as u32 }));
            assert!(
                !e.contains::<AnimationTargetId>() && !e.contains::<AnimatedBy>(),
                "Bevy's animation still targets joint {}",
                skeleton.joint(j).name
            );
        }
    }
    // The references: the characters as the plugin holds them now, driven by the same steps.
    let mut references: Vec<Character> =
        heroes.iter().map(|&h| character(&app, h).character().clone()).collect();
    let run = data().graphs().behaviour_index("run").expect("the data has run") as u16;
    let mut seen: Vec<Vec<Event>> = vec![Vec::new(); heroes.len()];
    let mut expected: Vec<Vec<Event>> = vec![Vec::new(); heroes.len()];
    for frame in 0..150 {
        if frame == 20 {
            // Only the first character is asked; the others keep walking.
            app.world_mut()
                .write_message(BpmgRequest { entity: heroes[0], behaviour: "run".into() })
                .expect("requests are registered");
            references[0].request("run").expect("run is reachable from walk");
        }
        app.update();
        let dt_s = app.world().resource::<Time>().delta_secs();
        assert!((dt_s - DT_S).abs() < 1e-6, "the fixed step is {dt_s} s");
        for (k, reference) in references.iter_mut().enumerate() {
            expected[k].extend_from_slice(reference.tick(dt_s));
            let d = largest_difference(&app, heroes[k], reference);
            assert!(d <= TOLERANCE, "character {k}, frame {frame}: a joint is {d} off the reference");
        }
        for message in read(&app, &mut events) {
            let k =
                heroes.iter().position(|&h| h == message.entity).expect("an event of a spawned character");
            seen[k].push(message.event);
        }
    }
    assert_eq!(seen, expected, "the events sent are the reference's");
    assert!(seen[0].iter().any(|e| matches!(e, Event::PartStarted { .. })), "no part started: {:?}", seen[0]);
    assert!(seen[0].contains(&Event::Arrived { behaviour: run }), "never arrived in run: {:?}", seen[0]);
    assert_eq!(character(&app, heroes[0]).character().behaviour(), "run");
    for k in 1..heroes.len() {
        assert!(seen[k].is_empty(), "character {k}, which nobody asked, reported {:?}", seen[k]);
        assert_eq!(character(&app, heroes[k]).character().behaviour(), "walk");
    }
}

#[test]
fn bad_requests_are_reported_and_change_nothing() {
    let dir = ScratchDir::new("bevy-requests");
    let file = write_glb(&dir, "walker", data().motion().skeleton());
    let mut app = app(&dir);
    let hero = spawn(&mut app, &file, Transform::IDENTITY);
    let nobody = app.world_mut().spawn(Transform::IDENTITY).id();
    update_until_bound(&mut app, &[hero]);
    let mut failed = app.world().resource::<Messages<BpmgRequestFailed>>().get_cursor();
    app.world_mut()
        .write_message(BpmgRequest { entity: hero, behaviour: "fly".into() })
        .expect("requests are registered");
    app.world_mut()
        .write_message(BpmgRequest { entity: nobody, behaviour: "run".into() })
        .expect("requests are registered");
    app.update();
    let failures = read(&app, &mut failed);
    assert_eq!(failures.len(), 2, "{failures:?}");
    assert_eq!((failures[0].entity, failures[0].behaviour.as_str()), (hero, "fly"));
    let RequestFailure::Rejected(why) = &failures[0].failure else { panic!("{:?}", failures[0]) };
    assert!(why.to_string().contains("unknown behaviour `fly`"), "{why}");
    assert_eq!(
        failures[1],
        BpmgRequestFailed { entity: nobody, behaviour: "run".into(), failure: RequestFailure::NoCharacter }
    );
    assert!(character(&app, hero).character().plan().is_none(), "a failed request left a plan");
    assert_eq!(character(&app, hero).character().behaviour(), "walk");
}

/// A copy of the data's skeleton with joints `renamed` (index → new name) and `moved`
/// (index → new parent).
fn altered_skeleton(renamed: &[(usize, &str)], moved: &[(usize, usize)]) -> Skeleton {
    let skeleton = data().motion().skeleton();
    let joints: Vec<Joint> = skeleton
        .joints()
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let mut joint = joint.clone();
            if let Some((_, name)) = renamed.iter().find(|(k, _)| *k == j) {
                joint.name = (*name).to_owned();
            }
            if let Some((_, parent)) = moved.iter().find(|(k, _)| *k == j) {
                joint.parent = Some(*parent);
            }
            joint
        })
        .collect();
    Skeleton::new(joints, skeleton.root()).expect("a valid skeleton")
}

/// Spawns `file` with a character binding by name only, updates until the binding fails, and
/// returns the error; checks that the message was sent, nothing was bound, and the app keeps
/// running.
fn failed_binding(dir: &Path, file: &str) -> BindError {
    let mut app = app(dir);
    let scene =
        app.world().resource::<AssetServer>().load(GltfAssetLabel::Scene(0).from_asset(file.to_owned()));
    let strict = BpmgCharacter::from_data(data(), "walk").expect("walk starts").without_retargeting();
    let hero = app.world_mut().spawn((WorldAssetRoot(scene), strict, Transform::IDENTITY)).id();
    failed_bindings(&mut app, &[hero]).remove(0)
}

/// Updates until every one of `heroes` is out of `Waiting` and returns their bind errors;
/// checks that each failed, its message was sent, nothing was bound, and the app keeps running.
fn failed_bindings(app: &mut App, heroes: &[Entity]) -> Vec<BindError> {
    let mut failed = app.world().resource::<Messages<BpmgBindFailed>>().get_cursor();
    update_until_bound(app, heroes);
    let errors: Vec<BindError> = heroes
        .iter()
        .map(|&hero| match character(app, hero).status().clone() {
            BindStatus::Failed(error) => error,
            other => panic!("a mismatched scene was bound: {other:?}"),
        })
        .collect();
    let mut sent = read(app, &mut failed);
    sent.sort_by_key(|m| heroes.iter().position(|&h| h == m.entity));
    let expected: Vec<BpmgBindFailed> = heroes
        .iter()
        .zip(&errors)
        .map(|(&entity, error)| BpmgBindFailed { entity, error: error.clone() })
        .collect();
    assert_eq!(sent, expected);
    let mut joints = app.world_mut().query::<&BpmgJoint>();
    assert_eq!(joints.iter(app.world()).count(), 0, "joints were bound");
    let before: Vec<_> =
        heroes.iter().map(|&h| character(app, h).character().pose().model_transforms().to_vec()).collect();
    for _ in 0..10 {
        app.update();
    }
    for (&hero, before) in heroes.iter().zip(&before) {
        assert_eq!(
            character(app, hero).character().pose().model_transforms(),
            before.as_slice(),
            "an unbound character ticked"
        );
    }
    errors
}

#[test]
fn a_scene_without_the_joints_is_an_error_naming_them() {
    let dir = ScratchDir::new("bevy-missing");
    let skeleton = data().motion().skeleton();
    let (a, b) =
        (skeleton.find("LeftHand").expect("LeftHand"), skeleton.find("RightFoot").expect("RightFoot"));
    let file = write_glb(&dir, "renamed", &altered_skeleton(&[(a, "left_hand"), (b, "right_foot")], &[]));
    let error = failed_binding(&dir, &file);
    let mut missing = vec!["LeftHand".to_owned(), "RightFoot".to_owned()];
    missing.sort_by_key(|n| skeleton.find(n));
    assert_eq!(error, BindError::MissingJoints { missing, skeleton_joints: skeleton.len() });
    let text = error.to_string();
    assert!(
        text.contains("`LeftHand`") && text.contains("`RightFoot`") && text.contains("lacks 2"),
        "{text}"
    );
    // Allowed to, the plugin binds the same scene through a retarget map instead.
    let mut app = app(&dir);
    let hero = spawn(&mut app, &file, Transform::IDENTITY);
    update_until_bound(&mut app, &[hero]);
    assert_eq!(character(&app, hero).status(), &BindStatus::Bound);
    let map = character(&app, hero).retargeter().expect("retargeted").map();
    let name = |j: usize| map.target().joints()[j].name.as_str();
    assert_eq!(name(map.target_roles().legs[1].foot), "right_foot");
    assert_eq!(map.target_roles().arms[0].map(|a| name(a.hand)), Some("left_hand"));
}

#[test]
fn a_scene_with_another_hierarchy_is_an_error_naming_the_joint() {
    let dir = ScratchDir::new("bevy-hierarchy");
    let skeleton = data().motion().skeleton();
    let hand = skeleton.find("LeftHand").expect("LeftHand");
    let file = write_glb(&dir, "moved", &altered_skeleton(&[], &[(hand, 0)]));
    let error = failed_binding(&dir, &file);
    let arm = skeleton.joint(skeleton.parent(hand).expect("the hand has a parent")).name.clone();
    assert_eq!(
        error,
        BindError::Hierarchy {
            joint: "LeftHand".into(),
            data_parent: arm,
            scene_parent: skeleton.joint(0).name.clone()
        }
    );
}

/// The glb the `keys` example shows binds to the repository's data.
#[test]
fn the_shipped_character_binds() {
    let mut app = app(&shipped_assets());
    let hero = spawn(&mut app, "character.glb", Transform::IDENTITY);
    update_until_bound(&mut app, &[hero]);
    assert_eq!(character(&app, hero).status(), &BindStatus::Bound);
    let mut reference = character(&app, hero).character().clone();
    for _ in 0..30 {
        app.update();
        reference.tick(app.world().resource::<Time>().delta_secs());
    }
    let d = largest_difference(&app, hero, &reference);
    assert!(d <= TOLERANCE, "a joint is {d} off the reference");
    let joints = data().motion().skeleton().len();
    assert!(character(&app, hero).joint_transform(joints - 1).is_some());
    assert_eq!(character(&app, hero).joint_transform(joints), None, "a joint past the skeleton");
}

/// Degrees between two headings (radians).
fn off(a: f32, b: f32) -> f32 {
    wrap(a - b).abs().to_degrees()
}

/// The heading (radians from +Z toward +X) that `rotation` turns +Z to.
fn yaw_of(rotation: Quat) -> f32 {
    let forward = rotation * Vec3::Z;
    forward.x.atan2(forward.z)
}

/// The world heading the character of `hero` travels in: its facing in its entity's frame,
/// turned by the entity's rotation.
fn world_facing(app: &App, hero: Entity) -> f32 {
    let place = app.world().get::<GlobalTransform>(hero).expect("a GlobalTransform");
    wrap(character(app, hero).character().facing() + yaw_of(place.rotation()))
}

/// The world position of `hero`'s motion root joint.
fn root_position(app: &App, hero: Entity) -> Vec3 {
    let c = character(app, hero);
    let root = c.joints()[c.character().motion().skeleton().root()];
    app.world().get::<GlobalTransform>(root).expect("a GlobalTransform").translation()
}

/// The measured speed of gait `name` of `data`, file units per second.
fn gait_speed(data: &BpmgData, name: &str) -> f32 {
    let c = data.character(name).expect("the gait starts");
    let b = data.graphs().behaviour_index(name).expect("the data has the gait");
    c.gaits().speed_of(b).expect("it is a gait")
}

/// Steers `hero` toward world heading `goal` at world `speed` and returns when its world
/// facing first came within [`TURN_TOLERANCE`] of the goal (seconds; at most `seconds`); then
/// checks that a second later it is still there, and over the second after that it stays
/// there, its root travelling along the goal at about `speed`.
fn turn_to(app: &mut App, hero: Entity, goal: f32, speed: f32, seconds: f32) -> f32 {
    app.world_mut().entity_mut(hero).insert(BpmgSteer::heading(goal, speed));
    let mut reached = None;
    for frame in 0..(seconds / DT_S) as usize {
        app.update();
        if off(world_facing(app, hero), goal) < TURN_TOLERANCE {
            reached = Some(frame as f32 * DT_S);
            break;
        }
    }
    let Some(reached) = reached else {
        panic!(
            "the character faces {:.1}° after {seconds} s, not within {TURN_TOLERANCE}° of the goal {:.1}°",
            world_facing(app, hero).to_degrees(),
            goal.to_degrees()
        )
    };
    let mut trace = Vec::new();
    for _ in 0..60 {
        app.update();
        trace.push(off(world_facing(app, hero), goal));
    }
    let from = root_position(app, hero);
    let mut worst = 0.0f32;
    for _ in 0..60 {
        app.update();
        worst = worst.max(off(world_facing(app, hero), goal));
    }
    let moved = root_position(app, hero) - from;
    let heading = moved.x.atan2(moved.z);
    let travelled = moved.with_y(0.0).length();
    eprintln!(
        "reached in {reached:.2} s; the second after: {:.1}° → {:.1}°; the next: worst {worst:.1}°, \
         travelled at {:.1}° off the goal, {travelled:.3} of {speed:.3}",
        trace[0],
        trace[59],
        off(heading, goal)
    );
    assert!(worst < TURN_TOLERANCE, "the facing left the goal again, by {worst:.1}°");
    assert!(
        off(heading, goal) < 30.0,
        "over the last second the root travelled at {:.1}°, the goal is {:.1}°",
        heading.to_degrees(),
        goal.to_degrees()
    );
    assert!(
        (0.6 * speed..1.6 * speed).contains(&travelled),
        "the root travelled {travelled:.2} world units in a second, the goal asks {speed:.2}"
    );
    reached
}

/// How close the facing must come to a steering goal, degrees.
const TURN_TOLERANCE: f32 = 25.0;

/// A character spawned steering (before its scene is bound) walks straight on, then turns 90°
/// left to a new goal within a few seconds and walks that way; the goal is in world metres
/// per second, so the entity's scale (the data's metres per unit) picks the walk.
#[test]
fn a_steered_character_turns_left_to_the_goal() {
    let data = turning();
    let mut app = app(&shipped_assets());
    let scale = data.metres_per_unit();
    let place = Transform::from_xyz(2.0, 0.0, -1.0).with_scale(Vec3::splat(scale));
    let walk = gait_speed(data, "walk") * scale;
    let start = data.character("walk").expect("walk starts").facing();
    let hero = spawn_shipped(&mut app, data, place, BpmgSteer::heading(start, walk));
    update_until_bound(&mut app, &[hero]);
    // The goal reached the character in its own frame: file units per second.
    let held = character(&app, hero).character().steer().expect("the character steers");
    assert!((held.speed() - walk / scale).abs() < 1e-3 * walk / scale, "{held:?}");
    assert!(held.yaw().is_some_and(|y| off(y, start) < 1e-3), "{held:?}");
    for _ in 0..60 {
        app.update();
    }
    assert!(off(world_facing(&app, hero), start) < 10.0, "a straight goal turned the character");
    let goal = wrap(start + 90f32.to_radians());
    let reached = turn_to(&mut app, hero, goal, walk, 4.0);
    let stats = character(&app, hero).character().steer_stats();
    eprintln!("turned 90° left in {reached:.2} s: {stats:?}");
    assert_eq!(character(&app, hero).character().behaviour(), "walk", "a walking speed walks");
}

/// A character whose entity is turned 90° about Y (and scaled) goes the world way the goal
/// says: the goal is turned into the character's frame.
#[test]
fn a_turned_character_goes_the_world_way() {
    let data = turning();
    let mut app = app(&shipped_assets());
    let scale = data.metres_per_unit();
    let place = Transform::from_rotation(Quat::from_rotation_y(90f32.to_radians()))
        .with_translation(Vec3::new(-1.0, 0.0, 3.0))
        .with_scale(Vec3::splat(scale));
    let walk = gait_speed(data, "walk") * scale;
    let hero = spawn_shipped(&mut app, data, place, ());
    update_until_bound(&mut app, &[hero]);
    let start = world_facing(&app, hero);
    let own = character(&app, hero).character().facing();
    assert!(off(start, own + 90f32.to_radians()) < 1e-3, "the entity turns the character");
    // A right turn in the world; in the character's frame the goal is 90° right of the world's.
    let goal = wrap(start - 90f32.to_radians());
    let reached = turn_to(&mut app, hero, goal, walk, 4.0);
    eprintln!("the turned character turned 90° right in {reached:.2} s");
    let held = character(&app, hero).character().steer().expect("the character steers");
    assert!(held.yaw().is_some_and(|y| off(y, goal - 90f32.to_radians()) < 1e-3), "{held:?}");
}

/// A held goal is not given again every frame (a request keeps winning over its gait, and
/// writing the same value is no new goal); a new value is; a replaced character gets it; removing
/// the component stops steering.
#[test]
fn a_held_goal_lets_a_request_win_until_it_changes() {
    let data = data();
    let mut app = app(&shipped_assets());
    let walk = gait_speed(data, "walk");
    let start = data.character("walk").expect("walk starts").facing();
    let steer = BpmgSteer::heading(start, walk);
    let hero = spawn_shipped(&mut app, data, Transform::IDENTITY, steer);
    update_until_bound(&mut app, &[hero]);
    let run_for = |app: &mut App, frames: usize| {
        for _ in 0..frames {
            app.update();
        }
    };
    run_for(&mut app, 30);
    app.world_mut()
        .write_message(BpmgRequest { entity: hero, behaviour: "run".into() })
        .expect("requests are registered");
    run_for(&mut app, 240);
    assert_eq!(character(&app, hero).character().behaviour(), "run", "the request won");
    // The same value again: the request still wins.
    app.world_mut().entity_mut(hero).insert(steer);
    run_for(&mut app, 120);
    assert_eq!(character(&app, hero).character().behaviour(), "run", "the same goal is no new goal");
    // A new goal: its gait.
    let other = BpmgSteer::heading(start, walk * 1.01);
    app.world_mut().entity_mut(hero).insert(other);
    run_for(&mut app, 240);
    assert_eq!(character(&app, hero).character().behaviour(), "walk", "the new goal walks");
    // A character put in its place gets the goal before its first tick.
    let fresh = data.character("walk").expect("walk starts");
    app.world_mut()
        .get_mut::<BpmgCharacter>(hero)
        .expect("the character")
        .replace(fresh)
        .expect("same skeleton");
    assert!(character(&app, hero).character().steer().is_none());
    app.update();
    let held = character(&app, hero).character().steer().expect("the replaced character steers");
    assert!((held.speed() - walk * 1.01).abs() < 1e-3, "{held:?}");
    app.world_mut().entity_mut(hero).remove::<BpmgSteer>();
    assert!(character(&app, hero).character().steer().is_none(), "removing the goal stops steering");
}

/// `BpmgLod` switches foot locking: two characters spawned alike, one with it off, play as
/// references with foot locking on and off; switching the component switches the character.
#[test]
fn the_lod_switches_foot_locking() {
    let mut app = app(&shipped_assets());
    let locked = spawn_shipped(&mut app, data(), Transform::IDENTITY, BpmgLod::FULL);
    let loose = spawn_shipped(&mut app, data(), Transform::from_xyz(3.0, 0.0, 0.0), BpmgLod::LOW);
    update_until_bound(&mut app, &[locked, loose]);
    assert!(character(&app, locked).character().config().foot_lock);
    assert!(!character(&app, loose).character().config().foot_lock, "the LOD reached the character");
    let mut references = [locked, loose].map(|h| character(&app, h).character().clone());
    let mut differed = [false; 2];
    for frame in 0..240 {
        if frame == 120 {
            // Both switch: each reference the same way.
            app.world_mut().entity_mut(locked).insert(BpmgLod::LOW);
            app.world_mut().entity_mut(loose).insert(BpmgLod { foot_lock: true });
            assert!(references[0].set_foot_lock(false) && references[1].set_foot_lock(true));
        }
        app.update();
        let dt_s = app.world().resource::<Time>().delta_secs();
        for (k, &hero) in [locked, loose].iter().enumerate() {
            references[k].tick(dt_s);
            let d = largest_difference(&app, hero, &references[k]);
            assert!(d <= TOLERANCE, "character {k}, frame {frame}: a joint is {d} off the reference");
        }
        if references[0].pose().model_transforms() != references[1].pose().model_transforms() {
            differed[usize::from(frame >= 120)] = true;
        }
    }
    assert!(!character(&app, locked).character().config().foot_lock);
    assert!(character(&app, loose).character().config().foot_lock);
    assert_eq!(
        differed,
        [true, true],
        "foot locking on and off gave the same poses (before, after the switch)"
    );
}

/// A character whose scene is not bound (none here) holds its goal in its own frame, once the
/// entity's place is known (its `GlobalTransform` is propagated after the plugin's systems), and
/// its level of detail; a character put in its place gets both.
#[test]
fn goals_reach_waiting_and_replaced_characters() {
    let mut app = app(&shipped_assets());
    // Past start-up, whose transform propagation would place a character spawned before it
    // ahead of the plugin's first frame: this one's `GlobalTransform` is known a frame late.
    app.update();
    let turn = Quat::from_rotation_y(-60f32.to_radians());
    let steer = BpmgSteer::new(Vec3::new(3.0, 7.0, 4.0));
    let made = BpmgCharacter::from_data(data(), "walk").expect("walk starts");
    let hero = app
        .world_mut()
        .spawn((made, Transform::from_rotation(turn).with_scale(Vec3::splat(0.5)), steer, BpmgLod::LOW))
        .id();
    for _ in 0..3 {
        app.update();
    }
    let check = |app: &App, what: &str| {
        let c = character(app, hero);
        assert_eq!(c.status(), &BindStatus::Waiting);
        let held = c.character().steer().unwrap_or_else(|| panic!("{what}: no goal"));
        // 5 world units per second, 10 in the half-size character's frame, turned back by 60°.
        assert!((held.speed() - 10.0).abs() < 1e-4, "{what}: {held:?}");
        let want = wrap(3f32.atan2(4.0) + 60f32.to_radians());
        assert!(held.yaw().is_some_and(|y| off(y, want) < 1e-3), "{what}: {held:?}");
        let place = app.world().get::<GlobalTransform>(hero).expect("a GlobalTransform");
        assert_eq!(steer.to_character(place), Some(held), "{what}");
        let back = BpmgSteer::from_character(held, place);
        assert!(back.velocity.abs_diff_eq(steer.velocity.with_y(0.0), 1e-4), "{what}: {back:?}");
        assert!(!c.character().config().foot_lock, "{what}: the LOD did not reach the character");
    };
    check(&app, "spawned");
    let fresh = data().character("walk").expect("walk starts");
    assert!(fresh.config().foot_lock && fresh.steer().is_none());
    app.world_mut()
        .get_mut::<BpmgCharacter>(hero)
        .expect("the character")
        .replace(fresh)
        .expect("same skeleton");
    app.update();
    check(&app, "replaced");
}

/// A joint name of the data's (CMU-like) skeleton in Mixamo's convention.
fn mixamo_name(name: &str) -> String {
    let base = match name {
        "LHipJoint" => "LeftHipJoint",
        "RHipJoint" => "RightHipJoint",
        "LowerBack" => "Spine",
        "Spine" => "Spine1",
        "Spine1" => "Spine2",
        "LeftFingerBase" => "LeftHandMiddle1",
        "RightFingerBase" => "RightHandMiddle1",
        "LThumb" => "LeftHandThumb1",
        "RThumb" => "RightHandThumb1",
        other => other,
    };
    format!("mixamorig:{base}")
}

/// What a Mixamo character's scene is like: the data's skeleton under Mixamo names, in
/// centimetres, under an `Armature` node turned 90° about X and scaled by 0.01 (its turn undone
/// in the hips' rest rotation, so the body stands upright, its lowest joint on the ground), an
/// unskinned end joint above the head, and when `skinned` a `SkinnedMesh` over the 31 joints.
/// An in-memory world, spawned as a glTF scene is.
fn mixamo_scene(app: &mut App, skinned: bool) -> Handle<WorldAsset> {
    let skeleton = data().motion().skeleton();
    let cm = data().metres_per_unit() * 100.0;
    let lowest = skeleton.rest_model_positions().iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let mut world = World::new();
    let armature_turn = Quat::from_rotation_x(FRAC_PI_2);
    let armature = world
        .spawn((
            Name::new("Armature"),
            Transform { rotation: armature_turn, scale: Vec3::splat(0.01), ..default() },
        ))
        .id();
    let mut joints: Vec<Entity> = Vec::new();
    for joint in skeleton.joints() {
        let rest = convert::quat(joint.rest_rotation);
        let (parent, local) = match joint.parent {
            Some(p) => {
                (joints[p], Transform::from_translation(convert::vec3(joint.offset) * cm).with_rotation(rest))
            }
            None => {
                // Metres above the ground in the scene, in the armature's turned centimetres.
                let at =
                    convert::vec3(joint.offset).with_y(joint.offset.y - lowest) * data().metres_per_unit();
                let undo = armature_turn.inverse();
                (armature, Transform::from_translation(undo * at / 0.01).with_rotation(undo * rest))
            }
        };
        joints.push(world.spawn((Name::new(mixamo_name(&joint.name)), local, ChildOf(parent))).id());
    }
    let head = joints[skeleton.find("Head").expect("a head")];
    world.spawn((Name::new("mixamorig:HeadTop_End"), Transform::from_xyz(0.0, 18.0, 0.0), ChildOf(head)));
    if skinned {
        world.spawn((
            Name::new("Beta_Surface"),
            Transform::IDENTITY,
            ChildOf(armature),
            SkinnedMesh { inverse_bindposes: Handle::default(), joints },
        ));
    }
    app.world_mut().resource_mut::<Assets<WorldAsset>>().add(WorldAsset::new(world))
}

/// The world position of joint `j` (an entity) after the last update.
fn world_at(app: &App, joint: Entity) -> Vec3 {
    app.world().get::<GlobalTransform>(joint).expect("a GlobalTransform").translation()
}

/// A Mixamo-style scene (another skeleton: no joint name of the data's, an armature turned 90°
/// about X and scaled to centimetres) binds through a retarget map, skinned or not: the roles
/// are found, two skinned characters share one map, the map's scale is the data's metres per
/// unit (the proportions are the data's), and while walking (one steered in world metres per
/// second) the scene's feet and hands (their `GlobalTransform`s) stay where the character's
/// go, scaled by the map, its thighs and upper arms point the character's way, the joints the
/// map does not drive stay at rest, and the hips travel as the character's root does, scaled.
#[test]
fn a_scene_of_another_skeleton_binds_through_a_retarget_map() {
    let data = data();
    let mut app = app(&shipped_assets());
    let skinned = mixamo_scene(&mut app, true);
    let bare = mixamo_scene(&mut app, false);
    let scale = data.metres_per_unit();
    let walk = gait_speed(data, "walk") * scale;
    let start = data.character("walk").expect("walk starts").facing();
    let turn = Quat::from_rotation_y(-0.6);
    let places = [
        Transform::IDENTITY,
        Transform::from_xyz(2.0, 0.0, -1.0).with_rotation(turn),
        Transform::from_xyz(-2.0, 0.0, 1.0),
    ];
    let mut heroes = Vec::new();
    for (k, (scene, place)) in
        [(&skinned, places[0]), (&skinned, places[1]), (&bare, places[2])].into_iter().enumerate()
    {
        let c = BpmgCharacter::from_data(data, "walk").expect("walk starts");
        let mut e = app.world_mut().spawn((WorldAssetRoot(scene.clone()), c, place));
        if k == 1 {
            // In world metres per second along the facing (in the world: turned by the entity).
            e.insert(BpmgSteer::heading(start - 0.6, walk));
        }
        heroes.push(e.id());
    }
    let started = Instant::now();
    update_until_bound(&mut app, &heroes);
    eprintln!("bound through retarget maps in {:.2} s", started.elapsed().as_secs_f32());
    let skeleton = data.motion().skeleton();
    for (k, &hero) in heroes.iter().enumerate() {
        let c = character(&app, hero);
        assert_eq!(c.status(), &BindStatus::Bound, "character {k}");
        let r = c.retargeter().unwrap_or_else(|| panic!("character {k} is not retargeted"));
        let map = r.map();
        // Skinned: the skin's 31 joints; bare: every named entity (the armature on top, the end
        // joint too).
        assert_eq!(
            c.joints().len(),
            if k == 2 { skeleton.len() + 2 } else { skeleton.len() },
            "character {k}"
        );
        let name = |j: usize| map.target().joints()[j].name.as_str();
        let roles = map.target_roles();
        assert_eq!(name(roles.hips), "mixamorig:Hips");
        assert_eq!(
            [roles.legs[0].upper, roles.legs[0].lower, roles.legs[0].foot].map(name),
            ["mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:LeftFoot"]
        );
        assert_eq!(roles.arms[1].map(|a| name(a.hand)), Some("mixamorig:RightHand"));
        assert!((map.scale() / scale - 1.0).abs() < 0.01, "character {k}: scale {} for {scale}", map.scale());
        for (j, &joint) in c.joints().iter().enumerate() {
            let e = app.world().entity(joint);
            assert_eq!(e.get::<Name>().map(Name::as_str), Some(name(j)));
            let written = e.get::<BpmgJoint>();
            assert_eq!(written.is_some(), map.is_driven(j), "character {k}, joint {}", name(j));
            assert!(written.is_none_or(|w| *w == BpmgJoint { character: hero, joint: j as u32 }));
        }
    }
    let map_of =
        |app: &App, k: usize| Arc::clone(character(app, heroes[k]).retargeter().expect("retargeted").map());
    assert!(Arc::ptr_eq(&map_of(&app, 0), &map_of(&app, 1)), "two spawns of one scene made two maps");
    assert!(!Arc::ptr_eq(&map_of(&app, 0), &map_of(&app, 2)), "the bare scene has another skeleton");
    // The goal reached the steered character in its own frame: file units per second.
    app.update();
    let held = character(&app, heroes[1]).character().steer().expect("the character steers");
    let file_walk = walk / scale;
    let expected_speed = walk / map_of(&app, 1).scale();
    assert!((held.speed() - expected_speed).abs() < 1e-3 * file_walk, "{held:?}, walk {file_walk}");

    let fingers: Vec<(Entity, Transform)> = heroes
        .iter()
        .map(|&h| {
            let e = scene_joint(&app, h, "mixamorig:LeftHandIndex1");
            (e, *app.world().get::<Transform>(e).expect("a Transform"))
        })
        .collect();
    let hips_from: Vec<(Vec3, Vec3)> = heroes
        .iter()
        .map(|&h| (world_at(&app, scene_joint(&app, h, "mixamorig:Hips")), source_root(&app, h)))
        .collect();
    let mut worst = vec![[0.0f32; 3]; heroes.len()];
    for _ in 0..150 {
        app.update();
        for (k, &hero) in heroes.iter().enumerate() {
            let now = retarget_offsets(&app, hero);
            worst[k] = std::array::from_fn(|i| worst[k][i].max(now[i]));
        }
    }
    eprintln!(
        "retargeted: feet and hands at most (across m, up or down m), thighs and upper arms (°) off: {worst:?}"
    );
    let height = skeleton.rest_height() * scale;
    for (k, &[across, up, angle]) in worst.iter().enumerate() {
        // Across exactly; in height within the retargeter's floor (where the character's planted
        // feet stand, smoothed) and standing heights.
        assert!(
            across < 0.002 * height,
            "character {k}: a foot or hand is {across} m off across ({height} m tall)"
        );
        assert!(
            up < 0.03 * height,
            "character {k}: a foot or hand is {up} m off in height ({height} m tall)"
        );
        assert!(angle < 3.0, "character {k}: a thigh or upper arm points {angle}° off");
        let (e, rest) = fingers[k];
        assert_eq!(app.world().get::<Transform>(e), Some(&rest), "character {k}: an undriven joint moved");
        // The hips travelled as the character's root did, scaled by the map.
        let moved = world_at(&app, scene_joint(&app, heroes[k], "mixamorig:Hips")) - hips_from[k].0;
        let wanted = source_root(&app, heroes[k]) - hips_from[k].1;
        assert!(wanted.with_y(0.0).length() > 0.25 * walk * 2.5, "character {k} hardly walked: {wanted}");
        assert!(
            (moved - wanted).length() < 0.02 * wanted.length(),
            "character {k}: the hips moved {moved}, the root {wanted}"
        );
    }
    // A character put in the place of one (elsewhere) is followed from its first frame on.
    let fresh = data.character("run").expect("run starts");
    app.world_mut()
        .get_mut::<BpmgCharacter>(heroes[0])
        .expect("the character")
        .replace(fresh)
        .expect("same skeleton");
    for frame in 0..30 {
        app.update();
        let [across, _, angle] = retarget_offsets(&app, heroes[0]);
        assert!(across < 0.002 * height && angle < 3.0, "frame {frame} after replace: {across} m, {angle}°");
    }
}

/// The scene entity of the joint called `name` of `hero`'s retarget map's target.
fn scene_joint(app: &App, hero: Entity, name: &str) -> Entity {
    let c = character(app, hero);
    let j = c.retargeter().expect("retargeted").map().target().find(name).expect("a scene joint");
    c.joints()[j]
}

/// Where `hero`'s character's motion root is in the world (its frame: through the map).
fn source_root(app: &App, hero: Entity) -> Vec3 {
    let c = character(app, hero);
    let place = app.world().get::<GlobalTransform>(hero).expect("a GlobalTransform");
    let root = c.character().motion().skeleton().root();
    c.character_frame(place)
        .transform_point(convert::vec3(c.character().pose().model_transforms()[root].translation.into()))
}

/// How far the Mixamo-style scene of `hero` is from its character's pose, in the world: the
/// largest horizontal and vertical distances of a foot or hand from the character's (its frame
/// scaled by the map), and the largest angle of a thigh or upper arm from the character's.
fn retarget_offsets(app: &App, hero: Entity) -> [f32; 3] {
    let c = character(app, hero);
    let skeleton = c.character().motion().skeleton();
    let place = app.world().get::<GlobalTransform>(hero).expect("a GlobalTransform");
    let frame = c.character_frame(place);
    let model = c.character().pose().model_transforms();
    let source = |name: &str| {
        let j = skeleton.find(name).expect("a joint of the data");
        frame.transform_point(convert::vec3(model[j].translation.into()))
    };
    let scene = |name: &str| world_at(app, scene_joint(app, hero, &mixamo_name(name)));
    let mut worst = [0.0f32; 3];
    for end in ["LeftFoot", "RightFoot", "LeftHand", "RightHand"] {
        let d = scene(end) - source(end);
        worst[0] = worst[0].max(d.with_y(0.0).length());
        worst[1] = worst[1].max(d.y.abs());
    }
    for (a, b) in [
        ("LeftUpLeg", "LeftLeg"),
        ("RightUpLeg", "RightLeg"),
        ("LeftArm", "LeftForeArm"),
        ("RightArm", "RightForeArm"),
    ] {
        worst[2] = worst[2].max((scene(b) - scene(a)).angle_between(source(b) - source(a)).to_degrees());
    }
    worst
}

/// A scene that no retarget map fits (no legs) is a bind error saying so after why binding by
/// name failed, as is a role table naming a joint the scene lacks.
#[test]
fn a_scene_without_legs_is_a_bind_error_saying_so() {
    let mut app = app(&shipped_assets());
    let mut world = World::new();
    let mut parent = world.spawn((Name::new("Armature"), Transform::from_scale(Vec3::splat(0.01)))).id();
    for name in ["mixamorig:Hips", "mixamorig:Spine", "mixamorig:Neck", "mixamorig:Head"] {
        parent = world.spawn((Name::new(name), Transform::from_xyz(0.0, 20.0, 0.0), ChildOf(parent))).id();
    }
    let legless = app.world_mut().resource_mut::<Assets<WorldAsset>>().add(WorldAsset::new(world));
    let mixamo = mixamo_scene(&mut app, true);
    let table = RoleTable([("left_hand".to_owned(), RoleNames::One("mixamorig:LeftPalm".into()))].into());
    let hero = |app: &mut App, scene: &Handle<WorldAsset>, c: BpmgCharacter| {
        app.world_mut().spawn((WorldAssetRoot(scene.clone()), c, Transform::IDENTITY)).id()
    };
    let walker = || BpmgCharacter::from_data(data(), "walk").expect("walk starts");
    let heroes = [hero(&mut app, &legless, walker()), hero(&mut app, &mixamo, walker().with_roles(table))];
    let errors = failed_bindings(&mut app, &heroes);
    let skeleton = data().motion().skeleton();
    for (k, error) in errors.iter().enumerate() {
        let BindError::Retarget { names, joints, retarget } = error else {
            panic!("not a retarget error: {error:?}")
        };
        let BindError::MissingJoints { missing, skeleton_joints } = names.as_ref() else {
            panic!("{names:?}")
        };
        assert_eq!((missing.len(), *skeleton_joints), (skeleton.len(), skeleton.len()), "character {k}");
        assert_eq!(*joints, if k == 0 { 5 } else { skeleton.len() }, "character {k}");
        let RetargetError::Roles { skeleton: which, .. } = retarget else { panic!("{retarget:?}") };
        assert_eq!(which, "the target skeleton");
    }
    let text = errors.iter().map(ToString::to_string).collect::<Vec<_>>();
    eprintln!("{text:#?}");
    assert!(
        text[0].contains("lacks 31 of the motion data's 31 joints")
            && text[0].contains("retargeted onto the scene's skeleton (5 joints)")
            && text[0].contains("no recognisable left and right legs"),
        "{}",
        text[0]
    );
    assert!(text[1].contains("`mixamorig:LeftPalm`") && text[1].contains("left_hand"), "{}", text[1]);
}
