//! The map from a source skeleton to a target skeleton, and the per-tick pose transfer.

use glam::{Affine3A, Quat, Vec3};

use super::roles::{LegRoles, RoleTable, Roles};
use super::{RetargetError, TargetSkeleton};
use crate::motion::MotionSet;
use crate::runtime::ik::{self, TwoBoneConfig};
use crate::skeleton::{RestSource, Skeleton};

/// How a target joint is posed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Drive {
    /// Its bind rotation relative to its parent (fingers, eyes, end joints).
    Bind,
    /// World rotation `slerp(S_a, S_b, t) · k`, from the source joints `a` and `b`.
    Rotate { a: u32, b: u32, t: f32, k: Quat },
}

/// Per leg: what the foot lock needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LegMap {
    pub(crate) target: LegRoles,
    pub(crate) source: LegRoles,
    /// The source ankle's and toe's standing heights (5th percentile over the clips), source
    /// units.
    pub(crate) source_ankle: f32,
    pub(crate) source_toe: Option<f32>,
    /// The target ankle's and toe's bind heights, target units.
    pub(crate) target_ankle: f32,
    pub(crate) target_toe: Option<f32>,
    /// The source leg's thigh and shin, source units.
    pub(crate) source_length: f32,
}

/// Parameters of [`Retargeter`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RetargetConfig {
    /// Put the target's feet where the source's go, scaled (two-bone IK on each leg, every
    /// tick): planted where the source's are planted, at the target's own ankle height, the toe
    /// held where the source pivots on its toe. Off, the legs only copy the source's bone
    /// directions (and the feet slide and float by the difference in proportions). Default on.
    pub foot_lock: bool,
    /// A source foot joint (ankle or toe) counts as planted within this height above its
    /// standing height, source rest heights. Default 0.04.
    pub contact_height: f32,
    /// … and still enough below this horizontal speed, rest heights per second. Default 0.25.
    pub contact_speed: f32,
    /// Seconds the feet take to blend between following the source's ankle and its toe (and
    /// the locks to blend in or out when switched). Default 0.1.
    pub blend_s: f32,
}

impl Default for RetargetConfig {
    fn default() -> Self {
        Self { foot_lock: true, contact_height: 0.04, contact_speed: 0.25, blend_s: 0.1 }
    }
}

/// Everything fixed about retargeting one source skeleton onto one target: the roles on both
/// sides, how each target joint is driven, the scale from source to target units.
///
/// Built once ([`RetargetMap::new`]); share it (`Arc`) between any number of [`Retargeter`]s.
#[derive(Clone, Debug, PartialEq)]
pub struct RetargetMap {
    target: TargetSkeleton,
    source_joints: usize,
    source_names: Vec<String>,
    source_roles: Roles,
    target_roles: Roles,
    drives: Vec<Drive>,
    scale: f32,
    /// Added to the hip joints' mapped height: the target ankles' standing height minus the
    /// source's, scaled.
    pelvis_offset: f32,
    /// Source: the lowest foot joint's standing height; target: its bind height.
    source_level: f32,
    target_level: f32,
    legs: [LegMap; 2],
    /// Per target joint: whether it is the hips or below them.
    moves_with_hips: Vec<bool>,
    /// Per leg: the upper leg's joint and every joint below it, ascending.
    leg_joints: [Vec<usize>; 2],
    source_rest_height: f32,
    base_rotation: Quat,
}

impl RetargetMap {
    /// Maps the skeleton of `motion` onto `target`, roles found automatically and then
    /// overridden by the tables (either may be empty).
    ///
    /// The source's reference posture is its zero pose when that stands ([`RestSource::ZeroPose`]),
    /// else the most upright frame of its clips; the target's is its bind pose. Each mapped
    /// bone is aligned between the two (the shortest turn taking the source bone's direction
    /// onto the target's), so T-pose, A-pose and arms-down rests all map; a foot is aligned
    /// flat to flat.
    ///
    /// # Errors
    /// [`RetargetError::Roles`] when either skeleton has no recognisable legs or a table names
    /// an unknown role or joint.
    pub fn new(
        motion: &MotionSet,
        target: TargetSkeleton,
        source_table: &RoleTable,
        target_table: &RoleTable,
    ) -> Result<Self, RetargetError> {
        let skeleton = motion.skeleton();
        let source_roles = Roles::find(skeleton, source_table, "the motion's skeleton")?;
        let target_roles = Roles::find(target.proxy(), target_table, "the target skeleton")?;
        let stats = SourceStats::measure(motion, &source_roles);
        Ok(Self::build(skeleton, &stats, target, source_roles, target_roles))
    }

