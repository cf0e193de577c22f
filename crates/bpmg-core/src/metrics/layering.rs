//! The layering table: for each base behaviour and each layer behaviour, the response and
//! transition time of the layered request, and the quality of the motion while layered beside
//! the same run without the layer (foot skate, which a layer must not change, included).

use std::sync::Arc;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::graph::GraphSet;
use crate::motion::MotionSet;
use crate::runtime::{Character, CharacterConfig};
use crate::search::{PartMask, PlanRequest, Planner, SearchConfig, TransitionPlan};

use super::quality::{Quality, QualityConfig, QualityError, SourceQuality, measure_positions};

/// What [`measure_layering`] plays.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LayeringConfig {
    /// Seconds in the base behaviour before the layer is requested (default 1).
    pub request_at_s: f32,
    /// Seconds measured from the request on, with and without the layer (default 6).
    pub seconds: f32,
}

impl Default for LayeringConfig {
    fn default() -> Self {
        Self { request_at_s: 1.0, seconds: 6.0 }
    }
}

/// One row: a layer behaviour over a base behaviour.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayeringRow {
    /// The base behaviour (the whole body plays it, then every part but the layer's).
    pub base: String,
    /// The layer behaviour.
    pub layer: String,
    /// The layer's parts.
    pub parts: Vec<String>,
    /// Request frames tried: every whole-body state of the base's clips.
    pub requests: usize,
    /// Of which a plan was found.
    pub served: usize,
    /// Mean response of the layered request over the served ones, frames.
    pub mean_response: Option<f64>,
    /// Mean transition time, frames.
    pub mean_time: Option<f64>,
    /// Whether the played request (at [`LayeringConfig::request_at_s`]) was served.
    pub played: bool,
    /// The motion from the request on, layered.
    pub layered: Quality,
    /// The same run without the layer.
    pub base_only: Quality,
}

/// The layer parts of `layer`: the parts its spec lets it drive, else both arms (`None` when
/// it has neither).
fn layer_parts(graphs: &GraphSet, motion: &MotionSet, layer: &str) -> Option<PartMask> {
    let names: Vec<String> = match motion.behaviour_spec(layer).and_then(|s| s.parts.clone()) {
        Some(p) => p,
        None => vec!["arms".into()],
    };
    let mask = crate::runtime::parts_named(graphs, &names).ok()?;
    (mask != PartMask::all(graphs.parts().len())).then_some(mask)
}

/// Measures every pair of a connected base behaviour a whole body may play (its spec allows
/// every part) and another connected behaviour as a layer over its parts (those its spec
/// names, else both arms). Response and time are averaged over every request frame of the
/// base's clips (the search alone, with `config`'s search); the quality is that of one run:
/// the base for [`LayeringConfig::request_at_s`], then the layered request, measured for
/// [`LayeringConfig::seconds`] beside the same run without it.
///
/// # Errors
/// [`QualityError`] when no character can be made.
pub fn measure_layering(
    graphs: Arc<GraphSet>,
    motion: Arc<MotionSet>,
    config: CharacterConfig,
    layering: &LayeringConfig,
    quality: &QualityConfig,
) -> Result<Vec<LayeringRow>, QualityError> {
    let fps = graphs.config().fps;
    let connected = graphs.connected_behaviours();
    let source = SourceQuality::of(&motion, quality);
    let mut planner = Planner::new(&graphs);
    let mut plan = TransitionPlan::default();
    let mut rows = Vec::new();
    for &b in &connected {
        let base = &graphs.behaviours()[b];
        if motion.behaviour_spec(base).and_then(|s| s.parts.as_ref()).is_some() {
            continue; // a behaviour that drives only some parts is no base
        }
        for &l in connected.iter().filter(|&&l| l != b) {
            let layer = &graphs.behaviours()[l];
            let Some(parts) = layer_parts(&graphs, &motion, layer) else { continue };
            let (requests, served, response, time) =
                search_layer(&graphs, &mut planner, &mut plan, b, parts, l, &config.search);
            let mut with = Character::new(Arc::clone(&graphs), Arc::clone(&motion), config, base)?;
            let mut without = with.clone();
            let (before, after) = ((layering.request_at_s * fps) as usize, (layering.seconds * fps) as usize);
            for _ in 0..before {
                with.tick(1.0 / fps);
                without.tick(1.0 / fps);
            }
            let played = with.request_parts(layer, parts).is_ok();
            let joints = motion.skeleton().len();
            let (mut a, mut z) = (Vec::with_capacity(after * joints), Vec::with_capacity(after * joints));
            for _ in 0..after {
                with.tick(1.0 / fps);
                without.tick(1.0 / fps);
                a.extend(with.pose().model_transforms().iter().map(|m| Vec3::from(m.translation)));
                z.extend(without.pose().model_transforms().iter().map(|m| Vec3::from(m.translation)));
            }
            let mean = |x: f64| (served > 0).then(|| x / served as f64);
            rows.push(LayeringRow {
                base: base.clone(),
                layer: layer.clone(),
                parts: parts.iter().map(|p| graphs.part(p).part.clone()).collect(),
                requests,
                served,
                mean_response: mean(response),
                mean_time: mean(time),
                played,
                layered: measure_positions(&a, joints, fps, &source, quality),
                base_only: measure_positions(&z, joints, fps, &source, quality),
            });
        }
    }
    Ok(rows)
}

/// The layered request `parts` → `layer` from every whole-body state of `base`'s clips:
/// (requests, served, summed response, summed time).
fn search_layer(
    graphs: &GraphSet,
    planner: &mut Planner,
    plan: &mut TransitionPlan,
    base: usize,
    parts: PartMask,
    layer: usize,
    search: &SearchConfig,
) -> (usize, usize, f64, f64) {
    let n = graphs.parts().len();
    let (mut requests, mut served, mut response, mut time) = (0, 0, 0.0, 0.0);
    let mut cursors = vec![(0, 0); n];
    for (c, info) in graphs.clips().iter().enumerate().filter(|(_, i)| i.behaviour_index as usize == base) {
        for f in 0..info.frames {
            if !graphs.parts().iter().all(|g| g.contains(c, f)) {
                continue;
            }
            cursors.iter_mut().for_each(|x| *x = (c, f));
            requests += 1;
            if let Ok(cost) =
                planner.plan_into(graphs, &PlanRequest::parts(&cursors, parts, layer), search, plan)
            {
                served += 1;
                response += f64::from(cost.response);
                time += f64::from(cost.time);
            }
        }
    }
    (requests, served, response, time)
}
