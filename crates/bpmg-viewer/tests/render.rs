//! The viewer rendered offscreen (Mesa lavapipe on a machine without a GPU): the pictures it
//! makes, and how they answer the keyboard. Images are checked by colour classes, not against
//! stored snapshots, so they do not depend on the adapter's rasterisation details.

mod common;

use bpmg_viewer::app::{Config, ViewerApp};
use bpmg_viewer::headless::Offscreen;
use bpmg_viewer::state::ViewMode;
use common::offscreen_app;
use egui_kittest::Harness;
use image::RgbaImage;

const SIZE: [u32; 2] = [1280, 720];

/// Colour classes of the four parts, in the paper's order: lower body (yellow), trunk
/// (green), right arm (red), left arm (blue). Shading changes brightness, not the hue class.
fn class(p: &image::Rgba<u8>) -> Option<usize> {
    let [r, g, b] = [p[0], p[1], p[2]].map(i32::from);
    if r > 120 && g > r * 6 / 10 && g < r * 11 / 10 && b < g * 45 / 100 {
        Some(0)
    } else if g > r + 50 && g > b + 40 {
        Some(1)
    } else if r > g + 90 && r > b + 90 {
        Some(2)
    } else if b > r + 80 && b > g + 50 {
        Some(3)
    } else {
        None
    }
}

/// The part of `image` inside `rect` (points at 1 pixel per point).
fn crop(image: &RgbaImage, rect: egui::Rect) -> RgbaImage {
    let x0 = rect.min.x.max(0.0) as u32;
    let y0 = rect.min.y.max(0.0) as u32;
    let w = (rect.width() as u32).min(image.width() - x0);
    let h = (rect.height() as u32).min(image.height() - y0);
    image::imageops::crop_imm(image, x0, y0, w, h).to_image()
}

fn class_counts(view: &RgbaImage) -> [usize; 4] {
    let mut n = [0; 4];
    for p in view.pixels() {
        if let Some(c) = class(p) {
            n[c] += 1;
        }
    }
    n
}

fn part_mask(view: &RgbaImage) -> Vec<bool> {
    view.pixels().map(|p| class(p).is_some()).collect()
}

/// The paper's straight clips (`assets/locomotion`): behaviour switching is what these tests
/// look at, and its graphs build fastest. Steering, on the default turning data, is tested in
/// `tests/steering.rs`.
fn assets_config() -> Config {
    Config { data_dir: Some(bpmg_testing::workspace_root().join("assets/locomotion")), ..Config::default() }
}

fn view(offscreen: &mut Offscreen, app: &mut ViewerApp) -> RgbaImage {
    let image = offscreen.render(app, SIZE, 2).expect("render");
    crop(&image, app.last_view_rect.expect("the 3D view was laid out"))
}

#[test]
fn four_part_colours_are_drawn_and_the_character_moves() {
    let (mut offscreen, mut app) = offscreen_app(assets_config());
    app.run_until(0.5);
    let early = view(&mut offscreen, &mut app);
    let counts = class_counts(&early);
    eprintln!("part pixels at 0.5 s (lower body, trunk, right arm, left arm): {counts:?}");
    for (part, n) in ["lower body", "trunk", "right arm", "left arm"].iter().zip(counts) {
        assert!(n > 150, "{part}: only {n} pixels of its colour in the view ({counts:?})");
    }
    app.run_until(1.5);
    let late = view(&mut offscreen, &mut app);
    let (a, b) = (part_mask(&early), part_mask(&late));
    let changed = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    let drawn = a.iter().filter(|x| **x).count();
    assert!(changed * 4 > drawn, "the figure barely changed: {changed} of {drawn} pixels");
    // The camera follows, but the ground trail behind the character grows as it travels.
    let trail = |img: &RgbaImage| {
        img.pixels()
            .filter(|p| {
                let [r, g, b] = [p[0], p[1], p[2]].map(i32::from);
                r > 60 && b > 60 && g * 10 < r * 7 && (r - b).abs() < 40
            })
            .count()
    };
    assert!(trail(&late) > trail(&early), "no longer trail: {} then {}", trail(&early), trail(&late));
}

#[test]
fn script_requests_reach_both_methods_and_bpmg_answers_first() {
    let config = Config { script: bpmg_viewer::app::parse_script("run@1").unwrap(), ..assets_config() };
    let (mut offscreen, mut app) = offscreen_app(config);
    app.run_until(1.2);
    let req = app.last_request.clone().expect("the script fired");
    assert_eq!(req.behaviour, "run");
    assert_eq!(req.step, 60, "fired at 1 s = frame 60");
    let outcome = |m| req.outcomes.iter().find(|(x, _)| *x == m).map(|(_, o)| o.clone()).unwrap();
    let bpmg = outcome(bpmg_viewer::sim::Method::Bpmg);
    assert!(bpmg.refused.is_none(), "BPMG refused: {:?}", bpmg.refused);
    let smg = outcome(bpmg_viewer::sim::Method::Smg);
    if let (Some(s), Some(b)) = (smg.response_frames, bpmg.response_frames) {
        assert!(b <= s, "BPMG responds no later than SMG: {b} vs {s}");
    }
    // The render shows the figure mid-transition.
    let v = view(&mut offscreen, &mut app);
    assert!(class_counts(&v).iter().all(|&n| n > 100), "{:?}", class_counts(&v));
}