    fn build(
        skeleton: &Skeleton,
        stats: &SourceStats,
        target: TargetSkeleton,
        source_roles: Roles,
        target_roles: Roles,
    ) -> Self {
        let src_ref = &stats.reference;
        let sp = |j: usize| Vec3::from(src_ref[j].translation);
        let sq = |j: usize| Quat::from_mat3a(&src_ref[j].matrix3).normalize();
        let bind = target.bind_world();
        let tp = |j: usize| Vec3::from(bind[j].translation);
        let tq = |j: usize| bind[j].to_scale_rotation_translation().1.normalize();
        let (sl, tl) = (&source_roles.legs, &target_roles.legs);

        // Facing: left hip minus right hip, crossed with up (+Y), is forward.
        let facing = |left: Vec3, right: Vec3| {
            let f = (left - right).cross(Vec3::Y);
            let f = Vec3::new(f.x, 0.0, f.z);
            f.try_normalize().unwrap_or(Vec3::Z)
        };
        let fs = facing(sp(sl[0].upper), sp(sl[1].upper));
        let ft = facing(tp(tl[0].upper), tp(tl[1].upper));
        // The target's bind turned to face where the source's reference faces.
        let yc = Quat::from_rotation_y(fs.x.atan2(fs.z) - ft.x.atan2(ft.z));

        let foot_low = |p: &dyn Fn(usize) -> Vec3, legs: &[LegRoles; 2]| {
            legs.iter()
                .flat_map(|l| std::iter::once(l.foot).chain(l.toe))
                .map(|j| p(j).y)
                .fold(f32::INFINITY, f32::min)
        };
        let target_level = foot_low(&tp, tl);
        // The scale is the ratio of the legs' lengths (thigh and shin, both legs), so that the
        // same leg directions put the target's feet where the source's go, scaled.
        let legs_length = |p: &dyn Fn(usize) -> Vec3, legs: &[LegRoles; 2]| {
            legs.iter()
                .map(|l| (p(l.lower) - p(l.upper)).length() + (p(l.foot) - p(l.lower)).length())
                .sum::<f32>()
        };
        let (source_legs, target_legs) = (legs_length(&sp, sl), legs_length(&tp, tl));
        let scale = if source_legs > 1e-9 && target_legs > 0.0 && (target_legs / source_legs).is_finite() {
            target_legs / source_legs
        } else {
            target.proxy().leg_length() / skeleton.leg_length().max(1e-9)
        };
        // The hips are placed so that the target's hip joints land on the source's, mapped; the
        // ankles stand at their own heights above the lowest foot joint, so the hip joints are
        // raised by the difference.
        let ankles =
            |h: &dyn Fn(usize) -> f32, legs: &[LegRoles; 2]| 0.5 * (h(legs[0].foot) + h(legs[1].foot));
        let pelvis_offset = ankles(&|j| tp(j).y - target_level, tl)
            - scale * ankles(&|j| stats.standing(j) - stats.level, sl);

        let n = target.len();
        let mut drives = vec![Drive::Bind; n];
        let mut aligned: Vec<Option<Quat>> = vec![None; n];
        // Source samples and the two bone directions of one mapped target joint.
        let mut set = |tj: usize,
                       a: usize,
                       b: usize,
                       t: f32,
                       src_dir: Option<Vec3>,
                       tgt_dir: Option<Vec3>,
                       inherit: Option<usize>,
                       flat: Option<Vec3>| {
            let s_ref = sq(a).slerp(sq(b), t).normalize();
            let align = match (src_dir, tgt_dir) {
                (Some(s), Some(d)) => flat.map_or_else(|| arc(s, yc * d), |f| arc(s, f)),
                _ => inherit.and_then(|p| aligned[p]).unwrap_or(Quat::IDENTITY),
            };
            aligned[tj] = Some(align);
            let k = ((align * s_ref).conjugate() * yc * tq(tj)).normalize();
            drives[tj] = Drive::Rotate { a: a as u32, b: b as u32, t, k };
        };
        let dir = |p: &dyn Fn(usize) -> Vec3, from: usize, to: Option<usize>| {
            to.and_then(|to| (p(to) - p(from)).try_normalize())
        };

        // Trunk: hips towards the chest, then the spine and neck chains sampled by length.
        let chest = |r: &Roles| r.spine.last().copied();
        let trunk_top = |r: &Roles| r.neck.first().copied().or(r.head).or_else(|| chest(r));
        set(
            target_roles.hips,
            source_roles.hips,
            source_roles.hips,
            0.0,
            dir(&sp, source_roles.hips, trunk_top(&source_roles)),
            dir(&tp, target_roles.hips, trunk_top(&target_roles)),
            None,
            None,
        );
        let spine_end = |r: &Roles| r.neck.first().copied().or(r.head);
        let neck_end = |r: &Roles| r.head;
        for (tc, sc, t_end, s_end, below_s) in [
            (
                &target_roles.spine,
                &source_roles.spine,
                spine_end(&target_roles),
                spine_end(&source_roles),
                source_roles.hips,
            ),
            (
                &target_roles.neck,
                &source_roles.neck,
                neck_end(&target_roles),
                neck_end(&source_roles),
                chest(&source_roles).unwrap_or(source_roles.hips),
            ),
        ] {
            let t_pts = chain_points(&tp, tc, t_end);
            let s_pts = if sc.is_empty() { vec![below_s] } else { sc.clone() };
            let s_pos = chain_points(&sp, &s_pts, s_end);
            for (k, &tj) in tc.iter().enumerate() {
                let f = t_pts.fraction(k);
                let (m, t) = s_pos.locate(f);
                let (a, b) = (s_pts[m], s_pts[(m + 1).min(s_pts.len() - 1)]);
                let src_dir = s_pos.segment(m);
                let tgt_dir = t_pts.segment(k);
                let parent = target.joints()[tj].parent;
                set(tj, a, b, if a == b { 0.0 } else { t }, src_dir, tgt_dir, parent, None);
            }
        }
        if let (Some(th), Some(sh)) = (target_roles.head, source_roles.head) {
            let parent = target.joints()[th].parent;
            set(th, sh, sh, 0.0, None, None, parent, None);
        }
        // Arms.
        for side in 0..2 {
            let (Some(ta), Some(sa)) = (target_roles.arms[side], source_roles.arms[side]) else { continue };
            if let (Some(tc), Some(sc)) = (ta.clavicle, sa.clavicle) {
                set(tc, sc, sc, 0.0, dir(&sp, sc, Some(sa.upper)), dir(&tp, tc, Some(ta.upper)), None, None);
            }
            set(
                ta.upper,
                sa.upper,
                sa.upper,
                0.0,
                dir(&sp, sa.upper, Some(sa.lower)),
                dir(&tp, ta.upper, Some(ta.lower)),
                None,
                None,
            );
            set(
                ta.lower,
                sa.lower,
                sa.lower,
                0.0,
                dir(&sp, sa.lower, Some(sa.hand)),
                dir(&tp, ta.lower, Some(ta.hand)),
                None,
                None,
            );
            set(ta.hand, sa.hand, sa.hand, 0.0, None, None, Some(ta.lower), None);
        }
        // Legs; the foot maps flat to flat.
        let mut legs = [LegMap {
            target: tl[0],
            source: sl[0],
            source_ankle: 0.0,
            source_toe: None,
            target_ankle: 0.0,
            target_toe: None,
            source_length: 0.0,
        }; 2];
        for side in 0..2 {
            let (t, s) = (tl[side], sl[side]);
            set(
                t.upper,
                s.upper,
                s.upper,
                0.0,
                dir(&sp, s.upper, Some(s.lower)),
                dir(&tp, t.upper, Some(t.lower)),
                None,
                None,
            );
            set(
                t.lower,
                s.lower,
                s.lower,
                0.0,
                dir(&sp, s.lower, Some(s.foot)),
                dir(&tp, t.lower, Some(t.foot)),
                None,
                None,
            );
            let source_ankle = stats.standing(s.foot);
            let source_toe = s.toe.map(|j| stats.standing(j));
            match (t.toe, s.toe, source_toe) {
                (Some(tt), Some(st), Some(toe_h)) => {
                    let d = sp(st) - sp(s.foot);
                    let horizontal = Vec3::new(d.x, 0.0, d.z).try_normalize().unwrap_or(fs);
                    let len = d.length();
                    let drop = (toe_h - source_ankle).clamp(-0.95 * len, 0.95 * len);
                    let flat = horizontal * (len * len - drop * drop).max(0.0).sqrt() + Vec3::Y * drop;
                    set(
                        t.foot,
                        s.foot,
                        s.foot,
                        0.0,
                        dir(&sp, s.foot, Some(st)),
                        dir(&tp, t.foot, Some(tt)),
                        None,
                        Some(flat),
                    );
                    set(tt, st, st, 0.0, None, None, Some(t.foot), None);
                }
                _ => set(t.foot, s.foot, s.foot, 0.0, None, None, Some(t.lower), None),
            }
            legs[side] = LegMap {
                target: t,
                source: s,
                source_ankle,
                source_toe,
                target_ankle: tp(t.foot).y,
                target_toe: t.toe.map(|j| tp(j).y),
                source_length: (sp(s.lower) - sp(s.upper)).length() + (sp(s.foot) - sp(s.lower)).length(),
            };
        }
        let base_rotation = target.base().to_scale_rotation_translation().1.normalize();
        let proxy = target.proxy();
        let below =
            |top: usize| (0..n).filter(|&j| j == top || proxy.is_ancestor(top, j)).collect::<Vec<_>>();
        let moves_with_hips =
            (0..n).map(|j| j == target_roles.hips || proxy.is_ancestor(target_roles.hips, j)).collect();
        let leg_joints = [below(tl[0].upper), below(tl[1].upper)];
        Self {
            moves_with_hips,
            leg_joints,
            source_joints: skeleton.len(),
            source_names: skeleton.joints().iter().map(|j| j.name.clone()).collect(),
            source_roles,
            target_roles,
            drives,
            scale,
            pelvis_offset,
            source_level: stats.level,
            target_level,
            legs,
            source_rest_height: skeleton.rest_height(),
            base_rotation,
            target,
        }
    }

