//! Motion quality as a viewer sees it: how hard joints accelerate and jerk, how far planted feet
//! slide, and how often a joint *pops* — each over all joints and frames, beside the same
//! figure for the source clips.
//!
//! # Method
//!
//! On world joint positions `p_j(t)` sampled every `1 / fps` seconds (root motion included), in
//! rest heights:
//!
//! - **acceleration** `|p(t+1) − 2 p(t) + p(t−1)| · fps²` (rest heights/s²) and **jerk**
//!   `|p(t+2) − 3 p(t+1) + 3 p(t) − p(t−1)| · fps³` (rest heights/s³), every joint and interior
//!   sample, pooled; their 99th and 99.9th percentiles (nearest rank) are reported;
//! - **foot skate**: the mean horizontal speed of the foot joints over the samples where they
//!   are in contact (low and slow, as in [`super::smoothness`]), rest heights/s;
//! - **pops**: joint-samples where a joint moves farther in one frame than
//!   [`QualityConfig::pop_factor`] times the farthest it moves in one frame in any source clip.
//!
//! Joints above the motion root (a static file root) are left out ([`Feet::ignored`]).
//!
//! [`SourceQuality::of`] measures every source clip the same way (its own root motion), so each
//! statistic can be read beside the source's; [`measure_sequence`] plays a long seeded sequence
//! of behaviour requests on the runtime character and measures what it shows.

use std::sync::Arc;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::feet::{Feet, clip_positions, skating};
use crate::generate::rng::SplitMix64;
use crate::graph::GraphSet;
use crate::motion::MotionSet;
use crate::runtime::{Character, CharacterConfig, CharacterError};

/// Parameters of the quality measures.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct QualityConfig {
    /// Height above a foot's ground level below which it may be in contact, in rest heights
    /// (default 0.03).
    pub contact_height: f32,
    /// Speed below which a low foot is in contact, in rest heights per second (default 0.3).
    pub contact_speed: f32,
    /// A joint pops when one frame moves it more than this times its largest one-frame step in
    /// any source clip (default 1.5).
    pub pop_factor: f32,
}

impl Default for QualityConfig {
    fn default() -> Self {
        Self { contact_height: 0.03, contact_speed: 0.3, pop_factor: 1.5 }
    }
}

/// The quality statistics of some motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Quality {
    /// Pose samples measured.
    pub samples: u64,
    /// 99th percentile of joint acceleration, rest heights/s².
    pub acc_p99: f32,
    /// 99.9th percentile of joint acceleration, rest heights/s².
    pub acc_p999: f32,
    /// 99th percentile of joint jerk, rest heights/s³.
    pub jerk_p99: f32,
    /// Mean horizontal foot speed while in contact, rest heights/s (`None`: no contact).
    pub skate: Option<f32>,
    /// Foot samples in contact.
    pub contact_samples: u64,
    /// Joint-samples that moved more than the pop factor allows.
    pub pops: u64,
}

/// Pooled values of one or more windows of motion, before the percentiles are taken.
#[derive(Clone, Debug, Default)]
pub(crate) struct Accumulator {
    acc: Vec<f32>,
    jerk: Vec<f32>,
    skate_sum: f64,
    contacts: u64,
    pops: u64,
    samples: u64,
}

