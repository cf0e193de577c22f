//! Per-part cursors: where each part is, how fast it plays, and its place in the plan.

use super::blend::{Ground, smoothstep};

/// A cursor's place in the current plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// No plan: playing the current clip at rate 1.
    Idle,
    /// Playing the start clip at rate 1 until the plan's origin frame `i_p`.
    Waiting,
    /// On the transition path at the plan's rate; `step` transitions of the path are done.
    OnPath {
        /// Transitions already taken.
        step: u16,
    },
    /// Staying in its own clip (already in the target), time-scaled until the sync frame.
    Staying,
    /// In the target clip at rate 1, waiting for the other parts to reach the sync frame.
    InTarget,
}

/// The crossfade after a jump: the source clip keeps playing from the frame after the jump and
/// fades out over `length` frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Crossfade {
    pub(crate) src_clip: u32,
    pub(crate) src_frame: f32,
    /// Ground alignment the source was played with (root part only).
    pub(crate) src_ground: Ground,
    /// Frames played since the jump.
    pub(crate) elapsed: f32,
    /// Blend window in frames (≥ 1).
    pub(crate) length: f32,
    /// Weight of the target when this crossfade started (non-zero when a jump interrupts an
    /// earlier crossfade: the weight continues from there instead of restarting).
    pub(crate) start_weight: f32,
}

impl Crossfade {
    /// The target's weight now, in `[0, 1]`.
    #[inline]
    pub(crate) fn weight(&self) -> f32 {
        let w0 = self.start_weight;
        w0 + (1.0 - w0) * smoothstep(self.elapsed / self.length)
    }
}

/// One part's cursor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PartCursor {
    /// Clip being played (index into the graph set's clips).
    pub clip: u32,
    /// Continuous frame position in the clip.
    pub frame: f32,
    /// Playback rate (1 outside transition paths; the plan's `l_p / l'_p` on a path).
    pub rate: f32,
    /// Place in the current plan.
    pub stage: Stage,
    pub(crate) fade: Option<Crossfade>,
}

impl PartCursor {
    pub(crate) fn new(clip: u32, frame: f32) -> Self {
        Self { clip, frame, rate: 1.0, stage: Stage::Idle, fade: None }
    }

    /// The node the cursor is on (the frame it last passed).
    #[inline]
    #[must_use]
    pub fn node(&self) -> (usize, u32) {
        (self.clip as usize, self.frame.max(0.0).floor() as u32)
    }

    /// Whether the part is crossfading out of a jump.
    #[inline]
    #[must_use]
    pub fn blending(&self) -> bool {
        self.fade.is_some()
    }

    /// Moves the crossfade on by `frames` target frames.
    #[inline]
    pub(crate) fn advance_fade(&mut self, frames: f32) {
        if let Some(f) = &mut self.fade {
            f.elapsed += frames;
            f.src_frame += frames;
            if f.elapsed >= f.length {
                self.fade = None;
            }
        }
    }
}