    /// The target skeleton.
    #[must_use]
    pub fn target(&self) -> &TargetSkeleton {
        &self.target
    }

    /// The source's roles (joint indices of the motion's skeleton).
    #[must_use]
    pub fn source_roles(&self) -> &Roles {
        &self.source_roles
    }

    /// The target's roles (joint indices of [`RetargetMap::target`]).
    #[must_use]
    pub fn target_roles(&self) -> &Roles {
        &self.target_roles
    }

    /// Target units per source unit: the ratio of the legs' lengths (thigh and shin).
    #[must_use]
    pub fn scale(&self) -> f32 {
        self.scale
    }

    /// Whether target joint `j` follows the source (else it keeps its bind rotation).
    #[must_use]
    pub fn is_driven(&self, j: usize) -> bool {
        matches!(self.drives.get(j), Some(Drive::Rotate { .. }))
    }

    /// The target joints that keep their bind rotation (fingers, eyes, end joints, and roles
    /// the source lacks).
    #[must_use]
    pub fn unmapped(&self) -> Vec<usize> {
        (0..self.target.len()).filter(|&j| !self.is_driven(j)).collect()
    }

    /// Per driven target joint, the source joint (or the two, with a weight, for chains of
    /// unequal length) it follows: `(target, source a, source b, t)`.
    #[must_use]
    pub fn pairs(&self) -> Vec<(usize, usize, usize, f32)> {
        self.drives
            .iter()
            .enumerate()
            .filter_map(|(j, d)| match *d {
                Drive::Rotate { a, b, t, .. } => Some((j, a as usize, b as usize, t)),
                Drive::Bind => None,
            })
            .collect()
    }

