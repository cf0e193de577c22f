//! Motion matching measured as the graph methods are: every request from every request frame
//! played on the runtime character, its response and transition time read off what it shows,
//! and the motion of its windows pooled into the [`super::quality`] statistics.
//!
//! # Method
//!
//! A *request frame* of motion matching is a candidate frame of the database (not within
//! [`DatabaseConfig::end_margin_frames`](crate::matching::DatabaseConfig::end_margin_frames)
//! of its clip's end: a character can play there); the frames at clip ends are counted as
//! `outside_frames`, as the graph methods count frames outside their components. From each, every
//! other behaviour is requested on a [`MatchingCharacter`] warped there, then ticked at
//! `1 / fps`:
//!
//! - **response**: frames from the request until the first joint moves towards the target —
//!   the first jump into a frame of the target behaviour (the request's own search jumps at
//!   once, so usually 0);
//! - **transition time** `T`: frames until the body plays the target behaviour with the
//!   transition's blend below [`MatchingEvalConfig::settle_fraction`] (5 %) of its initial
//!   offset ([`MatchingCharacter::transition_blend_remaining`]: the summed rotation offsets of
//!   the jump into the target, decaying on their own). Jumps the character takes later, inside
//!   the target behaviour, are its ordinary playing (as a graph character's loops are) and
//!   are not waited for: on the CMU clips motion matching jumps every 10–20 frames, so the sum
//!   of every offset rarely falls below 5 % at all. A request not settled within
//!   [`MatchingEvalConfig::horizon_frames`] is unreachable.
//!
//! The quality window is the request frame's pose and `T + W + 1` ticks (`W` =
//! [`MatchingEvalConfig::window_frames`], the graphs' blend window), as for the graph methods.
//! There is no threshold and no connectivity: every behaviour with a candidate can be
//! requested.

use std::sync::Arc;

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::quality::{Accumulator, Quality, QualityConfig, SourceQuality};
use super::tables::{Request, Requests, Served};
use crate::matching::Database;
use crate::motion::MotionSet;
use crate::runtime::{MatchingCharacter, MatchingCharacterError, MatchingConfig};

/// Parameters of [`evaluate_matching`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MatchingEvalConfig {
    /// The blend counts as done below this fraction of its initial offset (default 0.05).
    pub settle_fraction: f32,
    /// Longest transition waited for, frames (default 180, the graphs' search horizon).
    pub horizon_frames: u32,
    /// Ticks measured after `T` for quality (default 10, the graphs' blend window `W`).
    pub window_frames: u32,
    /// Request every `frame_stride`-th frame (default 1: all).
    pub frame_stride: usize,
}

impl Default for MatchingEvalConfig {
    fn default() -> Self {
        Self { settle_fraction: 0.05, horizon_frames: 180, window_frames: 10, frame_stride: 1 }
    }
}

/// What [`evaluate_matching`] measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MatchingEvaluation {
    /// Every request (`time` = `T`, `response` as above; no parts, so no waits), for the
    /// Table 1 row ([`Requests::summary`]) and Table 2 ([`Requests::matrix`]). `connected`
    /// lists every behaviour (connectivity is no notion of motion matching).
    pub requests: Requests,
    /// The largest response over served requests, frames.
    pub max_response: Option<u32>,
    /// Mean jumps per served request, over its `T` frames.
    pub mean_jumps: Option<f64>,
    /// The windows pooled.
    pub quality: Quality,
    /// The source clips, measured the same way.
    pub source_quality: SourceQuality,
}

