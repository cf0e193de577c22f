//! Runtime storm: 1,000 characters × 10,000 ticks on the generated locomotion set, each
//! character asking for a random behaviour on 5 % of its ticks and ticking by a random dt in
//! [0, 0.1] s (all from seeded generators, so every run is the same run).
//!
//! After every tick, for every character:
//! - no value of the pose is NaN or infinite, and every local rotation has unit length;
//! - no joint turns, and the motion root does not move, by more than the bound derived from
//!   the data (see [`Bounds`]);
//!
//! and over the whole run, memory stays flat after warm-up, as counted by the allocator of this
//! test binary:
//! - no leak: the number of live heap blocks never rises above its value after warm-up (by
//!   more than [`SLACK_BLOCKS`]);
//! - no creep: the live bytes never rise more than [`FLAT_BYTES`] above their value after
//!   warm-up, requests included (a planner keeps a fixed room for options and gives back what a
//!   large search grew beyond it; a character's plan paths keep a fixed room too);
//! - the ticks themselves hold their memory: the live bytes grow by at most [`TICK_BYTES`]
//!   over all crowd ticks after warm-up, and they allocate at most once per crowd tick (the
//!   thread pool's queues, the occasional on-demand loop plan that needs more room);
//! - a character holds at most [`BYTES_PER_CHARACTER`] of heap.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;
use std::time::Instant;

use bpmg_core::generate::{GenerateConfig, generate_locomotion};
use bpmg_core::graph::{GraphBuilder, GraphSet};
use bpmg_core::runtime::{Character, CharacterConfig, Crowd, PartCursor, Stage};
use bpmg_core::{MotionSet, Segmentation};
use bpmg_testing::alloc;
use glam::{Quat, Vec3};
use rayon::prelude::*;

const CHARACTERS: usize = 1_000;
const TICKS: usize = 10_000;
/// Probability that a character makes a request on a tick.
const REQUEST_P: f64 = 0.05;
const MAX_DT_S: f32 = 0.1;
/// Ticks before the heap is expected to be flat (buffers sized, every plan shape seen).
const WARM_UP_TICKS: usize = 500;
/// Live heap blocks that may appear after warm-up (a leak of one block per thousand character
/// ticks would be ten thousand).
const SLACK_BLOCKS: i64 = 64;
/// How much the live heap may grow over all crowd ticks after warm-up.
const TICK_BYTES: i64 = 256 * 1024;
/// How far the live heap may rise above its value after warm-up, over the whole run (for
/// 1,000 characters: 64 bytes each).
const FLAT_BYTES: i64 = 64 * 1024;
/// The most heap one character may hold, its planner's scratch included.
const BYTES_PER_CHARACTER: i64 = 1024 * 1024;
/// Slack on the smooth motion term: interpolated sampling (normalised lerp between frames)
/// does not move at a perfectly uniform speed, and angles are measured in f32.
const SLACK: f32 = 1.25;
/// What foot locking may add to a leg joint's turn per frame (rad): the lock holds the ankle
/// at most 5 % of the leg's length from the animation and releases over 20 frames.
const IK_TURN: f32 = 0.02;
/// Absolute tolerance of an angle (rad) or a distance (m) measured in f32.
const EPS: f32 = 2e-3;

#[global_allocator]
static GLOBAL: bpmg_testing::alloc::Counting = bpmg_testing::alloc::Counting;

/// SplitMix64: a small seeded generator, one per character so the run does not depend on how
/// rayon splits the work.
#[derive(Clone, Copy)]
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.unit() * n as f64) as usize % n
    }
}

/// The angle between two rotations in radians, in [0, π], stable for small angles (unlike
/// `acos` of the dot product).
fn angle(a: Quat, b: Quat) -> f32 {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    2.0 * (a - b).length().atan2((a + b).length())
}

