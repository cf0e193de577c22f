//! The paper's dataset and behaviour-to-behaviour measures (Tables 1 and 2): every request of a
//! graph set evaluated once ([`Requests`]), then summarised as TBF and response
//! ([`DatasetSummary`]) and as the LM / response matrices ([`BehaviourMatrix`]).
//!
//! # Requests
//!
//! A *request frame* is a frame `(clip, f)` that lies in the largest strongly connected component
//! of **every** part graph: only there can the whole body be asked to change behaviour (the
//! search needs every part's cursor inside its graph). Frames outside are not requested; they are
//! counted ([`Requests::outside_frames`]) and reported, never averaged in. From each request
//! frame every behaviour other than the clip's own is requested. A request the search cannot
//! serve (no plan within the horizon and the time window, or a target behaviour outside the
//! component) is *unreachable*: it is counted per behaviour pair and left out of every mean.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::graph::GraphSet;
use crate::search::{PlanRequest, Planner, SearchConfig, SearchError, TransitionPlan, plan};

/// The outcome of one request `(clip, frame) → target behaviour`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Request {
    /// Clip the character is playing (every part at the same frame).
    pub clip: u32,
    /// The request frame `f_req`.
    pub frame: u32,
    /// Behaviour of the clip.
    pub from_behaviour: u32,
    /// Requested behaviour (never `from_behaviour`).
    pub target: u32,
    /// The plan's timing, or `None` when no plan exists (unreachable).
    pub served: Option<Served>,
}

/// Timing of a served request, in frames.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Served {
    /// `T` (paper eq. 1): frames until the whole body plays the target clip.
    pub time: u32,
    /// Response `min(I) − f_req`: frames until the first part starts its transition.
    pub response: u32,
    /// Each part's own wait `i_p − f_req`, in part order (the per-part response).
    pub waits: Vec<u32>,
}

/// Every request of one graph set: the raw material of every table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Requests {
    /// Behaviour names, in the graph set's order.
    pub behaviours: Vec<String>,
    /// Part names, in the graph set's order.
    pub parts: Vec<String>,
    /// Behaviours connected in every part graph they play in, the paper's connectivity
    /// ([`GraphSet::connected_behaviours`]).
    pub connected: Vec<usize>,
    /// Behaviours covered: at least the coverage floor of their frames in every part graph
    /// they play in ([`GraphSet::covered_behaviours`]).
    #[serde(default)]
    pub covered: Vec<usize>,
    /// Each behaviour's coverage: the lowest share of its frames kept by a part graph it plays
    /// in ([`GraphSet::coverage`]), in behaviour order.
    #[serde(default)]
    pub coverage: Vec<f32>,
    /// Frames of each behaviour's clips, in the graph's clips.
    pub behaviour_frames: Vec<usize>,
    /// Frames of each behaviour that are request frames (in every part's component).
    pub behaviour_request_frames: Vec<usize>,
    /// Frames that lie outside the component of some part graph, so are never requested.
    pub outside_frames: usize,
    /// Every request, sorted by `(clip, frame, target)`.
    pub requests: Vec<Request>,
}

/// Whether `(clip, frame)` is in the component of every part graph.
fn is_request_frame(graphs: &GraphSet, clip: usize, frame: u32) -> bool {
    graphs.parts().iter().all(|g| g.contains(clip, frame))
}

fn served_of(plan: &TransitionPlan) -> Served {
    Served { time: plan.time, response: plan.response, waits: plan.parts.iter().map(|p| p.wait).collect() }
}

/// Evaluates every request of `graphs` with the fast search, in parallel over request frames
/// (one clone of one [`Planner`] per rayon split).
///
/// # Errors
/// [`SearchError::BadConfig`] when `search` is out of range (checked once up front). An
/// unreachable target is not an error: it is recorded as an unserved [`Request`].
pub fn evaluate_requests(graphs: &GraphSet, search: &SearchConfig) -> Result<Requests, SearchError> {
    search.validate()?;
    let frames = request_frames(graphs);
    let behaviours = graphs.behaviours().len() as u32;
    // The tables once; rayon calls `map_init`'s init once per split of the work, which may be
    // far more often than once per thread, so each split gets a clone (sharing the tables).
    let proto = Planner::new(graphs);
    let per_frame: Vec<Vec<Request>> = frames
        .par_iter()
        .map_init(
            || (proto.clone(), TransitionPlan::default()),
            |(planner, out), &(clip, frame)| {
                let from = graphs.clips()[clip].behaviour_index;
                (0..behaviours)
                    .filter(|&t| t != from)
                    .map(|target| {
                        let cursors = vec![(clip, frame); graphs.parts().len()];
                        let served = planner
                            .plan_into(
                                graphs,
                                &PlanRequest::whole_body(&cursors, target as usize),
                                search,
                                out,
                            )
                            .ok()
                            .map(|_| served_of(out));
                        Request { clip: clip as u32, frame, from_behaviour: from, target, served }
                    })
                    .collect()
            },
        )
        .collect();
    Ok(assemble(graphs, per_frame.into_iter().flatten().collect()))
}

