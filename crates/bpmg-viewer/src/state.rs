//! What the user chose: method view, playback, threshold, camera.

use crate::render::scene::OrbitCamera;

/// Which characters are shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewMode {
    /// One character on a standard motion graph.
    Smg,
    /// One character on body part motion graphs.
    Bpmg,
    /// An SMG and a BPMG character side by side, receiving the same requests.
    SideBySide,
    /// One character driven by motion matching.
    Mm,
    /// SMG, BPMG and motion matching side by side, receiving the same requests.
    ThreeWay,
}

impl ViewMode {
    /// The next mode (`M`): SMG → BPMG → side by side → MM → SMG | BPMG | MM → SMG.
    #[must_use]
    pub fn next(self) -> Self {
        match self {
            ViewMode::Smg => ViewMode::Bpmg,
            ViewMode::Bpmg => ViewMode::SideBySide,
            ViewMode::SideBySide => ViewMode::Mm,
            ViewMode::Mm => ViewMode::ThreeWay,
            ViewMode::ThreeWay => ViewMode::Smg,
        }
    }

    /// Label for the UI.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            ViewMode::Smg => "SMG",
            ViewMode::Bpmg => "BPMG",
            ViewMode::SideBySide => "SMG | BPMG side by side",
            ViewMode::Mm => "MM (motion matching)",
            ViewMode::ThreeWay => "SMG | BPMG | MM side by side",
        }
    }
}

/// How the camera looks at the characters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CameraView {
    /// A third-person orbit camera behind and above (the mouse orbits and zooms).
    #[default]
    Orbit,
    /// Straight down from above, framing a followed path (`--view top`).
    Top,
}

/// The slider's threshold (fraction of rest height) until the first build reports the one it
/// chose from the data, and the fallback when no threshold up to 1.0 connects every behaviour.
pub const DEFAULT_THRESHOLD: f32 = 0.25;

/// Playback speeds `+`/`-` step through.
pub const SPEEDS: [f32; 8] = [0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 4.0];

/// The user's choices.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewState {
    /// Shown characters.
    pub mode: ViewMode,
    /// Simulation paused (Space).
    pub paused: bool,
    /// Index into [`SPEEDS`].
    pub speed_index: usize,
    /// Candidate threshold of the graphs, fraction of rest height.
    pub threshold: f32,
    /// How the characters blend their jumps (`B` toggles).
    pub blend: bpmg_core::runtime::BlendMode,
    /// Whether planted feet lock (`F` toggles; on by default).
    pub foot_lock: bool,
    /// The camera.
    pub camera: OrbitCamera,
    /// Whether the camera follows the characters (`C` toggles; on by default).
    pub follow: bool,
    /// How the camera looks.
    pub view: CameraView,
    /// Whether the capsule figure is drawn over a skinned character (`K`; off by default).
    pub skeleton_overlay: bool,
}

impl Default for ViewState {
    fn default() -> Self {
        Self {
            mode: ViewMode::Bpmg,
            paused: false,
            speed_index: 4,
            threshold: DEFAULT_THRESHOLD,
            blend: bpmg_core::runtime::BlendMode::default(),
            foot_lock: true,
            camera: OrbitCamera::default(),
            follow: true,
            view: CameraView::Orbit,
            skeleton_overlay: false,
        }
    }
}

impl ViewState {
    /// Playback speed factor.
    #[must_use]
    pub fn speed(&self) -> f32 {
        SPEEDS[self.speed_index.min(SPEEDS.len() - 1)]
    }

    /// One speed step faster (`+`) or slower (`-`).
    pub fn change_speed(&mut self, faster: bool) {
        self.speed_index = if faster {
            (self.speed_index + 1).min(SPEEDS.len() - 1)
        } else {
            self.speed_index.saturating_sub(1)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode_cycles_and_speed_saturates() {
        let m = ViewMode::Smg;
        assert_eq!(m.next().next().next().next().next(), m);
        let mut s = ViewState::default();
        assert_eq!(s.speed(), 1.0);
        for _ in 0..20 {
            s.change_speed(true);
        }
        assert_eq!(s.speed(), 4.0);
        for _ in 0..20 {
            s.change_speed(false);
        }
        assert_eq!(s.speed(), 0.1);
    }
}
