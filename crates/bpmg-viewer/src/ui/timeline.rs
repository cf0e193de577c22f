//! Per-part timelines of the last request: wait, transition path, blend windows, target, and
//! the synchronisation frame, with a cursor at the current frame.

use egui::{Color32, Pos2, Rect, Stroke, StrokeKind, Vec2};

use crate::app::ViewerApp;
use crate::sim::{PartTimeline, PartView, SegmentKind};

fn kind_colour(kind: SegmentKind) -> Color32 {
    match kind {
        SegmentKind::Wait => Color32::from_rgb(90, 90, 100),
        SegmentKind::Path => Color32::from_rgb(200, 140, 40),
        SegmentKind::Blend => Color32::from_rgb(220, 90, 200),
        SegmentKind::Target => Color32::from_rgb(60, 160, 90),
    }
}

/// Draws the timelines of the shown characters.
pub fn show(app: &ViewerApp, ui: &mut egui::Ui) {
    legend(ui);
    let (Some(world), Some(req)) = (&app.world, &app.last_request) else {
        ui.label("no request yet");
        return;
    };
    let now = world.sim.step_count().saturating_sub(req.step) as f32;
    let rows: Vec<(String, PartView)> = app
        .shown()
        .into_iter()
        .filter_map(|(i, _)| world.sim.actors().get(i))
        .flat_map(|a| a.player.parts().into_iter().map(move |p| (a.player.method().label().to_owned(), p)))
        .collect();
    let span = rows
        .iter()
        .filter_map(|(_, p)| p.timeline.as_ref())
        .flat_map(|t| t.segments.iter().map(|s| s.end).chain(t.sync_frame))
        .max()
        .unwrap_or(60)
        .max(now as u32 + 1)
        .max(30) as f32;
    egui::ScrollArea::vertical().show(ui, |ui| {
        for (method, part) in rows {
            ui.horizontal(|ui| row(ui, &method, &part, span, now));
        }
    });
}

/// The heading and the colour of each kind of segment.
fn legend(ui: &mut egui::Ui) {
    ui.horizontal(|ui| {
        ui.strong("Timeline of the last request");
        for (kind, name) in [
            (SegmentKind::Wait, "wait"),
            (SegmentKind::Path, "transition path"),
            (SegmentKind::Blend, "blend window"),
            (SegmentKind::Target, "target clip"),
        ] {
            ui.label(egui::RichText::new(format!("[{name}]")).color(kind_colour(kind)));
        }
        ui.label(egui::RichText::new("| sync frame").color(Color32::WHITE));
    });
}

/// One part's row: its name, then its timeline over `span` frames with the cursor at `now`.
fn row(ui: &mut egui::Ui, method: &str, part: &PartView, span: f32, now: f32) {
    ui.add_sized(
        Vec2::new(150.0, 16.0),
        egui::Label::new(
            egui::RichText::new(format!("{method} {}", part.name)).color(super::part_colour32(&part.name)),
        ),
    );
    let width = ui.available_width().max(50.0);
    let (rect, response) = ui.allocate_exact_size(Vec2::new(width, 16.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_gray(28));
    let x = |f: f32| rect.left() + rect.width() * (f / span).clamp(0.0, 1.0);
    if let Some(t) = &part.timeline {
        segments(&painter, rect, t, &x);
        let hover: Vec<String> = t
            .segments
            .iter()
            .map(|s| format!("{:?} {} frames {}–{}", s.kind, s.clip, s.start, s.end))
            .chain(t.sync_frame.map(|f| format!("sync at frame {f}")))
            .collect();
        response.on_hover_text(hover.join("\n"));
    }
    let nx = x(now);
    painter.line_segment(
        [Pos2::new(nx, rect.top()), Pos2::new(nx, rect.bottom())],
        Stroke::new(1.5, Color32::from_rgb(80, 200, 255)),
    );
    painter.rect_stroke(rect, 2.0, Stroke::new(1.0, Color32::from_gray(60)), StrokeKind::Inside);
}

/// The segments of a timeline in `rect` (`x` maps a frame to a position), clip names where
/// they fit, and the sync frame.
fn segments(painter: &egui::Painter, rect: Rect, t: &PartTimeline, x: &dyn Fn(f32) -> f32) {
    for s in &t.segments {
        let r = Rect::from_min_max(
            Pos2::new(x(s.start as f32), rect.top() + 2.0),
            Pos2::new(x(s.end as f32).max(x(s.start as f32) + 1.0), rect.bottom() - 2.0),
        );
        painter.rect_filled(r, 1.0, kind_colour(s.kind));
    }
    // Clip names where they fit: on waits and target runs (blend windows sit on top of the path
    // and are too short to label).
    for s in t.segments.iter().filter(|s| matches!(s.kind, SegmentKind::Wait | SegmentKind::Target)) {
        let (x0, x1) = (x(s.start as f32), x(s.end as f32));
        if x1 - x0 > 8.0 * s.clip.len() as f32 {
            painter.text(
                Pos2::new(x0 + 3.0, rect.center().y),
                egui::Align2::LEFT_CENTER,
                &s.clip,
                egui::FontId::proportional(11.0),
                Color32::from_gray(235),
            );
        }
    }
    if let Some(sync) = t.sync_frame {
        let sx = x(sync as f32);
        painter.line_segment(
            [Pos2::new(sx, rect.top()), Pos2::new(sx, rect.bottom())],
            Stroke::new(2.0, Color32::WHITE),
        );
    }
}
