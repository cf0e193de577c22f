//! Smoothness of transitions, which the paper claims but does not measure: the largest joint
//! acceleration and the foot skating inside each transition window, beside the same statistics
//! of the unedited source clip over the same frames.
//!
//! # Method
//!
//! A transition is played by the runtime [`Character`] (see
//! [`measure_smoothness`]): warped to the request frame, asked for the target
//! behaviour, then ticked at `1 / fps` for `T + W + 1` ticks (`T` the plan's transition time,
//! `W` the blend window: the last crossfade ends at most `W` frames after the last part lands),
//! reading world joint positions (root motion included) after every tick. The *source* window
//! is the request clip itself from the request frame on, for as many frames (fewer where the
//! clip ends): what the unedited motion did over the same time.
//!
//! On a window of positions `p_j(t)` (every joint `j`, samples `t` at `1 / fps`):
//!
//! - **max acceleration**: `max_j,t |p_j(t+1) − 2 p_j(t) + p_j(t−1)| · fps²`, over interior
//!   samples, in rest heights per s²;
//! - **foot skating**: the mean horizontal speed (central difference) of the foot joints over
//!   the samples where the foot is *in contact*, in rest heights per s. A foot is in contact
//!   when its height is at most its ground level plus [`SmoothnessConfig::contact_height`] and
//!   its 3D speed is at most [`SmoothnessConfig::contact_speed`] (both relative to rest
//!   height). A foot's ground level is the 5th percentile of its height over every frame of the
//!   source clips (robust to the odd marker glitch). Foot joints are the joints whose rest
//!   height lies within [`FOOT_REST_BAND`] rest heights of the lowest joint (ankles and toes).
//!
//! Both are reported per method as mean and 95th percentile over transitions, beside the same
//! over the source windows. The transition windows are also pooled into the statistics of
//! [`super::quality`] (acceleration and jerk percentiles over every joint and sample, foot skate,
//! pops), reported beside the same for the whole source clips.

use std::sync::Arc;

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use super::feet::{FOOT_REST_BAND, Feet};
use super::feet::{clip_positions, skating};
use super::quality::{Accumulator, Quality, QualityConfig, SourceQuality};
use crate::graph::GraphSet;
use crate::motion::MotionSet;
use crate::runtime::{Character, CharacterConfig, CharacterError};
use crate::search::Scratch;
pub use crate::stats::percentile;

/// Parameters of the smoothness measurement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SmoothnessConfig {
    /// Height above a foot's ground level below which it may be in contact, in rest heights
    /// (default 0.03, about 5 cm on a 1.7 m body).
    pub contact_height: f32,
    /// Speed below which a low foot is in contact, in rest heights per second (default 0.3,
    /// about 0.5 m/s).
    pub contact_speed: f32,
    /// Measure every `frame_stride`-th request frame of each clip (default 1: all).
    pub frame_stride: usize,
}

impl Default for SmoothnessConfig {
    fn default() -> Self {
        Self { contact_height: 0.03, contact_speed: 0.3, frame_stride: 1 }
    }
}

/// The statistics of one window of motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WindowStats {
    /// Largest joint acceleration, in rest heights per s² (0 for fewer than 3 samples).
    pub max_acceleration: f32,
    /// Mean horizontal foot speed while in contact, in rest heights per s; `None` when no foot
    /// touched the ground in the window.
    pub skating: Option<f32>,
    /// Foot samples in contact (feet × samples).
    pub contact_samples: u32,
    /// Samples in the window.
    pub samples: u32,
}

