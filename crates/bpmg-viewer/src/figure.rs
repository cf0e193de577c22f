//! Turns a character's joint transforms into the bones, joints and trail the 3D view draws,
//! coloured by body part as in the paper's Fig. 1.

use bpmg_core::Skeleton;
use glam::{Affine3A, Vec3};

use crate::render::scene::{Ball, Bone};

/// Standing height the view scales every skeleton to, so the grid reads in metres.
pub const DISPLAY_HEIGHT_M: f32 = 1.75;

/// Part colours (linear RGB): lower body yellow, trunk green, right arm red, left arm blue.
pub const LOWER_BODY: [f32; 3] = [0.95, 0.70, 0.02];
/// Trunk.
pub const TRUNK: [f32; 3] = [0.05, 0.62, 0.10];
/// Right arm.
pub const RIGHT_ARM: [f32; 3] = [0.85, 0.04, 0.03];
/// Left arm.
pub const LEFT_ARM: [f32; 3] = [0.04, 0.20, 0.95];

/// The colour of a part by its name (the names of `bpmg_core::parts`); other names are grey.
#[must_use]
pub fn part_colour(part: &str) -> [f32; 3] {
    match part {
        bpmg_core::parts::LOWER_BODY => LOWER_BODY,
        bpmg_core::parts::TRUNK => TRUNK,
        bpmg_core::parts::RIGHT_ARM => RIGHT_ARM,
        bpmg_core::parts::LEFT_ARM => LEFT_ARM,
        _ => [0.6, 0.6, 0.6],
    }
}

/// How one character is drawn.
#[derive(Clone, Debug)]
pub struct Figure {
    /// World metres per file unit.
    pub scale: f32,
    /// Added to every point after scaling (side-by-side placement).
    pub offset: Vec3,
    /// Colour of each joint (and of the bone that ends at it).
    pub joint_colours: Vec<[f32; 3]>,
}

impl Figure {
    /// A figure for `skeleton`, coloured by `joint_part` (one part name per joint).
    #[must_use]
    pub fn new(skeleton: &Skeleton, joint_part: &[&str], offset: Vec3) -> Self {
        let scale = DISPLAY_HEIGHT_M / skeleton.rest_height();
        let joint_colours = (0..skeleton.len())
            .map(|j| part_colour(joint_part.get(j).copied().unwrap_or(bpmg_core::parts::TRUNK)))
            .collect();
        Self { scale, offset, joint_colours }
    }

    /// A world point (metres) from a file-unit point.
    #[must_use]
    pub fn world(&self, p: Vec3) -> Vec3 {
        p * self.scale + self.offset
    }

    /// Pushes bones and joints of the pose `transforms` (model transforms, file units).
    pub fn push_pose(
        &self,
        skeleton: &Skeleton,
        transforms: &[Affine3A],
        bones: &mut Vec<Bone>,
        balls: &mut Vec<Ball>,
    ) {
        let bone_radius = 0.028;
        let ball_radius = 0.042;
        let world: Vec<Vec3> = transforms.iter().map(|m| self.world(Vec3::from(m.translation))).collect();
        for (j, joint) in skeleton.joints().iter().enumerate() {
            // A static file root above the motion root (at the room origin) is not body: no
            // ball for it and no bone from it to the hips.
            if skeleton.is_above_root(j) {
                continue;
            }
            let (Some(&p), Some(&colour)) = (world.get(j), self.joint_colours.get(j)) else { continue };
            if let Some(parent) = joint.parent.filter(|&q| !skeleton.is_above_root(q))
                && let Some(&a) = world.get(parent)
                && (a - p).length() > 1e-3
            {
                bones.push(Bone { a, b: p, radius: bone_radius, colour });
            }
            let on_parent = joint.parent.and_then(|q| world.get(q)).is_some_and(|a| (*a - p).length() < 1e-3);
            if !on_parent {
                balls.push(Ball { centre: p, radius: ball_radius, colour });
            }
            for site in &joint.end_sites {
                let Some(m) = transforms.get(j) else { continue };
                let tip = self.world(m.transform_point3(*site));
                if (tip - p).length() > 1e-3 {
                    bones.push(Bone { a: p, b: tip, radius: bone_radius, colour });
                    balls.push(Ball { centre: tip, radius: bone_radius * 1.2, colour });
                }
            }
        }
    }

