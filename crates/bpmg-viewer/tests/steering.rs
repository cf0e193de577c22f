//! Steering in the viewer: the input layer driven by synthetic key and stick events (no
//! window), scripted steering and paths on the default turning data, the follow camera and the
//! top view, rendered offscreen (Mesa lavapipe on a machine without a GPU).

#![allow(clippy::unwrap_used)]

mod common;

use bpmg_core::runtime::steer::wrap;
use bpmg_viewer::app::{Config, ViewerApp};
use bpmg_viewer::headless::Offscreen;
use bpmg_viewer::sim::Method;
use bpmg_viewer::state::{CameraView, ViewMode};
use bpmg_viewer::steer::{SteerCommand, Stick, world_heading};
use egui_kittest::Harness;
use glam::{Vec2, Vec3};

const SIZE: [u32; 2] = [1280, 720];

/// The built-in demo figure: a small straight data set that builds in a moment. Goals are what
/// the input layer is judged on here, not turns.
fn demo_harness() -> Harness<'static, ViewerApp> {
    let mut harness = Harness::builder()
        .with_size(egui::vec2(SIZE[0] as f32, SIZE[1] as f32))
        .build_eframe(|cc| ViewerApp::from_eframe(cc, Config { data_dir: None, ..Config::default() }));
    common::wait_for_build(&mut harness);
    // Paused: goals are set all the same, and the camera (which turns once to face the way the
    // character travels) stays where the expected headings are computed from.
    harness.key_press(egui::Key::Space);
    harness.step();
    assert!(harness.state().state.paused);
    harness
}

/// Every character's goal as (heading, speed).
fn goals(app: &ViewerApp) -> Vec<Option<(f32, f32)>> {
    let world = app.world.as_ref().unwrap();
    world
        .sim
        .actors()
        .iter()
        .map(|a| a.player.steer().map(|g| (g.yaw().unwrap_or(f32::NAN), g.speed())))
        .collect()
}

#[test]
fn held_keys_steer_every_character_relative_to_the_camera() {
    let mut harness = demo_harness();
    let speeds = harness.state().world.as_ref().unwrap().sim.gait_speeds();
    assert!(!speeds.is_empty(), "the demo has gaits");
    assert!(goals(harness.state()).iter().all(Option::is_none), "no goal before a key");
    let yaw = harness.state().state.camera.yaw;

    // W: away from the camera at the middle gait, for every character.
    harness.key_down(egui::Key::W);
    harness.step();
    let want = world_heading(Vec2::Y, yaw);
    for g in goals(harness.state()) {
        let (h, s) = g.expect("W set a goal");
        assert!(wrap(h - want).abs() < 1e-3, "heading {h} for {want}");
        assert!((s - speeds[(speeds.len() - 1) / 2]).abs() < 1e-4, "the middle gait: {s} of {speeds:?}");
    }
    // W+D with Shift: diagonally right, at the fastest gait.
    harness.event(egui::Event::ModifiersChanged(egui::Modifiers::SHIFT));
    harness.key_down(egui::Key::D);
    harness.step();
    let want = world_heading(Vec2::new(1.0, 1.0).normalize(), yaw);
    let (h, s) = goals(harness.state())[1].unwrap();
    assert!(wrap(h - want).abs() < 1e-3, "heading {h} for {want}");
    assert!((s - speeds[speeds.len() - 1]).abs() < 1e-4, "Shift: the fastest gait");
    // Shift let go: the middle gait again.
    harness.event(egui::Event::ModifiersChanged(egui::Modifiers::default()));
    harness.step();
    let held = harness.state().last_steer;
    assert!(
        matches!(held, Some(SteerCommand::Go { speed, .. }) if (speed - speeds[(speeds.len() - 1) / 2]).abs() < 1e-4)
    );
    // A number key still requests its behaviour while the keys are held, and it holds: the
    // held keys send nothing new.
    harness.key_press(egui::Key::Num1);
    harness.step();
    harness.step();
    let req = harness.state().last_request.clone().expect("key 1 made a request");
    assert_eq!(req.behaviour, harness.state().behaviours()[0]);
    assert_eq!(harness.state().last_steer, held, "no goal sent over the request");
    // Let go: one last goal, straight on at the slowest gait.
    harness.key_up(egui::Key::W);
    harness.key_up(egui::Key::D);
    harness.step();
    assert_eq!(harness.state().last_steer, Some(SteerCommand::Ease { speed: speeds[0] }));
    let world = harness.state().world.as_ref().unwrap();
    for a in world.sim.actors() {
        let g = a.player.steer().unwrap();
        assert!((g.speed() - speeds[0]).abs() < 1e-4);
        // Straight on: along the facing the character had when the keys were let go.
        assert!(wrap(g.yaw().unwrap() - a.player.facing()).abs() < 0.3, "{g:?}");
    }
}