/// The heading of a motion-root rotation: the yaw of its forward +Z axis (as the runtime
/// aligns clips on the ground).
fn heading(q: Quat) -> Quat {
    let f = q * Vec3::Z;
    let yaw = if f.x.abs() + f.z.abs() > 1e-6 { f.x.atan2(f.z) } else { 0.0 };
    Quat::from_rotation_y(yaw)
}

/// `q` without its twist about the up axis (the runtime's seams take the heading off this way).
fn without_heading(q: Quat) -> Quat {
    let t = Quat::from_xyzw(0.0, q.y, 0.0, q.w);
    if t.length_squared() < 1e-12 { q } else { t.normalize().conjugate() * q }
}

/// A joint whose parent lies in another part (a *seam*): the runtime gives it the rotation it has
/// relative to the ground (its chain from the top, the heading taken off at the motion root) in
/// its own part's clip, so that rotation, not its local one, moves as its clips do.
#[derive(Debug)]
struct Seam {
    /// The joints from the top down to and including the motion root.
    top: Vec<usize>,
    /// The joints below the motion root down to the seam's parent.
    below: Vec<usize>,
}

impl Seam {
    /// The seams of the skeleton under the graphs' segmentation, per joint.
    fn all(graphs: &GraphSet, motion: &MotionSet) -> Vec<Option<Seam>> {
        let (skel, seg) = (motion.skeleton(), graphs.segmentation());
        (0..skel.len())
            .map(|j| {
                let parent = skel.parent(j).filter(|&p| seg.part_of(p) != seg.part_of(j))?;
                let mut chain = vec![];
                let mut k = Some(parent);
                while let Some(a) = k {
                    chain.push(a);
                    k = skel.parent(a);
                }
                chain.reverse();
                let split = chain.iter().position(|&k| k == skel.root()).map_or(0, |i| i + 1);
                Some(Seam { top: chain[..split].to_vec(), below: chain[split..].to_vec() })
            })
            .collect()
    }

    /// Joint `j`'s ground-relative rotation in a pose of local rotations `q`.
    fn rotation(&self, q: &[Quat], j: usize) -> Quat {
        let top = self.top.iter().fold(Quat::IDENTITY, |r, &k| r * q[k]);
        let top = if self.top.is_empty() { top } else { without_heading(top) };
        self.below.iter().fold(top, |r, &k| r * q[k]) * q[j]
    }
}

/// Per-tick motion bounds derived from the clips and graphs. With `Δf = dt · fps · max_rate`
/// frames played in a tick, joint `j` may turn by at most
///
/// `SLACK · ω_j · Δf` (playing its clips)
/// `+ 1.5 · Δf / L_min · (J_j + 2 ω_j L_max)` (while it crossfades: the smoothstep weight rises
///   by at most `1.5 Δf / L` and the source and target differ by at most the jump plus what
///   both moved during the fade)
/// `+ (⌈Δf⌉ + 1) · J_j` (on a tick where its part jumped: a jump that interrupts a crossfade
///   moves the pose by up to the jump times the weight; a part jumps at most once a frame),
///
/// where `ω_j` is the joint's largest turn between two consecutive frames of any clip, `J_j`
/// its largest turn across a transition of its part's graph (source frame after the jump
/// against the target frame; for the motion root with the heading of each side removed, since
/// the runtime re-aligns it), and `L_min`, `L_max` the shortest and longest blends. The motion
/// root's world position is bounded the same way from its largest speed per frame `v` and its
/// largest height change across a transition.
///
/// `max_rate` is the fastest a cursor plays at any instant: the search's `max_rate`, plus what
/// a ramped rate change overshoots (up to 0.512 × the change, between `min_rate` and 1).
/// "Crossfades" include inertialization: its offset moves by at most `(1 + 1/e)|v0| +
/// y|x0|/e` per second, within the crossfade bound for the default half-life. A leg held by
/// foot locking may turn a little more than its clips: [`IK_TURN`] per frame. For a seam joint
/// ([`Seam`]) the rotation bounded is its ground-relative one, from the clips' ground-relative
/// rotations.
#[derive(Debug)]
struct Bounds {
    fps: f32,
    max_rate: f32,
    omega: Vec<f32>,
    jump: Vec<f32>,
    speed: f32,
    jump_height: f32,
    blend_min: f32,
    blend_max: f32,
}

