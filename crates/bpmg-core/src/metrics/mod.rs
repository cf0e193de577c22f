//! The paper's measures (DESIGN.md "Metrics"): transition time and TBF, response (whole-body
//! and per part), connectivity, the behaviour-to-behaviour local maneuverability and response
//! matrices, and — what the paper claims but does not measure — smoothness.
//!
//! Everything is in frames of the graph's frame rate (60 fps for the paper's set-up). The
//! entry points:
//!
//! - [`evaluate_requests`]: every request of one graph set (the raw material; parallel);
//! - [`Requests::summary`] / [`Requests::matrix`] / [`common_summaries`]: Table 1, Table 2 and
//!   the comparison on the requests both methods serve;
//! - [`evaluate_sweep`]: builds every [`Method`] at every threshold and does the above;
//! - [`choose_thresholds`]: a sweep from the data (first cross-behaviour transitions to past
//!   SMG's full connectivity).
//!
//! ```no_run
//! use bpmg_core::metrics::{EvalConfig, Method, evaluate_sweep};
//! use bpmg_core::{MotionSet, Segmentation};
//!
//! let set = MotionSet::load_dir("data".as_ref())?.set.resampled(60.0);
//! let segmentation = Segmentation::paper(set.skeleton())?;
//! let sweep = evaluate_sweep(&set, &segmentation, &EvalConfig::default(), &[0.1, 0.2])?;
//! for row in &sweep {
//!     for m in &row.methods {
//!         println!("{} {} TBF {:?}", row.threshold, m.method.key(), m.summary.tbf);
//!     }
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod feet;
pub mod layering;
pub mod motion_matching;
pub mod quality;
pub mod retarget;
pub mod smoothness;
pub mod steering;
mod tables;

use serde::{Deserialize, Serialize};

use crate::graph::{BuildConfig, BuildError, Connectivity, GraphBuilder, GraphSet};
use crate::motion::MotionSet;
use crate::parts::Segmentation;
use crate::search::{SearchConfig, SearchError};

pub use layering::{LayeringConfig, LayeringRow, measure_layering};
pub use motion_matching::{MatchingEvalConfig, MatchingEvalError, MatchingEvaluation, evaluate_matching};
pub use quality::{
    Quality, QualityConfig, QualityError, SequenceConfig, SequenceQuality, SourceQuality, measure_sequence,
};
pub use smoothness::{Smoothness, SmoothnessConfig, measure_smoothness};
pub use steering::{PathRow, SteeringConfig, SteeringRow, measure_path, measure_steering};
pub use tables::{
    BehaviourMatrix, DatasetSummary, Request, Requests, Served, common_summaries, evaluate_requests,
    evaluate_requests_reference,
};

/// A method under evaluation: which graphs answer the requests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The standard motion graph: one whole-body part.
    Smg,
    /// Body part motion graphs with the whole-body candidates in every part (ours, the default).
    Bpmg,
    /// Body part motion graphs with per-part candidates only (the paper's graphs).
    BpmgPaper,
    /// Motion matching (no graph: a nearest-neighbour search over a feature database,
    /// [`crate::matching`]), the baseline a game team would pick; evaluated by
    /// [`evaluate_matching`], not by the threshold sweep.
    #[serde(rename = "mm")]
    MotionMatching,
}

impl Method {
    /// The graph methods, in report order: the ones a threshold sweep builds and evaluates.
    pub const GRAPHS: [Method; 3] = [Method::Smg, Method::Bpmg, Method::BpmgPaper];

    /// Every method, in report order (the graph methods, then motion matching).
    pub const ALL: [Method; 4] = [Method::Smg, Method::Bpmg, Method::BpmgPaper, Method::MotionMatching];

    /// The name used in JSON, CSV and tables: `smg`, `bpmg`, `bpmg_paper`, `mm`.
    #[must_use]
    pub fn key(self) -> &'static str {
        match self {
            Method::Smg => "smg",
            Method::Bpmg => "bpmg",
            Method::BpmgPaper => "bpmg_paper",
            Method::MotionMatching => "mm",
        }
    }

    /// Parses [`key`](Self::key).
    #[must_use]
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.key() == key)
    }

    /// A builder of this method's graphs from `config`: SMG over the whole body, the BPMG
    /// methods over `segmentation` with (`Bpmg`) or without (`BpmgPaper`) the whole-body
    /// candidates ([`BuildConfig::include_whole_body`] is set here); `None` for motion matching,
    /// which plays no graphs.
    #[must_use]
    pub fn builder<'a>(
        self,
        set: &'a MotionSet,
        segmentation: &'a Segmentation,
        config: &BuildConfig,
    ) -> Option<GraphBuilder<'a>> {
        let include_whole_body = self != Method::BpmgPaper;
        let config = BuildConfig { include_whole_body, ..config.clone() };
        let builder = match self {
            Method::Smg => GraphBuilder::whole_body(set),
            Method::Bpmg | Method::BpmgPaper => GraphBuilder::new(set, segmentation),
            Method::MotionMatching => return None,
        };
        Some(builder.config(config))
    }

    /// Whether the method plays motion graphs (every method but motion matching).
    #[must_use]
    pub fn is_graph(self) -> bool {
        self != Method::MotionMatching
    }
}

