//! Where parts meet: the rotation of a part's top joint taken relative to the ground, not to
//! the joint above it.
//!
//! A part's top joint (the *seam*: CMU `LowerBack` under the hips, `LeftShoulder` under the
//! chest) hangs from a joint of another part. Composed from local rotations, as the paper does,
//! the part above shows through: when the lower body plays a run and the trunk a walk, the
//! trunk sways with the run's pelvis plus the walk's own correction for the walk's pelvis, two
//! motions the source never put together, and a rotation the source corrects in the same frame
//! (a pelvis glitch, a part a frame out of step) reaches the hands as a jolt. On the CMU clips,
//! frames where the parts play different clips were markedly rougher than frames where they
//! play one clip (measurements: docs/tuning.md, section "Seams").
//!
//! With seams, a part's top joint takes the rotation it has *relative to its clip's heading* in
//! its own clip — the product of its chain from the root, the root's heading about the up axis
//! taken out — and the joints above it keep only their heading over it: its local rotation is
//! `D⁻¹ · R`, `R` that product in its own clip, `D` the same product over what the pose shows
//! above it. Where every part plays the same frame of one clip `D = R`'s chain and nothing
//! changes. Inertialization offsets of a seam joint live in that ground-relative space, so a
//! jump of the part above does not move the part below and a jump of the seam's own part
//! blends from the rotation it showed.

use glam::Quat;

use crate::clip::Clip;
use crate::parts::Segmentation;
use crate::skeleton::Skeleton;

use crate::pose::sample::Frames;

/// One seam: a joint whose parent belongs to another part.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Seam {
    /// The joint.
    pub(crate) joint: u32,
    /// Its part.
    pub(crate) part: u32,
    /// The joints from the skeleton's top down to the joint's parent, top first.
    chain: Vec<u32>,
    /// How many joints of `chain`, from the top, down to and including the motion root: their
    /// product carries the clip's heading (0 when the motion root is not above the seam).
    heading: usize,
    /// The parts of `chain`'s joints, each once.
    pub(crate) chain_parts: Vec<u32>,
    /// The earlier seams (indices into the list) whose joints lie on `chain`.
    pub(crate) chain_seams: Vec<u32>,
    /// The nearest earlier seam with the same chain (both shoulders under the chest), whose
    /// rotations above the seam this one can reuse.
    pub(crate) twin: Option<u32>,
}

/// The seams of `skeleton` under `seg`, in skeleton order (a seam's chain may hold an earlier
/// seam, never a later one). The heading is taken off at the motion root
/// ([`Skeleton::root`]), which need not be the top joint (Bandai's static file root sits above
/// the hips).
pub(crate) fn seams(skeleton: &Skeleton, seg: &Segmentation) -> Vec<Seam> {
    let root = skeleton.root() as u32;
    let mut seams: Vec<Seam> = (0..skeleton.len())
        .filter_map(|j| {
            let parent = skeleton.parent(j)?;
            if seg.part_of(parent) == seg.part_of(j) {
                return None;
            }
            let mut chain = Vec::new();
            let mut k = Some(parent);
            while let Some(a) = k {
                chain.push(a as u32);
                k = skeleton.parent(a);
            }
            chain.reverse();
            let heading = chain.iter().position(|&k| k == root).map_or(0, |i| i + 1);
            let mut chain_parts: Vec<u32> = chain.iter().map(|&k| seg.part_of(k as usize) as u32).collect();
            chain_parts.sort_unstable();
            chain_parts.dedup();
            let part = seg.part_of(j) as u32;
            Some(Seam {
                joint: j as u32,
                part,
                chain,
                heading,
                chain_parts,
                chain_seams: Vec::new(),
                twin: None,
            })
        })
        .collect();
    let joints: Vec<u32> = seams.iter().map(|s| s.joint).collect();
    for s in &mut seams {
        s.chain_seams =
            joints.iter().enumerate().filter(|(_, j)| s.chain.contains(j)).map(|(i, _)| i as u32).collect();
    }
    for i in 1..seams.len() {
        seams[i].twin = (0..i).rev().find(|&k| seams[k].chain == seams[i].chain).map(|k| k as u32);
    }
    seams
}

/// `q` without its heading: the twist about the up axis (Y) taken off the front, so that
/// `twist · without_heading(q) = q`.
#[inline]
#[must_use]
pub(crate) fn without_heading(q: Quat) -> Quat {
    let t = Quat::from_xyzw(0.0, q.y, 0.0, q.w);
    let l2 = t.length_squared();
    if l2 < 1e-12 {
        return q;
    }
    (t * l2.sqrt().recip()).conjugate() * q
}

impl Seam {
    /// The chain's rotation without the root's heading, from `rotation` per joint.
    #[inline]
    fn chain_rotation(&self, rotation: impl Fn(usize) -> Quat) -> Quat {
        let (top, below) = self.chain.split_at(self.heading);
        let q = top.iter().fold(Quat::IDENTITY, |q, &k| q * rotation(k as usize));
        let q = if top.is_empty() { q } else { without_heading(q) };
        below.iter().fold(q, |q, &k| q * rotation(k as usize))
    }

    /// The ground-relative rotation above the seam in the seam's part's clip at its bracket,
    /// `frames` (the seam joint's is this times its own sample there).
    #[inline]
    pub(crate) fn sampled_above(&self, frames: &Frames<'_>) -> Quat {
        self.chain_rotation(|k| frames.rotation(k))
    }

