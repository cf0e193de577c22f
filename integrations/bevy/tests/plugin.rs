//! The plugin in a headless Bevy app (no window, no GPU): a glb of the project's own making
//! (recorded from a character and written by `bpmg_core::io::gltf`) is loaded and spawned
//! with a `BpmgCharacter`, ticked at fixed steps, and compared with a character driven the
//! same way outside Bevy.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use bevy::animation::{AnimatedBy, AnimationPlugin, AnimationTargetId};
use bevy::asset::AssetPlugin;
use bevy::ecs::message::{Message, MessageCursor, Messages};
use bevy::gltf::convert_coordinates::GltfConvertCoordinates;
use bevy::gltf::{GltfAssetLabel, GltfLoaderSettings, GltfPlugin};
use bevy::math::Quat;
use bevy::mesh::MeshPlugin;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy::world_serialization::{WorldAsset, WorldAssetRoot, WorldSerializationPlugin};
use bpmg_bevy::bpmg_core::io::gltf::write_glb_file;
use bpmg_bevy::bpmg_core::io::record::Recorder;
use bpmg_bevy::bpmg_core::runtime::{Character, Event};
use bpmg_bevy::bpmg_core::{Joint, Skeleton};
use bpmg_bevy::{
    BindError, BindStatus, BpmgBindFailed, BpmgCharacter, BpmgData, BpmgEvent, BpmgJoint, BpmgPlugin,
    BpmgRequest, BpmgRequestFailed, Method, RequestFailure, convert,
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
    DATA.get_or_init(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/locomotion");
        match BpmgData::build_dir(&dir, Method::Bpmg, Default::default()) {
            Ok(data) => data,
            Err(e) => panic!("cannot build the graphs of {}: {e}", dir.display()),
        }
    })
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

/// Spawns `file`, updates until the binding fails, and returns the error; checks that the
/// message was sent, nothing was bound, and the app keeps running.
fn failed_binding(dir: &Path, file: &str) -> BindError {
    let mut app = app(dir);
    let hero = spawn(&mut app, file, Transform::IDENTITY);
    let mut failed = app.world().resource::<Messages<BpmgBindFailed>>().get_cursor();
    update_until_bound(&mut app, &[hero]);
    let BindStatus::Failed(error) = character(&app, hero).status().clone() else {
        panic!("a mismatched scene was bound: {:?}", character(&app, hero).status())
    };
    assert_eq!(read(&app, &mut failed), vec![BpmgBindFailed { entity: hero, error: error.clone() }]);
    let mut joints = app.world_mut().query::<&BpmgJoint>();
    assert_eq!(joints.iter(app.world()).count(), 0, "joints were bound");
    let before = character(&app, hero).character().pose().model_transforms().to_vec();
    for _ in 0..10 {
        app.update();
    }
    assert_eq!(
        character(&app, hero).character().pose().model_transforms(),
        before,
        "an unbound character ticked"
    );
    error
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
    let assets = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut app = app(&assets);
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
