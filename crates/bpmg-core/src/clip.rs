//! Behaviour-labelled clips: per-frame root translation and local joint rotations, sampling with
//! interpolation, and resampling to another frame rate.

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::error::ClipError;
use crate::skeleton::Skeleton;

/// The translation of one joint other than the motion root, for files that animate it (BVH
/// position channels on every joint). Joints without a track use their rest offset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TranslationTrack {
    /// The animated joint.
    pub joint: usize,
    /// One local translation per frame.
    pub values: Vec<Vec3>,
}

/// A clip of motion on a known skeleton.
///
/// Frame `f`'s rotations are `rotations[f * joint_count .. (f + 1) * joint_count]`, frame-major
/// and contiguous so that a frame is one slice. Rotations are unit quaternions; the motion
/// root's local translation is `root_translation[f]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clip {
    /// Name, usually the file stem (`walk`), or `stem#animation` for glTF.
    pub name: String,
    /// Behaviour label (`walk`, `run`, …), from the file stem or the folder's manifest.
    pub behaviour: String,
    fps: f32,
    joint_count: usize,
    frames: usize,
    root_translation: Vec<Vec3>,
    rotations: Vec<Quat>,
    translation_tracks: Vec<TranslationTrack>,
}

impl Clip {
    /// Builds a clip and checks its shape and values. Rotations are normalised.
    pub fn new(
        name: impl Into<String>,
        behaviour: impl Into<String>,
        fps: f32,
        joint_count: usize,
        root_translation: Vec<Vec3>,
        mut rotations: Vec<Quat>,
        translation_tracks: Vec<TranslationTrack>,
    ) -> Result<Self, ClipError> {
        let name = name.into();
        if !(fps.is_finite() && fps > 0.0) {
            return Err(ClipError::BadFps { clip: name, fps });
        }
        let frames = root_translation.len();
        if frames == 0 {
            return Err(ClipError::NoFrames { clip: name });
        }
        if joint_count == 0 || rotations.len() != frames * joint_count {
            return Err(ClipError::Shape {
                clip: name,
                what: format!("{} rotations for {frames} frames of {joint_count} joints", rotations.len()),
            });
        }
        for track in &translation_tracks {
            if track.values.len() != frames || track.joint >= joint_count {
                return Err(ClipError::Shape {
                    clip: name,
                    what: format!("translation track of joint {} does not fit the clip", track.joint),
                });
            }
            if let Some(frame) = track.values.iter().position(|v| !v.is_finite()) {
                return Err(ClipError::NonFinite {
                    clip: name,
                    frame,
                    what: format!("translation of joint {}", track.joint),
                });
            }
        }
        if let Some(frame) = root_translation.iter().position(|v| !v.is_finite()) {
            return Err(ClipError::NonFinite { clip: name, frame, what: "root translation".into() });
        }
        for (k, q) in rotations.iter_mut().enumerate() {
            let len = q.length();
            if !(len.is_finite() && len > 1e-12) {
                let (frame, joint) = (k / joint_count, k % joint_count);
                return Err(ClipError::NonFinite {
                    clip: name,
                    frame,
                    what: format!("rotation of joint {joint}"),
                });
            }
            *q /= len;
        }
        Ok(Self {
            name,
            behaviour: behaviour.into(),
            fps,
            joint_count,
            frames,
            root_translation,
            rotations,
            translation_tracks,
        })
    }

    /// Frames per second.
    #[inline]
    #[must_use]
    pub fn fps(&self) -> f32 {
        self.fps
    }

    /// Number of frames (at least 1).
    #[inline]
    #[must_use]
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Joints per frame.
    #[inline]
    #[must_use]
    pub fn joint_count(&self) -> usize {
        self.joint_count
    }

    /// Duration as a file states it: frames × frame time, in seconds.
    #[inline]
    #[must_use]
    pub fn duration_s(&self) -> f32 {
        self.frames as f32 / self.fps
    }

