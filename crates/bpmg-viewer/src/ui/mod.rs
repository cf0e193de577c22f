//! The egui panels around the 3D view.

mod timeline;

use egui::{Color32, RichText};

use crate::app::ViewerApp;
use crate::figure;
use crate::sim::{PartActivity, STEP_S};

fn colour(c: [f32; 3]) -> Color32 {
    let e =
        |v: f32| (255.0 * if v <= 0.003_130_8 { v * 12.92 } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 }) as u8;
    Color32::from_rgb(e(c[0]), e(c[1]), e(c[2]))
}

/// Colour of a part's label (as its bones).
#[must_use]
pub fn part_colour32(part: &str) -> Color32 {
    colour(figure::part_colour(part))
}

/// Frames at the simulation rate as milliseconds.
fn ms(frames: u32) -> f32 {
    frames as f32 * STEP_S * 1000.0
}

/// Lays out every panel (the central 3D view is the app's).
pub fn panels(app: &mut ViewerApp, ui: &mut egui::Ui) {
    egui::Panel::top("bpmg top").show(ui, |ui| top_bar(app, ui));
    egui::Panel::right("bpmg side").resizable(false).exact_size(380.0).show(ui, |ui| {
        egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| side_panel(app, ui));
    });
    egui::Panel::bottom("bpmg timeline").resizable(false).exact_size(150.0).show(ui, |ui| {
        timeline::show(app, ui);
    });
}

fn top_bar(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new("bpmg viewer").strong());
        ui.separator();
        ui.label(format!("mode [M]: {}", app.state.mode.label()));
        ui.separator();
        let current = app.world.as_ref().and_then(|w| w.sim.actors().get(1)).map(|a| a.player.behaviour());
        for (k, name) in app.behaviours().to_vec().iter().enumerate().take(9) {
            let text = RichText::new(format!("[{}] {name}", k + 1));
            let text = if Some(k) == current { text.strong().color(Color32::WHITE) } else { text };
            if ui.button(text).clicked() {
                app.request(k);
            }
        }
        ui.separator();
        let play = if app.state.paused { "paused [Space]" } else { "playing [Space]" };
        ui.label(play);
        ui.label(format!("speed [+/-]: ×{}", app.state.speed()));
        ui.label("step [, .]  reset [R]");
        ui.separator();
        if let Some(w) = &app.world {
            ui.label(format!("t = {:.2} s (frame {})", w.sim.time_s(), w.sim.step_count()));
        }
        ui.label(format!("{:.0} FPS", app.fps.fps()));
    });
}

fn side_panel(app: &mut ViewerApp, ui: &mut egui::Ui) {
    if let Some(world) = &app.world {
        ui.add(
            egui::Label::new(format!(
                "data: {} ({} clips)",
                world.data.dir.display(),
                world.data.set.clips().len()
            ))
            .wrap(),
        );
    }
    if let Some(character) = &app.character {
        let map = &character.map;
        ui.add(
            egui::Label::new(format!(
                "character: {} ({} joints, {} follow the data; ×{:.3} its units)",
                character.name(),
                map.target().len(),
                map.target().len() - map.unmapped().len(),
                map.scale()
            ))
            .wrap(),
        );
        ui.label(
            RichText::new(format!(
                "skeleton over it [K]: {}",
                if app.state.skeleton_overlay { "on" } else { "off" }
            ))
            .weak(),
        );
    }
    steering_section(app, ui);
    ui.separator();
    parts_section(app, ui);
    ui.separator();
    last_request_section(app, ui);
    ui.separator();
    graphs_section(app, ui);
    errors_section(app, ui);
    ui.separator();
    ui.label(RichText::new("drag: orbit · scroll: zoom").weak());
}

/// The steering goal of every character, the gait it plays and how far its facing is from the
/// goal's heading.
fn steering_section(app: &ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Steering");
    ui.label(
        RichText::new(format!(
            "WASD / arrows steer · Shift fastest · Ctrl slowest · C follow ({})",
            if app.state.follow { "on" } else { "off" }
        ))
        .weak(),
    );
    let Some(world) = &app.world else { return };
    let (metres, _) = world.data.set.metres_per_unit_or_assumed();
    let behaviours = world.data.set.behaviours();
    egui::Grid::new("steering").striped(true).show(ui, |ui| {
        for h in ["method", "goal", "gait", "error"] {
            ui.label(RichText::new(h).strong());
        }
        ui.end_row();
        for actor in world.sim.actors() {
            let p = &actor.player;
            ui.label(p.method().label());
            match p.steer() {
                Some(goal) => {
                    let heading = goal.yaw().map_or("—".to_owned(), |y| format!("{:+.0}°", y.to_degrees()));
                    ui.label(format!("{heading} {:.1} m/s", goal.speed() * metres));
                    ui.label(behaviours.get(p.behaviour()).map_or("?", String::as_str));
                    let error = goal
                        .yaw()
                        .map(|y| bpmg_core::runtime::steer::wrap(y - p.facing()).to_degrees().abs());
                    ui.label(error.map_or("—".to_owned(), |e| format!("{e:.0}°")));
                }
                None => {
                    ui.label(RichText::new("not steering").weak());
                    ui.label(behaviours.get(p.behaviour()).map_or("?", String::as_str));
                    ui.label("");
                }
            }
            ui.end_row();
        }
    });
}