/// An evaluation that could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// A graph could not be built at a threshold.
    #[error("building the graphs at threshold {threshold}: {source}")]
    Build {
        /// The threshold.
        threshold: f32,
        /// Why.
        #[source]
        source: BuildError,
    },
    /// The search configuration is out of range.
    #[error(transparent)]
    Search(#[from] SearchError),
    /// No method was asked for.
    #[error("no method to evaluate")]
    NoMethod,
}

/// Builds the graph set of each graph method in `methods` at `config.threshold`, as
/// [`Method::builder`] does, but with the whole-body scan shared between SMG and BPMG. Returns
/// the sets in the order of `methods`, motion matching (no graphs) left out.
fn build_methods(
    set: &MotionSet,
    segmentation: &Segmentation,
    config: &BuildConfig,
    methods: &[Method],
) -> Result<Vec<GraphSet>, BuildError> {
    let mut pair: Option<(GraphSet, GraphSet)> = None;
    if methods.iter().any(|m| matches!(m, Method::Smg | Method::Bpmg)) {
        pair = Some(
            GraphBuilder::new(set, segmentation)
                .config(bpmg_config(config, Method::Bpmg))
                .build_with_smg()?,
        );
    }
    let mut paper: Option<GraphSet> = None;
    if methods.contains(&Method::BpmgPaper) {
        paper = Some(
            GraphBuilder::new(set, segmentation).config(bpmg_config(config, Method::BpmgPaper)).build()?,
        );
    }
    let mut out = Vec::with_capacity(methods.len());
    for m in methods {
        let built = match m {
            Method::Smg => pair.as_ref().map(|(_, smg)| smg.clone()),
            Method::Bpmg => pair.as_ref().map(|(bpmg, _)| bpmg.clone()),
            Method::BpmgPaper => paper.clone(),
            Method::MotionMatching => continue,
        };
        // Each set was built above for the methods that need it; the fallback never runs but
        // keeps this path free of panics.
        let g = match built {
            Some(g) => g,
            None => GraphBuilder::whole_body(set).config(config.clone()).build()?,
        };
        out.push(g);
    }
    Ok(out)
}

/// `config` with the whole-body candidates as `method` has them (see [`Method::builder`]).
fn bpmg_config(config: &BuildConfig, method: Method) -> BuildConfig {
    BuildConfig { include_whole_body: method != Method::BpmgPaper, ..config.clone() }
}

/// What to evaluate and how.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalConfig {
    /// Build parameters; the threshold is replaced by each value of the sweep.
    pub build: BuildConfig,
    /// Search parameters (time window, playback rates, horizon).
    pub search: SearchConfig,
    /// The methods, in report order (the sweep evaluates the graph methods among them).
    pub methods: Vec<Method>,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            build: BuildConfig::default(),
            search: SearchConfig::default(),
            methods: Method::GRAPHS.to_vec(),
        }
    }
}

/// One method at one threshold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodResult {
    /// The method.
    pub method: Method,
    /// Every request and its outcome.
    pub requests: Requests,
    /// Table 1's row.
    pub summary: DatasetSummary,
}

/// Every method at one threshold.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThresholdResult {
    /// The threshold, in fractions of rest height.
    pub threshold: f32,
    /// One result per method, in [`EvalConfig::methods`] order.
    pub methods: Vec<MethodResult>,
}

impl ThresholdResult {
    /// The result of `method`, if it was evaluated.
    #[must_use]
    pub fn get(&self, method: Method) -> Option<&MethodResult> {
        self.methods.iter().find(|m| m.method == method)
    }
}