#[test]
fn unreadable_folder_is_reported_not_a_panic() {
    let config = Config { data_dir: Some("/nonexistent/bpmg-data".into()), ..Config::default() };
    let offscreen = Offscreen::new().expect("an adapter");
    let mut app = ViewerApp::new(config, Some(offscreen.render_state()));
    app.use_external_clock();
    app.wait_for_build();
    assert!(app.world.is_none());
    assert!(
        app.errors
            .iter()
            .any(|e| e.contains("/nonexistent/bpmg-data") && e.contains("not a readable folder")),
        "{:?}",
        app.errors
    );
    let mut offscreen = offscreen;
    let image = offscreen.render(&mut app, [640, 400], 2).expect("renders the error state");
    assert_eq!(image.dimensions(), (640, 400));
}

/// The app in egui_kittest, driven through its keyboard input.
fn harness() -> Harness<'static, ViewerApp> {
    let mut harness = Harness::builder()
        .with_size(egui::vec2(SIZE[0] as f32, SIZE[1] as f32))
        .wgpu()
        .build_eframe(|cc| ViewerApp::from_eframe(cc, assets_config()));
    // The build runs in the background while the UI stays live; wait for it.
    common::wait_for_build(&mut harness);
    harness
}

#[test]
fn number_key_requests_the_listed_behaviour() {
    let mut harness = harness();
    assert!(harness.state().last_request.is_none());
    let behaviours = harness.state().behaviours().to_vec();
    assert!(behaviours.len() >= 2);
    harness.key_press(egui::Key::Num2);
    harness.step();
    let req = harness.state().last_request.clone().expect("key 2 made a request");
    assert_eq!(req.behaviour, behaviours[1]);
    // The panel says so too.
    harness.step();
    use egui_kittest::kittest::Queryable;
    assert!(harness.query_by_label_contains(&format!("{} requested at frame", behaviours[1])).is_some());
    // Key 1 asks for the first behaviour.
    harness.key_press(egui::Key::Num1);
    harness.step();
    assert_eq!(harness.state().last_request.as_ref().unwrap().behaviour, behaviours[0]);
}

#[test]
fn space_pauses_period_steps_and_m_shows_both_methods() {
    let mut harness = harness();
    harness.key_press(egui::Key::Space);
    harness.step();
    assert!(harness.state().state.paused);
    let frame = harness.state().world.as_ref().unwrap().sim.step_count();
    for _ in 0..5 {
        harness.step();
    }
    assert_eq!(harness.state().world.as_ref().unwrap().sim.step_count(), frame, "paused");
    harness.key_press(egui::Key::Period);
    harness.step();
    assert_eq!(harness.state().world.as_ref().unwrap().sim.step_count(), frame + 1, "one step");
    harness.key_press(egui::Key::Comma);
    harness.step();
    assert_eq!(harness.state().world.as_ref().unwrap().sim.step_count(), frame, "one step back");

    // BPMG alone: one figure. M: side by side, two figures with a gap between them.
    assert_eq!(harness.state().state.mode, ViewMode::Bpmg);
    let single = figure_columns(&mut harness);
    assert_eq!(single, 1, "one figure in BPMG mode");
    harness.key_press(egui::Key::M);
    harness.step();
    assert_eq!(harness.state().state.mode, ViewMode::SideBySide);
    let both = figure_columns(&mut harness);
    assert_eq!(both, 2, "two figures side by side");
    // M: motion matching alone, then SMG | BPMG | MM, then back to SMG.
    harness.key_press(egui::Key::M);
    harness.step();
    assert_eq!(harness.state().state.mode, ViewMode::Mm);
    assert_eq!(figure_columns(&mut harness), 1, "one figure in MM mode");
    harness.key_press(egui::Key::M);
    harness.step();
    assert_eq!(harness.state().state.mode, ViewMode::ThreeWay);
    assert_eq!(figure_columns(&mut harness), 3, "three figures side by side");
    harness.key_press(egui::Key::M);
    harness.step();
    assert_eq!(harness.state().state.mode, ViewMode::Smg);
}