/// What every part of every character plays: behaviour, clip and frame, and whether it waits
/// or is in a transition.
fn parts_section(app: &ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Parts");
    if let Some(world) = &app.world {
        let behaviours = world.data.set.behaviours();
        for actor in world.sim.actors() {
            ui.label(RichText::new(actor.player.method().label()).strong());
            for part in actor.player.parts() {
                let activity = match part.activity {
                    PartActivity::Playing => "playing".to_owned(),
                    PartActivity::Waiting { frames_left } => format!("waits {frames_left} f"),
                    PartActivity::Transition { frames_left, blending } => {
                        format!("{} {frames_left} f", if blending { "blends," } else { "in transition," })
                    }
                };
                ui.horizontal_wrapped(|ui| {
                    ui.label(RichText::new(&part.name).color(part_colour32(&part.name)));
                    ui.label(
                        RichText::new(behaviours.get(part.behaviour).map_or("?", String::as_str)).strong(),
                    );
                    ui.label(
                        RichText::new(format!(
                            "{} @ {:.0}/{} · {activity}",
                            part.clip, part.frame, part.clip_frames
                        ))
                        .weak(),
                    );
                });
            }
        }
    }
}

/// The outcome of the last request for each method: response and transition time, or why it
/// was refused.
fn last_request_section(app: &ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Last request");
    match &app.last_request {
        None => {
            ui.label("none yet: press a number key");
        }
        Some(req) => {
            ui.label(format!("{} requested at frame {}", req.behaviour, req.step));
            egui::Grid::new("outcomes").striped(true).show(ui, |ui| {
                ui.label("method");
                ui.label("response");
                ui.label("transition");
                ui.end_row();
                for (method, o) in &req.outcomes {
                    ui.label(method.label());
                    match (&o.refused, o.response_frames, o.transition_frames) {
                        (Some(_), _, _) => {
                            ui.label(RichText::new("refused").color(Color32::LIGHT_RED));
                            ui.label("");
                        }
                        (None, r, t) => {
                            let f = |v: Option<u32>| {
                                v.map_or("–".into(), |v| format!("{v} f = {:.0} ms", ms(v)))
                            };
                            ui.label(f(r));
                            ui.label(f(t));
                        }
                    }
                    ui.end_row();
                }
            });
            for (method, o) in &req.outcomes {
                if let Some(why) = &o.refused {
                    ui.add(
                        egui::Label::new(
                            RichText::new(format!("{}: {why}", method.label())).color(Color32::LIGHT_RED),
                        )
                        .wrap(),
                    );
                }
            }
        }
    }
}

/// The blend mode and the threshold slider (which rebuilds the graphs), with the build's
/// progress.
fn graphs_section(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.heading("Blending");
    let mut inertialize = app.state.blend == bpmg_core::runtime::BlendMode::Inertialize;
    if ui
        .checkbox(&mut inertialize, "inertialize (B)")
        .on_hover_text("on: jumps decay with a spring (default); off: the paper's crossfade")
        .changed()
    {
        app.toggle_blend();
    }
    let mut foot_lock = app.state.foot_lock;
    if ui
        .checkbox(&mut foot_lock, "foot locking (F)")
        .on_hover_text(
            "on: planted feet stay put, held by two-bone IK (default); off: the legs play as animated",
        )
        .changed()
    {
        app.toggle_foot_lock();
    }
    ui.separator();
    ui.heading("Graphs");
    let mut threshold = app.state.threshold;
    // The top comes from the data (its distance bound); 0.5 until the first build reports it.
    let top = app.world.as_ref().map_or(0.5, |w| w.threshold_max);
    let slider = ui.add(egui::Slider::new(&mut threshold, 0.01..=top).text("threshold (× rest height)"));
    app.state.threshold = threshold;
    if slider.drag_stopped() || (slider.changed() && !slider.dragged()) {
        app.rebuild();
    }
    if let Some(job) = &app.job {
        let (fraction, stage) = job.progress.get();
        ui.horizontal(|ui| {
            ui.spinner();
            match job.threshold {
                Some(t) => ui.label(format!("building at {t:.3}: {stage}")),
                None => ui.label(format!("building: {stage}")),
            };
        });
        ui.add(egui::ProgressBar::new(fraction).show_percentage());
    } else if let Some(world) = &app.world {
        ui.label(format!("built at threshold {:.3}", world.threshold));
    }
}

/// Errors and warnings, with a button that clears them.
fn errors_section(app: &mut ViewerApp, ui: &mut egui::Ui) {
    if !app.errors.is_empty() {
        ui.separator();
        ui.heading(RichText::new("Errors and warnings").color(Color32::LIGHT_RED));
        for e in &app.errors {
            ui.add(egui::Label::new(RichText::new(e).color(Color32::LIGHT_RED)).wrap());
        }
        if ui.button("clear").clicked() {
            app.errors.clear();
        }
    }
}
