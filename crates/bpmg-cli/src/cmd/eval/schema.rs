//! The JSON document `bpmg eval --json` writes (`docs/evaluation.json`), as types: this file is
//! its schema. Every number is in frames at the build frame rate unless its name or the
//! `units` entries say otherwise; thresholds are fractions of the rest height, rounded to four
//! decimals. docs/evaluation.md describes each section.

use std::collections::BTreeMap;

use bpmg_core::BuildConfig;
use bpmg_core::metrics::{BehaviourMatrix, DatasetSummary, Quality, SmoothnessConfig};
use bpmg_core::search::SearchConfig;
use serde::Serialize;

/// A threshold as written: f32 printed as f64 shows noise digits (0.11699999868869781).
#[must_use]
pub fn threshold(t: f32) -> f64 {
    (f64::from(t) * 1e4).round() / 1e4
}

/// The whole document.
#[derive(Debug, Serialize)]
pub struct Document<'a> {
    /// The data folder.
    pub data: String,
    /// The build frame rate.
    pub fps: f32,
    /// The clips, in load order.
    pub clips: Vec<ClipEntry<'a>>,
    /// The build and search parameters of the sweep.
    pub config: ConfigEntry<'a>,
    /// The thresholds at which transitions first appear and each method connects every
    /// behaviour (absent when the sweep ran at given thresholds).
    pub connectivity: Option<Connectivity>,
    /// The paper's Table 1: one row per method and threshold.
    pub table1: Vec<Table1Row>,
    /// Pairs of methods on the requests both serve, per threshold.
    pub common: Vec<CommonRow>,
    /// The paper's Table 2 per method, each at its lowest threshold connecting every behaviour.
    pub table2: BTreeMap<&'static str, Table2Entry>,
    /// Table 2 at the lowest threshold at which every method connects every behaviour.
    pub table2_same_threshold: SameThreshold,
    /// The transition-window smoothness of the default blend mode, per method.
    pub smoothness: SmoothnessSection<'a>,
    /// Motion quality per method and blend mode, beside the source clips'.
    pub quality: QualitySection<'a>,
    /// Search and build variants at fixed thresholds (`--variants`).
    pub variants: Vec<VariantRow<'a>>,
    /// Motion matching, the baseline without graphs (absent when not evaluated).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motion_matching: Option<MatchingSection<'a>>,
    /// The layering table (`--layering`; absent when not measured).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub layering: Option<LayeringSection<'a>>,
}

/// The layering table: per base and layer behaviour, the layered request's response and time
/// (frames) and the quality while layered beside the base alone (BPMG graphs).
#[derive(Debug, Serialize)]
pub struct LayeringSection<'a> {
    /// The BPMG threshold the graphs were built at.
    pub threshold: f64,
    /// One row per (base, layer).
    pub rows: &'a [bpmg_core::metrics::LayeringRow],
}

/// Motion matching's rows: Table 1 (no threshold and no connectivity: every behaviour with a
/// candidate frame can be requested), Table 2 and the quality table, with its settings.
#[derive(Debug, Serialize)]
pub struct MatchingSection<'a> {
    /// The feature database's parameters (weights, trajectory frames, end margin, smoothing).
    pub database: &'a bpmg_core::matching::DatabaseConfig,
    /// The character's (search interval, ignored neighbourhood, springs, foot locking).
    pub character: &'a bpmg_core::runtime::MatchingConfig,
    /// The evaluation's (settle fraction, horizon, window, stride).
    pub evaluation: &'a bpmg_core::metrics::MatchingEvalConfig,
    /// Rows of the database (frames of every clip) and the bytes it holds.
    pub rows: usize,
    /// See [`rows`](Self::rows).
    pub memory_bytes: usize,
    /// Table 1's row: `tbf` is the mean transition time (until the target plays with the
    /// transition's blend below 5 %), `response` the mean frames until the first jump into the
    /// target; `outside_frames` are the frames within the end margin of a clip (no candidates).
    pub table1: Summary,
    /// Frames outside the candidates.
    pub outside_frames: usize,
    /// The largest response over served requests.
    pub max_response: Option<u32>,
    /// Mean jumps per served request during its `T` frames.
    pub mean_jumps: Option<f64>,
    /// Table 2's matrices.
    pub table2: BehaviourMatrix,
    /// Every request's window pooled (as `quality.methods.*.inertialize`).
    pub quality: &'a Quality,
}