impl Bounds {
    fn new(graphs: &GraphSet, motion: &MotionSet, config: &CharacterConfig, seams: &[Option<Seam>]) -> Self {
        let skel = motion.skeleton();
        let (n, root) = (skel.len(), skel.root());
        let mut omega = vec![0.0_f32; n];
        let mut speed = 0.0_f32;
        let rotation = |q: &[Quat], j: usize| seams[j].as_ref().map_or(q[j], |s| s.rotation(q, j));
        for clip in motion.clips() {
            for f in 1..clip.frames() {
                let (a, b) = (clip.rotations(f - 1), clip.rotations(f));
                for (j, w) in omega.iter_mut().enumerate() {
                    *w = w.max(angle(rotation(a, j), rotation(b, j)));
                }
                speed = speed.max((clip.root_translation(f) - clip.root_translation(f - 1)).length());
            }
        }
        let mut jump = vec![0.0_f32; n];
        let (mut jump_height, mut blend_min, mut blend_max) = (0.0_f32, f32::INFINITY, 0.0_f32);
        let clips = motion.clips();
        for (p, g) in graphs.parts().iter().enumerate() {
            for t in g.transitions() {
                let (a, b) = (&clips[t.from_clip as usize], &clips[t.to_clip as usize]);
                let fa = (t.from_frame as usize + 1).min(a.frames() - 1);
                let fb = t.to_frame as usize;
                for &j in &graphs.segmentation().parts()[p].joints {
                    let (qa, qb) = (rotation(a.rotations(fa), j), rotation(b.rotations(fb), j));
                    let d = if j == root {
                        angle(heading(qa).inverse() * qa, heading(qb).inverse() * qb)
                    } else {
                        angle(qa, qb)
                    };
                    jump[j] = jump[j].max(d);
                }
                if graphs.segmentation().part_of(root) == p {
                    jump_height =
                        jump_height.max((a.root_translation(fa).y - b.root_translation(fb).y).abs());
                }
                if t.blend_frames > 0 {
                    blend_min = blend_min.min(f32::from(t.blend_frames));
                    blend_max = blend_max.max(f32::from(t.blend_frames));
                }
            }
        }
        let fps = graphs.config().fps;
        let ramp_overshoot = 0.52 * (config.search.max_rate.max(1.0) - config.search.min_rate).max(0.0);
        // Phase locking plays a free part up to `phase_lock` faster.
        let max_rate = config.search.max_rate.max(1.0) + ramp_overshoot + config.phase_lock;
        Self { fps, max_rate, omega, jump, speed, jump_height, blend_min, blend_max: blend_max.max(1.0) }
    }

    /// The most joint `j` may turn in a tick of `dt_s`.
    fn turn(&self, j: usize, dt_s: f32, blending: bool, jumped: bool, leg: bool) -> f32 {
        let ik = if leg { IK_TURN * dt_s * self.fps * self.max_rate } else { 0.0 };
        self.limit(self.omega[j], self.jump[j], dt_s, blending, jumped) + ik
    }

    /// The most the motion root may move in a tick of `dt_s`.
    fn travel(&self, dt_s: f32, blending: bool, jumped: bool) -> f32 {
        self.limit(self.speed, self.jump_height, dt_s, blending, jumped)
    }

    fn limit(&self, per_frame: f32, jump: f32, dt_s: f32, blending: bool, jumped: bool) -> f32 {
        let df = dt_s * self.fps * self.max_rate;
        let mut b = SLACK * per_frame * df + EPS;
        if blending || jumped {
            b += 1.5 * df / self.blend_min.max(1.0) * (jump + 2.0 * per_frame * self.blend_max);
        }
        if jumped {
            b += (df.ceil() + 1.0) * jump;
        }
        b
    }
}