    /// A source joint's name.
    #[must_use]
    pub fn source_name(&self, j: usize) -> &str {
        self.source_names.get(j).map_or("?", String::as_str)
    }

    /// Where the source's standing foot level maps to in target space: target height =
    /// `scale · (source height − source level) + target level`.
    #[must_use]
    pub fn levels(&self) -> (f32, f32) {
        (self.source_level, self.target_level)
    }

    /// The target heights (bind) of each leg's ankle and toe.
    #[must_use]
    pub fn target_foot_heights(&self) -> [(f32, Option<f32>); 2] {
        [0, 1].map(|s| (self.legs[s].target_ankle, self.legs[s].target_toe))
    }

    /// Maps a source world position to the target's world: scaled about the origin, the
    /// source's standing foot level onto the target's.
    #[must_use]
    pub fn map_point(&self, p: Vec3) -> Vec3 {
        Vec3::new(
            p.x * self.scale,
            (p.y - self.source_level) * self.scale + self.target_level,
            p.z * self.scale,
        )
    }
}

/// Points along a chain: its joints' positions and the end point after them.
struct ChainPoints {
    points: Vec<Vec3>,
    /// Cumulative length at each point, normalised to 0..1 at the last.
    at: Vec<f32>,
}

fn chain_points(p: &dyn Fn(usize) -> Vec3, chain: &[usize], end: Option<usize>) -> ChainPoints {
    let mut points: Vec<Vec3> = chain.iter().map(|&j| p(j)).collect();
    points.extend(end.map(p));
    let mut at = vec![0.0f32; points.len()];
    for i in 1..points.len() {
        at[i] = at[i - 1] + (points[i] - points[i - 1]).length();
    }
    let total = at.last().copied().unwrap_or(0.0);
    if total > 0.0 {
        at.iter_mut().for_each(|a| *a /= total);
    } else {
        // Evenly when the points coincide.
        let last = at.len().saturating_sub(1).max(1) as f32;
        at.iter_mut().enumerate().for_each(|(i, a)| *a = i as f32 / last);
    }
    ChainPoints { points, at }
}

impl ChainPoints {
    fn fraction(&self, k: usize) -> f32 {
        self.at.get(k).copied().unwrap_or(1.0)
    }

    /// The direction of the segment from point `k` to point `k + 1`.
    fn segment(&self, k: usize) -> Option<Vec3> {
        let (a, b) = (self.points.get(k)?, self.points.get(k + 1)?);
        (*b - *a).try_normalize()
    }

    /// The joint index `m` (into the chain's joints, not the end point) whose segment holds
    /// fraction `f`, and how far along it.
    fn locate(&self, f: f32) -> (usize, f32) {
        let joints = if self.points.len() > 1 { self.points.len() - 1 } else { 1 };
        for m in 0..joints {
            let (a, b) = (self.at[m], self.at.get(m + 1).copied().unwrap_or(1.0));
            if f < b || m + 1 == joints {
                let t = if b > a { ((f - a) / (b - a)).clamp(0.0, 1.0) } else { 0.0 };
                // A target joint where a source joint is (up to rounding) takes that joint.
                if t > 1.0 - SNAP && m + 1 < joints {
                    return (m + 1, 0.0);
                }
                return (m, if t < SNAP { 0.0 } else { t });
            }
        }
        (0, 0.0)
    }
}

/// Chain fractions this close to a joint's snap to it.
const SNAP: f32 = 1e-3;