/// One clip.
#[derive(Debug, Serialize)]
pub struct ClipEntry<'a> {
    /// Clip name.
    pub name: &'a str,
    /// Behaviour label.
    pub behaviour: &'a str,
    /// Frames at the build frame rate.
    pub frames: usize,
}

/// The sweep's parameters.
#[derive(Debug, Serialize)]
pub struct ConfigEntry<'a> {
    /// Build parameters (the threshold is each row's).
    pub build: &'a BuildConfig,
    /// Search parameters.
    pub search: &'a SearchConfig,
}

/// Where connectivity begins.
#[derive(Debug, Serialize)]
pub struct Connectivity {
    /// The lowest threshold with any transition.
    pub first_transitions: Option<f64>,
    /// Per method key: the lowest threshold connecting every behaviour (the paper's
    /// connectivity), if any in the range.
    pub all_connected: BTreeMap<String, Option<f64>>,
    /// Per method key: the lowest threshold covering every behaviour (the coverage floor of
    /// its frames in every part it plays in), if any in the range.
    pub all_covered: BTreeMap<String, Option<f64>>,
}

/// TBF and response over a set of requests.
#[derive(Debug, Serialize)]
pub struct Summary {
    /// Mean transition time `T` of the served requests.
    pub tbf: Option<f64>,
    /// Mean response (frames until the first part starts).
    pub response: Option<f64>,
    /// Mean response per part that started first.
    pub response_by_part: BTreeMap<String, Option<f64>>,
    /// Requests made.
    pub requests: usize,
    /// Requests with a plan.
    pub served: usize,
    /// Requests without one.
    pub unreachable: usize,
}

impl From<&DatasetSummary> for Summary {
    fn from(s: &DatasetSummary) -> Self {
        Self {
            tbf: s.tbf,
            response: s.response,
            response_by_part: s.response_by_part.iter().cloned().collect(),
            requests: s.requests,
            served: s.served,
            unreachable: s.unreachable,
        }
    }
}

/// One row of Table 1.
#[derive(Debug, Serialize)]
pub struct Table1Row {
    /// TBF and response.
    #[serde(flatten)]
    pub summary: Summary,
    /// Method key (`smg`, `bpmg`, `bpmg_paper`; motion matching has its own section).
    pub method: &'static str,
    /// The build threshold.
    pub threshold: f64,
    /// Behaviours connected (at least one frame in the component of every part they play in).
    pub connected: usize,
    /// Their names.
    pub connected_behaviours: Vec<String>,
    /// Behaviours covered (at least the coverage floor of their frames in every part they
    /// play in).
    pub covered: usize,
    /// Their names.
    pub covered_behaviours: Vec<String>,
    /// Per behaviour, its coverage: the lowest share of its frames a part graph it plays in
    /// keeps.
    pub coverage: BTreeMap<String, f64>,
    /// Unreachable requests whose target behaviour is not connected.
    pub unreachable_unconnected_target: usize,
    /// Frames outside some part's component.
    pub outside_frames: usize,
}

impl Table1Row {
    /// The row of `method` at `threshold`.
    #[must_use]
    pub fn new(method: &'static str, threshold: f32, s: &DatasetSummary) -> Self {
        Self {
            summary: s.into(),
            method,
            threshold: self::threshold(threshold),
            connected: s.connected,
            connected_behaviours: s.connected_behaviours.clone(),
            covered: s.covered,
            covered_behaviours: s.covered_behaviours.clone(),
            coverage: s
                .coverage
                .iter()
                .map(|(b, share)| (b.clone(), (f64::from(*share) * 1e4).round() / 1e4))
                .collect(),
            unreachable_unconnected_target: s.unreachable_unconnected_target,
            outside_frames: s.outside_frames,
        }
    }
}