/// The statistics of a window: `positions` holds `samples × joints` world positions,
/// sample-major, one sample every `1 / fps` seconds.
///
/// # Panics
/// If `positions.len()` is not a multiple of `joints`, or a foot index is out of range.
#[must_use]
pub fn window_stats(
    positions: &[Vec3],
    joints: usize,
    fps: f32,
    feet: &Feet,
    config: &SmoothnessConfig,
) -> WindowStats {
    assert!(joints > 0 && positions.len().is_multiple_of(joints), "whole samples of every joint");
    let n = positions.len() / joints;
    let at = |t: usize, j: usize| positions[t * joints + j];
    let unit = 1.0 / feet.rest_height.max(f32::MIN_POSITIVE);
    let mut max_acc = 0.0f32;
    for t in 1..n.saturating_sub(1) {
        for j in (0..joints).filter(|j| !feet.ignored.contains(j)) {
            let a = (at(t + 1, j) - 2.0 * at(t, j) + at(t - 1, j)).length() * fps * fps * unit;
            max_acc = max_acc.max(a);
        }
    }
    let (sum, contacts) =
        skating(positions, joints, fps, feet, (config.contact_height, config.contact_speed));
    let contacts = contacts as u32;
    WindowStats {
        max_acceleration: max_acc,
        skating: (contacts > 0).then(|| (sum / f64::from(contacts)) as f32),
        contact_samples: contacts,
        samples: n as u32,
    }
}

/// Mean, 95th percentile and maximum of a statistic over transitions (or source windows).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Distribution {
    /// Values counted.
    pub count: usize,
    /// Their mean.
    pub mean: f32,
    /// Their 95th percentile (nearest rank).
    pub p95: f32,
    /// Their maximum.
    pub max: f32,
}

impl Distribution {
    /// The distribution of `values` (all zero when empty).
    #[must_use]
    pub fn of(values: &[f32]) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let mut v = values.to_vec();
        let mean = (v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len() as f64) as f32;
        let p95 = percentile(&mut v, 0.95).unwrap_or(0.0);
        Self { count: v.len(), mean, p95, max: v.last().copied().unwrap_or(0.0) }
    }
}

/// One measured transition: the request, its plan's timing, and the statistics of the
/// transition window beside those of the source clip over the same frames.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransitionSample {
    /// Request clip.
    pub clip: u32,
    /// Request frame.
    pub frame: u32,
    /// Target behaviour.
    pub target: u32,
    /// The plan's `T`, in frames.
    pub time: u32,
    /// The plan's response, in frames.
    pub response: u32,
    /// The played transition window.
    pub transition: WindowStats,
    /// The unedited request clip over the same frames (fewer where it ends).
    pub source: WindowStats,
}

/// A statistic over the transitions beside the same over their source windows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Paired {
    /// Over the transition windows.
    pub transition: Distribution,
    /// Over the source windows.
    pub source: Distribution,
}

/// The smoothness of one method: every measured transition and the summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Smoothness {
    /// Requests played (request frames × other behaviours, after the stride).
    pub requests: usize,
    /// Requests the character could not serve (no plan): not measured.
    pub unreachable: usize,
    /// Max joint acceleration per window, rest heights per s².
    pub max_acceleration: Paired,
    /// Foot skating per window (windows with a contact only), rest heights per s.
    pub skating: Paired,
    /// The feet used.
    pub feet: Feet,
    /// Every measured transition.
    pub samples: Vec<TransitionSample>,
    /// The transition windows pooled (see [`super::quality`]).
    pub quality: Quality,
    /// The source clips, measured the same way.
    pub source_quality: SourceQuality,
}

/// Why smoothness could not be measured.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SmoothnessError {
    /// The character could not be made from the graphs and motion.
    #[error(transparent)]
    Character(#[from] CharacterError),
    /// No behaviour is connected, so no character can start.
    #[error("no behaviour is connected in every part graph")]
    NothingConnected,
    /// The stride is 0.
    #[error("frame_stride must be at least 1")]
    Stride,
}