#[test]
fn the_stick_steers_with_its_tilt_as_speed_and_c_toggles_follow() {
    let mut harness = demo_harness();
    let speeds = harness.state().world.as_ref().unwrap().sim.gait_speeds();
    let yaw = harness.state().state.camera.yaw;
    harness.state_mut().set_stick(Some(Stick { x: -1.0, y: 0.0 }));
    harness.step();
    let (h, s) = goals(harness.state())[1].unwrap();
    assert!(wrap(h - world_heading(-Vec2::X, yaw)).abs() < 1e-3, "full left");
    assert!((s - speeds[speeds.len() - 1]).abs() < 1e-4, "full tilt: the fastest gait");
    // Inside the dead zone: let go.
    harness.state_mut().set_stick(Some(Stick { x: 0.05, y: 0.0 }));
    harness.step();
    assert_eq!(harness.state().last_steer, Some(SteerCommand::Ease { speed: speeds[0] }));
    assert!(harness.state().state.follow);
    harness.key_press(egui::Key::C);
    harness.step();
    assert!(!harness.state().state.follow, "C turns following off");
    harness.key_press(egui::Key::C);
    harness.step();
    assert!(harness.state().state.follow);
}

/// An offscreen app on the default (turning) data, built and ready.
fn offscreen_app(config: Config) -> (Offscreen, ViewerApp) {
    let (offscreen, app) = common::offscreen_app(config);
    assert!(app.errors.is_empty(), "{:?}", app.errors);
    (offscreen, app)
}

/// Pixels of the steering goal's cyan arrow.
fn cyan(image: &image::RgbaImage) -> usize {
    image
        .pixels()
        .filter(|p| {
            let [r, g, b] = [p[0], p[1], p[2]].map(i32::from);
            g > 150 && b > 150 && r < g - 80 && (g - b).abs() < 60
        })
        .count()
}

#[test]
fn a_steering_script_turns_every_method_and_draws_the_goal() {
    let config = Config { steer: Some("0@0,90@1.5".into()), mode: ViewMode::ThreeWay, ..Config::default() };
    let (mut offscreen, mut app) = offscreen_app(config);
    assert!(app.world.as_ref().unwrap().data.dir.ends_with("assets/turning"), "the default data");
    app.run_until(0.1);
    let start: Vec<f32> =
        app.world.as_ref().unwrap().sim.actors().iter().map(|a| a.player.facing()).collect();
    app.run_until(6.0);
    let world = app.world.as_ref().unwrap();
    for (a, s0) in world.sim.actors().iter().zip(&start) {
        let turned = wrap(a.player.facing() - s0).to_degrees();
        assert!((60.0..120.0).contains(&turned), "{}: turned {turned}°", a.player.method().label());
    }
    for m in [Method::Smg, Method::Bpmg, Method::Mm] {
        assert!(world.sim.actors().iter().any(|a| a.player.method() == m), "{m:?} steered");
    }
    let image = offscreen.render(&mut app, SIZE, 2).unwrap();
    assert!(cyan(&image) > 50, "the goal arrows are drawn: {} cyan pixels", cyan(&image));
}