/// The shortest rotation taking direction `from` onto `to` (both unit).
fn arc(from: Vec3, to: Vec3) -> Quat {
    let q = Quat::from_rotation_arc(from, to);
    if q.is_finite() { q.normalize() } else { Quat::IDENTITY }
}

/// What the map needs from the source's clips: a standing reference pose, the standing height
/// of each foot joint and the lowest foot joint's level.
struct SourceStats {
    reference: Vec<Affine3A>,
    /// Per source joint, its 5th-percentile height over the sampled frames (feet only; others 0).
    standing: Vec<f32>,
    level: f32,
}

impl SourceStats {
    fn standing(&self, j: usize) -> f32 {
        self.standing.get(j).copied().unwrap_or(0.0)
    }

    fn measure(motion: &MotionSet, roles: &Roles) -> Self {
        let skeleton = motion.skeleton();
        let n = skeleton.len();
        let feet: Vec<usize> = roles.legs.iter().flat_map(|l| std::iter::once(l.foot).chain(l.toe)).collect();
        let mut heights: Vec<Vec<f32>> = vec![Vec::new(); n];
        let mut best: Option<(f32, usize, usize)> = None;
        let mut rotations = vec![Quat::IDENTITY; n];
        let mut translations = vec![Vec3::ZERO; n];
        let mut model = vec![Affine3A::IDENTITY; n];
        // At most about 4000 frames in all, spread over the clips.
        let total = motion.total_frames().max(1);
        let stride = total.div_ceil(4000).max(1);
        for (c, clip) in motion.clips().iter().enumerate() {
            for f in (0..clip.frames()).step_by(stride) {
                clip.sample(skeleton, f as f32, &mut rotations, &mut translations);
                skeleton.local_to_model(&rotations, &translations, &mut model);
                let y = |j: usize| model[j].translation.y;
                for &j in &feet {
                    heights[j].push(y(j));
                }
                // Upright: both ankles far below the hips.
                let score =
                    roles.legs.iter().map(|l| y(roles.hips) - y(l.foot)).fold(f32::INFINITY, f32::min);
                if score.is_finite() && best.is_none_or(|b| score > b.0) {
                    best = Some((score, c, f));
                }
            }
        }
        let mut standing = vec![0.0; n];
        for &j in &feet {
            let h = &mut heights[j];
            h.sort_by(f32::total_cmp);
            standing[j] = h.get(h.len() / 20).copied().unwrap_or(0.0);
        }
        let reference = match (skeleton.rest_info().source, best) {
            (RestSource::Poses, Some((_, c, f))) => {
                let clip = &motion.clips()[c];
                clip.sample(skeleton, f as f32, &mut rotations, &mut translations);
                skeleton.local_to_model(&rotations, &translations, &mut model);
                model
            }
            _ => skeleton.rest_model_transforms(),
        };
        let level = feet.iter().map(|&j| standing[j]).fold(f32::INFINITY, f32::min);
        let level = if level.is_finite() { level } else { 0.0 };
        if motion.clips().is_empty() {
            // No clips: the reference pose's own heights.
            let low = feet.iter().map(|&j| reference[j].translation.y).fold(f32::INFINITY, f32::min);
            for &j in &feet {
                standing[j] = reference[j].translation.y - low;
            }
            return Self { reference, standing, level: 0.0 };
        }
        Self { reference, standing, level }
    }
}

/// Retargets poses of one character onto the target, tick by tick: allocation-free after
/// [`Retargeter::new`].
///
/// Each mapped target joint takes the source's world rotation change from the reference
/// posture, applied to its own bind rotation; the hips are placed so that the hip joints follow
/// the source's, scaled by [`RetargetMap::scale`]; then, with foot locks on, each leg reaches
/// with two-bone IK for where the source's ankle is (scaled, standing height onto standing
/// height) — or, while the source pivots on its toe, for where that puts the toe on the
/// source's. So the feet stay planted exactly where the source's are, whatever the legs'
/// proportions.
#[derive(Clone, Debug)]
pub struct Retargeter {
    map: std::sync::Arc<RetargetMap>,
    config: RetargetConfig,
    want: Vec<Quat>,
    rotations: Vec<Quat>,
    translations: Vec<Vec3>,
    world: Vec<Affine3A>,
    world_rot: Vec<Quat>,
    /// Last source ankle and toe positions per leg.
    last: [[Vec3; 2]; 2],
    /// Per leg: how far the IK follows the source's feet (0..1, ramped).
    weight: [f32; 2],
    /// Per leg: the ankle goal's offset from the source's mapped ankle (left by a toe pivot,
    /// fading in the air), and the gap between toe and ankle goals when the pivot began.
    offset: [Vec3; 2],
    toe_gap: [Vec3; 2],
    was_on_toe: [bool; 2],
    planted: [bool; 2],
    on_toe: [bool; 2],
    /// How far above their standing heights the source's planted feet stand (its floor's
    /// height here), smoothed, source units.
    floor: f32,
    started: bool,
}

/// The leg solver: a narrow soft limit, since retargeting follows source legs that straighten
/// fully (CMU's walks) and the runtime's wider one would bend the target's knees by 20°.
const LEG_IK: TwoBoneConfig = TwoBoneConfig { softness: 0.001 };

