//! How faithfully a [`Retargeter`] carries motion over: limb directions against the source's,
//! toe heights while planted, planted-foot skate beside the source's, the hips' path against
//! the scale, and pops.
//!
//! # Method
//!
//! Every clip of the motion is played frame by frame (its own rate, its root motion) through
//! the source's forward kinematics and a fresh retargeter, and on world joint positions:
//!
//! - **limb directions**: per frame, for the upper and lower arm and leg bones of both sides
//!   (joint to the next role's joint), the angle between the target bone's direction and the
//!   source bone's, degrees; median, 99th percentile and maximum, and the median per bone;
//! - **contact**: a source ankle or toe is in contact when it is within
//!   [`RetargetConfig::contact_height`] of its standing height and slower than
//!   [`RetargetConfig::contact_speed`] (rest heights, as the retargeter's own test);
//! - **toe height**: over the source toe's contacts, the target toe's height above its bind
//!   height, target units (metres for glTF); mean and minimum;
//! - **skate**: over every frame a foot has a joint in contact, the horizontal speed of its
//!   stillest joint in contact (the pivot: the heel at a heel strike, the toe once the heel
//!   lifts — a longer foot's ankle moves more as it rolls, which is not sliding), for the target
//!   and for the source, hips heights per second, mean;
//! - **root path**: the largest difference between the horizontal travel of the target's hip
//!   joints (their midpoint) and the source's times [`RetargetMap::scale`], as a fraction of
//!   the source's travel (once it exceeds a tenth of the hips' height);
//! - **pops**: frames where a driven target joint moves farther than [`POP_FACTOR`] times the
//!   farthest its source joint moves in one frame in any clip (scaled), as
//!   [`super::quality`] counts them.

use std::sync::Arc;

use glam::{Affine3A, Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::motion::MotionSet;
use crate::retarget::{RetargetConfig, RetargetMap, Retargeter};

/// A target joint steps farther than this times the source's largest step of the frame: a pop.
pub const POP_FACTOR: f32 = 1.5;

/// The measures of one retargeting.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RetargetQuality {
    /// Frames measured.
    pub frames: usize,
    /// Limb direction angle, degrees: median, 99th percentile, maximum.
    pub direction_median: f32,
    /// 99th percentile, degrees.
    pub direction_p99: f32,
    /// Largest, degrees.
    pub direction_max: f32,
    /// Per bone (`left_upper_arm`, …): median angle, degrees.
    pub per_bone: Vec<(String, f32)>,
    /// Toe contacts measured (toes × frames).
    pub planted: usize,
    /// Mean toe height above its bind height in contact, target units.
    pub toe_mean: f32,
    /// Lowest, target units.
    pub toe_min: f32,
    /// Mean sliding speed of the feet in contact, hips heights per second: the target's.
    pub skate: f32,
    /// The source's, on the same samples.
    pub source_skate: f32,
    /// Largest relative error of the hips' horizontal path against the scaled source's.
    pub root_path_error: f32,
    /// Frames with a pop.
    pub pops: usize,
}

