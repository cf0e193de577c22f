//! Motion matching: the method game engines ship (Unreal's Pose Search, Unity's Kinematica,
//! Daniel Holden's open Motion-Matching demo), as a baseline beside the motion graphs. No graph
//! is built: every frame of every clip is a row of a feature [`Database`], and the runtime
//! ([`crate::runtime::MatchingCharacter`]) searches it for the frame whose features are nearest
//! to what the character shows and where the player wants it to go, then jumps there.
//!
//! # Features
//!
//! One row per frame, in the ground frame of the motion root at that frame (its ground
//! projection, heading removed — the frame the graphs' lower body uses — smoothed over
//! [`DatabaseConfig::smoothing_s`] as Holden's "simulation bone" is), after Holden's demo:
//!
//! | group | dims | weight (default) |
//! | --- | ---: | ---: |
//! | left and right foot (ankle) positions | 6 | 0.75 |
//! | left and right foot velocities | 6 | 1.0 |
//! | motion root (hips) velocity | 3 | 1.0 |
//! | future ground positions at 20, 40, 60 frames (x, z) | 6 | 1.0 |
//! | future facing directions at 20, 40, 60 frames (x, z) | 6 | 1.5 |
//!
//! The future trajectory comes from the clip itself; past a clip's end it is extrapolated at
//! the clip's closing ground velocity and heading (so a row near the end does not look as if
//! the body stopped). Each group is normalised: every dimension has the database mean taken off
//! and is divided by the group's standard deviation (the mean of its dimensions' standard
//! deviations) over its weight, so the squared Euclidean distance between rows weighs each
//! group as the weights say, whatever its units.
//!
//! # Search
//!
//! [`Database::search`] is an exact nearest-neighbour search over the *candidates* of one
//! behaviour: the rows at least [`DatabaseConfig::end_margin_frames`] from their clip's end
//! (a jump must leave room to play on). It prunes with Holden's two layers of bounding boxes
//! (16 and 64 rows, per clip) and stops summing a row's distance once it exceeds the best;
//! [`reference::search`] is the brute force it is tested against (the same row and the same
//! distance, bit for bit).

mod bounds;
mod features;
#[cfg(feature = "eval")]
pub mod reference;

use serde::{Deserialize, Serialize};

use crate::motion::MotionSet;

pub use features::{DIMS, Group, Trajectory};

/// Parameters of a [`Database`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DatabaseConfig {
    /// Weight of the foot positions (default 0.75, Holden's).
    pub weight_foot_position: f32,
    /// Weight of the foot velocities (default 1.0).
    pub weight_foot_velocity: f32,
    /// Weight of the hips velocity (default 1.0).
    pub weight_hip_velocity: f32,
    /// Weight of the future ground positions (default 1.0).
    pub weight_trajectory_position: f32,
    /// Weight of the future facing directions (default 1.5).
    pub weight_trajectory_direction: f32,
    /// Frames ahead of the three trajectory samples (default 20, 40, 60: at 60 fps a third, two
    /// thirds and one second), increasing and at least 1.
    pub trajectory_frames: [u32; 3],
    /// Half-width in seconds of the window that smooths the motion root's ground frame (its
    /// position and heading) before features are taken in it (default 0.5: a gait cycle in
    /// all, so the hips' sway from step to step averages out). At least 0.
    pub smoothing_s: f32,
    /// Rows this close to their clip's end (frames) are no candidates (default 10): a jump must
    /// land where the clip plays on. At least 1, and below the length of some clip of every
    /// behaviour.
    pub end_margin_frames: u32,
}

impl Default for DatabaseConfig {
    fn default() -> Self {
        Self {
            weight_foot_position: 0.75,
            weight_foot_velocity: 1.0,
            weight_hip_velocity: 1.0,
            weight_trajectory_position: 1.0,
            weight_trajectory_direction: 1.5,
            trajectory_frames: [20, 40, 60],
            smoothing_s: 0.5,
            end_margin_frames: 10,
        }
    }
}

impl DatabaseConfig {
    /// The weight of `group`.
    #[must_use]
    pub fn weight(&self, group: Group) -> f32 {
        match group {
            Group::FootPosition => self.weight_foot_position,
            Group::FootVelocity => self.weight_foot_velocity,
            Group::HipVelocity => self.weight_hip_velocity,
            Group::TrajectoryPosition => self.weight_trajectory_position,
            Group::TrajectoryDirection => self.weight_trajectory_direction,
        }
    }