/// Builds every method of `config` at every threshold and evaluates all requests.
///
/// # Errors
/// [`EvalError::Build`] when a build fails, [`EvalError::Search`] for a bad search
/// configuration, [`EvalError::NoMethod`] when `config.methods` has no graph method.
pub fn evaluate_sweep(
    set: &MotionSet,
    segmentation: &Segmentation,
    config: &EvalConfig,
    thresholds: &[f32],
) -> Result<Vec<ThresholdResult>, EvalError> {
    if !config.methods.iter().any(|m| m.is_graph()) {
        return Err(EvalError::NoMethod);
    }
    config.search.validate()?;
    let mut out = Vec::with_capacity(thresholds.len());
    for &threshold in thresholds {
        let build_config = BuildConfig { threshold, ..config.build.clone() };
        let graphs = build_methods(set, segmentation, &build_config, &config.methods)
            .map_err(|source| EvalError::Build { threshold, source })?;
        let mut methods = Vec::with_capacity(graphs.len());
        for (&method, g) in config.methods.iter().filter(|m| m.is_graph()).zip(&graphs) {
            let requests = evaluate_requests(g, &config.search)?;
            let summary = requests.summary();
            methods.push(MethodResult { method, requests, summary });
        }
        tracing::debug!(threshold, "evaluated");
        out.push(ThresholdResult { threshold, methods });
    }
    Ok(out)
}

/// The lowest threshold of the sweep at which `method` connects every behaviour, with its
/// result (Table 2 uses it).
#[must_use]
pub fn lowest_fully_connected(sweep: &[ThresholdResult], method: Method) -> Option<(f32, &MethodResult)> {
    sweep.iter().find_map(|row| {
        let m = row.get(method)?;
        (m.summary.connected == m.requests.behaviours.len()).then_some((row.threshold, m))
    })
}

/// The lowest threshold of the sweep at which `method` covers every behaviour
/// ([`GraphSet::covered_behaviours`]), with its result.
#[must_use]
pub fn lowest_fully_covered(sweep: &[ThresholdResult], method: Method) -> Option<(f32, &MethodResult)> {
    sweep.iter().find_map(|row| {
        let m = row.get(method)?;
        (m.summary.covered == m.requests.behaviours.len()).then_some((row.threshold, m))
    })
}

/// Connectivity points of a data set, found by bisection on a grid of `1/1000` of rest height.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConnectivityPoints {
    /// Lowest threshold at which BPMG (with the whole-body union) connects two behaviours: the
    /// first transitions between behaviours.
    pub first_transitions: Option<f32>,
    /// Lowest threshold at which each method connects every behaviour, the paper's
    /// connectivity (`None` when no threshold up to the data's
    /// [`distance_bound`](crate::graph::distance_bound) does).
    pub all_connected: Vec<(Method, Option<f32>)>,
    /// Lowest threshold at which each method covers every behaviour (at least
    /// [`BuildConfig::coverage_floor`] of its frames in every part graph it plays in): the
    /// default threshold of the tools.
    #[serde(default)]
    pub all_covered: Vec<(Method, Option<f32>)>,
}

/// The threshold [`connectivity_points`] tries first: bisection runs below it when it connects,
/// and only above it (up to the data's distance bound) when it does not, so data that connects
/// below 1.0 is searched exactly as before the bound existed.
pub const MAX_SCAN_THRESHOLD: f32 = 1.0;

/// The data's cap on thresholds, in thousandths: [`MAX_SCAN_THRESHOLD`] or, when higher, the
/// [`distance_bound`](crate::graph::distance_bound) of the set (above it no threshold adds
/// a candidate).
fn scan_cap_milli(set: &MotionSet, segmentation: &Segmentation, base: &BuildConfig) -> u32 {
    let bound = crate::graph::distance_bound(set, segmentation, base);
    let first = (MAX_SCAN_THRESHOLD * 1000.0) as u32;
    // A bound of NaN or infinity (no feature values) leaves the first cap.
    if bound.is_finite() { first.max((f64::from(bound) * 1000.0).ceil() as u32) } else { first }
}

/// The lowest threshold on the `0.001` grid in `(0, cap]` at which `method` connects at least
/// `behaviours` behaviours (the paper's connectivity; [`lowest_threshold_meeting`] for
/// coverage), where the cap is [`MAX_SCAN_THRESHOLD`] or, when that does not
/// connect them, the data's distance bound. Bisection: it relies on connectivity growing with
/// the threshold. A larger threshold only adds candidates (the local minima do not depend on
/// it), so the largest component can only grow; the count of behaviours in it could in
/// principle drop when another component becomes the largest, which bisection would not see.
///
/// # Errors
/// A [`BuildError`] from a build.
pub fn lowest_threshold_connecting(
    set: &MotionSet,
    segmentation: &Segmentation,
    base: &BuildConfig,
    method: Method,
    behaviours: usize,
) -> Result<Option<f32>, BuildError> {
    lowest_threshold_where(set, segmentation, base, method, |g| g.connected_behaviours().len() >= behaviours)
}