impl Accumulator {
    /// Adds a window of `positions` (`samples × joints`, sample-major). `max_step` holds each
    /// joint's largest one-frame step in the sources (rest heights); `None` counts no pops.
    pub(crate) fn add(
        &mut self,
        positions: &[Vec3],
        joints: usize,
        fps: f32,
        feet: &Feet,
        max_step: Option<&[f32]>,
        config: &QualityConfig,
    ) {
        if joints == 0 {
            return;
        }
        let n = positions.len() / joints;
        let at = |t: usize, j: usize| positions[t * joints + j];
        let unit = 1.0 / feet.rest_height.max(f32::MIN_POSITIVE);
        let body = |j: &usize| !feet.ignored.contains(j);
        self.samples += n as u64;
        for t in 1..n.saturating_sub(1) {
            for j in (0..joints).filter(body) {
                let a = at(t + 1, j) - 2.0 * at(t, j) + at(t - 1, j);
                self.acc.push(a.length() * fps * fps * unit);
            }
        }
        for t in 1..n.saturating_sub(2) {
            for j in (0..joints).filter(body) {
                let k = at(t + 2, j) - 3.0 * at(t + 1, j) + 3.0 * at(t, j) - at(t - 1, j);
                self.jerk.push(k.length() * fps * fps * fps * unit);
            }
        }
        if let Some(max_step) = max_step {
            for t in 1..n {
                for (j, &m) in max_step.iter().enumerate().take(joints).filter(|(j, _)| body(j)) {
                    if (at(t, j) - at(t - 1, j)).length() * unit > config.pop_factor * m {
                        self.pops += 1;
                    }
                }
            }
        }
        let (sum, contacts) =
            skating(positions, joints, fps, feet, (config.contact_height, config.contact_speed));
        self.skate_sum += sum;
        self.contacts += contacts;
    }

    /// Adds everything `other` pooled.
    pub(crate) fn merge(&mut self, other: Accumulator) {
        self.acc.extend_from_slice(&other.acc);
        self.jerk.extend_from_slice(&other.jerk);
        self.skate_sum += other.skate_sum;
        self.contacts += other.contacts;
        self.pops += other.pops;
        self.samples += other.samples;
    }

    /// The statistics of everything added (the order of additions does not matter).
    pub(crate) fn finish(mut self) -> Quality {
        Quality {
            samples: self.samples,
            acc_p99: rank(&mut self.acc, 0.99),
            acc_p999: rank(&mut self.acc, 0.999),
            jerk_p99: rank(&mut self.jerk, 0.99),
            skate: (self.contacts > 0).then(|| (self.skate_sum / self.contacts as f64) as f32),
            contact_samples: self.contacts,
            pops: self.pops,
        }
    }
}

/// The nearest-rank `q`-quantile of `values` (0 when empty); reorders `values`.
fn rank(values: &mut [f32], q: f64) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let k = ((q * values.len() as f64).ceil() as usize).clamp(1, values.len()) - 1;
    *values.select_nth_unstable_by(k, f32::total_cmp).1
}

/// One source clip's quality.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClipQuality {
    /// Clip name.
    pub name: String,
    /// Its statistics (no pops by construction: its steps set the bound).
    pub quality: Quality,
}

/// The source clips' quality, and the per-joint step bounds that define a pop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceQuality {
    /// Per clip.
    pub clips: Vec<ClipQuality>,
    /// Per joint: the largest one-frame step in any source clip, rest heights.
    pub max_step: Vec<f32>,
    /// The feet and ground levels used for contacts.
    pub feet: Feet,
}

impl SourceQuality {
    /// Measures every clip of `motion` (at its own frame rate: the graphs' rate, 60 fps, for a
    /// set made for the runtime).
    #[must_use]
    pub fn of(motion: &MotionSet, config: &QualityConfig) -> Self {
        let feet = Feet::of(motion);
        let skeleton = motion.skeleton();
        let joints = skeleton.len();
        let unit = 1.0 / feet.rest_height.max(f32::MIN_POSITIVE);
        let mut max_step = vec![0.0f32; joints];
        let mut positions = Vec::new();
        let mut scratch = vec![Vec3::ZERO; joints];
        let mut clips = Vec::with_capacity(motion.clips().len());
        for clip in motion.clips() {
            positions.clear();
            for f in 0..clip.frames() {
                clip_positions(skeleton, clip, f, &mut scratch);
                positions.extend_from_slice(&scratch);
            }
            for t in 1..clip.frames() {
                for (j, m) in max_step.iter_mut().enumerate() {
                    let step = (positions[t * joints + j] - positions[(t - 1) * joints + j]).length() * unit;
                    *m = m.max(step);
                }
            }
            let mut acc = Accumulator::default();
            acc.add(&positions, joints, clip.fps(), &feet, None, config);
            clips.push(ClipQuality { name: clip.name.clone(), quality: acc.finish() });
        }
        Self { clips, max_step, feet }
    }