/// The slow reference of [`evaluate_requests`]: one request after another, each with a fresh
/// [`plan`] call (no reused scratch, no threads). Tests compare the two.
///
/// # Errors
/// As [`evaluate_requests`].
pub fn evaluate_requests_reference(
    graphs: &GraphSet,
    search: &SearchConfig,
) -> Result<Requests, SearchError> {
    search.validate()?;
    let mut requests = Vec::new();
    for (clip, frame) in request_frames(graphs) {
        let from = graphs.clips()[clip].behaviour_index;
        for target in 0..graphs.behaviours().len() as u32 {
            if target == from {
                continue;
            }
            let cursors = vec![(clip, frame); graphs.parts().len()];
            let served = match plan(graphs, &PlanRequest::whole_body(&cursors, target as usize), search) {
                Ok(p) => Some(served_of(&p)),
                Err(SearchError::Unreachable { .. }) => None,
                Err(e) => return Err(e),
            };
            requests.push(Request { clip: clip as u32, frame, from_behaviour: from, target, served });
        }
    }
    Ok(assemble(graphs, requests))
}

/// Request frames in `(clip, frame)` order.
fn request_frames(graphs: &GraphSet) -> Vec<(usize, u32)> {
    graphs
        .clips()
        .iter()
        .enumerate()
        .flat_map(|(c, info)| (0..info.frames).map(move |f| (c, f)))
        .filter(|&(c, f)| is_request_frame(graphs, c, f))
        .collect()
}

fn assemble(graphs: &GraphSet, requests: Vec<Request>) -> Requests {
    let nb = graphs.behaviours().len();
    let mut behaviour_frames = vec![0usize; nb];
    let mut behaviour_request_frames = vec![0usize; nb];
    let mut outside_frames = 0;
    for (c, info) in graphs.clips().iter().enumerate() {
        let b = info.behaviour_index as usize;
        for f in 0..info.frames {
            let inside = is_request_frame(graphs, c, f);
            if b < nb {
                behaviour_frames[b] += 1;
                behaviour_request_frames[b] += usize::from(inside);
            }
            outside_frames += usize::from(!inside);
        }
    }
    Requests {
        behaviours: graphs.behaviours().to_vec(),
        parts: graphs.parts().iter().map(|g| g.part.clone()).collect(),
        connected: graphs.connected_behaviours(),
        covered: graphs.covered_behaviours(),
        coverage: (0..nb).map(|b| graphs.coverage(b).map_or(0.0, |(share, _)| share)).collect(),
        behaviour_frames,
        behaviour_request_frames,
        outside_frames,
        requests,
    }
}

/// Dataset measures of one method at one threshold (a row of the paper's Table 1). Means are
/// over served requests only; `None` when nothing was served.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DatasetSummary {
    /// Requests made: request frames × behaviours other than the current one (after any
    /// filter, e.g. the common requests).
    pub requests: usize,
    /// Requests the search served.
    pub served: usize,
    /// Requests with no plan (never averaged in).
    pub unreachable: usize,
    /// Of those, requests whose target behaviour is not connected at all.
    pub unreachable_unconnected_target: usize,
    /// Frames outside some part's component (never requested).
    pub outside_frames: usize,
    /// TBF: mean `T` over served requests, in frames.
    pub tbf: Option<f64>,
    /// Mean response `min(I) − f_req` over served requests, in frames.
    pub response: Option<f64>,
    /// Mean wait of each part (its own response), in part order.
    pub response_by_part: Vec<(String, Option<f64>)>,
    /// Number of connected behaviours (the paper's connectivity: at least one frame in every
    /// part graph the behaviour plays in).
    pub connected: usize,
    /// Their names.
    pub connected_behaviours: Vec<String>,
    /// Number of covered behaviours (at least the coverage floor of their frames in every part
    /// graph they play in).
    #[serde(default)]
    pub covered: usize,
    /// Their names.
    #[serde(default)]
    pub covered_behaviours: Vec<String>,
    /// Each behaviour's coverage (the lowest part's share of its frames), by name.
    #[serde(default)]
    pub coverage: Vec<(String, f32)>,
}

fn mean(sum: u64, n: usize) -> Option<f64> {
    (n > 0).then(|| sum as f64 / n as f64)
}

impl Requests {
    /// Table 1's row: TBF, response, per-part response, connectivity and unreachable counts
    /// over every request.
    #[must_use]
    pub fn summary(&self) -> DatasetSummary {
        self.summary_where(|_| true)
    }