/// How much further than the source's leg (a share of the leg's length) the target's may reach.
const REACH_MARGIN: f32 = 0.01;

/// Time constants of the floor estimate going down and up, seconds.
const FLOOR_DOWN_S: f32 = 0.03;
const FLOOR_UP_S: f32 = 0.5;

impl Retargeter {
    /// A retargeter on `map`, posed in the bind pose until the first [`Retargeter::apply`].
    #[must_use]
    pub fn new(map: std::sync::Arc<RetargetMap>, config: RetargetConfig) -> Self {
        let target = &map.target;
        let n = target.len();
        Self {
            want: vec![Quat::IDENTITY; n],
            rotations: target.joints().iter().map(|j| j.rotation).collect(),
            translations: target.joints().iter().map(|j| j.translation).collect(),
            world: target.bind_world().to_vec(),
            world_rot: target.bind_world().iter().map(|m| m.to_scale_rotation_translation().1).collect(),
            last: [[Vec3::ZERO; 2]; 2],
            weight: [0.0; 2],
            offset: [Vec3::ZERO; 2],
            toe_gap: [Vec3::ZERO; 2],
            was_on_toe: [false; 2],
            planted: [false; 2],
            on_toe: [false; 2],
            floor: 0.0,
            started: false,
            config,
            map,
        }
    }

    /// The map.
    #[must_use]
    pub fn map(&self) -> &std::sync::Arc<RetargetMap> {
        &self.map
    }

    /// Turns foot locking on or off (the locks blend out over [`RetargetConfig::blend_s`]).
    pub fn set_foot_lock(&mut self, on: bool) {
        self.config.foot_lock = on;
    }

    /// Whether foot locking is on.
    #[must_use]
    pub fn foot_lock(&self) -> bool {
        self.config.foot_lock
    }

    /// How far the target is lowered this tick to flatten the source's floor, target units
    /// (the target's world height is [`RetargetMap::map_point`]'s minus this).
    #[must_use]
    pub fn floor_offset(&self) -> f32 {
        self.floor * self.map.scale
    }

    /// Forgets the feet's history: call after the source teleports.
    pub fn reset(&mut self) {
        self.started = false;
        self.planted = [false; 2];
        self.on_toe = [false; 2];
        self.was_on_toe = [false; 2];
        self.offset = [Vec3::ZERO; 2];
    }