    /// The largest value of a statistic over the clips (0 without clips).
    #[must_use]
    pub fn largest(&self, stat: impl Fn(&Quality) -> f32) -> f32 {
        self.clips.iter().map(|c| stat(&c.quality)).fold(0.0, f32::max)
    }

    /// The smallest value of a statistic over the clips (0 without clips).
    #[must_use]
    pub fn smallest(&self, stat: impl Fn(&Quality) -> f32) -> f32 {
        self.clips.iter().map(|c| stat(&c.quality)).reduce(f32::min).unwrap_or(0.0)
    }

    /// The mean foot skate over the clips that have contacts, weighted by contact samples.
    #[must_use]
    pub fn mean_skate(&self) -> Option<f32> {
        let (sum, n) = self.clips.iter().fold((0.0f64, 0u64), |(s, n), c| match c.quality.skate {
            Some(k) => (s + f64::from(k) * c.quality.contact_samples as f64, n + c.quality.contact_samples),
            None => (s, n),
        });
        (n > 0).then(|| (sum / n as f64) as f32)
    }
}

/// A long seeded sequence of behaviour requests.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SequenceConfig {
    /// Length in seconds (default 60).
    pub seconds: f32,
    /// Seed of the request times and targets (default 1).
    pub seed: u64,
    /// Shortest and longest time between two requests, seconds (default 0.6 and 2.0).
    pub min_interval_s: f32,
    /// See [`min_interval_s`](Self::min_interval_s).
    pub max_interval_s: f32,
}

impl Default for SequenceConfig {
    fn default() -> Self {
        Self { seconds: 60.0, seed: 1, min_interval_s: 0.6, max_interval_s: 2.0 }
    }
}

impl SequenceConfig {
    /// The requests: `(time in seconds, behaviour index)`, each behaviour one of `behaviours`
    /// other than the previous request's (the first differs from `start`). Depends on the seed
    /// alone.
    #[must_use]
    pub fn requests(&self, behaviours: &[usize], start: usize) -> Vec<(f32, usize)> {
        let mut rng = SplitMix64::new(self.seed);
        let mut out = Vec::new();
        let (lo, hi) =
            (self.min_interval_s.max(1e-3), self.max_interval_s.max(self.min_interval_s.max(1e-3)));
        let mut t = 0.0f32;
        let mut last = start;
        loop {
            t += lo + (hi - lo) * rng.unit();
            // NaN seconds end the sequence too.
            if t.partial_cmp(&self.seconds) != Some(std::cmp::Ordering::Less) {
                break;
            }
            let others: Vec<usize> = behaviours.iter().copied().filter(|&b| b != last).collect();
            if others.is_empty() {
                break;
            }
            let b = others[((rng.unit() * others.len() as f32) as usize).min(others.len() - 1)];
            out.push((t, b));
            last = b;
        }
        out
    }
}

/// What [`measure_sequence`] measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceQuality {
    /// The sequence.
    pub sequence: SequenceConfig,
    /// Requests made.
    pub requests: usize,
    /// Requests the character could not serve.
    pub failed: usize,
    /// Mean response (frames until the first part moves) and transition time `T` of the served
    /// requests.
    pub mean_response: f32,
    /// See [`mean_response`](Self::mean_response).
    pub mean_time: f32,
    /// The motion shown.
    pub quality: Quality,
    /// The source clips.
    pub source: SourceQuality,
}

/// Why quality could not be measured.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum QualityError {
    /// The character could not be made from the graphs and motion.
    #[error(transparent)]
    Character(#[from] CharacterError),
    /// No behaviour is connected, so no character can start.
    #[error("no behaviour is connected in every part graph")]
    NothingConnected,
    /// The sequence is shorter than three frames, or its intervals are not finite.
    #[error("the sequence must be finite and last at least three frames")]
    Sequence,
}