/// Plays every request of `graphs` (every `config.frame_stride`-th request frame × every other
/// behaviour) on the runtime [`Character`] and measures each transition window against its
/// source window (see the module docs). `motion` must be the set the graphs were built from.
/// Requests run in parallel, one character clone per rayon worker.
///
/// # Errors
/// [`SmoothnessError`] when no character can be made.
pub fn measure_smoothness(
    graphs: Arc<GraphSet>,
    motion: Arc<MotionSet>,
    character: CharacterConfig,
    config: &SmoothnessConfig,
) -> Result<Smoothness, SmoothnessError> {
    if config.frame_stride == 0 {
        return Err(SmoothnessError::Stride);
    }
    let start = graphs.connected_behaviours().first().copied().ok_or(SmoothnessError::NothingConnected)?;
    let base =
        Character::new(Arc::clone(&graphs), Arc::clone(&motion), character, &graphs.behaviours()[start])?;
    let quality_config = QualityConfig {
        contact_height: config.contact_height,
        contact_speed: config.contact_speed,
        ..QualityConfig::default()
    };
    let source_quality = SourceQuality::of(&motion, &quality_config);
    let feet = source_quality.feet.clone();
    let frames: Vec<(usize, u32)> = graphs
        .clips()
        .iter()
        .enumerate()
        .flat_map(|(c, info)| (0..info.frames).map(move |f| (c, f)))
        .filter(|&(c, f)| graphs.parts().iter().all(|g| g.contains(c, f)))
        .filter(|&(_, f)| (f as usize).is_multiple_of(config.frame_stride))
        .collect();
    let measure = Measure {
        graphs: &graphs,
        motion: &motion,
        base: &base,
        feet: &feet,
        max_step: &source_quality.max_step,
        quality_config: &quality_config,
        config,
        joints: motion.skeleton().len(),
        fps: graphs.config().fps,
        blend: graphs.config().window as u32,
    };
    let per_frame: Vec<(usize, Vec<TransitionSample>, Accumulator)> = frames
        .par_iter()
        .map_init(
            || Worker::new(&base, measure.joints),
            |worker, &(clip, frame)| measure.frame(worker, clip, frame),
        )
        .collect();
    let unreachable = per_frame.iter().map(|(u, _, _)| u).sum();
    let mut pooled = Accumulator::default();
    let mut samples: Vec<TransitionSample> = Vec::new();
    for (_, s, a) in per_frame {
        samples.extend(s);
        pooled.merge(a);
    }
    let pick = |f: &dyn Fn(&WindowStats) -> Option<f32>| -> Paired {
        let t: Vec<f32> = samples.iter().filter_map(|s| f(&s.transition)).collect();
        let s: Vec<f32> = samples.iter().filter_map(|s| f(&s.source)).collect();
        Paired { transition: Distribution::of(&t), source: Distribution::of(&s) }
    };
    Ok(Smoothness {
        requests: samples.len() + unreachable,
        unreachable,
        max_acceleration: pick(&|w| Some(w.max_acceleration)),
        skating: pick(&|w| w.skating),
        feet,
        samples,
        quality: pooled.finish(),
        source_quality,
    })
}

/// What every request measurement of [`measure_smoothness`] shares.
struct Measure<'a> {
    graphs: &'a GraphSet,
    motion: &'a MotionSet,
    /// The character every measurement starts from.
    base: &'a Character,
    feet: &'a Feet,
    max_step: &'a [f32],
    quality_config: &'a QualityConfig,
    config: &'a SmoothnessConfig,
    joints: usize,
    fps: f32,
    /// Frames a transition blends over.
    blend: u32,
}

/// One rayon worker's character and buffers.
struct Worker {
    character: Character,
    /// World joint positions of the frames of a window, frame-major.
    window: Vec<Vec3>,
    /// One frame's joint positions.
    frame: Vec<Vec3>,
    search: Option<Box<Scratch>>,
}

impl Worker {
    fn new(base: &Character, joints: usize) -> Self {
        Self {
            character: base.clone(),
            window: Vec::new(),
            frame: vec![Vec3::ZERO; joints],
            search: Some(Box::default()),
        }
    }
}