    /// Checks the ranges documented on the fields.
    ///
    /// # Errors
    /// [`MatchingError::BadConfig`] naming the field.
    pub fn validate(&self) -> Result<(), MatchingError> {
        let bad = |what: String| Err(MatchingError::BadConfig { what });
        for g in Group::ALL {
            let w = self.weight(g);
            if !(w.is_finite() && w >= 0.0) {
                return bad(format!("the weight of {} is {w}; it must be a finite number ≥ 0", g.name()));
            }
        }
        let t = self.trajectory_frames;
        if t[0] == 0 || t[0] >= t[1] || t[1] >= t[2] {
            return bad(format!("trajectory_frames {t:?} must be increasing and at least 1"));
        }
        if !(self.smoothing_s.is_finite() && self.smoothing_s >= 0.0) {
            return bad(format!("smoothing_s {} must be a finite number of seconds ≥ 0", self.smoothing_s));
        }
        if self.end_margin_frames == 0 {
            return bad("end_margin_frames must be at least 1".into());
        }
        Ok(())
    }
}

/// A database that cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MatchingError {
    /// A parameter is out of range.
    #[error("invalid motion-matching configuration: {what}")]
    BadConfig {
        /// What is wrong.
        what: String,
    },
    /// The skeleton has fewer than two legs, so there are no foot features.
    #[error("motion matching needs two legs with feet: {reason}")]
    NoFeet {
        /// Why none were found.
        reason: String,
    },
    /// A behaviour has no clip longer than the end margin, so no frame of it is a candidate.
    #[error(
        "behaviour `{behaviour}` has no frame that is a candidate: every clip of it is at most {margin} frames long (end_margin_frames)"
    )]
    NoCandidates {
        /// The behaviour.
        behaviour: String,
        /// The end margin.
        margin: u32,
    },
    /// The motion set has no clips.
    #[error("the motion set has no clips")]
    Empty,
}

/// One clip's rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct ClipRows {
    /// Row of frame 0.
    pub(crate) start: usize,
    /// Frames (rows) of the clip.
    pub(crate) frames: u32,
    /// Frames `0..candidates` are candidates.
    pub(crate) candidates: u32,
    /// Behaviour index.
    pub(crate) behaviour: u32,
}

/// The best row found by a search: the row and its squared distance to the query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Match {
    /// The clip.
    pub clip: usize,
    /// The frame in the clip.
    pub frame: u32,
    /// Squared distance in the normalised feature space.
    pub cost: f32,
}

/// Rows a search must not return: those of `clip` within `radius` frames of `frame` (the frame
/// playing and its neighbours: jumping there would change nothing).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Exclude {
    /// The clip playing.
    pub clip: usize,
    /// The frame playing.
    pub frame: u32,
    /// Rows with `|f − frame| < radius` are skipped (0 skips none).
    pub radius: u32,
}

impl Exclude {
    /// Whether row `frame` of `clip` is skipped.
    #[inline]
    #[must_use]
    pub fn skips(&self, clip: usize, frame: u32) -> bool {
        clip == self.clip && frame.abs_diff(self.frame) < self.radius
    }
}

/// The feature database of a motion set, normalised, with its pruning boxes. Immutable once
/// built; a character shares it through an `Arc`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Database {
    config: DatabaseConfig,
    fps: f32,
    /// Rows × [`DIMS`], row-major, normalised.
    features: Vec<f32>,
    /// Per dimension: `normalised = (raw − offset) / scale`.
    offset: Vec<f32>,
    scale: Vec<f32>,
    clips: Vec<ClipRows>,
    /// Per behaviour: its clips.
    behaviour_clips: Vec<Vec<u32>>,
    behaviours: Vec<String>,
    /// Per behaviour: the median ground speed of its frames (file units per second).
    median_speed: Vec<f32>,
    /// Per row: the (smoothed) ground speed, file units per second.
    speeds: Vec<f32>,
    /// The direction the data moves in, in the ground frame (unit x, z): the mean direction of
    /// the furthest trajectory sample.
    forward: [f32; 2],
    bounds: bounds::Bounds,
    /// The joints the foot features follow (left ankle, right ankle) and the motion root.
    feet: [usize; 2],
}