    /// The seam joint's ground-relative rotation at whole frame `frame` of `clip`.
    #[inline]
    pub(crate) fn at_frame(&self, clip: &Clip, frame: usize) -> Quat {
        let r = clip.rotations(frame);
        self.chain_rotation(|k| r[k]) * r[self.joint as usize]
    }

    /// The rotation above the seam that a pose shows, without the root's heading.
    #[inline]
    pub(crate) fn shown_above(&self, local_rotations: &[Quat]) -> Quat {
        self.chain_rotation(|k| local_rotations[k])
    }
}

#[cfg(test)]
mod tests {
    use glam::{EulerRot, Vec3};

    use super::*;

    /// A part of `joints`, each a feature joint, anchored at the root.
    fn part(name: &str, joints: Vec<usize>) -> crate::parts::Part {
        crate::parts::Part {
            name: name.into(),
            feature_joints: joints.clone(),
            joints,
            anchor: crate::parts::Anchor::Root,
        }
    }

    #[test]
    fn heading_comes_off_the_front() {
        for (yaw, pitch, roll) in [(0.3, 0.2, -0.1), (2.9, -0.4, 0.3), (-1.2, 0.0, 0.0), (0.0, 0.5, 0.2)] {
            let tilt = Quat::from_euler(EulerRot::YXZ, 0.0, pitch, roll);
            let q = Quat::from_rotation_y(yaw) * tilt;
            let rest = without_heading(q);
            // What is left has no twist about Y, and the heading times it gives q back.
            let twist = q * rest.conjugate();
            assert!(twist.x.abs() < 1e-6 && twist.z.abs() < 1e-6, "{twist}");
            assert!(without_heading(rest).dot(rest).abs() > 1.0 - 1e-6);
            // Headings alone leave nothing.
            assert!(without_heading(Quat::from_rotation_y(yaw)).dot(Quat::IDENTITY).abs() > 1.0 - 1e-6);
        }
        // Upside down (no twist defined) stays finite.
        assert!(without_heading(Quat::from_rotation_x(std::f32::consts::PI)).is_finite());
    }

    #[test]
    fn seams_are_the_joints_below_another_part() {
        use crate::skeleton::Joint;
        let joints = vec![
            Joint::new("Hips", None, Vec3::ZERO),
            Joint::new("LeftUpLeg", Some(0), Vec3::X),
            Joint::new("Spine", Some(0), Vec3::Y),
            Joint::new("Chest", Some(2), Vec3::Y),
            Joint::new("LeftArm", Some(3), Vec3::X),
            Joint::new("LeftHand", Some(4), Vec3::X),
        ];
        let skeleton = Skeleton::new(joints, 0).unwrap_or_else(|e| panic!("{e}"));
        let seg = Segmentation::new(
            &skeleton,
            vec![part("lower", vec![0, 1]), part("trunk", vec![2, 3]), part("arm", vec![4, 5])],
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let s = seams(&skeleton, &seg);
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].joint, s[0].part, s[0].chain.clone(), s[0].heading), (2, 1, vec![0], 1));
        assert_eq!((s[1].joint, s[1].part, s[1].chain.clone(), s[1].heading), (4, 2, vec![0, 2, 3], 1));
        // The shown rotation above a seam drops only the root's heading.
        let mut local = vec![Quat::IDENTITY; 6];
        local[0] = Quat::from_rotation_y(1.0) * Quat::from_rotation_x(0.2);
        local[2] = Quat::from_rotation_z(0.3);
        let above = s[1].shown_above(&local);
        let want = Quat::from_rotation_x(0.2) * Quat::from_rotation_z(0.3);
        assert!(above.dot(want).abs() > 1.0 - 1e-6, "{above} vs {want}");
    }

    #[test]
    fn heading_comes_off_at_the_motion_root_below_a_static_top() {
        use crate::skeleton::Joint;
        // Bandai's layout: a static file root above the moving hips.
        let joints = vec![
            Joint::new("joint_Root", None, Vec3::ZERO),
            Joint::new("Hips", Some(0), Vec3::Y),
            Joint::new("Spine", Some(1), Vec3::Y),
        ];
        let skeleton = Skeleton::new(joints, 1).unwrap_or_else(|e| panic!("{e}"));
        let seg = Segmentation::new(&skeleton, vec![part("lower", vec![0, 1]), part("trunk", vec![2])])
            .unwrap_or_else(|e| panic!("{e}"));
        let s = seams(&skeleton, &seg);
        assert_eq!((s[0].chain.clone(), s[0].heading), (vec![0, 1], 2));
        // Two poses whose hips differ only in heading (about the model's up axis, under the
        // static top's rotation) show the same rotation above the seam.
        let top = Quat::from_rotation_x(-1.0);
        let hips = Quat::from_rotation_y(0.4) * Quat::from_rotation_x(0.3);
        let turned = top.conjugate() * Quat::from_rotation_y(-2.0) * top * hips;
        let a = [top, hips, Quat::IDENTITY];
        let b = [top, turned, Quat::IDENTITY];
        let (qa, qb) = (s[0].shown_above(&a), s[0].shown_above(&b));
        assert!(qa.dot(qb).abs() > 1.0 - 1e-6, "{qa} vs {qb}");
    }
}