/// Measures `map` on every clip of `motion` (the map's source).
#[must_use]
pub fn measure_retarget(
    motion: &MotionSet,
    map: &Arc<RetargetMap>,
    config: RetargetConfig,
) -> RetargetQuality {
    let skeleton = motion.skeleton();
    let n = skeleton.len();
    let sr = map.source_roles().clone();
    let tr = map.target_roles().clone();
    let mut bones: Vec<(String, usize, usize, usize, usize)> = Vec::new();
    for side in 0..2 {
        let s = ["left", "right"][side];
        if let (Some(sa), Some(ta)) = (sr.arms[side], tr.arms[side]) {
            bones.push((format!("{s}_upper_arm"), sa.upper, sa.lower, ta.upper, ta.lower));
            bones.push((format!("{s}_lower_arm"), sa.lower, sa.hand, ta.lower, ta.hand));
        }
        let (sl, tl) = (sr.legs[side], tr.legs[side]);
        bones.push((format!("{s}_upper_leg"), sl.upper, sl.lower, tl.upper, tl.lower));
        bones.push((format!("{s}_lower_leg"), sl.lower, sl.foot, tl.lower, tl.foot));
    }
    // Driven target joints beside the source joint they follow (the nearer one of a chain's two).
    let pairs: Vec<(usize, usize)> =
        map.pairs().into_iter().map(|(t, a, b, w)| (t, if w > 0.5 { b } else { a })).collect();
    let mut angles: Vec<Vec<f32>> = vec![Vec::new(); bones.len()];
    let (mut toe_sum, mut toe_min, mut planted) = (0.0f64, f32::INFINITY, 0usize);
    let (mut skate_t, mut skate_s, mut contacts) = (0.0f64, 0.0f64, 0usize);
    let rest_height = skeleton.rest_height();
    let (mut root_error, mut pops, mut frames) = (0.0f32, 0usize, 0usize);
    let (_, tgt_level) = map.levels();
    let hips_h_target = map.target().bind_world()[tr.hips].translation.y - tgt_level;
    let hips_h_source = hips_h_target / map.scale();
    let mut rotations = vec![Quat::IDENTITY; n];
    let mut translations = vec![Vec3::ZERO; n];
    let mut model = vec![Affine3A::IDENTITY; n];
    let mut last_source: Vec<Vec3> = Vec::new();
    let mut last_target: Vec<Vec3> = Vec::new();
    // The farthest each source joint moves in one frame, over every clip.
    let mut largest_step = vec![0.0f32; n];
    for clip in motion.clips() {
        let mut before: Option<Vec<Vec3>> = None;
        for f in 0..clip.frames() {
            clip.sample(skeleton, f as f32, &mut rotations, &mut translations);
            skeleton.local_to_model(&rotations, &translations, &mut model);
            let now: Vec<Vec3> = model.iter().map(|m| Vec3::from(m.translation)).collect();
            if let Some(b) = &before {
                for (j, l) in largest_step.iter_mut().enumerate() {
                    *l = l.max((now[j] - b[j]).length());
                }
            }
            before = Some(now);
        }
    }
    for clip in motion.clips() {
        let dt = 1.0 / clip.fps();
        let mut onto = Retargeter::new(Arc::clone(map), config);
        let mut start: Option<(Vec3, Vec3)> = None;
        for f in 0..clip.frames() {
            clip.sample(skeleton, f as f32, &mut rotations, &mut translations);
            skeleton.local_to_model(&rotations, &translations, &mut model);
            let target = onto.apply(&model, dt);
            let sp: Vec<Vec3> = model.iter().map(|m| Vec3::from(m.translation)).collect();
            let tp: Vec<Vec3> = target.iter().map(|m| Vec3::from(m.translation)).collect();
            frames += 1;
            for (k, &(_, sa, sb, ta, tb)) in bones.iter().enumerate() {
                if let (Some(s), Some(t)) =
                    ((sp[sb] - sp[sa]).try_normalize(), (tp[tb] - tp[ta]).try_normalize())
                {
                    angles[k].push(s.dot(t).clamp(-1.0, 1.0).acos().to_degrees());
                }
            }
            let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
            // The hip joints' midpoint is what the retargeter places.
            let mid = |p: &[Vec3], l: &[crate::retarget::LegRoles; 2]| 0.5 * (p[l[0].upper] + p[l[1].upper]);
            let (s_hips, t_hips) = (mid(&sp, &sr.legs), mid(&tp, &tr.legs));
            match start {
                None => start = Some((s_hips, t_hips)),
                Some((s0, t0)) => {
                    let travel = flat(s_hips - s0).length();
                    if travel > 0.1 * hips_h_source {
                        let error = (flat(t_hips - t0) - flat(s_hips - s0) * map.scale()).length()
                            / (travel * map.scale());
                        root_error = root_error.max(error);
                    }
                }
            }
            if f > 0 {
                let (h_max, v_max) =
                    (config.contact_height * rest_height, config.contact_speed * rest_height);
                for side in 0..2 {
                    let leg = map.leg(side);
                    let (sl, tl) = (leg.source, leg.target);
                    let joints = [(sl.foot, tl.foot, Some(leg.source_ankle), Some(leg.target_ankle), false)]
                        .into_iter()
                        .chain(match (sl.toe, tl.toe) {
                            (Some(st), Some(tt)) => Some((st, tt, leg.source_toe, leg.target_toe, true)),
                            _ => None,
                        });
                    // The foot slides when none of its joints in contact stays put: the stillest
                    // one (the pivot: the heel at a heel strike, the toe once the heel lifts).
                    let (mut slide_t, mut slide_s) = (f32::INFINITY, f32::INFINITY);
                    for (sj, tj, standing, bind, is_toe) in joints {
                        let (Some(standing), Some(bind)) = (standing, bind) else { continue };
                        let speed = flat(sp[sj] - last_source[sj]).length() / dt;
                        // The source joint is in contact: low and slow.
                        if sp[sj].y - standing >= h_max || speed >= v_max {
                            continue;
                        }
                        slide_t = slide_t.min(flat(tp[tj] - last_target[tj]).length() / dt / hips_h_target);
                        slide_s = slide_s.min(speed / hips_h_source);
                        if is_toe || tl.toe.is_none() {
                            let h = tp[tj].y - bind;
                            toe_sum += f64::from(h);
                            toe_min = toe_min.min(h);
                            planted += 1;
                        }
                    }
                    if slide_t.is_finite() {
                        skate_t += f64::from(slide_t);
                        skate_s += f64::from(slide_s);
                        contacts += 1;
                    }
                }
            }
            if f > 0 {
                let popped = pairs.iter().any(|&(t, a)| {
                    (tp[t] - last_target[t]).length() > POP_FACTOR * map.scale() * largest_step[a]
                });
                pops += usize::from(popped);
            }
            last_source = sp;
            last_target = tp;
        }
    }
    let mut all: Vec<f32> = angles.iter().flatten().copied().collect();
    all.sort_by(f32::total_cmp);
    let q = |v: &[f32], p: f32| {
        v.get(((v.len() as f32 * p) as usize).min(v.len().saturating_sub(1))).copied().unwrap_or(0.0)
    };
    let per_bone = bones
        .iter()
        .zip(&mut angles)
        .map(|((name, ..), a)| {
            a.sort_by(f32::total_cmp);
            (name.clone(), q(a, 0.5))
        })
        .collect();
    let count = planted.max(1) as f64;
    let contact_count = contacts.max(1) as f64;
    RetargetQuality {
        frames,
        direction_median: q(&all, 0.5),
        direction_p99: q(&all, 0.99),
        direction_max: all.last().copied().unwrap_or(0.0),
        per_bone,
        planted,
        toe_mean: (toe_sum / count) as f32,
        toe_min: if toe_min.is_finite() { toe_min } else { 0.0 },
        skate: (skate_t / contact_count) as f32,
        source_skate: (skate_s / contact_count) as f32,
        root_path_error: root_error,
        pops,
    }
}