impl Database {
    /// Builds the database of every frame of `motion` (at its own frame rate; the runtime plays
    /// it at that rate).
    ///
    /// # Errors
    /// [`MatchingError`] for a bad configuration, a skeleton without two legs, an empty set or a
    /// behaviour with no candidate row.
    pub fn build(motion: &MotionSet, config: &DatabaseConfig) -> Result<Self, MatchingError> {
        config.validate()?;
        if motion.clips().is_empty() {
            return Err(MatchingError::Empty);
        }
        let skeleton = motion.skeleton();
        let legs = crate::contact::Feet::find(skeleton, &crate::parts::Segmentation::whole_body(skeleton))
            .map_err(|e| MatchingError::NoFeet { reason: e.to_string() })?;
        if legs.len() < 2 {
            return Err(MatchingError::NoFeet { reason: format!("found {} leg(s)", legs.len()) });
        }
        let feet = [legs.legs()[0].ankle, legs.legs()[1].ankle];
        let raw = features::raw_features(motion, feet, config);
        let mut clips = Vec::with_capacity(motion.clips().len());
        let mut start = 0usize;
        for clip in motion.clips() {
            let frames = clip.frames() as u32;
            let behaviour = motion.behaviour_index(&clip.behaviour).unwrap_or(0) as u32;
            clips.push(ClipRows {
                start,
                frames,
                candidates: frames.saturating_sub(config.end_margin_frames),
                behaviour,
            });
            start += frames as usize;
        }
        let behaviours = motion.behaviours().to_vec();
        let mut behaviour_clips = vec![Vec::new(); behaviours.len()];
        for (c, rows) in clips.iter().enumerate() {
            behaviour_clips[rows.behaviour as usize].push(c as u32);
        }
        for (b, cs) in behaviour_clips.iter().enumerate() {
            if cs.iter().all(|&c| clips[c as usize].candidates == 0) {
                return Err(MatchingError::NoCandidates {
                    behaviour: behaviours[b].clone(),
                    margin: config.end_margin_frames,
                });
            }
        }
        let (offset, scale) = features::normalisation(&raw.rows, config);
        let mut features = raw.rows;
        for row in features.chunks_exact_mut(DIMS) {
            for ((x, o), s) in row.iter_mut().zip(&offset).zip(&scale) {
                *x = (*x - o) / s;
            }
        }
        let median_speed = behaviour_clips
            .iter()
            .map(|cs| {
                let mut v: Vec<f32> =
                    cs.iter().flat_map(|&c| raw.speeds[c as usize].iter().copied()).collect();
                crate::stats::percentile(&mut v, 0.5).unwrap_or(0.0)
            })
            .collect();
        let bounds = bounds::Bounds::new(&features, &clips);
        let speeds = raw.speeds.concat();
        Ok(Self {
            config: *config,
            fps: motion.clips()[0].fps(),
            features,
            offset,
            scale,
            clips,
            behaviour_clips,
            behaviours,
            median_speed,
            speeds,
            forward: raw.forward,
            bounds,
            feet,
        })
    }

    /// The configuration it was built with.
    #[must_use]
    pub fn config(&self) -> &DatabaseConfig {
        &self.config
    }

    /// Frame rate of the rows.
    #[must_use]
    pub fn fps(&self) -> f32 {
        self.fps
    }

    /// Rows (frames of every clip).
    #[must_use]
    pub fn rows(&self) -> usize {
        self.features.len() / DIMS
    }

    /// Number of clips.
    #[must_use]
    pub fn clip_count(&self) -> usize {
        self.clips.len()
    }

    /// Frames of clip `clip` (0 out of range).
    #[must_use]
    pub fn clip_frames(&self, clip: usize) -> u32 {
        self.clips.get(clip).map_or(0, |c| c.frames)
    }

    /// Frames `0..candidates` of clip `clip` are candidates (0 out of range).
    #[must_use]
    pub fn clip_candidates(&self, clip: usize) -> u32 {
        self.clips.get(clip).map_or(0, |c| c.candidates)
    }

    /// Behaviour index of clip `clip`.
    #[must_use]
    pub fn clip_behaviour(&self, clip: usize) -> usize {
        self.clips.get(clip).map_or(0, |c| c.behaviour as usize)
    }

    /// The behaviours, in the motion set's order.
    #[must_use]
    pub fn behaviours(&self) -> &[String] {
        &self.behaviours
    }

    /// Index of behaviour `name`.
    #[must_use]
    pub fn behaviour_index(&self, name: &str) -> Option<usize> {
        self.behaviours.iter().position(|b| b == name)
    }

    /// The median ground speed of behaviour `b`'s frames, file units per second (0 out of
    /// range).
    #[must_use]
    pub fn median_speed(&self, b: usize) -> f32 {
        self.median_speed.get(b).copied().unwrap_or(0.0)
    }

    /// The (smoothed) ground speed at frame `frame` of `clip`, file units per second (clamped
    /// into the clip; 0 for a clip out of range).
    #[must_use]
    pub fn speed(&self, clip: usize, frame: u32) -> f32 {
        self.clips
            .get(clip)
            .map_or(0.0, |c| self.speeds[c.start + frame.min(c.frames.saturating_sub(1)) as usize])
    }

    /// The direction the data moves in, in the motion root's ground frame (unit x, z).
    #[must_use]
    pub fn forward(&self) -> [f32; 2] {
        self.forward
    }

    /// The joints of the foot features: left and right ankle.
    #[must_use]
    pub fn foot_joints(&self) -> [usize; 2] {
        self.feet
    }

    /// The normalised features of frame `frame` of clip `clip` (clamped into the clip; a clip
    /// out of range gives the first row).
    #[must_use]
    pub fn row(&self, clip: usize, frame: u32) -> &[f32] {
        let r = self.clips.get(clip).map_or(0, |c| c.start + frame.min(c.frames.saturating_sub(1)) as usize);
        &self.features[r * DIMS..(r + 1) * DIMS]
    }