/// Whether a part left its clip's smooth playback this tick: another clip, a frame that went
/// back or further than it can play, or another step of its path.
fn jumped(before: &PartCursor, after: &PartCursor, df_max: f32) -> bool {
    let step = |c: &PartCursor| match c.stage {
        Stage::OnPath { step } => Some(step),
        _ => None,
    };
    before.clip != after.clip
        || after.frame < before.frame - 1e-4
        || after.frame > before.frame + df_max + 1e-3
        || (step(before).is_some() && step(after).is_some() && step(before) != step(after))
}

/// One character and what the test remembers of its last pose.
struct Actor {
    rng: Rng,
    rotations: Vec<Quat>,
    root_rotation: Quat,
    root_position: Vec3,
    cursors: Vec<PartCursor>,
    /// Per part: whether it was blending out of a jump (crossfade or inertialization).
    blending: Vec<bool>,
    requests: u64,
    served: u64,
    /// The largest measured turn or travel as a fraction of its bound, over the run.
    worst: f32,
}

impl Actor {
    fn remember(&mut self, c: &Character) {
        self.rotations.copy_from_slice(c.pose().local_rotations());
        let root = c.pose().root_transform();
        self.root_rotation = Quat::from_mat3a(&root.matrix3).normalize();
        self.root_position = root.translation.into();
        self.cursors.copy_from_slice(c.cursors());
        for (p, b) in self.blending.iter_mut().enumerate() {
            *b = c.part_blending(p);
        }
    }
}

/// Checks one character after a tick of `dt_s` against what it was; returns the largest
/// fraction of a bound used, or a description of the first violation.
fn check(
    c: &Character,
    a: &Actor,
    dt_s: f32,
    bounds: &Bounds,
    (joint_part, legs, seams): (&[usize], &[bool], &[Option<Seam>]),
    root: usize,
) -> Result<f32, String> {
    for (j, q) in c.pose().local_rotations().iter().enumerate() {
        if !q.is_finite() || (q.length() - 1.0).abs() > 1e-3 {
            return Err(format!("joint {j}: rotation {q:?} is not a unit quaternion"));
        }
    }
    if c.pose().local_translations().iter().any(|t| !t.is_finite())
        || c.pose().model_transforms().iter().any(|m| !m.is_finite())
    {
        return Err("a translation or transform is not finite".into());
    }
    let df_max = dt_s * bounds.fps * bounds.max_rate;
    let parts: Vec<(bool, bool)> = a
        .cursors
        .iter()
        .zip(c.cursors())
        .enumerate()
        .map(|(p, (b, n))| (a.blending[p] || c.part_blending(p), jumped(b, n, df_max)))
        .collect();
    let mut worst = 0.0_f32;
    let transform = c.pose().root_transform();
    let root_rotation = Quat::from_mat3a(&transform.matrix3).normalize();
    for j in 0..joint_part.len() {
        let (blending, jump) = parts[joint_part[j]];
        let turned = if j == root {
            angle(a.root_rotation, root_rotation)
        } else if let Some(seam) = &seams[j] {
            angle(seam.rotation(&a.rotations, j), seam.rotation(c.pose().local_rotations(), j))
        } else {
            angle(a.rotations[j], c.pose().local_rotations()[j])
        };
        let limit = bounds.turn(j, dt_s, blending, jump, legs[j]);
        worst = worst.max(turned / limit);
        if turned > limit {
            return Err(format!(
                "joint {j} turned {turned:.4} rad in a tick of {dt_s:.4} s (bound {limit:.4}; blending {blending}, jumped {jump})"
            ));
        }
    }
    let (blending, jump) = parts[joint_part[root]];
    let moved = (Vec3::from(transform.translation) - a.root_position).length();
    let limit = bounds.travel(dt_s, blending, jump);
    worst = worst.max(moved / limit);
    if moved > limit {
        return Err(format!(
            "the root moved {moved:.4} in a tick of {dt_s:.4} s (bound {limit:.4}; blending {blending}, jumped {jump})"
        ));
    }
    Ok(worst)
}