#[test]
fn the_follow_camera_keeps_the_character_in_the_middle_third_through_the_figure_eight() {
    let config = Config { path: Some("eight:3".into()), ..Config::default() };
    let (mut offscreen, mut app) = offscreen_app(config);
    // One frame lays the view out (its aspect), then the run: the camera follows every 1/30 s
    // of simulated time, as a 30 Hz display would.
    let image = offscreen.render(&mut app, SIZE, 2).unwrap();
    let rect = app.last_view_rect.unwrap();
    assert_eq!(image.width(), SIZE[0]);
    let aspect = rect.width() / rect.height();
    let (index, offset) = app.shown()[0];
    let lap_s = {
        let world = app.world.as_ref().unwrap();
        let path = world.sim.actors()[index].script.as_ref().unwrap().clone();
        // Two 3 m loops at the start gait's speed.
        let (metres, _) = world.data.set.metres_per_unit_or_assumed();
        2.0 * std::f32::consts::TAU * 3.0 / (path.speed() * metres)
    };
    let mut worst = 0.0f32;
    let mut t = 0.0;
    let mut far = Vec2::ZERO;
    while t < f64::from(lap_s) {
        t += 1.0 / 30.0;
        app.run_until(t);
        app.follow_camera();
        let root = app.root_world(index, offset).unwrap();
        let ndc = app.view_camera().matrices(aspect).view_proj.project_point3(root);
        worst = worst.max(ndc.x.abs()).max(ndc.y.abs());
        far = far.max(Vec2::new(root.x, root.z).abs());
    }
    assert!(far.max_element() > 3.0, "the character went round the eight: {far}");
    assert!(worst < 1.0 / 3.0, "the root left the middle third: |ndc| up to {worst}");
    // And what is drawn there: the figure's pixels centre in the middle third.
    let image = offscreen.render(&mut app, SIZE, 1).unwrap();
    let view = image::imageops::crop_imm(
        &image,
        rect.min.x as u32,
        rect.min.y as u32,
        rect.width() as u32,
        rect.height() as u32,
    )
    .to_image();
    let (mut n, mut sum) = (0usize, Vec2::ZERO);
    for (x, y, p) in view.enumerate_pixels() {
        let [r, g, b] = [p[0], p[1], p[2]].map(i32::from);
        if g > r + 50 && g > b + 40 {
            n += 1;
            sum += Vec2::new(x as f32, y as f32);
        }
    }
    assert!(n > 100, "the trunk is drawn");
    let c = sum / n as f32 / Vec2::new(view.width() as f32, view.height() as f32);
    assert!((1.0 / 3.0..2.0 / 3.0).contains(&c.x) && (0.2..0.8).contains(&c.y), "figure centre {c}");
}

#[test]
fn the_top_view_frames_the_whole_path() {
    let config = Config { path: Some("circle:4".into()), view: CameraView::Top, ..Config::default() };
    let (mut offscreen, mut app) = offscreen_app(config);
    app.run_until(4.0);
    let _ = offscreen.render(&mut app, SIZE, 2).unwrap();
    let rect = app.last_view_rect.unwrap();
    let camera = app.view_camera();
    assert!(camera.pitch > 1.4, "looking down: pitch {}", camera.pitch);
    let world = app.world.as_ref().unwrap();
    let (index, offset) = app.shown()[0];
    let path = world.sim.actors()[index].script.as_ref().unwrap().placed_path().unwrap().clone();
    let scale = bpmg_viewer::figure::DISPLAY_HEIGHT_M / world.data.set.skeleton().rest_height();
    let m = camera.matrices(rect.width() / rect.height());
    for p in path.points() {
        let ndc = m.view_proj.project_point3(Vec3::new(p.x, 0.0, p.y) * scale + offset);
        assert!(ndc.x.abs() < 1.0 && ndc.y.abs() < 1.0, "path point {p} is off screen: {ndc}");
    }
}