    /// Every normalised row, row-major ([`DIMS`] per row).
    #[must_use]
    pub fn features(&self) -> &[f32] {
        &self.features
    }

    /// Writes the query of a character playing frame `frame` of `clip` that wants to follow
    /// `trajectory` (in that frame's ground frame): the frame's own pose features with the
    /// trajectory in place of the clip's. `out` must hold [`DIMS`] values.
    pub fn query_into(&self, clip: usize, frame: u32, trajectory: &Trajectory, out: &mut [f32; DIMS]) {
        out.copy_from_slice(self.row(clip, frame));
        let raw = trajectory.raw();
        let first = Group::TrajectoryPosition.range().start;
        for (k, x) in raw.iter().enumerate() {
            let d = first + k;
            out[d] = (x - self.offset[d]) / self.scale[d];
        }
    }

    /// The squared distance between a query and row `frame` of `clip`.
    #[must_use]
    pub fn cost(&self, query: &[f32; DIMS], clip: usize, frame: u32) -> f32 {
        squared_distance(query, self.row(clip, frame))
    }

    /// The candidate of behaviour `behaviour` nearest to `query`, skipping the rows `exclude`
    /// names, if it is nearer than `best_cost` (the cost of staying where the character is;
    /// `f32::INFINITY` to find the nearest at any cost). Ties go to the earlier clip and frame.
    /// `None` when no candidate is nearer, or the behaviour is out of range. Allocates nothing.
    #[must_use]
    pub fn search(
        &self,
        query: &[f32; DIMS],
        behaviour: usize,
        exclude: Option<Exclude>,
        best_cost: f32,
    ) -> Option<Match> {
        let clips = self.behaviour_clips.get(behaviour)?;
        let mut best = Best { row: None, cost: best_cost };
        for &c in clips {
            let c = c as usize;
            self.bounds.search_clip(&self.features, query, c, &self.clips[c], exclude, &mut best);
        }
        best.row.map(|(clip, frame)| Match { clip, frame, cost: best.cost })
    }

    /// A database over rows already normalised (`layout`: per clip its frames and behaviour),
    /// for tests of the search on random data.
    #[cfg(test)]
    pub(crate) fn from_normalised(features: Vec<f32>, layout: &[(u32, u32)], config: DatabaseConfig) -> Self {
        let mut clips = Vec::new();
        let mut start = 0usize;
        for &(frames, behaviour) in layout {
            let candidates = frames.saturating_sub(config.end_margin_frames);
            clips.push(ClipRows { start, frames, candidates, behaviour });
            start += frames as usize;
        }
        assert_eq!(start * DIMS, features.len());
        let nb = layout.iter().map(|l| l.1 as usize + 1).max().unwrap_or(0);
        let mut behaviour_clips = vec![Vec::new(); nb];
        for (c, rows) in clips.iter().enumerate() {
            behaviour_clips[rows.behaviour as usize].push(c as u32);
        }
        let bounds = bounds::Bounds::new(&features, &clips);
        Self {
            config,
            fps: 60.0,
            features,
            offset: vec![0.0; DIMS],
            scale: vec![1.0; DIMS],
            clips,
            behaviour_clips,
            behaviours: (0..nb).map(|b| format!("b{b}")).collect(),
            median_speed: vec![1.0; nb],
            speeds: vec![1.0; start],
            forward: [0.0, 1.0],
            bounds,
            feet: [0, 0],
        }
    }

    /// Per clip, its rows (for the reference search).
    #[cfg(feature = "eval")]
    pub(crate) fn clip_rows(&self) -> &[ClipRows] {
        &self.clips
    }

    /// Per behaviour, its clips.
    #[cfg(feature = "eval")]
    pub(crate) fn behaviour_clips(&self, behaviour: usize) -> Option<&[u32]> {
        self.behaviour_clips.get(behaviour).map(Vec::as_slice)
    }

    /// Bytes the database holds (features, boxes and tables), for reports.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        (self.features.len() + self.offset.len() + self.scale.len()) * 4
            + self.bounds.memory_bytes()
            + self.clips.len() * std::mem::size_of::<ClipRows>()
    }
}

/// The best row so far.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Best {
    pub(crate) row: Option<(usize, u32)>,
    pub(crate) cost: f32,
}

/// `Σ (a − b)²` over the dimensions, in order (the reference's and the fast search's sum).
#[inline]
#[must_use]
pub(crate) fn squared_distance(a: &[f32], b: &[f32]) -> f32 {
    let mut s = 0.0f32;
    for (x, y) in a.iter().zip(b) {
        let d = x - y;
        s += d * d;
    }
    s
}

#[cfg(test)]
mod tests;
