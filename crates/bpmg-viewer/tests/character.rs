//! The user's own skinned character in the viewer (`--character`, issues 31 and 32): Mixamo's Xbot
//! (`../shared/characters/xbot/Xbot.glb`: 65 joints, two skinned meshes, a T-pose bind, a
//! centimetre armature) retargeted from the default data and drawn skinned offscreen (Mesa
//! lavapipe on a machine without a GPU). The CPU skinning in `bpmg_viewer::render::skin` is
//! the slow reference of the shader's; the images are read by colour, not against snapshots.
//!
//! The character lives outside the repository; without it these tests print a notice and
//! skip, except under `CI=true`, where its absence fails them. Set `BPMG_VIEWER_TEST_IMAGES`
//! to a folder to keep the rendered images.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::PathBuf;

use bpmg_viewer::app::{Config, ViewerApp};
use bpmg_viewer::character::CharacterModel;
use bpmg_viewer::headless::Offscreen;
use bpmg_viewer::render::scene::SceneSnapshot;
use bpmg_viewer::render::skin::{self, SkinnedDraw};
use bpmg_viewer::state::ViewMode;
use egui_kittest::Harness;
use glam::{Mat4, Vec3};
use image::RgbaImage;

const SIZE: [u32; 2] = [1280, 720];

/// `../shared/characters/xbot/Xbot.glb` (next to `../shared/mocap`), or `None` with a notice;
/// a failure under `CI=true`.
fn xbot() -> Option<PathBuf> {
    bpmg_testing::xbot()
}

/// Xbot's material colours (a salmon surface, dark red-brown joints) after shading: red well
/// above green and blue, green and blue close. The capsule figure's colours, the grid, the
/// trail (magenta), the goal (cyan) and the path (blue-grey) are not.
fn is_character(p: &image::Rgba<u8>) -> bool {
    let [r, g, b] = [p[0], p[1], p[2]].map(i32::from);
    r > 50 && r > g + 35 && r > b + 35 && (g - b).abs() < 45
}

/// The capsule figure's trunk green and left-arm blue (classes of `tests/render.rs`).
fn is_figure(p: &image::Rgba<u8>) -> bool {
    let [r, g, b] = [p[0], p[1], p[2]].map(i32::from);
    (g > r + 50 && g > b + 40) || (b > r + 80 && b > g + 50)
}

fn save(image: &RgbaImage, name: &str) {
    if let Some(dir) = std::env::var_os("BPMG_VIEWER_TEST_IMAGES") {
        image
            .save(std::path::Path::new(&dir).join(format!("character_{name}.png")))
            .expect("write test image");
    }
}

/// The 3D view of the last render.
fn view(offscreen: &mut Offscreen, app: &mut ViewerApp) -> (RgbaImage, egui::Rect) {
    let image = offscreen.render(app, SIZE, 2).expect("render");
    let rect = app.last_view_rect.expect("the 3D view was laid out");
    let (x0, y0) = (rect.min.x.max(0.0) as u32, rect.min.y.max(0.0) as u32);
    let w = (rect.width() as u32).min(image.width() - x0);
    let h = (rect.height() as u32).min(image.height() - y0);
    (image::imageops::crop_imm(&image, x0, y0, w, h).to_image(), rect)
}

/// The scene the view drew last, at its size.
fn scene(app: &ViewerApp, rect: egui::Rect) -> SceneSnapshot {
    app.snapshot([rect.width() as u32, rect.height() as u32], rect.width() / rect.height())
}

/// Screen box (pixels of the view) of the CPU-skinned vertices of `draw`.
fn screen_box(draw: &SkinnedDraw, view_proj: Mat4, size: [u32; 2]) -> [f32; 4] {
    let mut b = [f32::MAX, f32::MAX, f32::MIN, f32::MIN];
    for p in skin::skin_positions(&draw.mesh, &draw.joints, draw.model) {
        let c = view_proj.project_point3(p);
        let (x, y) = ((c.x * 0.5 + 0.5) * size[0] as f32, (0.5 - c.y * 0.5) * size[1] as f32);
        b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
    }
    b
}

fn bounds(points: impl IntoIterator<Item = Vec3>) -> (Vec3, Vec3) {
    points.into_iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), p| (lo.min(p), hi.max(p)))
}