impl Measure<'_> {
    /// Every request from `(clip, frame)` to another behaviour: the requests that could not be
    /// planned, a sample per planned one, and the pooled quality of their windows.
    fn frame(
        &self,
        worker: &mut Worker,
        clip: usize,
        frame: u32,
    ) -> (usize, Vec<TransitionSample>, Accumulator) {
        let from = self.graphs.clips()[clip].behaviour_index as usize;
        let mut unreachable = 0;
        let mut out = Vec::new();
        let mut pooled = Accumulator::default();
        for target in (0..self.graphs.behaviours().len()).filter(|&t| t != from) {
            match self.request(worker, clip, frame, target, &mut pooled) {
                Some(sample) => out.push(sample),
                None => unreachable += 1,
            }
        }
        (unreachable, out, pooled)
    }

    /// Plays the request from `(clip, frame)` to behaviour `target` and measures its window
    /// (pooled into `pooled` too) against the source clip's; `None` when it cannot be planned.
    fn request(
        &self,
        worker: &mut Worker,
        clip: usize,
        frame: u32,
        target: usize,
        pooled: &mut Accumulator,
    ) -> Option<TransitionSample> {
        let (joints, fps) = (self.joints, self.fps);
        let Worker { character: ch, window, frame: positions, search } = worker;
        // Every measurement starts from the same character (placement included), so the
        // results do not depend on which requests a rayon split ran before: `warp` keeps the
        // world placement, whose size sets the f32 rounding of the positions the
        // accelerations are taken from.
        ch.clone_from(self.base);
        // The frame is in every part's graph, so the warp succeeds.
        ch.warp(clip, frame).ok()?;
        let plan = ch.with_scratch(search, |ch| ch.request(&self.graphs.behaviours()[target])).ok()?;
        let ticks = plan.time + self.blend + 1;
        window.clear();
        window.extend(ch.pose().model_transforms().iter().map(|m| Vec3::from(m.translation)));
        for _ in 0..ticks {
            ch.tick(1.0 / fps);
            window.extend(ch.pose().model_transforms().iter().map(|m| Vec3::from(m.translation)));
        }
        let transition = window_stats(window, joints, fps, self.feet, self.config);
        pooled.add(window, joints, fps, self.feet, Some(self.max_step), self.quality_config);
        let source_clip = &self.motion.clips()[clip];
        let last = (frame as usize + ticks as usize).min(source_clip.frames() - 1);
        window.clear();
        for f in frame as usize..=last {
            clip_positions(self.motion.skeleton(), source_clip, f, positions);
            window.extend_from_slice(positions);
        }
        let source = window_stats(window, joints, fps, self.feet, self.config);
        Some(TransitionSample {
            clip: clip as u32,
            frame,
            target: target as u32,
            time: plan.time,
            response: plan.response,
            transition,
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn feet(joints: Vec<usize>, ground: Vec<f32>) -> Feet {
        Feet { joints, ground, rest_height: 2.0, ignored: vec![] }
    }

    /// The measurement does not depend on how rayon splits the requests: one thread and two
    /// give the same bits (each measurement starts from the same character).
    #[test]
    fn smoothness_is_the_same_on_any_number_of_threads() {
        use crate::generate::{GenerateConfig, generate_locomotion};
        use crate::graph::GraphBuilder;
        use crate::parts::Segmentation;
        let motion = generate_locomotion(&GenerateConfig { cycles: 2, ..GenerateConfig::default() }).unwrap();
        let seg = Segmentation::paper(motion.skeleton()).unwrap();
        let graphs = GraphBuilder::new(&motion, &seg).threshold(0.3).build().unwrap();
        let (graphs, motion) = (Arc::new(graphs), Arc::new(motion));
        let config = SmoothnessConfig { frame_stride: 3, ..SmoothnessConfig::default() };
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                measure_smoothness(
                    Arc::clone(&graphs),
                    Arc::clone(&motion),
                    CharacterConfig::default(),
                    &config,
                )
            })
            .unwrap()
        };
        let one = on(1);
        assert!(one.samples.len() > 10, "{} transitions measured", one.samples.len());
        assert_eq!(on(2), one);
        assert_eq!(on(3), one);
    }

    #[test]
    fn constant_velocity_has_no_acceleration_and_a_jump_has_a_known_one() {
        // Two joints moving at 1 unit per sample: zero acceleration.
        let p: Vec<Vec3> = (0..10).flat_map(|t| [Vec3::X * t as f32, Vec3::Y + Vec3::Z * t as f32]).collect();
        let s = window_stats(&p, 2, 60.0, &feet(vec![], vec![]), &SmoothnessConfig::default());
        assert!(s.max_acceleration.abs() < 1e-3, "{}", s.max_acceleration);
        assert_eq!((s.samples, s.contact_samples, s.skating), (10, 0, None));
        // A step of 0.5 units at sample 5 on an otherwise still joint: the second difference
        // is 0.5 at samples 4 and 5, so the max is 0.5 · 60² / rest height 2 = 900.
        let p: Vec<Vec3> = (0..10).map(|t| if t >= 5 { Vec3::X * 0.5 } else { Vec3::ZERO }).collect();
        let s = window_stats(&p, 1, 60.0, &feet(vec![], vec![]), &SmoothnessConfig::default());
        assert!((s.max_acceleration - 900.0).abs() < 1e-2, "{}", s.max_acceleration);
    }

    #[test]
    fn skating_is_the_horizontal_speed_of_a_low_slow_foot() {
        let cfg = SmoothnessConfig { contact_height: 0.05, contact_speed: 0.5, frame_stride: 1 };
        // Rest height 2: a foot sliding at 0.01 units per sample at 60 fps moves 0.6 units/s =
        // 0.3 rest heights/s, below the contact speed; it is at its ground level.
        let slide: Vec<Vec3> = (0..8).map(|t| Vec3::new(0.01 * t as f32, 0.1, 0.0)).collect();
        let s = window_stats(&slide, 1, 60.0, &feet(vec![0], vec![0.1]), &cfg);
        assert_eq!(s.contact_samples, 8);
        assert!((s.skating.unwrap() - 0.3).abs() < 1e-4, "{:?}", s.skating);
        // The same foot lifted 0.2 units (0.1 rest heights > 0.05) is not in contact.
        let lifted: Vec<Vec3> = slide.iter().map(|p| *p + Vec3::Y * 0.2).collect();
        let s = window_stats(&lifted, 1, 60.0, &feet(vec![0], vec![0.1]), &cfg);
        assert_eq!((s.contact_samples, s.skating), (0, None));
        // A fast foot (1.2 rest heights/s) on the ground is a swing, not a contact.
        let fast: Vec<Vec3> = (0..8).map(|t| Vec3::new(0.04 * t as f32, 0.1, 0.0)).collect();
        assert_eq!(window_stats(&fast, 1, 60.0, &feet(vec![0], vec![0.1]), &cfg).contact_samples, 0);
        // A planted foot does not skate.
        let planted = vec![Vec3::new(1.0, 0.1, 2.0); 5];
        let s = window_stats(&planted, 1, 60.0, &feet(vec![0], vec![0.1]), &cfg);
        assert_eq!((s.contact_samples, s.skating), (5, Some(0.0)));
    }

    #[test]
    fn distribution_and_percentile() {
        let v: Vec<f32> = (1..=100).map(|x| x as f32).collect();
        let d = Distribution::of(&v);
        assert_eq!((d.count, d.p95, d.max), (100, 95.0, 100.0));
        assert!((d.mean - 50.5).abs() < 1e-5);
        assert_eq!(Distribution::of(&[]), Distribution::default());
        assert_eq!(percentile(&mut [3.0, 1.0, 2.0], 0.0), Some(1.0));
        assert_eq!(percentile(&mut [], 0.5), None);
    }
}