    /// [`summary`](Self::summary) restricted to the requests `keep` accepts.
    #[must_use]
    pub fn summary_where(&self, keep: impl Fn(&Request) -> bool) -> DatasetSummary {
        let parts = self.parts.len();
        let (mut n, mut served, mut unconnected) = (0usize, 0usize, 0usize);
        let (mut t_sum, mut r_sum) = (0u64, 0u64);
        let mut w_sum = vec![0u64; parts];
        for r in self.requests.iter().filter(|r| keep(r)) {
            n += 1;
            match &r.served {
                Some(s) => {
                    served += 1;
                    t_sum += u64::from(s.time);
                    r_sum += u64::from(s.response);
                    for (acc, &w) in w_sum.iter_mut().zip(&s.waits) {
                        *acc += u64::from(w);
                    }
                }
                None => unconnected += usize::from(!self.connected.contains(&(r.target as usize))),
            }
        }
        DatasetSummary {
            requests: n,
            served,
            unreachable: n - served,
            unreachable_unconnected_target: unconnected,
            outside_frames: self.outside_frames,
            tbf: mean(t_sum, served),
            response: mean(r_sum, served),
            response_by_part: self
                .parts
                .iter()
                .cloned()
                .zip(w_sum.iter().map(|&s| mean(s, served)))
                .collect(),
            connected: self.connected.len(),
            connected_behaviours: self.connected.iter().map(|&b| self.behaviours[b].clone()).collect(),
            covered: self.covered.len(),
            covered_behaviours: self.covered.iter().map(|&b| self.behaviours[b].clone()).collect(),
            coverage: self.behaviours.iter().cloned().zip(self.coverage.iter().copied()).collect(),
        }
    }

    /// Table 2: the behaviour-to-behaviour LM and response matrices (paper eq. 2).
    ///
    /// `lm[K][L]` is the mean, over the request frames `k` of behaviour `K`'s clips from which
    /// `L` is reachable, of the quickest transition `T(k, L)` into any clip of `L` (the search
    /// already takes the minimum over every instance of `L`); `response[K][L]` the same with the
    /// response. The diagonal is 0 (nothing to do), as in the paper. A cell nobody reaches is
    /// `None`; [`BehaviourMatrix::unreachable`] counts the unserved frames of every cell.
    #[must_use]
    pub fn matrix(&self) -> BehaviourMatrix {
        let nb = self.behaviours.len();
        let mut t_sum = vec![vec![0u64; nb]; nb];
        let mut r_sum = vec![vec![0u64; nb]; nb];
        let mut served = vec![vec![0usize; nb]; nb];
        let mut unreachable = vec![vec![0usize; nb]; nb];
        for r in &self.requests {
            let (k, l) = (r.from_behaviour as usize, r.target as usize);
            if k >= nb || l >= nb {
                continue;
            }
            match &r.served {
                Some(s) => {
                    served[k][l] += 1;
                    t_sum[k][l] += u64::from(s.time);
                    r_sum[k][l] += u64::from(s.response);
                }
                None => unreachable[k][l] += 1,
            }
        }
        let cell = |sum: &Vec<Vec<u64>>, k: usize, l: usize| {
            if k == l { Some(0.0) } else { mean(sum[k][l], served[k][l]) }
        };
        BehaviourMatrix {
            behaviours: self.behaviours.clone(),
            lm: (0..nb).map(|k| (0..nb).map(|l| cell(&t_sum, k, l)).collect()).collect(),
            response: (0..nb).map(|k| (0..nb).map(|l| cell(&r_sum, k, l)).collect()).collect(),
            served,
            unreachable,
        }
    }

    /// The keys `(clip, frame, target)` of the served requests (to intersect two methods'
    /// requests over the same clips).
    #[must_use]
    pub fn served_keys(&self) -> std::collections::BTreeSet<(u32, u32, u32)> {
        self.requests.iter().filter(|r| r.served.is_some()).map(|r| (r.clip, r.frame, r.target)).collect()
    }
}

/// Both methods on only the requests both can serve (request frames of both, targets both
/// reach): the fair comparison when one method's component holds frames the other's does not.
#[must_use]
pub fn common_summaries(a: &Requests, b: &Requests) -> (DatasetSummary, DatasetSummary) {
    let (ka, kb) = (a.served_keys(), b.served_keys());
    let both: std::collections::BTreeSet<_> = ka.intersection(&kb).copied().collect();
    let keep = |r: &Request| both.contains(&(r.clip, r.frame, r.target));
    (a.summary_where(keep), b.summary_where(keep))
}

/// Behaviour-to-behaviour matrices (the paper's Table 2), indexed `[from][to]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BehaviourMatrix {
    /// Behaviour names (row and column order).
    pub behaviours: Vec<String>,
    /// Local maneuverability `LM(K, L)` in frames; `None` where no frame of `K` reaches `L`.
    pub lm: Vec<Vec<Option<f64>>>,
    /// Mean response from `K` to `L` in frames; `None` as for `lm`.
    pub response: Vec<Vec<Option<f64>>>,
    /// Served request frames per cell.
    pub served: Vec<Vec<usize>>,
    /// Unserved request frames per cell.
    pub unreachable: Vec<Vec<usize>>,
}