/// Guards the whole `--character` path on the default data: the map is built from the data,
/// every method's character is retargeted every step and drawn skinned through the offscreen
/// renderer (not as capsules), the GPU's skinning puts the mesh where the CPU reference does,
/// and the mesh follows the retargeted skeleton through two and a half seconds of walking and
/// a 90° turn.
#[test]
fn xbot_is_drawn_skinned_where_each_method_walks() {
    let Some(path) = xbot() else { return };
    let config = Config {
        character: Some(path),
        mode: ViewMode::ThreeWay,
        steer: Some("0@0,90@1".into()),
        ..Config::default()
    };
    let (mut offscreen, mut app) = common::offscreen_app(config);
    assert!(app.character.is_some(), "the character loaded: {:?}", app.character_error);
    let map = app.character.as_ref().unwrap().map.clone();
    let height = {
        let (lo, hi) = bounds(map.target().bind_world().iter().map(|m| Vec3::from(m.translation)));
        hi.y - lo.y
    };
    // Through the walk and the turn: per character, the CPU-skinned mesh (target space, as
    // the shader skins before placing) stays within its joints' box, enlarged by the body's
    // thickness, and fills most of it.
    let margin = 0.12 * height;
    let mut worst = 0.0f32;
    for k in 0..=10 {
        app.run_until(0.25 * f64::from(k));
        let world = app.world.as_ref().unwrap();
        for actor in world.sim.actors() {
            let retargeter = actor.retarget.as_ref().expect("every character is retargeted");
            let (jlo, jhi) = bounds(retargeter.world().iter().map(|m| Vec3::from(m.translation)));
            let mut matrices = vec![Mat4::IDENTITY; map.target().skin_joints().len()];
            retargeter.skin_matrices(&mut matrices);
            let mesh = &app.character.as_ref().unwrap().mesh;
            let (vlo, vhi) = bounds(skin::skin_positions(mesh, &matrices, Mat4::IDENTITY));
            let out = (jlo - vlo).max(vhi - jhi).max_element();
            worst = worst.max(out);
            let method = actor.player.method().label();
            assert!(
                out < margin,
                "{method} at {:.2} s: the mesh ({vlo}..{vhi}) leaves its joints' box ({jlo}..{jhi}) by \
                 {out:.3}",
                world.sim.time_s()
            );
            // Upright, facing the way it walks (once it has walked a little).
            let at = |j: usize| Vec3::from(retargeter.world()[j].translation);
            let roles = map.target_roles();
            let head = roles.head.expect("Xbot has a head");
            assert!(at(head).y > at(roles.hips).y + 0.2 * height, "{method}: the head is not above the hips");
            let across = at(roles.legs[0].upper) - at(roles.legs[1].upper);
            let forward = across.cross(Vec3::Y).normalize();
            let trail = &actor.trail;
            if trail.len() > 10 {
                let travel = trail[trail.len() - 1] - trail[trail.len() - 6];
                let travel = Vec3::new(travel.x, 0.0, travel.z).normalize();
                assert!(
                    forward.dot(travel) > 0.7,
                    "{method} at {:.2} s: faces {forward}, walks {travel}",
                    world.sim.time_s()
                );
            }
            assert!(
                (vhi - vlo).y > 0.8 * (jhi - jlo).y,
                "{method}: the mesh is {:.3} tall, its joints {:.3}",
                (vhi - vlo).y,
                (jhi - jlo).y
            );
        }
    }
    eprintln!(
        "the mesh left its joints' box by at most {worst:.3} ({:.1}% of the height)",
        100.0 * worst / height
    );

    // At 2.5 s, in the turn: the skinned render, then the same moment drawn with capsules.
    let started = std::time::Instant::now();
    let (skinned, rect) = view(&mut offscreen, &mut app);
    let skinned_s = started.elapsed().as_secs_f32();
    save(&skinned, "three_way");
    let snap = scene(&app, rect);
    assert_eq!(snap.skinned.len(), 3, "one skinned draw per method");
    assert!(
        snap.bones.iter().all(|b| b.radius < 0.02),
        "no capsule figure under the mesh, only the ground's tubes"
    );
    let character = app.character.take();
    let started = std::time::Instant::now();
    let (capsules, _) = view(&mut offscreen, &mut app);
    let capsules_s = started.elapsed().as_secs_f32();
    app.character = character;
    let started = std::time::Instant::now();
    let again = view(&mut offscreen, &mut app).0;
    eprintln!(
        "two UI frames and a render: {skinned_s:.3} s skinned (first, uploading), {:.3} s again, \
         {capsules_s:.3} s with capsules",
        started.elapsed().as_secs_f32()
    );
    // The second frame draws from the meshes uploaded by the first.
    assert_eq!(again, skinned, "the same frame renders the same");
    save(&capsules, "three_way_capsules");
    let differ = skinned
        .pixels()
        .zip(capsules.pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0).any(|(x, y)| x.abs_diff(y) > 24))
        .count();
    let total = (skinned.width() * skinned.height()) as usize;
    assert!(
        differ * 100 > total,
        "the skinned render differs from the capsules' in only {differ} of {total} pixels"
    );
    assert!(
        capsules.pixels().filter(|p| is_character(p)).count() * 10
            < skinned.pixels().filter(|p| is_character(p)).count()
    );

    // Each character's pixels lie where the CPU reference projects its mesh: many inside the
    // mesh's screen box, next to none outside every box.
    // Where each method's source figure stands (its root over the ground, in its lane), its
    // mesh stands, on the grid.
    for ((index, offset), draw) in app.shown().into_iter().zip(&snap.skinned) {
        let root = app.root_world(index, offset).unwrap();
        let placed = skin::skin_positions(&draw.mesh, &draw.joints, draw.model);
        let (lo, hi) = bounds(placed.iter().copied());
        let centre = 0.5 * (lo + hi);
        let off = Vec3::new(centre.x - root.x, 0.0, centre.z - root.z).length();
        eprintln!("character {index}: mesh {lo}..{hi}, root {root}: {off:.3} m apart on the ground");
        assert!(off < 0.35, "character {index}: the mesh's centre is {off:.2} m from its root");
        assert!(
            lo.y.abs() < 0.06,
            "character {index}: its lowest point is at {:.3} m, not on the grid",
            lo.y
        );
    }
    let camera = snap.camera.unwrap();
    let size = [skinned.width(), skinned.height()];
    let boxes: Vec<[f32; 4]> = snap.skinned.iter().map(|d| screen_box(d, camera.view_proj, size)).collect();
    let inside = |x: f32, y: f32, b: &[f32; 4], pad: f32| {
        x >= b[0] - pad && x <= b[2] + pad && y >= b[1] - pad && y <= b[3] + pad
    };
    for (k, b) in boxes.iter().enumerate() {
        let area = (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0);
        assert!(area > 2000.0, "character {k} is projected into a box of {area} pixels: {b:?}");
        let n = skinned
            .enumerate_pixels()
            .filter(|(x, y, p)| is_character(p) && inside(*x as f32 + 0.5, *y as f32 + 0.5, b, 0.0))
            .count();
        eprintln!("character {k}: box {b:?}, {n} character pixels in it ({:.0}%)", 100.0 * n as f32 / area);
        assert!(n as f32 > 0.15 * area, "character {k}: only {n} character pixels in its box of {area}");
    }
    let stray = skinned
        .enumerate_pixels()
        .filter(|(x, y, p)| {
            is_character(p) && !boxes.iter().any(|b| inside(*x as f32 + 0.5, *y as f32 + 0.5, b, 3.0))
        })
        .count();
    assert!(stray < 50, "{stray} character pixels outside every projected mesh");
}