    /// The local rotations of frame `frame`.
    ///
    /// # Panics
    /// If `frame >= self.frames()`.
    #[inline]
    #[must_use]
    pub fn rotations(&self, frame: usize) -> &[Quat] {
        &self.rotations[frame * self.joint_count..(frame + 1) * self.joint_count]
    }

    /// All rotations, frame-major.
    #[inline]
    #[must_use]
    pub fn all_rotations(&self) -> &[Quat] {
        &self.rotations
    }

    /// The motion root's local translation at `frame`.
    ///
    /// # Panics
    /// If `frame >= self.frames()`.
    #[inline]
    #[must_use]
    pub fn root_translation(&self, frame: usize) -> Vec3 {
        self.root_translation[frame]
    }

    /// The motion root's local translation for every frame.
    #[inline]
    #[must_use]
    pub fn root_translations(&self) -> &[Vec3] {
        &self.root_translation
    }

    /// Translation tracks of joints other than the motion root.
    #[inline]
    #[must_use]
    pub fn translation_tracks(&self) -> &[TranslationTrack] {
        &self.translation_tracks
    }

    /// Local translations of every joint at `frame`: rest offsets, the root translation for the
    /// motion root, and any translation track.
    ///
    /// # Panics
    /// If `out.len() != skeleton.len()` or the clip does not belong to `skeleton`.
    pub fn local_translations(&self, skeleton: &Skeleton, frame: usize, out: &mut [Vec3]) {
        assert_eq!(out.len(), skeleton.len());
        for (o, j) in out.iter_mut().zip(skeleton.joints()) {
            *o = j.offset;
        }
        out[skeleton.root()] = self.root_translation[frame];
        for track in &self.translation_tracks {
            out[track.joint] = track.values[frame];
        }
    }

    /// Samples the clip at a continuous frame position (clamped to the clip), interpolating
    /// rotations with slerp and translations linearly. Does not allocate.
    ///
    /// # Panics
    /// If the output lengths differ from `skeleton.len()`.
    pub fn sample(&self, skeleton: &Skeleton, frame: f32, rotations: &mut [Quat], translations: &mut [Vec3]) {
        assert_eq!(rotations.len(), self.joint_count);
        let (f0, f1, t) = self.bracket(frame);
        let (r0, r1) = (self.rotations(f0), self.rotations(f1));
        for ((out, a), b) in rotations.iter_mut().zip(r0).zip(r1) {
            *out = slerp_short(*a, *b, t);
        }
        self.local_translations(skeleton, f0, translations);
        if f1 != f0 {
            let root = skeleton.root();
            translations[root] = self.root_translation[f0].lerp(self.root_translation[f1], t);
            for track in &self.translation_tracks {
                translations[track.joint] = track.values[f0].lerp(track.values[f1], t);
            }
        }
    }

    /// The motion root's translation at a continuous frame position (clamped), interpolated.
    #[must_use]
    pub fn sample_root_translation(&self, frame: f32) -> Vec3 {
        let (f0, f1, t) = self.bracket(frame);
        self.root_translation[f0].lerp(self.root_translation[f1], t)
    }

    /// The motion root's rotation at a continuous frame position (clamped), interpolated.
    ///
    /// # Panics
    /// If `root` is not below [`joint_count`](Self::joint_count).
    #[must_use]
    pub fn sample_root_rotation(&self, root: usize, frame: f32) -> Quat {
        let (f0, f1, t) = self.bracket(frame);
        slerp_short(self.rotations(f0)[root], self.rotations(f1)[root], t)
    }

    #[inline]
    fn bracket(&self, frame: f32) -> (usize, usize, f32) {
        let last = (self.frames - 1) as f32;
        let f = if frame.is_nan() { 0.0 } else { frame.clamp(0.0, last) };
        let f0 = f as usize; // f ≥ 0: truncation is the floor (and needs no libm call)
        let f1 = (f0 + 1).min(self.frames - 1);
        (f0, f1, f - f0 as f32)
    }