fn data() -> (Arc<GraphSet>, Arc<MotionSet>) {
    let motion = generate_locomotion(&GenerateConfig::default()).unwrap();
    let seg = Segmentation::paper(motion.skeleton()).unwrap();
    let graphs = GraphBuilder::new(&motion, &seg).build().unwrap();
    (Arc::new(graphs), Arc::new(motion))
}

#[test]
fn storm_of_characters_stays_sane_and_flat() {
    let start = Instant::now();
    let (graphs, motion) = data();
    let config = CharacterConfig::default();
    let seams = Seam::all(&graphs, &motion);
    let bounds = Bounds::new(&graphs, &motion, &config, &seams);
    let behaviours = graphs.behaviours().to_vec();
    let root = motion.skeleton().root();
    let joint_part: Vec<usize> =
        (0..motion.skeleton().len()).map(|j| graphs.segmentation().part_of(j)).collect();
    eprintln!("storm: bounds {bounds:?}");
    // The joints foot locking may turn: every leg's hip and what hangs below it.
    let mut legs = vec![false; joint_part.len()];
    let feet = bpmg_core::contact::Feet::find(motion.skeleton(), graphs.segmentation()).unwrap();
    for leg in feet.legs() {
        for &j in &leg.subtree {
            legs[j] = true;
        }
    }
    // Leaf joints the generator never turns have ω = 0 and must then not turn at all.
    assert!(bounds.omega.iter().all(|w| w.is_finite() && *w >= 0.0) && bounds.omega.iter().any(|w| *w > 0.0));
    assert!(bounds.blend_min.is_finite() && bounds.speed > 0.0);

    // The heap before the crowd: the data, the shared tables and the first character.
    let live_at_start = alloc::live_bytes();
    // Spread the crowd over every frame that all parts keep, in every behaviour.
    let first = Character::new(Arc::clone(&graphs), Arc::clone(&motion), config, &behaviours[0]).unwrap();
    let starts: Vec<(usize, u32)> = graphs
        .clips()
        .iter()
        .enumerate()
        .flat_map(|(c, info)| (0..info.frames).map(move |f| (c, f)))
        .filter(|&(c, f)| graphs.parts().iter().all(|g| g.contains(c, f)))
        .collect();
    assert!(!starts.is_empty());
    let mut seed = Rng(0x5704_4d00);
    let mut characters = Vec::with_capacity(CHARACTERS);
    let mut actors = Vec::with_capacity(CHARACTERS);
    for k in 0..CHARACTERS {
        let mut c = first.clone();
        let (clip, frame) = starts[seed.below(starts.len())];
        c.warp(clip, frame).unwrap();
        let mut a = Actor {
            rng: Rng(seed.next() ^ k as u64),
            rotations: vec![Quat::IDENTITY; joint_part.len()],
            root_rotation: Quat::IDENTITY,
            root_position: Vec3::ZERO,
            cursors: c.cursors().to_vec(),
            blending: vec![false; c.cursors().len()],
            requests: 0,
            served: 0,
            worst: 0.0,
        };
        a.remember(&c);
        characters.push(c);
        actors.push(a);
    }
    let mut crowd = Crowd::new(characters);
    let mut dt = vec![0.0_f32; CHARACTERS];
    let mut dt_rng = Rng(0xd7);
    let (mut live_after_warm_up, mut live_max) = (0_i64, 0_i64);
    let (mut blocks_after_warm_up, mut blocks_max) = (0_i64, 0_i64);
    let (mut tick_allocs, mut tick_phases, mut tick_bytes) = (0_u64, 0_u64, 0_i64);
    let setup_s = start.elapsed().as_secs_f32();

    for tick in 0..TICKS {
        // Requests, in parallel, each character from its own generator.
        crowd.characters.par_iter_mut().zip(actors.par_iter_mut()).for_each(|(c, a)| {
            if a.rng.unit() < REQUEST_P {
                a.requests += 1;
                let b = a.rng.below(behaviours.len());
                if c.request(&behaviours[b]).is_ok() {
                    a.served += 1;
                }
                // A request changes the plan, not the pose: the pose to compare with stays.
                a.cursors.copy_from_slice(c.cursors());
            }
        });
        for d in &mut dt {
            *d = (dt_rng.unit() * f64::from(MAX_DT_S)) as f32;
        }
        let (allocs_before, live_before) = (alloc::allocations(), alloc::live_bytes());
        crowd.tick_each(&dt);
        if tick >= WARM_UP_TICKS {
            tick_allocs += alloc::allocations() - allocs_before;
            tick_bytes += alloc::live_bytes() - live_before;
            tick_phases += 1;
        }
        let failure = crowd
            .characters
            .par_iter()
            .zip(actors.par_iter_mut())
            .zip(dt.par_iter())
            .enumerate()
            .find_map_any(|(k, ((c, a), &dt_s))| {
                let r = check(c, a, dt_s, &bounds, (&joint_part, &legs, &seams), root);
                a.remember(c);
                match r {
                    Ok(worst) => {
                        a.worst = a.worst.max(worst);
                        None
                    }
                    Err(e) => Some(format!("tick {tick}, character {k}: {e}")),
                }
            });
        if let Some(e) = failure {
            panic!("{e}");
        }
        let (live, blocks) = (alloc::live_bytes(), alloc::live_blocks());
        if tick == WARM_UP_TICKS {
            (live_after_warm_up, blocks_after_warm_up) = (live, blocks);
        }
        if tick >= WARM_UP_TICKS {
            live_max = live_max.max(live);
            blocks_max = blocks_max.max(blocks);
        }
    }
    let requests: u64 = actors.iter().map(|a| a.requests).sum();
    let served: u64 = actors.iter().map(|a| a.served).sum();
    let worst = actors.iter().map(|a| a.worst).fold(0.0_f32, f32::max);
    eprintln!(
        "storm: {CHARACTERS} characters × {TICKS} ticks in {:.1} s (set-up {setup_s:.1} s); {requests} requests, \
         {served} served; largest motion {:.0} % of its bound; after warm-up: live heap {live_after_warm_up} B in {blocks_after_warm_up} blocks, at \
         most {live_max} B in {blocks_max} blocks; crowd ticks: {tick_allocs} allocations and {tick_bytes} B in \
         {tick_phases} ticks",
        start.elapsed().as_secs_f32(),
        100.0 * worst
    );
    let expected = CHARACTERS as f64 * TICKS as f64 * REQUEST_P;
    assert!((requests as f64 - expected).abs() < 0.05 * expected, "{requests} requests");
    assert!(served > requests / 2, "only {served} of {requests} requests served");
    assert!(
        blocks_max - blocks_after_warm_up <= SLACK_BLOCKS,
        "{} heap blocks more after warm-up: a leak",
        blocks_max - blocks_after_warm_up
    );
    assert!(
        live_max - live_after_warm_up <= FLAT_BYTES,
        "the live heap rose by {} B after warm-up",
        live_max - live_after_warm_up
    );
    assert!(tick_bytes <= TICK_BYTES, "the crowd ticks grew the heap by {tick_bytes} B after warm-up");
    assert!(tick_allocs <= tick_phases, "{tick_allocs} allocations in {tick_phases} crowd ticks");
    let per_character = (live_max - live_at_start) / CHARACTERS as i64;
    assert!(per_character <= BYTES_PER_CHARACTER, "{per_character} B of heap per character");
}