/// Guards the skinning convention (joint world × inverse bind) and the CPU reference: in the
/// bind pose (a retargeter before its first pose) every skin matrix is the identity, and
/// skinning returns the file's own positions.
#[test]
fn the_bind_pose_skins_to_the_files_positions() {
    let Some(path) = xbot() else { return };
    let set = bpmg_viewer::demo::motion_set();
    let character = CharacterModel::load(&path, &set).unwrap();
    let map = &character.map;
    assert_eq!(map.target().skin_joints().len(), 65);
    assert!(map.scale() > 0.0);
    let bind = bpmg_core::retarget::Retargeter::new(map.clone(), Default::default());
    let mut matrices = vec![Mat4::ZERO; 65];
    bind.skin_matrices(&mut matrices);
    for (j, m) in matrices.iter().enumerate() {
        assert!(m.abs_diff_eq(Mat4::IDENTITY, 1e-3), "skin joint {j}: {m}");
    }
    let skinned = skin::skin_positions(&character.mesh, &matrices, Mat4::IDENTITY);
    assert_eq!(skinned.len(), 28_374, "both meshes");
    for (p, v) in skinned.iter().zip(&character.mesh.vertices) {
        assert!((*p - Vec3::from(v.position)).length() < 2e-3, "{p} for {:?}", v.position);
    }
    // The placement undoes the map's scale: the skinned bind stands as tall as the data's
    // figure would (its legs at the figure's scale), on the ground.
    let (lo, hi) = bounds(skinned.iter().map(|p| character.placement(1.0, Vec3::ZERO).transform_point3(*p)));
    assert!(lo.y.abs() < 0.02 / map.scale(), "the soles at the ground: {lo}");
    assert!(hi.y > 0.5 * set.skeleton().rest_height() && hi.y < 2.0 * set.skeleton().rest_height(), "{hi}");
}

