//! Per-part cursors: where each part is, how fast it plays, and its place in the plan.

use super::blend::smoothstep;
use crate::pose::Ground;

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

/// A change of playback rate spread over `length` frames of time, so joint velocities do not
/// step. The rate follows `to + (from − to) g(u)`, `u` the fraction of the ramp done, with
///
/// ```text
/// g(u) = 1 − 18u² + 32u³ − 15u⁴      g(0) = 1, g(1) = 0, g'(0) = g'(1) = 0, ∫₀¹ g = 0
/// ```
///
/// The last property makes the ramp cost no time: once it is over, the cursor is exactly where
/// an instant change of rate at the ramp's start would have put it, so plans keep their timing
/// (the parts still arrive together), and during the ramp it is off by at most
/// `0.11 |from − to| length` frames. The rate dips (or peaks) past `to` by up to
/// `0.512 |from − to|`; it is kept at least a tenth of the smaller rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RateRamp {
    pub(crate) from: f32,
    /// Frames of time since the ramp started.
    pub(crate) elapsed: f32,
    /// Frames of time the ramp lasts (> 0).
    pub(crate) length: f32,
}

impl RateRamp {
    /// The slowest the cursor plays while ramping towards `to`: a tenth of the smaller rate.
    #[inline]
    fn floor(&self, to: f32) -> f32 {
        0.1 * self.from.min(to)
    }
}

/// The ramp shape `g` (see [`RateRamp`]).
#[inline]
fn ramp_shape(u: f32) -> f32 {
    let u2 = u * u;
    1.0 - 18.0 * u2 + 32.0 * u2 * u - 15.0 * u2 * u2
}

/// `G(u) = ∫₀ᵘ g`.
#[inline]
fn ramp_integral(u: f32) -> f32 {
    let u2 = u * u;
    u - 6.0 * u2 * u + 8.0 * u2 * u2 - 3.0 * u2 * u2 * u
}

/// One part's cursor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PartCursor {
    /// Clip being played (index into the graph set's clips).
    pub clip: u32,
    /// Continuous frame position in the clip.
    pub frame: f32,
    /// Playback rate the cursor plays at, or moves towards while a rate change ramps (1 outside
    /// transition paths; the plan's `l_p / l'_p` on a path).
    pub rate: f32,
    /// Place in the current plan.
    pub stage: Stage,
    pub(crate) fade: Option<Crossfade>,
    pub(crate) ramp: Option<RateRamp>,
}

impl PartCursor {
    pub(crate) fn new(clip: u32, frame: f32) -> Self {
        Self { clip, frame, rate: 1.0, stage: Stage::Idle, fade: None, ramp: None }
    }

    /// The playback rate at this instant (the ramp's, while one runs).
    #[inline]
    #[must_use]
    pub fn instant_rate(&self) -> f32 {
        match &self.ramp {
            None => self.rate,
            Some(r) => {
                let u = (r.elapsed / r.length).clamp(0.0, 1.0);
                (self.rate + (r.from - self.rate) * ramp_shape(u)).max(r.floor(self.rate))
            }
        }
    }

    /// Sets the playback rate to `rate`, ramping from the instantaneous rate over `ramp_frames`
    /// frames of time (0: at once).
    pub(crate) fn set_rate(&mut self, rate: f32, ramp_frames: f32) {
        let from = self.instant_rate();
        self.rate = rate;
        self.ramp = (ramp_frames > 0.0 && (from - rate).abs() > 1e-6).then_some(RateRamp {
            from,
            elapsed: 0.0,
            length: ramp_frames,
        });
    }

