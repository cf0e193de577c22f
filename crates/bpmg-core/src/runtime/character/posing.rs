//! The character's pose each tick: every part sampled from its cursor (crossfaded, or with
//! its inertial offset), the seams, then the shared steps (local to model, foot locks).

use super::*;

impl Character {
    /// Samples every joint from its part's cursor, crossfades, and runs forward kinematics.
    /// The frame brackets and crossfade weight are found once per part, then each part's own
    /// joints are sampled; the arithmetic per joint is that of `sample_rotation` and
    /// [`slerp_short`], so poses do not depend on how the work is grouped.
    pub(super) fn update_pose(&mut self) {
        self.sample_parts();
        if self.seams_on() {
            let clips = self.motion.clips();
            let seams = Seams { local: self.local_seams, samples: &self.samples };
            pose_seams(&self.shared, clips, &seams, &self.inertia, &mut self.pose.local_rotations);
        }
        let root = self.motion.skeleton().root();
        self.pose.local_translations[root] = self.root_translation();
        let body = Body {
            skeleton: self.motion.skeleton(),
            parents: &self.shared.parents,
            legs: self.shared.feet.as_ref(),
            foot_lock: self.config.foot_lock,
            ground: self.ground,
        };
        body.pose(&mut self.locks, &self.cursors, &mut self.pose);
    }

    /// Every joint's local rotation from its part's cursor (crossfaded or with its offset),
    /// and its sample before offsets in `sampled`.
    pub(super) fn sample_parts(&mut self) {
        let motion = &*self.motion;
        let clips = motion.clips();
        let root = motion.skeleton().root();
        let shared = &*self.shared;
        for (s, cur) in self.samples.iter_mut().zip(&self.cursors) {
            let clip = &clips[cur.clip as usize];
            *s = PartSample {
                clip: cur.clip,
                frames: Bracket::of(clip, cur.frame),
                fade: cur
                    .fade
                    .as_ref()
                    .map(|f| (f.src_clip, Bracket::of(&clips[f.src_clip as usize], f.src_frame), f.weight())),
            };
        }
        for (p, (s, joints)) in self.samples.iter().zip(&shared.part_joints).enumerate() {
            let frames = s.frames.frames(&clips[s.clip as usize]);
            match (s.fade, self.inertia.part_decay(p)) {
                (None, decay) => {
                    let offset = decay.map(|d| (d, &self.inertia.rot_x0[..], &self.inertia.rot_v0[..]));
                    let out = &mut self.pose.local_rotations;
                    sample_joints(&frames, joints.iter().map(|&j| j as usize), offset, out);
                }
                (Some((src_clip, src, w)), _) => {
                    let src = src.frames(&clips[src_clip as usize]);
                    for &j in joints {
                        let j = j as usize;
                        let q = frames.rotation(j);
                        let mut qs = src.rotation(j);
                        if j == root
                            && let Some(f) = &self.cursors[shared.root_part].fade
                        {
                            qs = Quat::from_rotation_y(f.src_ground.yaw - self.ground.yaw) * qs;
                        }
                        self.pose.local_rotations[j] = slerp_short(qs, q, w);
                    }
                }
            }
        }
    }

    /// The motion root's translation now (clip space of the root's part): sampled, crossfaded
    /// from the continuing source, plus the inertialization offset.
    #[inline]
    pub(super) fn root_translation(&self) -> Vec3 {
        let clips = self.motion.clips();
        let root_part = self.shared.root_part;
        let cur = &self.cursors[root_part];
        let mut pos = clips[cur.clip as usize].sample_root_translation(cur.frame);
        if let Some(f) = &cur.fade {
            let rel = self.ground.inverse().then(&f.src_ground);
            let src = clips[f.src_clip as usize].sample_root_translation(f.src_frame);
            pos = rel.apply(src).lerp(pos, f.weight());
        }
        pos + self.inertia.translation(root_part).0
    }
}

/// What [`pose_seams`] reads of the character besides its tables: which seams a layer composes
/// locally, and each part's sample this tick.
struct Seams<'a> {
    local: u64,
    samples: &'a [PartSample],
}

/// Whether seam `k` composes its local rotation (bit `k` of a layer's mask; seams past 64 never).
#[inline]
pub(super) fn is_local_seam(mask: u64, k: usize) -> bool {
    k < 64 && mask >> k & 1 == 1
}

/// Gives every seam joint its ground-relative rotation (see [`super::seam`]), after the per-part
/// sampling has written every joint's local rotation. The samples the seams need (the seam's
/// chain in its own clip) are taken again here rather than kept per joint by the sampling: a
/// handful of joints for the seams that are not plain, instead of a buffer per character that a
/// crowd's ticks stream through memory (removing it made the 10,000-character tick 6 % faster).
fn pose_seams(
    shared: &Shared,
    clips: &[crate::clip::Clip],
    seams: &Seams<'_>,
    inertia: &Inertia,
    local_rotations: &mut [Quat],
) {
    let samples = seams.samples;
    // Bit `i`: seam `i` was rewritten (its local rotation is no longer its clip's).
    let mut rewritten = 0u64;
    // The last seam rewritten: its index, its part's sample and its rotations above the seam
    // (sampled, shown).
    let mut last: Option<(u32, PartSample, Quat, Quat)> = None;
    for (i, seam) in shared.seams.iter().enumerate() {
        if is_local_seam(seams.local, i) {
            continue; // a layered part composed under the part above (see `layer`)
        }
        let (p, j) = (seam.part as usize, seam.joint as usize);
        let s = &samples[p];
        // Where the seam's part and the parts above play the same frames without offsets, and
        // no seam above was rewritten, what they show is the seam's own chain: nothing to do.
        // (An offset of the seam's own part lives in its ground-relative space, so it counts.)
        let plain = |q: &u32| samples[*q as usize] == *s && !inertia.part_active(*q as usize);
        if !inertia.part_active(p)
            && seam.chain_parts.iter().all(plain)
            && seam.chain_seams.iter().all(|&k| k < 64 && rewritten >> k & 1 == 0)
        {
            continue;
        }
        let frames = s.frames.frames(&clips[s.clip as usize]);
        let sample_above = || seam.sampled_above(&frames);
        // Earlier seams are already final, so `shown_above` sees what the pose shows. A twin
        // (the other shoulder) reuses both rotations above it: no seam between the two lies on
        // their chain, and where the parts play the same frames the chain samples alike.
        let (above, shown) = match last {
            Some((k, ks, above, shown)) if seam.twin == Some(k) => {
                (if ks == *s { above } else { sample_above() }, shown)
            }
            _ => (sample_above(), seam.shown_above(local_rotations)),
        };
        let mut r = above * frames.rotation(j);
        if let Some(d) = inertia.part_decay(p) {
            r = exp_rotation(d.offset(inertia.rot_x0[j], inertia.rot_v0[j])) * r;
        }
        local_rotations[j] = shown.conjugate() * r;
        last = Some((i as u32, *s, above, shown));
        if i < 64 {
            rewritten |= 1 << i;
        }
    }
}