/// Guards `K`: with a character loaded, the capsule figure is off, and `K` draws it over the
/// mesh (through the overlay pass, so it shows although the mesh encloses it), and off again.
#[test]
fn k_shows_the_skeleton_over_the_mesh() {
    let Some(path) = xbot() else { return };
    let mut harness =
        Harness::builder().with_size(egui::vec2(SIZE[0] as f32, SIZE[1] as f32)).wgpu().build_eframe(|cc| {
            ViewerApp::from_eframe(cc, Config { data_dir: None, character: Some(path), ..Config::default() })
        });
    common::wait_for_build(&mut harness);
    harness.key_press(egui::Key::Space);
    harness.step();
    // In the 3D view only: the panels name the parts in their colours.
    let count = |harness: &mut Harness<'static, ViewerApp>, name: &str| {
        harness.step();
        let image = harness.render().expect("render");
        save(&image, name);
        let rect = harness.state().last_view_rect.expect("the 3D view was laid out");
        let ppp = image.width() as f32 / SIZE[0] as f32;
        let image = image::imageops::crop_imm(
            &image,
            (rect.min.x * ppp) as u32,
            (rect.min.y * ppp) as u32,
            (rect.width() * ppp) as u32,
            (rect.height() * ppp) as u32,
        )
        .to_image();
        let (character, figure) = (
            image.pixels().filter(|p| is_character(p)).count(),
            image.pixels().filter(|p| is_figure(p)).count(),
        );
        (character, figure)
    };
    assert!(!harness.state().state.skeleton_overlay);
    let (mesh, none) = count(&mut harness, "overlay_off");
    assert!(mesh > 3000, "the mesh is drawn: {mesh} pixels");
    assert!(none < 50, "no figure under the mesh: {none} trunk/left-arm pixels");
    harness.key_press(egui::Key::K);
    let (mesh_on, figure) = count(&mut harness, "overlay_on");
    assert!(harness.state().state.skeleton_overlay);
    assert!(figure > 500, "K draws the figure over the mesh: {figure} trunk/left-arm pixels");
    assert!(mesh_on > mesh / 2, "the mesh is still drawn: {mesh_on} pixels");
    harness.key_press(egui::Key::K);
    let (_, off) = count(&mut harness, "overlay_off_again");
    assert!(off < 50, "K again hides it: {off}");
}