    /// Poses the target from the source's world joint transforms (`source.len()` must be the
    /// source skeleton's joint count; any other input leaves the pose as it was), `dt_s`
    /// seconds after the previous call. Returns the target's world transforms.
    pub fn apply(&mut self, source: &[Affine3A], dt_s: f32) -> &[Affine3A] {
        let shared = std::sync::Arc::clone(&self.map);
        let map = &*shared;
        if source.len() != map.source_joints || source.iter().any(|m| !m.is_finite()) {
            return &self.world;
        }
        let q = |j: u32| Quat::from_mat3a(&source[j as usize].matrix3);
        for (w, d) in self.want.iter_mut().zip(&map.drives) {
            if let Drive::Rotate { a, b, t, k } = *d {
                let s = if a == b { q(a) } else { q(a).slerp(q(b), t) };
                *w = (s * k).normalize();
            }
        }
        // The hips first where the source's go, then moved so that the hip joints land on the
        // source's (the pelvis sits above its hip joints by another offset on each skeleton).
        self.update_contacts(source, dt_s);
        // The source's floor, flattened: heights are taken from where its planted feet stand.
        let floor = Vec3::Y * (self.floor * map.scale);
        let at = |p: &[Affine3A], j: usize| Vec3::from(p[j].translation);
        let hips = map.map_point(at(source, map.source_roles.hips)) - floor;
        self.forward(hips);
        let (sl, tl) = (&map.source_roles.legs, &map.target_roles.legs);
        let source_mid = 0.5 * (at(source, sl[0].upper) + at(source, sl[1].upper));
        let target_mid = 0.5 * (at(&self.world, tl[0].upper) + at(&self.world, tl[1].upper));
        let shift = map.map_point(source_mid) - floor + Vec3::Y * map.pelvis_offset - target_mid;
        let hips = hips + shift;
        // Moving the hips moves everything below them alike: no second pass.
        let hips_joint = map.target_roles.hips;
        let parent = map.target.joints()[hips_joint].parent.map_or(map.target.base(), |p| self.world[p]);
        self.translations[hips_joint] = parent.inverse().transform_point3(hips);
        for (w, &moves) in self.world.iter_mut().zip(&map.moves_with_hips) {
            if moves {
                w.translation += glam::Vec3A::from(shift);
            }
        }
        if self.weight.iter().any(|&w| w > 0.0) {
            for side in 0..2 {
                let w = smooth(self.weight[side]);
                if w <= 0.0 {
                    continue;
                }
                let leg = map.legs[side];
                let t = leg.target;
                let (hip, knee, ankle) =
                    (at(&self.world, t.upper), at(&self.world, t.lower), at(&self.world, t.foot));
                let lift = self.floor;
                let map_ankle = |p: Vec3, standing: f32, bind: f32| {
                    Vec3::new(p.x * map.scale, (p.y - lift - standing) * map.scale + bind, p.z * map.scale)
                };
                let ankle_goal = map_ankle(at(source, leg.source.foot), leg.source_ankle, leg.target_ankle);
                // Pivoting on the toe (heel up, toe planted), the target's toe moves as the
                // source's does: the ankle goes where that puts it, less the offset between the
                // two when the pivot began (the feet differ in shape), so nothing jumps.
                let pivot = match (t.toe, leg.source.toe, leg.source_toe, leg.target_toe) {
                    (Some(tt), Some(st), Some(sh), Some(th)) if self.on_toe[side] => {
                        Some(map_ankle(at(source, st), sh, th) - (at(&self.world, tt) - ankle))
                    }
                    _ => None,
                };
                let o = &mut self.offset[side];
                match pivot {
                    Some(on_toe) => {
                        if !self.was_on_toe[side] {
                            self.toe_gap[side] = on_toe - (ankle_goal + *o);
                        }
                        *o = on_toe - self.toe_gap[side] - ankle_goal;
                    }
                    // Planted flat: the offset holds. In the air it fades.
                    None if self.planted[side] => {}
                    None => *o *= (-dt_s.max(0.0) / self.config.blend_s.max(1e-3)).exp(),
                }
                self.was_on_toe[side] = pivot.is_some();
                let goal = ankle_goal + *o;
                // No further than the source's leg reaches (as a share of its length): a foot of
                // other proportions lifts a little at a toe-off rather than straighten the knee
                // or slide.
                let source_reach = (at(source, leg.source.foot) - at(source, leg.source.upper)).length()
                    / leg.source_length.max(1e-9);
                let target = reachable(hip, knee, ankle, ankle.lerp(goal, w), source_reach + REACH_MARGIN);
                let forward = t.toe.map_or(Vec3::ZERO, |toe| at(&self.world, toe) - ankle);
                let pole = ik::leg_pole(hip, knee, ankle, forward);
                let s = ik::solve(hip, knee, ankle, target, pole, LEG_IK);
                self.want[t.upper] = (s.hip * self.world_rot[t.upper]).normalize();
                self.want[t.lower] = (s.knee * s.hip * self.world_rot[t.lower]).normalize();
                self.want[t.foot] = self.world_rot[t.foot];
                // Only the leg moved.
                self.forward_joints(hips, map.leg_joints[side].iter().copied());
            }
        }
        &self.world
    }

    /// Forward kinematics from `want` (driven joints) and the bind (the rest), the hips at
    /// `hips` in world space.
    fn forward(&mut self, hips: Vec3) {
        let shared = std::sync::Arc::clone(&self.map);
        self.forward_joints(hips, 0..shared.target.len());
    }

    /// [`Retargeter::forward`] for `joints` only (ascending; their parents already posed).
    fn forward_joints(&mut self, hips: Vec3, joints: impl Iterator<Item = usize>) {
        let map = &*self.map;
        let all = map.target.joints();
        let base = map.target.base();
        for i in joints {
            let joint = &all[i];
            let (parent, parent_rot) = match joint.parent {
                Some(p) => (self.world[p], self.world_rot[p]),
                None => (base, map.base_rotation),
            };
            let rotation = match map.drives[i] {
                Drive::Rotate { .. } => (parent_rot.conjugate() * self.want[i]).normalize(),
                Drive::Bind => joint.rotation,
            };
            let translation = if i == map.target_roles.hips {
                parent.inverse().transform_point3(hips)
            } else {
                joint.translation
            };
            self.rotations[i] = rotation;
            self.translations[i] = translation;
            self.world[i] =
                parent * Affine3A::from_scale_rotation_translation(joint.scale, rotation, translation);
            self.world_rot[i] = (parent_rot * rotation).normalize();
        }
    }