    /// Pushes the root's ground trail (file-unit root positions, oldest first) as thin tubes
    /// on the ground, fading out with age; tubes read better than one-pixel lines.
    pub fn push_trail<'a>(&self, trail: impl IntoIterator<Item = &'a Vec3>, bones: &mut Vec<Bone>) {
        let lift = Vec3::Y * 0.012;
        let points: Vec<Vec3> =
            trail.into_iter().map(|p| self.world(*p) * Vec3::new(1.0, 0.0, 1.0) + lift).collect();
        let n = points.len().max(1) as f32;
        for (k, w) in points.windows(2).enumerate() {
            let fade = 0.25 + 0.75 * (k as f32 + 1.0) / n;
            bones.push(Bone {
                a: w[0],
                b: w[1],
                radius: 0.01,
                colour: [0.80 * fade, 0.25 * fade, 0.80 * fade],
            });
        }
    }
}

/// Colour of a followed path on the ground (linear RGB): a pale blue-grey, apart from the
/// grid's greys, the trail's magenta and the parts' hues.
pub const PATH_COLOUR: [f32; 3] = [0.55, 0.60, 0.80];
/// Colour of the steering goal's arrow: cyan.
pub const GOAL_COLOUR: [f32; 3] = [0.10, 0.80, 0.90];
/// Colour of the coming trajectory the goal asks for: near white.
pub const COMING_COLOUR: [f32; 4] = [0.90, 0.90, 0.85, 1.0];

impl Figure {
    /// Pushes a path on the ground (file-unit points x, z) as thin tubes, closed if asked.
    pub fn push_path(&self, points: &[glam::Vec2], closed: bool, bones: &mut Vec<Bone>) {
        let lift = Vec3::Y * 0.008;
        let at = |p: glam::Vec2| self.world(Vec3::new(p.x, 0.0, p.y)) * Vec3::new(1.0, 0.0, 1.0) + lift;
        let n = points.len();
        let edges = if closed { n } else { n.saturating_sub(1) };
        for k in 0..edges {
            bones.push(Bone {
                a: at(points[k]),
                b: at(points[(k + 1) % n]),
                radius: 0.008,
                colour: PATH_COLOUR,
            });
        }
    }

    /// Pushes the steering goal as an arrow on the ground from `from` (a file-unit root
    /// position) along `velocity` (x, z): one metre at the fastest gait's `top_speed`, never
    /// shorter than a quarter metre.
    pub fn push_goal(&self, from: Vec3, velocity: glam::Vec2, top_speed: f32, bones: &mut Vec<Bone>) {
        let Some(dir) = velocity.try_normalize() else { return };
        let len = (velocity.length() / top_speed.max(1e-6)).clamp(0.25, 1.0);
        let a = self.world(from) * Vec3::new(1.0, 0.0, 1.0) + Vec3::Y * 0.02;
        let d = Vec3::new(dir.x, 0.0, dir.y);
        let b = a + d * len;
        let side = Vec3::new(-d.z, 0.0, d.x);
        let r = 0.012;
        bones.push(Bone { a, b, radius: r, colour: GOAL_COLOUR });
        for s in [1.0, -1.0] {
            bones.push(Bone { a: b, b: b - d * 0.15 + side * (0.08 * s), radius: r, colour: GOAL_COLOUR });
        }
    }

    /// Pushes a coming trajectory (file-unit ground points, nearest first) as lines just above
    /// the ground.
    pub fn push_coming(&self, points: &[Vec3], segments: &mut Vec<crate::render::scene::Segment>) {
        let lift = Vec3::Y * 0.03;
        for w in points.windows(2) {
            segments.push(crate::render::scene::Segment {
                a: self.world(w[0]) * Vec3::new(1.0, 0.0, 1.0) + lift,
                b: self.world(w[1]) * Vec3::new(1.0, 0.0, 1.0) + lift,
                colour: COMING_COLOUR,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_static_room_root_is_not_drawn() {
        use bpmg_core::Joint;
        // A room root at the origin, the hips 5 m away with a spine and a leg.
        let skeleton = Skeleton::new(
            vec![
                Joint::new("joint_Root", None, Vec3::ZERO),
                Joint::new("Hips", Some(0), Vec3::new(500.0, 90.0, 0.0)),
                Joint::new("Spine", Some(1), Vec3::new(0.0, 40.0, 0.0)),
                Joint::new("LeftUpLeg", Some(1), Vec3::new(0.0, -90.0, 0.0)),
            ],
            1,
        )
        .unwrap();
        let figure = Figure::new(&skeleton, &["lower_body"; 4], Vec3::ZERO);
        let transforms = skeleton.rest_model_transforms();
        let (mut bones, mut balls) = (Vec::new(), Vec::new());
        figure.push_pose(&skeleton, &transforms, &mut bones, &mut balls);
        let room = figure.world(Vec3::ZERO);
        assert_eq!(bones.len(), 2, "hips to spine and to the leg only");
        assert!(bones.iter().all(|b| (b.a - room).length() > 1e-3 && (b.b - room).length() > 1e-3));
        assert_eq!(balls.len(), 3);
        assert!(balls.iter().all(|b| (b.centre - room).length() > 1e-3));
    }
}