/// Guards the errors: a glTF without a skin, and one whose skeleton has no legs, are refused
/// with a sentence naming the file and the reason; the app reports it in its errors and draws
/// the capsule figures; a screenshot run fails with it.
#[test]
fn a_character_without_a_skin_or_legs_is_a_clear_error() {
    let dir = bpmg_testing::ScratchDir::new("viewer-character-errors");
    // A scene of one node, no mesh, no skin.
    let rigid = dir.join("rigid.gltf");
    std::fs::write(
        &rigid,
        r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"name":"box"}]}"#,
    )
    .unwrap();
    let set = bpmg_viewer::demo::motion_set();
    let e = CharacterModel::load(&rigid, &set).unwrap_err();
    assert!(e.contains("rigid.gltf") && e.contains("no skin"), "{e}");

    // A skinned glTF (the core's writer: a skin over its joints, a capsule mesh) of a
    // skeleton with no legs: a spine and a head.
    use bpmg_core::{Clip, Joint, Skeleton};
    let skeleton = Skeleton::new(
        vec![
            Joint::new("Hips", None, Vec3::new(0.0, 1.0, 0.0)),
            Joint::new("Spine", Some(0), Vec3::new(0.0, 0.3, 0.0)),
            Joint::new("Head", Some(1), Vec3::new(0.0, 0.3, 0.0)),
        ],
        0,
    )
    .unwrap();
    let clip =
        Clip::new("still", "still", 30.0, 3, vec![Vec3::Y; 2], vec![glam::Quat::IDENTITY; 6], Vec::new())
            .unwrap();
    let legless = dir.join("legless.glb");
    bpmg_core::io::gltf::write_glb_file(&legless, &skeleton, &clip).unwrap();
    let e = CharacterModel::load(&legless, &set).unwrap_err();
    assert!(e.contains("legless.glb") && e.contains("leg"), "{e}");

    // In the app: reported once, the figures drawn instead.
    let offscreen = Offscreen::new().expect("an adapter");
    let config = Config { data_dir: None, character: Some(rigid.clone()), ..Config::default() };
    let mut app = ViewerApp::new(config.clone(), Some(offscreen.render_state()));
    app.use_external_clock();
    app.wait_for_build();
    assert!(app.world.is_some(), "the data still builds");
    assert!(app.character.is_none());
    assert!(app.errors.iter().any(|m| m.contains("rigid.gltf") && m.contains("no skin")), "{:?}", app.errors);
    let snap = app.snapshot([640, 400], 1.6);
    assert!(snap.skinned.is_empty() && !snap.balls.is_empty(), "the capsule figure is drawn");
    let shot = bpmg_viewer::headless::Shot { size: [320, 200], at_s: 0.5 };
    let e = bpmg_viewer::headless::render_app(config, &shot).unwrap_err().to_string();
    assert!(e.contains("rigid.gltf") && e.contains("no skin"), "{e}");
}

/// Y Bot's surface colour (`Alpha_Surface`, a light blue-green) after shading: green and blue
/// well above red and close to each other. The capsule figure's green trunk and blue arm, the
/// grid and the trails are not.
fn is_ybot(p: &image::Rgba<u8>) -> bool {
    let [r, g, b] = [p[0], p[1], p[2]].map(i32::from);
    b > r + 50 && g > r + 40 && b - g < 45 && g - b < 30
}

/// Mixamo's own format: Y Bot read from its FBX file is drawn skinned where each method
/// walks, as Xbot is from glTF — the bind pose skins to the file's positions, the mesh stays
/// on its retargeted joints through a walk and a turn, and its pixels lie where the CPU
/// reference projects it.
#[test]
fn ybot_fbx_is_drawn_skinned_where_each_method_walks() {
    let Some(path) = bpmg_testing::ybot() else { return };
    let config = Config {
        character: Some(path),
        mode: ViewMode::ThreeWay,
        steer: Some("0@0,90@1".into()),
        ..Config::default()
    };
    let (mut offscreen, mut app) = common::offscreen_app(config);
    assert!(app.character.is_some(), "the character loaded: {:?}", app.character_error);
    let map = app.character.as_ref().unwrap().map.clone();
    let bind = bpmg_core::retarget::Retargeter::new(map.clone(), Default::default());
    let mut matrices = vec![Mat4::ZERO; map.target().skin_joints().len()];
    bind.skin_matrices(&mut matrices);
    assert!(matrices.iter().all(|m| m.abs_diff_eq(Mat4::IDENTITY, 1e-4)), "the bind pose skins to itself");
    let height = {
        let (lo, hi) = bounds(map.target().bind_world().iter().map(|m| Vec3::from(m.translation)));
        hi.y - lo.y
    };
    for k in 0..=10 {
        app.run_until(0.25 * f64::from(k));
        let world = app.world.as_ref().unwrap();
        for actor in world.sim.actors() {
            let retargeter = actor.retarget.as_ref().expect("every character is retargeted");
            let (jlo, jhi) = bounds(retargeter.world().iter().map(|m| Vec3::from(m.translation)));
            retargeter.skin_matrices(&mut matrices);
            let mesh = &app.character.as_ref().unwrap().mesh;
            let (vlo, vhi) = bounds(skin::skin_positions(mesh, &matrices, Mat4::IDENTITY));
            let out = (jlo - vlo).max(vhi - jhi).max_element();
            assert!(out < 0.12 * height, "the mesh leaves its joints' box by {out:.3}");
            assert!((vhi - vlo).y > 0.8 * (jhi - jlo).y, "the mesh is {:.3} tall", (vhi - vlo).y);
        }
    }
    let (image, rect) = view(&mut offscreen, &mut app);
    save(&image, "ybot_three_way");
    let snap = scene(&app, rect);
    assert_eq!(snap.skinned.len(), 3, "one skinned draw per method");
    let camera = snap.camera.unwrap();
    let size = [image.width(), image.height()];
    for (k, draw) in snap.skinned.iter().enumerate() {
        let b = screen_box(draw, camera.view_proj, size);
        let area = (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0);
        assert!(area > 2000.0, "character {k} is projected into a box of {area} pixels: {b:?}");
        let n = image
            .enumerate_pixels()
            .filter(|(x, y, p)| {
                let (x, y) = (*x as f32 + 0.5, *y as f32 + 0.5);
                is_ybot(p) && x >= b[0] && x <= b[2] && y >= b[1] && y <= b[3]
            })
            .count();
        eprintln!("character {k}: box {b:?}, {n} Y Bot pixels in it ({:.0}%)", 100.0 * n as f32 / area);
        assert!(n as f32 > 0.1 * area, "character {k}: only {n} Y Bot pixels in its box of {area}");
    }
}