/// Renders and counts the trunks (green column ranges) in the view: one per figure.
fn figure_columns(harness: &mut Harness<'static, ViewerApp>) -> usize {
    harness.step();
    let image = harness.render().expect("render");
    let view = crop(&image, harness.state().last_view_rect.expect("view laid out"));
    if let Some(dir) = std::env::var_os("BPMG_VIEWER_TEST_IMAGES") {
        let n = std::fs::read_dir(&dir).map(|d| d.count()).unwrap_or(0);
        image
            .save(std::path::Path::new(&dir).join(format!("figure_columns_{n}.png")))
            .expect("write test image");
    }
    let mut columns = vec![0usize; view.width() as usize];
    for (x, _, p) in view.enumerate_pixels() {
        if class(p) == Some(1) {
            columns[x as usize] += 1;
        }
    }
    // Runs of columns with trunk colour, merging gaps narrower than 12 pixels.
    let mut runs = 0;
    let mut gap = usize::MAX;
    for &c in &columns {
        if c >= 3 {
            if gap > 12 {
                runs += 1;
            }
            gap = 0;
        } else {
            gap = gap.saturating_add(1);
        }
    }
    runs
}

/// A fresh folder under the system temp dir, removed when the test passes.
fn temp_folder(name: &str) -> bpmg_testing::ScratchDir {
    bpmg_testing::ScratchDir::new(&format!("viewer-{name}"))
}

fn loaded_app(dir: std::path::PathBuf) -> ViewerApp {
    let mut app = ViewerApp::new(Config { data_dir: Some(dir), ..Config::default() }, None);
    app.use_external_clock();
    app.wait_for_build();
    app
}

#[test]
fn bad_file_is_reported_with_its_name() {
    let dir = temp_folder("bad-file");
    std::fs::write(dir.join("broken.bvh"), "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 zero 0\n").unwrap();
    let app = loaded_app(dir.to_path_buf());
    assert!(app.world.is_none());
    assert!(app.errors.iter().any(|e| e.contains("broken.bvh")), "{:?}", app.errors);
}

#[test]
fn skeleton_without_body_parts_warns_and_still_plays() {
    // Joint names the segmentation cannot place: a warning naming the file, then whole-body
    // graphs for both characters.
    let dir = temp_folder("no-parts");
    let mut bvh = String::from(
        "HIERARCHY\nROOT Bone0\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n  JOINT Bone1\n  {\n    OFFSET 0 -10 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 -10 0\n    }\n  }\n}\nMOTION\nFrames: 240\nFrame Time: 0.0166667\n",
    );
    for f in 0..240 {
        let a = (f as f32 * 0.1).sin() * 20.0;
        bvh.push_str(&format!("0 20 {:.3} 0 {a:.3} 0 0 {a:.3} 0\n", f as f32 * 0.5));
    }
    std::fs::write(dir.join("swing.bvh"), bvh).unwrap();
    let mut app = loaded_app(dir.to_path_buf());
    assert!(app.world.is_some(), "{:?}", app.errors);
    assert!(
        app.errors.iter().any(|e| e.contains("swing.bvh") && e.contains("cannot be split into body parts")),
        "{:?}",
        app.errors
    );
    app.run_until(1.0);
    assert_eq!(app.world.as_ref().unwrap().sim.step_count(), 60);
}

#[test]
fn threshold_change_rebuilds_in_the_background() {
    let mut harness = harness();
    let before = harness.state().world.as_ref().unwrap().threshold;
    harness.state_mut().state.threshold = 0.4;
    harness.state_mut().rebuild();
    assert!(harness.state().job.is_some(), "the rebuild runs as a job");
    // The UI keeps running frames while the job works, and shows its progress.
    let mut frames = 0;
    while harness.state().job.is_some() && frames < 3000 {
        harness.step();
        frames += 1;
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let world = harness.state().world.as_ref().unwrap();
    assert!((world.threshold - 0.4).abs() < 1e-6, "rebuilt at 0.4, was {before}");
    assert!(harness.state().errors.is_empty(), "{:?}", harness.state().errors);
}

#[test]
fn three_way_mode_shows_motion_matching_beside_both_graphs() {
    let config = Config {
        script: bpmg_viewer::app::parse_script("run@1").unwrap(),
        mode: bpmg_viewer::state::ViewMode::ThreeWay,
        ..assets_config()
    };
    let (mut offscreen, mut app) = offscreen_app(config);
    app.run_until(1.2);
    assert_eq!(app.shown().len(), 3, "SMG | BPMG | MM");
    let req = app.last_request.clone().expect("the script fired");
    let mm = req.outcomes.iter().find(|(m, _)| *m == bpmg_viewer::sim::Method::Mm).map(|(_, o)| o.clone());
    let mm = mm.expect("motion matching received the request");
    assert!(mm.refused.is_none(), "MM refused: {:?}", mm.refused);
    // Its search runs at once on the request.
    assert_eq!(mm.response_frames, Some(0));
    let v = view(&mut offscreen, &mut app);
    assert!(class_counts(&v).iter().all(|&n| n > 100), "{:?}", class_counts(&v));
    // M cycles through MM and the three-way view.
    use bpmg_viewer::state::ViewMode;
    assert_eq!(ViewMode::SideBySide.next(), ViewMode::Mm);
    assert_eq!(ViewMode::Mm.next(), ViewMode::ThreeWay);
    assert_eq!(ViewMode::ThreeWay.next(), ViewMode::Smg);
}