/// Why motion matching could not be evaluated.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MatchingEvalError {
    /// The character could not be made.
    #[error(transparent)]
    Character(#[from] MatchingCharacterError),
    /// A parameter is out of range.
    #[error("invalid motion-matching evaluation: {0}")]
    BadConfig(&'static str),
}

/// Plays every request of `db` (see the module docs) on a [`MatchingCharacter`] made from
/// `db`, `motion` and `character`, in parallel over request frames (one character clone per
/// rayon split; each request starts from the same character, so results do not depend on the
/// split).
///
/// # Errors
/// [`MatchingEvalError`] for a database of other data or a bad configuration.
pub fn evaluate_matching(
    db: Arc<Database>,
    motion: Arc<MotionSet>,
    character: MatchingConfig,
    config: &MatchingEvalConfig,
    quality: &QualityConfig,
) -> Result<MatchingEvaluation, MatchingEvalError> {
    if config.frame_stride == 0 {
        return Err(MatchingEvalError::BadConfig("frame_stride must be at least 1"));
    }
    if !(config.settle_fraction.is_finite() && config.settle_fraction > 0.0 && config.settle_fraction < 1.0) {
        return Err(MatchingEvalError::BadConfig("settle_fraction must lie in (0, 1)"));
    }
    let start = db.behaviours().first().cloned().unwrap_or_default();
    let base = MatchingCharacter::new(Arc::clone(&db), Arc::clone(&motion), character, &start)?;
    let source_quality = SourceQuality::of(&motion, quality);
    let feet = &source_quality.feet;
    let max_step = &source_quality.max_step;
    let joints = motion.skeleton().len();
    let fps = db.fps();
    let nb = db.behaviours().len() as u32;
    let frames: Vec<(usize, u32)> = (0..db.clip_count())
        .flat_map(|c| (0..db.clip_candidates(c)).map(move |f| (c, f)))
        .filter(|&(_, f)| (f as usize).is_multiple_of(config.frame_stride))
        .collect();
    let per_frame: Vec<(Vec<(Request, u64)>, Accumulator)> = frames
        .par_iter()
        .map_init(
            || (base.clone(), Vec::<Vec3>::new()),
            |(ch, window), &(clip, frame)| {
                let from = db.clip_behaviour(clip) as u32;
                let mut pooled = Accumulator::default();
                let mut out = Vec::new();
                for target in (0..nb).filter(|&t| t != from) {
                    ch.clone_from(&base);
                    let served = play(ch, window, clip, frame, target as usize, config);
                    if served.is_some() {
                        pooled.add(window, joints, fps, feet, Some(max_step), quality);
                    }
                    let jumps = served.as_ref().map_or(0, |(_, j)| *j);
                    let request = Request {
                        clip: clip as u32,
                        frame,
                        from_behaviour: from,
                        target,
                        served: served.map(|(s, _)| s),
                    };
                    out.push((request, jumps));
                }
                (out, pooled)
            },
        )
        .collect();
    let mut pooled = Accumulator::default();
    let mut requests = Vec::new();
    let mut jumps = 0u64;
    for (rs, a) in per_frame {
        for (r, j) in rs {
            jumps += j;
            requests.push(r);
        }
        pooled.merge(a);
    }
    let served: Vec<&Served> = requests.iter().filter_map(|r| r.served.as_ref()).collect();
    let max_response = served.iter().map(|s| s.response).max();
    let mean_jumps = (!served.is_empty()).then(|| jumps as f64 / served.len() as f64);
    let mut behaviour_frames = vec![0usize; nb as usize];
    let mut behaviour_request_frames = vec![0usize; nb as usize];
    let mut outside_frames = 0;
    for c in 0..db.clip_count() {
        let b = db.clip_behaviour(c);
        behaviour_frames[b] += db.clip_frames(c) as usize;
        behaviour_request_frames[b] += db.clip_candidates(c) as usize;
        outside_frames += (db.clip_frames(c) - db.clip_candidates(c)) as usize;
    }
    Ok(MatchingEvaluation {
        requests: Requests {
            behaviours: db.behaviours().to_vec(),
            parts: Vec::new(),
            connected: (0..nb as usize).collect(),
            // No graph keeps a share: every clip plays whole, from any of its match candidates.
            covered: (0..nb as usize).collect(),
            coverage: behaviour_request_frames
                .iter()
                .zip(&behaviour_frames)
                .map(|(&c, &a)| if a == 0 { 0.0 } else { c as f32 / a as f32 })
                .collect(),
            behaviour_frames,
            behaviour_request_frames,
            outside_frames,
            requests,
        },
        max_response,
        mean_jumps,
        quality: pooled.finish(),
        source_quality,
    })
}

/// Plays one request on `ch` from `(clip, frame)`, recording the window's world joint
/// positions into `window`; the served timing and the jumps taken during `T`, or `None` when
/// the body did not settle in the target within the horizon.
fn play(
    ch: &mut MatchingCharacter,
    window: &mut Vec<Vec3>,
    clip: usize,
    frame: u32,
    target: usize,
    config: &MatchingEvalConfig,
) -> Option<(Served, u64)> {
    let dt = 1.0 / ch.database().fps();
    ch.warp(clip, frame).ok()?;
    let name = ch.database().behaviours()[target].clone();
    window.clear();
    window.extend(ch.pose().model_transforms().iter().map(|m| Vec3::from(m.translation)));
    let jumps_before = ch.jumps();
    ch.request(&name).ok()?;
    let settled = |ch: &MatchingCharacter| {
        ch.playing_behaviour() == target
            && ch.transition_blend_remaining().is_some_and(|r| r < config.settle_fraction)
    };
    let mut time = None;
    for k in 1..=config.horizon_frames {
        ch.tick(dt);
        window.extend(ch.pose().model_transforms().iter().map(|m| Vec3::from(m.translation)));
        if settled(ch) {
            time = Some(k);
            break;
        }
    }
    let time = time?;
    let jumps = ch.jumps() - jumps_before;
    for _ in 0..=config.window_frames {
        ch.tick(dt);
        window.extend(ch.pose().model_transforms().iter().map(|m| Vec3::from(m.translation)));
    }
    let response = ch.response()?.round() as u32;
    Some((Served { time, response, waits: Vec::new() }, jumps))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::generate::{GenerateConfig, generate_locomotion};
    use crate::matching::DatabaseConfig;

    #[test]
    fn every_request_is_measured_and_the_split_does_not_matter() {
        let motion = generate_locomotion(&GenerateConfig { cycles: 2, ..GenerateConfig::default() }).unwrap();
        let db = Arc::new(Database::build(&motion, &DatabaseConfig::default()).unwrap());
        let motion = Arc::new(motion);
        let config = MatchingEvalConfig { frame_stride: 7, ..MatchingEvalConfig::default() };
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                evaluate_matching(
                    Arc::clone(&db),
                    Arc::clone(&motion),
                    MatchingConfig::default(),
                    &config,
                    &QualityConfig::default(),
                )
            })
            .unwrap()
        };
        let one = on(1);
        let frames: usize = (0..db.clip_count()).map(|c| db.clip_candidates(c).div_ceil(7) as usize).sum();
        assert_eq!(one.requests.requests.len(), frames * 3);
        let s = one.requests.summary();
        assert!(s.served > s.requests / 2, "{s:?}");
        // The request's own search jumps into the target: the response is at most one search
        // interval (6 frames), and T at least the blend's settling (about 3.4 half-lives).
        assert!(one.max_response.unwrap() <= 6, "{:?}", one.max_response);
        assert!(s.tbf.unwrap() >= 15.0, "{s:?}");
        assert!(one.quality.samples > 0 && one.quality.acc_p99.is_finite());
        assert_eq!(on(2), one);
        let e = evaluate_matching(
            Arc::clone(&db),
            Arc::clone(&motion),
            MatchingConfig::default(),
            &MatchingEvalConfig { frame_stride: 0, ..config },
            &QualityConfig::default(),
        );
        assert!(matches!(e, Err(MatchingEvalError::BadConfig(_))));
    }
}