/// Mixamo's own clip on Mixamo's own character: `Walking.fbx` (in place) and a copy slowed to
/// 1.3× its length (glTF on the same rig) as the data, Y Bot's FBX as the character. The
/// viewer builds the graphs, every method walks the clip's ground motion rebuilt from its feet
/// (a walker's pace in metres), and each is drawn skinned.
#[test]
fn walking_fbx_plays_on_ybot_and_travels() {
    let (Some(ybot), Some(mixamo)) = (bpmg_testing::ybot(), bpmg_testing::mixamo_dir()) else { return };
    let scratch = bpmg_testing::ScratchDir::new("viewer-mixamo");
    let walking = std::fs::read(mixamo.join("Walking.fbx")).unwrap();
    std::fs::write(scratch.path().join("Walking.fbx"), walking).unwrap();
    let (skeleton, clips) = bpmg_core::io::fbx::read_file(&mixamo.join("Walking.fbx")).unwrap();
    let slow = clips[0].resampled(&skeleton, 1.3 * clips[0].fps());
    let slow = bpmg_core::Clip::new(
        "slow",
        "slow_walk",
        clips[0].fps(),
        slow.joint_count(),
        slow.root_translations().to_vec(),
        slow.all_rotations().to_vec(),
        Vec::new(),
    )
    .unwrap();
    bpmg_core::io::gltf::write_glb_file(&scratch.path().join("slow_walk.glb"), &skeleton, &slow).unwrap();
    std::fs::write(
        scratch.path().join("behaviours.toml"),
        "order = [\"walk\", \"slow_walk\"]\n[clips]\n\"Walking.fbx\" = \"walk\"\n\"slow_walk.glb\" = \"slow_walk\"\n",
    )
    .unwrap();
    let config = Config {
        data_dir: Some(scratch.path().to_path_buf()),
        character: Some(ybot),
        mode: ViewMode::ThreeWay,
        script: vec![("slow_walk".into(), 2.0)],
        ..Config::default()
    };
    let (mut offscreen, mut app) = common::offscreen_app(config);
    assert!(app.character.is_some(), "the character loaded: {:?}", app.character_error);
    let starts: Vec<Vec3> = {
        let world = app.world.as_ref().unwrap();
        world.sim.actors().iter().map(|a| a.trail.back().copied().unwrap_or(Vec3::ZERO)).collect()
    };
    app.run_until(4.0);
    let world = app.world.as_ref().unwrap();
    for (actor, start) in world.sim.actors().iter().zip(&starts) {
        let end = actor.trail.back().copied().unwrap();
        let speed = Vec3::new(end.x - start.x, 0.0, end.z - start.z).length() / 4.0;
        eprintln!("{}: {speed:.2} m/s over 4 s", actor.player.method().label());
        assert!((0.7..1.7).contains(&speed), "{}: {speed} m/s", actor.player.method().label());
    }
    let (image, rect) = view(&mut offscreen, &mut app);
    save(&image, "walking_fbx_on_ybot");
    assert_eq!(scene(&app, rect).skinned.len(), 3, "one skinned draw per method");
    assert!(image.pixels().filter(|p| is_ybot(p)).count() > 5000, "Y Bot is drawn");
}