/// The quality of world joint positions (`positions`: frame-major, `joints` per frame, at
/// `fps`), measured as [`measure_sequence`] measures a sequence: against `source`'s feet for
/// skate and its largest steps for pops.
#[must_use]
pub fn measure_positions(
    positions: &[Vec3],
    joints: usize,
    fps: f32,
    source: &SourceQuality,
    config: &QualityConfig,
) -> Quality {
    let mut acc = Accumulator::default();
    acc.add(positions, joints, fps, &source.feet, Some(&source.max_step), config);
    acc.finish()
}

/// Plays `sequence` on a character made from `graphs`, `motion` and `config`, starting in the
/// first connected behaviour and requesting connected behaviours only, ticking at the graphs'
/// frame rate, and measures the world joint positions it shows.
///
/// # Errors
/// [`QualityError`] when no character can be made or the sequence is degenerate.
pub fn measure_sequence(
    graphs: Arc<GraphSet>,
    motion: Arc<MotionSet>,
    config: CharacterConfig,
    sequence: &SequenceConfig,
    quality: &QualityConfig,
) -> Result<SequenceQuality, QualityError> {
    let fps = graphs.config().fps;
    let ticks = (sequence.seconds * fps).floor();
    if !(ticks.is_finite()
        && ticks >= 2.0
        && sequence.min_interval_s.is_finite()
        && sequence.max_interval_s.is_finite())
    {
        return Err(QualityError::Sequence);
    }
    let connected = graphs.connected_behaviours();
    let start = connected.first().copied().ok_or(QualityError::NothingConnected)?;
    let mut ch =
        Character::new(Arc::clone(&graphs), Arc::clone(&motion), config, &graphs.behaviours()[start])?;
    let requests = sequence.requests(&connected, start);
    let source = SourceQuality::of(&motion, quality);
    let joints = motion.skeleton().len();
    let mut positions = Vec::with_capacity((ticks as usize + 1) * joints);
    positions.extend(ch.pose().model_transforms().iter().map(|m| Vec3::from(m.translation)));
    let (mut next, mut failed) = (0, 0);
    let (mut response, mut time, mut served) = (0.0f64, 0.0f64, 0usize);
    for k in 1..=ticks as usize {
        let t = k as f32 / fps;
        while next < requests.len() && requests[next].0 <= t {
            match ch.request(&graphs.behaviours()[requests[next].1]) {
                Ok(plan) => {
                    served += 1;
                    response += f64::from(plan.response);
                    time += f64::from(plan.time);
                }
                Err(_) => failed += 1,
            }
            next += 1;
        }
        ch.tick(1.0 / fps);
        positions.extend(ch.pose().model_transforms().iter().map(|m| Vec3::from(m.translation)));
    }
    let mut acc = Accumulator::default();
    acc.add(&positions, joints, fps, &source.feet, Some(&source.max_step), quality);
    let mean = |x: f64| if served > 0 { (x / served as f64) as f32 } else { 0.0 };
    Ok(SequenceQuality {
        sequence: *sequence,
        requests: requests.len(),
        failed,
        mean_response: mean(response),
        mean_time: mean(time),
        quality: acc.finish(),
        source,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn feet() -> Feet {
        Feet { joints: vec![], ground: vec![], rest_height: 2.0, ignored: vec![] }
    }

    #[test]
    fn uniform_motion_has_no_acceleration_and_a_step_has_known_figures() {
        let cfg = QualityConfig::default();
        let line: Vec<Vec3> = (0..20).map(|t| Vec3::X * t as f32 * 0.01).collect();
        let mut a = Accumulator::default();
        a.add(&line, 1, 60.0, &feet(), Some(&[0.005]), &cfg);
        let q = a.finish();
        assert_eq!(q.samples, 20);
        assert!(q.acc_p99 < 1e-2 && q.jerk_p99 < 1.0, "{q:?}");
        // Each step is 0.01 / 2 = 0.005 rest heights: exactly the bound, below 1.5 × it.
        assert_eq!(q.pops, 0);
        // A still joint that moves 0.5 units in one frame: second differences 0.5 (twice), so
        // the top acceleration is 0.5 · 60² / 2 = 900; third differences 0.5, 1.0, 0.5 → the
        // top jerk is 1.0 · 60³ / 2 = 108 000; the step of 0.25 rest heights pops.
        let step: Vec<Vec3> = (0..10).map(|t| if t >= 5 { Vec3::X * 0.5 } else { Vec3::ZERO }).collect();
        let mut a = Accumulator::default();
        a.add(&step, 1, 60.0, &feet(), Some(&[0.1]), &cfg);
        let q = a.finish();
        assert!((q.acc_p999 - 900.0).abs() < 1e-2, "{q:?}");
        assert!((q.jerk_p99 - 108_000.0).abs() < 1.0, "{q:?}");
        assert_eq!(q.pops, 1);
    }

    #[test]
    fn pooled_percentiles_do_not_depend_on_the_order_of_windows() {
        let cfg = QualityConfig::default();
        let w1: Vec<Vec3> = (0..30).map(|t| Vec3::new((t as f32 * 0.3).sin(), 0.0, 0.0)).collect();
        let w2: Vec<Vec3> = (0..25).map(|t| Vec3::new(0.0, (t as f32 * 0.7).cos(), 0.0)).collect();
        let (mut a, mut b, mut c, mut d) =
            (Accumulator::default(), Accumulator::default(), Accumulator::default(), Accumulator::default());
        a.add(&w1, 1, 60.0, &feet(), None, &cfg);
        b.add(&w2, 1, 60.0, &feet(), None, &cfg);
        c.add(&w2, 1, 60.0, &feet(), None, &cfg);
        d.add(&w1, 1, 60.0, &feet(), None, &cfg);
        a.merge(b);
        c.merge(d);
        assert_eq!(a.finish(), c.finish());
    }

    #[test]
    fn requests_follow_the_seed_and_change_behaviour() {
        let s = SequenceConfig { seconds: 30.0, seed: 9, ..SequenceConfig::default() };
        let r = s.requests(&[0, 1, 2], 0);
        assert_eq!(r, s.requests(&[0, 1, 2], 0));
        assert_ne!(r, SequenceConfig { seed: 10, ..s }.requests(&[0, 1, 2], 0));
        assert!(r.len() >= 15 && r.len() <= 50, "{}", r.len());
        let mut last = (0.0, 0);
        for &(t, b) in &r {
            assert!(t - last.0 >= 0.6 - 1e-4 && t - last.0 <= 2.0 + 1e-4 && t < 30.0);
            assert_ne!(b, last.1);
            last = (t, b);
        }
        assert!(s.requests(&[0], 0).is_empty());
    }

    #[test]
    fn a_generated_sequence_is_measured_beside_its_sources() {
        use crate::generate::{GenerateConfig, generate_locomotion};
        use crate::graph::GraphBuilder;
        use crate::parts::Segmentation;
        let motion = generate_locomotion(&GenerateConfig { cycles: 2, ..GenerateConfig::default() }).unwrap();
        let seg = Segmentation::paper(motion.skeleton()).unwrap();
        let graphs = GraphBuilder::new(&motion, &seg).threshold(0.3).build().unwrap();
        let seq = SequenceConfig { seconds: 10.0, ..SequenceConfig::default() };
        let m = measure_sequence(
            Arc::new(graphs),
            Arc::new(motion),
            CharacterConfig::default(),
            &seq,
            &QualityConfig::default(),
        )
        .unwrap();
        assert!(m.requests > 3 && m.failed < m.requests, "{m:?}");
        assert_eq!(m.quality.samples, 601);
        assert!(m.quality.acc_p99.is_finite() && m.quality.acc_p99 > 0.0);
        assert_eq!(m.source.clips.len(), 4);
        assert!(m.source.max_step.iter().all(|s| s.is_finite() && *s >= 0.0));
        assert!(m.source.clips.iter().all(|c| c.quality.pops == 0));
    }
}