    /// Frames the cursor moves in the next `dt` frames of time.
    #[inline]
    pub(crate) fn frames_in(&self, dt: f32) -> f32 {
        match &self.ramp {
            None => dt * self.rate,
            Some(r) => {
                let in_ramp = (r.length - r.elapsed).clamp(0.0, dt);
                let (u0, u1) = (r.elapsed / r.length, (r.elapsed + in_ramp) / r.length);
                let shaped = (r.from - self.rate) * r.length * (ramp_integral(u1) - ramp_integral(u0));
                // The floor on the rate only matters for extreme rate pairs; keep moving forward.
                (dt * self.rate + shaped).max(r.floor(self.rate) * dt)
            }
        }
    }

    /// Frames of time the cursor needs to move `frames` frames (the inverse of
    /// [`frames_in`](Self::frames_in); bisection while ramping).
    pub(crate) fn time_for(&self, frames: f32) -> f32 {
        if frames <= 0.0 {
            return 0.0;
        }
        if self.ramp.is_none() || self.rate <= 0.0 {
            return frames / self.rate.max(1e-6);
        }
        // frames_in is increasing in dt; bracket, then bisect.
        let mut hi = frames / self.rate.max(1e-6);
        let mut guard = 0;
        while self.frames_in(hi) < frames && guard < 64 {
            hi *= 2.0;
            guard += 1;
        }
        let mut lo = 0.0;
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if self.frames_in(mid) < frames {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }

    /// Moves the rate ramp's clock on by `dt` frames of time.
    #[inline]
    pub(crate) fn advance_ramp(&mut self, dt: f32) {
        if let Some(r) = &mut self.ramp {
            r.elapsed += dt;
            if r.elapsed >= r.length {
                self.ramp = None;
            }
        }
    }

    /// The node the cursor is on (the frame it last passed).
    #[inline]
    #[must_use]
    pub fn node(&self) -> (usize, u32) {
        (self.clip as usize, self.frame.max(0.0) as u32) // truncation: the floor of a frame ≥ 0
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ramp_shape_is_flat_at_both_ends_and_costs_no_time() {
        assert!((ramp_shape(0.0) - 1.0).abs() < 1e-6 && ramp_shape(1.0).abs() < 1e-6);
        assert!(ramp_integral(1.0).abs() < 1e-6);
        let e = 1e-3;
        for u in [0.0f32, 0.3, 0.6, 0.9] {
            let d = (ramp_integral(u + e) - ramp_integral(u)) / e;
            assert!((d - ramp_shape(u + 0.5 * e)).abs() < 1e-3, "G' = g at {u}");
        }
        assert!(((ramp_shape(e) - 1.0) / e).abs() < 0.1 && (ramp_shape(1.0 - e) / e).abs() < 0.1);
    }

    #[test]
    fn a_ramped_rate_change_ends_where_an_instant_one_would() {
        for (from, to) in [(1.0f32, 0.5), (0.5, 1.0), (1.0, 0.8), (0.7, 1.3)] {
            let mut c = PartCursor::new(0, 0.0);
            c.rate = from;
            c.set_rate(to, 10.0);
            // Continuous: the rate starts where it was.
            assert!((c.instant_rate() - from).abs() < 1e-6);
            let (mut moved, mut last_rate) = (0.0, from);
            for _ in 0..25 {
                let f = c.frames_in(1.0);
                assert!(f > 0.0);
                moved += f;
                c.advance_ramp(1.0);
                // No step larger than the ramp's steepest slope allows (|g'| ≤ 3.94 per ramp).
                assert!((c.instant_rate() - last_rate).abs() < 0.4 * (from - to).abs() + 1e-6);
                last_rate = c.instant_rate();
            }
            assert!(c.ramp.is_none());
            assert!((moved - 25.0 * to).abs() < 1e-4, "{from}->{to}: moved {moved}");
            // The inverse.
            let mut d = PartCursor::new(0, 0.0);
            d.rate = from;
            d.set_rate(to, 10.0);
            for frames in [0.5f32, 3.0, 7.5, 14.0] {
                let t = d.time_for(frames);
                assert!((d.frames_in(t) - frames).abs() < 1e-4, "{from}->{to}: {frames}");
            }
        }
    }
}