    /// This clip at another frame rate, sampled with slerp. Keeps the first frame and every
    /// source instant up to the last whole target frame; 120 → 60 fps keeps every second frame
    /// exactly.
    ///
    /// Returns a copy when `target_fps` equals the clip's rate.
    ///
    /// # Panics
    /// If `target_fps` is not a positive finite number.
    #[must_use]
    pub fn resampled(&self, skeleton: &Skeleton, target_fps: f32) -> Clip {
        assert!(target_fps.is_finite() && target_fps > 0.0, "target fps must be positive");
        if (target_fps - self.fps).abs() < 1e-4 * self.fps {
            return self.clone();
        }
        let duration = (self.frames - 1) as f64 / f64::from(self.fps);
        let n = (duration * f64::from(target_fps) + 1e-6).floor() as usize + 1;
        let ratio = f64::from(self.fps) / f64::from(target_fps);
        let j = self.joint_count;
        let mut rotations = Vec::with_capacity(n * j);
        let mut root = Vec::with_capacity(n);
        let mut tracks: Vec<TranslationTrack> = self
            .translation_tracks
            .iter()
            .map(|t| TranslationTrack { joint: t.joint, values: Vec::with_capacity(n) })
            .collect();
        let mut rot = vec![Quat::IDENTITY; j];
        let mut tr = vec![Vec3::ZERO; skeleton.len()];
        for k in 0..n {
            let src = (k as f64 * ratio) as f32;
            self.sample(skeleton, src, &mut rot, &mut tr);
            rotations.extend_from_slice(&rot);
            root.push(tr[skeleton.root()]);
            for t in &mut tracks {
                t.values.push(tr[t.joint]);
            }
        }
        Clip {
            name: self.name.clone(),
            behaviour: self.behaviour.clone(),
            fps: target_fps,
            joint_count: j,
            frames: n,
            root_translation: root,
            rotations,
            translation_tracks: tracks,
        }
    }

    /// Multiplies the root translation (and every translation track) by `scale`: moves a clip
    /// recorded on a skeleton with other leg lengths onto the reference skeleton.
    pub fn scale_translations(&mut self, scale: f32) {
        for v in &mut self.root_translation {
            *v *= scale;
        }
        for t in &mut self.translation_tracks {
            for v in &mut t.values {
                *v *= scale;
            }
        }
    }

    /// Puts `transform` in front of the motion root's local transform in every frame: its
    /// rotation becomes `transform.rotation * rotation` and its translation
    /// `transform * translation`, so the whole body below the root moves by `transform` as seen
    /// from the root's parent. Used to turn a Z-up file into Y-up.
    ///
    /// # Panics
    /// If `root >= self.joint_count()`.
    pub fn transform_root_motion(&mut self, root: usize, transform: glam::Affine3A) {
        assert!(root < self.joint_count, "root out of range");
        let (_, rotation, _) = transform.to_scale_rotation_translation();
        for f in 0..self.frames {
            let q = &mut self.rotations[f * self.joint_count + root];
            *q = (rotation * *q).normalize();
            self.root_translation[f] = transform.transform_point3(self.root_translation[f]);
        }
    }

    /// A copy holding frames `range` only.
    ///
    /// # Panics
    /// If the range is empty or runs past the clip.
    #[must_use]
    pub fn slice(&self, range: std::ops::Range<usize>) -> Clip {
        assert!(range.start < range.end && range.end <= self.frames);
        let j = self.joint_count;
        Clip {
            name: self.name.clone(),
            behaviour: self.behaviour.clone(),
            fps: self.fps,
            joint_count: j,
            frames: range.len(),
            root_translation: self.root_translation[range.clone()].to_vec(),
            rotations: self.rotations[range.start * j..range.end * j].to_vec(),
            translation_tracks: self
                .translation_tracks
                .iter()
                .map(|t| TranslationTrack { joint: t.joint, values: t.values[range.clone()].to_vec() })
                .collect(),
        }
    }
}