/// The lowest threshold on the `0.001` grid at which `method`'s graphs meet `connectivity`
/// for every behaviour, searched as [`lowest_threshold_connecting`] searches.
///
/// # Errors
/// A [`BuildError`] from a build.
pub fn lowest_threshold_meeting(
    set: &MotionSet,
    segmentation: &Segmentation,
    base: &BuildConfig,
    method: Method,
    connectivity: Connectivity,
) -> Result<Option<f32>, BuildError> {
    lowest_threshold_where(set, segmentation, base, method, |g| g.meets(connectivity))
}

/// The bisection of [`lowest_threshold_connecting`] with `holds` as its test.
fn lowest_threshold_where(
    set: &MotionSet,
    segmentation: &Segmentation,
    base: &BuildConfig,
    method: Method,
    holds: impl Fn(&GraphSet) -> bool,
) -> Result<Option<f32>, BuildError> {
    let connected = |milli: u32| -> Result<bool, BuildError> {
        let c = BuildConfig { threshold: milli as f32 / 1000.0, ..base.clone() };
        let Some(builder) = method.builder(set, segmentation, &c) else { return Ok(false) };
        Ok(holds(&builder.build()?))
    };
    let first_milli = (MAX_SCAN_THRESHOLD * 1000.0) as u32;
    // Invariant: connected(hi), !connected(lo) (lo = 0 is "no candidates at all").
    let (mut lo, mut hi) = if connected(first_milli)? {
        (0u32, first_milli)
    } else {
        let cap = scan_cap_milli(set, segmentation, base);
        if cap <= first_milli || !connected(cap)? {
            return Ok(None);
        }
        (first_milli, cap)
    };
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if connected(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Some(hi as f32 / 1000.0))
}

/// [`ConnectivityPoints`] of a data set for the given methods.
///
/// # Errors
/// A [`BuildError`] from a build.
pub fn connectivity_points(
    set: &MotionSet,
    segmentation: &Segmentation,
    base: &BuildConfig,
    methods: &[Method],
) -> Result<ConnectivityPoints, BuildError> {
    let all = set.behaviours().len();
    let first_transitions =
        lowest_threshold_connecting(set, segmentation, base, Method::Bpmg, 2.min(all.max(1)))?;
    let all_connected = methods
        .iter()
        .map(|&m| Ok((m, lowest_threshold_connecting(set, segmentation, base, m, all)?)))
        .collect::<Result<Vec<_>, BuildError>>()?;
    let all_covered = methods
        .iter()
        .map(|&m| Ok((m, lowest_threshold_meeting(set, segmentation, base, m, Connectivity::Covered)?)))
        .collect::<Result<Vec<_>, BuildError>>()?;
    Ok(ConnectivityPoints { first_transitions, all_connected, all_covered })
}

/// A threshold sweep chosen from the data: at least `count` (≥ 2) evenly spaced values from
/// where the first transitions between behaviours appear to 15% past where SMG connects every
/// behaviour (or covers it, where that is later), plus each method's exact full-connectivity
/// and full-coverage points, so both show in Table 1. Values are rounded to `0.001`.
///
/// When SMG never connects every behaviour, the sweep ends at the data's cap (the larger of
/// [`MAX_SCAN_THRESHOLD`] and the distance bound).
///
/// # Errors
/// A [`BuildError`] from a build.
pub fn choose_thresholds(
    set: &MotionSet,
    segmentation: &Segmentation,
    base: &BuildConfig,
    count: usize,
) -> Result<(Vec<f32>, ConnectivityPoints), BuildError> {
    let points = connectivity_points(set, segmentation, base, &Method::GRAPHS)?;
    let start = points.first_transitions.unwrap_or(0.01);
    let smg =
        |list: &[(Method, Option<f32>)]| list.iter().find(|(m, _)| *m == Method::Smg).and_then(|(_, t)| *t);
    let smg_all = match (smg(&points.all_connected), smg(&points.all_covered)) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    };
    let cap = scan_cap_milli(set, segmentation, base) as f32 / 1000.0;
    let end = smg_all.map_or(cap, |t| (t * 1.15).min(cap)).max(start);
    let count = count.max(2);
    let mut milli: Vec<u32> = (0..count)
        .map(|k| {
            let t = start + (end - start) * k as f32 / (count - 1) as f32;
            (t * 1000.0).round() as u32
        })
        .collect();
    milli.extend(
        points
            .all_connected
            .iter()
            .chain(&points.all_covered)
            .filter_map(|(_, t)| t.map(|t| (t * 1000.0).round() as u32)),
    );
    milli.retain(|&m| m > 0);
    milli.sort_unstable();
    milli.dedup();
    Ok((milli.into_iter().map(|m| m as f32 / 1000.0).collect(), points))
}

#[cfg(test)]
mod tests;