    fn update_contacts(&mut self, source: &[Affine3A], dt_s: f32) {
        let map = &*self.map;
        let unit = map.source_rest_height;
        let (h_max, v_max) = (self.config.contact_height * unit, self.config.contact_speed * unit);
        let rate = if self.config.blend_s > 0.0 { dt_s.max(0.0) / self.config.blend_s } else { 1.0 };
        let horizontal = |a: Vec3, b: Vec3| Vec3::new(a.x - b.x, 0.0, a.z - b.z).length();
        let ramp = |w: &mut f32, on: bool| *w = if on { (*w + rate).min(1.0) } else { (*w - rate).max(0.0) };
        let mut floor = f32::INFINITY;
        for side in 0..2 {
            let leg = map.legs[side];
            let ankle = Vec3::from(source[leg.source.foot].translation);
            let toe = leg.source.toe.map_or(ankle, |t| Vec3::from(source[t].translation));
            if dt_s > 0.0 || !self.started {
                let speed =
                    |now: Vec3, before: Vec3| if self.started { horizontal(now, before) } else { 0.0 };
                let (ankle_speed, toe_speed) =
                    (speed(ankle, self.last[side][0]), speed(toe, self.last[side][1]));
                let ankle_down = ankle.y - leg.source_ankle < h_max && ankle_speed < v_max * dt_s;
                let toe_down = leg.source_toe.is_some_and(|h| toe.y - h < h_max) && toe_speed < v_max * dt_s;
                self.planted[side] = ankle_down || toe_down;
                // The foot turns about whichever planted joint is stiller: the toe once the
                // heel lifts, the ankle at a heel strike (with hysteresis, so noise on a flat
                // foot does not flip it every frame).
                self.on_toe[side] = toe_down
                    && (!ankle_down
                        || if self.on_toe[side] {
                            ankle_speed >= 0.5 * toe_speed
                        } else {
                            toe_speed < 0.5 * ankle_speed
                        });
                if self.planted[side] {
                    let toe_lift = leg.source_toe.map_or(f32::INFINITY, |h| toe.y - h);
                    floor = floor.min((ankle.y - leg.source_ankle).min(toe_lift));
                }
            }
            self.last[side] = [ankle, toe];
            if self.started {
                ramp(&mut self.weight[side], self.config.foot_lock);
            } else {
                // The first pose starts settled.
                self.weight[side] = if self.config.foot_lock { 1.0 } else { 0.0 };
            }
        }
        // The floor follows the planted feet smoothly and holds while none is planted: down
        // quickly (a foot must not sink), up slowly (a foot lifting off is not a step up).
        if floor.is_finite() {
            let tau = if floor < self.floor { FLOOR_DOWN_S } else { FLOOR_UP_S };
            let k = if self.started { 1.0 - (-dt_s.max(0.0) / tau).exp() } else { 1.0 };
            self.floor += (floor - self.floor) * k;
        }
        self.started = true;
    }

    /// The target's world transforms from the last [`Retargeter::apply`].
    #[must_use]
    pub fn world(&self) -> &[Affine3A] {
        &self.world
    }

    /// The target's local rotations (relative to each joint's parent node).
    #[must_use]
    pub fn local_rotations(&self) -> &[Quat] {
        &self.rotations
    }

    /// The target's local translations (only the hips' changes).
    #[must_use]
    pub fn local_translations(&self) -> &[Vec3] {
        &self.translations
    }

    /// How far each leg's IK follows the source's foot (left, right), 0 (free) to 1.
    #[must_use]
    pub fn lock_weights(&self) -> [f32; 2] {
        self.weight.map(smooth)
    }

    /// Whether each of the source's feet (left, right) is planted now.
    #[must_use]
    pub fn planted(&self) -> [bool; 2] {
        self.planted
    }

    /// Skinning matrices, one per skin joint: world transform times inverse bind matrix.
    /// `out` must have one entry per skin joint (others are left alone).
    pub fn skin_matrices(&self, out: &mut [glam::Mat4]) {
        let target = &self.map.target;
        for ((o, &j), ibm) in out.iter_mut().zip(target.skin_joints()).zip(target.inverse_binds()) {
            *o = glam::Mat4::from(self.world[j]) * *ibm;
        }
    }
}

/// `goal`, raised where the leg (hip, knee, ankle) would reach further than `share` of its
/// length (and never into the solver's soft limit): the foot lifts a little rather than slide
/// along the hip–goal line or straighten the knee.
fn reachable(hip: Vec3, knee: Vec3, ankle: Vec3, goal: Vec3, share: f32) -> Vec3 {
    let share = share.min(1.0 - LEG_IK.softness);
    let limit = ((knee - hip).length() + (ankle - knee).length()) * share;
    let d = goal - hip;
    let across = d.x * d.x + d.z * d.z;
    if d.length_squared() <= limit * limit || d.y >= 0.0 || across >= limit * limit {
        return goal;
    }
    Vec3::new(goal.x, hip.y - (limit * limit - across).sqrt(), goal.z)
}

/// `3w² − 2w³`: a lock weight with zero slope at both ends.
fn smooth(w: f32) -> f32 {
    let w = w.clamp(0.0, 1.0);
    w * w * (3.0 - 2.0 * w)
}

/// The skeleton a map was built from must be the one a source pose has: a check for callers.
impl RetargetMap {
    /// Whether `skeleton` has the joint count and names the map's source had.
    #[must_use]
    pub fn fits_source(&self, skeleton: &Skeleton) -> bool {
        skeleton.len() == self.source_joints
            && skeleton.joints().iter().zip(&self.source_names).all(|(j, n)| j.name == *n)
    }

    /// The foot map of a side (0 left, 1 right).
    #[cfg_attr(not(feature = "eval"), allow(dead_code))]
    pub(crate) fn leg(&self, side: usize) -> &LegMap {
        &self.legs[side]
    }
}

#[allow(dead_code)]
fn _assert_send_sync() {
    fn check<T: Send + Sync>() {}
    check::<RetargetMap>();
    check::<Retargeter>();
}