/// Two methods on the requests both serve.
#[derive(Debug, Serialize)]
pub struct CommonRow {
    /// The build threshold.
    pub threshold: f64,
    /// The two method keys.
    pub methods: [&'static str; 2],
    /// Requests both serve.
    pub requests: usize,
    /// Per method key, its summary over those requests.
    #[serde(flatten)]
    pub summaries: BTreeMap<&'static str, Summary>,
}

/// Table 2 of one method: per behaviour pair `[from][to]`, the mean of the local maxima of the
/// transition time (`lm`), the mean response, the requests served and those without a plan.
#[derive(Debug, Serialize)]
pub struct Table2Entry {
    /// The build threshold.
    pub threshold: f64,
    /// The matrices and their row and column labels (`behaviours`).
    #[serde(flatten)]
    pub matrix: BehaviourMatrix,
}

/// Table 2 at one shared threshold.
#[derive(Debug, Default, Serialize)]
pub struct SameThreshold {
    /// The threshold (absent when no threshold connects every method).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
    /// Per method key.
    #[serde(flatten)]
    pub methods: BTreeMap<&'static str, Table2Entry>,
}

/// Transition-window smoothness.
#[derive(Debug, Serialize)]
pub struct SmoothnessSection<'a> {
    /// Its parameters.
    pub config: &'a SmoothnessConfig,
    /// Units of the figures.
    pub units: SmoothnessUnits,
    /// Per method key.
    #[serde(flatten)]
    pub methods: BTreeMap<&'static str, SmoothnessEntry<'a>>,
}

/// Units of [`SmoothnessEntry`].
#[derive(Debug, Serialize)]
pub struct SmoothnessUnits {
    /// Of `max_acceleration`.
    pub max_acceleration: &'static str,
    /// Of `skating`.
    pub skating: &'static str,
}

impl Default for SmoothnessUnits {
    fn default() -> Self {
        Self { max_acceleration: "rest heights per s²", skating: "rest heights per s" }
    }
}

/// The smoothness of one method's transitions.
#[derive(Debug, Serialize)]
pub struct SmoothnessEntry<'a> {
    /// The build threshold.
    pub threshold: f64,
    /// Transitions played.
    pub transitions: usize,
    /// Requests without a plan.
    pub unreachable: usize,
    /// Peak joint acceleration per window, paired with the source clips'.
    pub max_acceleration: &'a bpmg_core::metrics::smoothness::Paired,
    /// Foot skating per window, paired with the source clips'.
    pub skating: &'a bpmg_core::metrics::smoothness::Paired,
    /// The contact joints measured.
    pub feet: &'a [usize],
}

/// Motion quality.
#[derive(Debug, Serialize)]
pub struct QualitySection<'a> {
    /// Units of the figures.
    pub units: QualityUnits,
    /// The runtime parameters the quality runs used.
    pub character: CharacterEntry,
    /// The source clips' figures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<&'a [bpmg_core::metrics::quality::ClipQuality]>,
    /// Per method key, per blend mode key.
    #[serde(flatten)]
    pub methods: BTreeMap<&'static str, BTreeMap<&'static str, QualityEntry<'a>>>,
}

/// Units of the quality figures.
#[derive(Debug, Serialize)]
pub struct QualityUnits {
    /// Of accelerations.
    pub acceleration: &'static str,
    /// Of jerks.
    pub jerk: &'static str,
    /// Of foot skating.
    pub skate: &'static str,
    /// What a pop is.
    pub pops: &'static str,
}

impl Default for QualityUnits {
    fn default() -> Self {
        Self {
            acceleration: "rest heights per s²",
            jerk: "rest heights per s³",
            skate: "rest heights per s",
            pops: "joint-frames moving more than pop_factor × the joint's fastest one-frame step in any source clip",
        }
    }
}

/// The runtime parameters of the quality runs.
#[derive(Debug, Serialize)]
pub struct CharacterEntry {
    /// Inertialization half-life.
    pub halflife_s: f32,
    /// Frames of a rate ramp.
    pub rate_ramp_frames: f32,
    /// Minimum dwell between two jumps of a part.
    pub min_dwell: u32,
    /// Time window of loop plans.
    pub loop_time_window: Option<u32>,
}

/// Quality of one method and blend mode.
#[derive(Debug, Serialize)]
pub struct QualityEntry<'a> {
    /// The build threshold.
    pub threshold: f64,
    /// Transitions played.
    pub transitions: usize,
    /// The figures.
    pub quality: &'a Quality,
}

/// One method of one variant at one threshold.
#[derive(Debug, Serialize)]
pub struct VariantRow<'a> {
    /// TBF and response.
    #[serde(flatten)]
    pub summary: Summary,
    /// Variant name.
    pub variant: &'a str,
    /// Method key.
    pub method: &'static str,
    /// The build threshold.
    pub threshold: f64,
    /// Behaviours connected.
    pub connected: usize,
    /// The blend window of the variant's build.
    pub window: usize,
    /// The variant's search parameters.
    pub search: &'a SearchConfig,
}
