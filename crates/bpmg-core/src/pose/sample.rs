//! Sampling a part's clip at a continuous frame: the frame bracket is found once per part and
//! tick, then every joint of the part is interpolated from it.

use glam::Quat;
#[cfg(test)]
use glam::Vec3;

use crate::clip::Clip;

/// Where one part's cursor samples its clip this tick: the two frames around the cursor and the
/// weight between them (see `sample_rotation`), and the same for its crossfade source.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct PartSample {
    pub(crate) clip: u32,
    pub(crate) frames: Bracket,
    /// The crossfade source and the target's weight, when blending.
    pub(crate) fade: Option<(u32, Bracket, f32)>,
}

/// Two neighbouring frames (`f0`, `f1 = f0 + 1` or `f0` at the end) and the weight of `f1`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Bracket {
    pub(crate) f0: usize,
    pub(crate) f1: usize,
    pub(crate) t: f32,
}

impl Bracket {
    /// The bracket of a continuous frame position in a clip (clamped; NaN and infinities
    /// sample frame 0), exactly as `sample_rotation` computes it.
    #[inline]
    pub(crate) fn of(clip: &Clip, frame: f32) -> Self {
        let last = clip.frames() - 1;
        let f = if frame.is_finite() { frame.clamp(0.0, last as f32) } else { 0.0 };
        let f0 = f as usize;
        let f1 = (f0 + 1).min(last);
        Self { f0, f1, t: f - f0 as f32 }
    }

    /// The bracket's two frames of `clip`, for sampling its joints (normalised lerp; see
    /// `sample_rotation`): the frames are looked up once, not per joint.
    #[inline]
    pub(crate) fn frames<'c>(&self, clip: &'c Clip) -> Frames<'c> {
        Frames {
            r0: clip.rotations(self.f0),
            r1: clip.rotations(self.f1),
            t: self.t,
            same: self.f1 == self.f0,
        }
    }
}

/// The two frames of a [`Bracket`] in one clip (see [`Bracket::frames`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Frames<'c> {
    r0: &'c [Quat],
    r1: &'c [Quat],
    t: f32,
    same: bool,
}

impl Frames<'_> {
    /// Joint `joint`'s rotation at the bracket.
    #[inline]
    pub(crate) fn rotation(&self, joint: usize) -> Quat {
        let a = self.r0[joint];
        if self.same {
            return a;
        }
        a.lerp(self.r1[joint], self.t)
    }
}

/// The reference sampler that [`Bracket`] computes in two steps (per part, then per joint): a
/// joint's local rotation at a continuous frame (clamped), interpolated between the two
/// neighbouring frames (normalised lerp along the shorter arc: adjacent frames are close, so it
/// matches slerp to well under a thousandth of a radian and costs a third).
#[cfg(test)]
fn sample_rotation(clip: &Clip, frame: f32, joint: usize) -> Quat {
    let last = clip.frames() - 1;
    let f = if frame.is_finite() { frame.clamp(0.0, last as f32) } else { 0.0 };
    let f0 = f as usize;
    let f1 = (f0 + 1).min(last);
    let a = clip.rotations(f0)[joint];
    if f1 == f0 {
        return a;
    }
    a.lerp(clip.rotations(f1)[joint], f - f0 as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bracket_sampling_matches_the_reference_sampler() {
        let (frames, joints) = (7usize, 3usize);
        let rotations: Vec<Quat> = (0..frames * joints)
            .map(|k| Quat::from_euler(glam::EulerRot::YXZ, 0.3 * k as f32, 0.1 * k as f32, -0.2 * k as f32))
            .collect();
        let clip = Clip::new("c", "walk", 60.0, joints, vec![Vec3::ZERO; frames], rotations, vec![]).unwrap();
        let positions = [
            -3.0,
            -0.0,
            0.0,
            0.25,
            1.0,
            2.5,
            5.999,
            6.0,
            6.5,
            100.0,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        for frame in positions {
            let b = Bracket::of(&clip, frame);
            for j in 0..joints {
                // Bit for bit: poses must not change with how sampling is grouped.
                assert_eq!(
                    b.frames(&clip).rotation(j),
                    sample_rotation(&clip, frame, j),
                    "frame {frame} joint {j}"
                );
            }
        }
    }
}