/// Slerp along the shorter arc, normalised; exact at `t = 0` and `t = 1`.
#[inline]
#[must_use]
pub fn slerp_short(a: Quat, b: Quat, t: f32) -> Quat {
    if t <= 0.0 {
        return a;
    }
    if t >= 1.0 {
        return if a.dot(b) < 0.0 { -b } else { b };
    }
    let b = if a.dot(b) < 0.0 { -b } else { b };
    a.slerp(b, t).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Joint;

    fn skel() -> Skeleton {
        Skeleton::new(vec![Joint::new("r", None, Vec3::ZERO), Joint::new("a", Some(0), Vec3::Y)], 0).unwrap()
    }

    fn clip(frames: usize, fps: f32) -> Clip {
        let root = (0..frames).map(|f| Vec3::new(f as f32, 0.0, 0.0)).collect();
        let rot = (0..frames)
            .flat_map(|f| [Quat::from_rotation_y(f as f32 * 0.1), Quat::from_rotation_x(f as f32 * 0.05)])
            .collect();
        Clip::new("c", "walk", fps, 2, root, rot, vec![]).unwrap()
    }

    #[test]
    fn rejects_bad_shapes() {
        assert!(matches!(
            Clip::new("c", "w", 0.0, 1, vec![Vec3::ZERO], vec![Quat::IDENTITY], vec![]),
            Err(ClipError::BadFps { .. })
        ));
        assert!(matches!(
            Clip::new("c", "w", 30.0, 1, vec![], vec![], vec![]),
            Err(ClipError::NoFrames { .. })
        ));
        assert!(matches!(
            Clip::new("c", "w", 30.0, 2, vec![Vec3::ZERO], vec![Quat::IDENTITY], vec![]),
            Err(ClipError::Shape { .. })
        ));
        let e = Clip::new(
            "c",
            "w",
            30.0,
            1,
            vec![Vec3::ZERO, Vec3::ZERO],
            vec![Quat::IDENTITY, Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)],
            vec![],
        );
        assert!(matches!(e, Err(ClipError::NonFinite { frame: 1, .. })), "{e:?}");
    }

    #[test]
    fn resample_halves_exactly() {
        let s = skel();
        let c = clip(9, 120.0);
        let r = c.resampled(&s, 60.0);
        assert_eq!(r.frames(), 5);
        for k in 0..5 {
            assert!((r.root_translation(k) - c.root_translation(2 * k)).length() < 1e-5);
            for (a, b) in r.rotations(k).iter().zip(c.rotations(2 * k)) {
                assert!(a.dot(*b).abs() > 1.0 - 1e-6);
            }
        }
        // Upsampling interpolates midway.
        let u = c.resampled(&s, 240.0);
        assert_eq!(u.frames(), 17);
        assert!((u.root_translation(1).x - 0.5).abs() < 1e-5);
    }

    #[test]
    fn sample_clamps_and_interpolates() {
        let s = skel();
        let c = clip(4, 30.0);
        let mut r = vec![Quat::IDENTITY; 2];
        let mut t = vec![Vec3::ZERO; 2];
        c.sample(&s, 1.5, &mut r, &mut t);
        assert!((t[0].x - 1.5).abs() < 1e-6);
        assert!((t[1] - Vec3::Y).length() < 1e-6);
        c.sample(&s, 99.0, &mut r, &mut t);
        assert!((t[0].x - 3.0).abs() < 1e-6);
        c.sample(&s, f32::NAN, &mut r, &mut t);
        assert!(t[0].x.abs() < 1e-6);
        let q = slerp_short(Quat::IDENTITY, -Quat::from_rotation_y(0.2), 0.5);
        assert!((q.length() - 1.0).abs() < 1e-6 && q.w > 0.0);
    }
}
