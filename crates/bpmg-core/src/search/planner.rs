//! The planner: a graph set's immutable search tables with the scratch of one search, and
//! the public entry points that check a request and run the fast search of [`super::fast`].

use std::sync::Arc;

use super::fast::Scratch;
use super::tables::Tables;
use super::{
    PartMask, PlanCost, PlanLayout, PlanRequest, SearchConfig, SearchError, TransitionPlan, check_part_inputs,
};
use crate::graph::GraphSet;

/// The fast search: the immutable tables of one graph set (adjacency, run ends, reach bounds,
/// arrival profiles; shared by clones through an `Arc`) and the scratch of one search. Create
/// one per thread (or per character) and plan many requests with it.
///
/// Its memory is fixed when it is made for a graph set: buffers of one entry per node, and
/// option lists of [`retained_options`](Self::retained_options) entries per part. A search that
/// finds more options than that grows a list for its own duration and gives the excess back
/// when it returns, so a planner's heap does not creep up with the rare large request, and the
/// common request does not allocate. A clone shares the tables and gets fresh scratch of the
/// same size (scratch holds nothing between searches).
#[derive(Debug, Default)]
pub struct Planner {
    /// Immutable tables of the graph set, shared by clones.
    tables: Arc<Tables>,
    /// Everything one search writes.
    scratch: Scratch,
}

impl Clone for Planner {
    fn clone(&self) -> Self {
        Self { tables: Arc::clone(&self.tables), scratch: self.scratch.clone() }
    }
}

impl Planner {
    /// Scratch and tables for `graphs`. Building the tables costs about one search per part and
    /// behaviour; clones share them.
    #[must_use]
    pub fn new(graphs: &GraphSet) -> Self {
        Self { tables: Tables::new(graphs, SearchConfig::default().dwell()), scratch: Scratch::default() }
    }

    /// A planner that keeps no arrival profiles, so every departure runs its BFS (the path
    /// large graphs take past the profile budget); for tests.
    #[cfg(test)]
    pub(crate) fn without_profiles(graphs: &GraphSet) -> Self {
        let mut p = Self::new(graphs);
        p.tables = Tables::with_budget(graphs, SearchConfig::default().dwell(), 0, 0);
        p
    }

    /// Checks a request's inputs and makes the tables for `graphs` and the config's dwell (a
    /// planner asked for another dwell than its tables were made for rebuilds them: keep one
    /// planner per configuration).
    fn prepare(
        &mut self,
        graphs: &GraphSet,
        request: &PlanRequest<'_>,
        config: &SearchConfig,
    ) -> Result<(), SearchError> {
        check_part_inputs(graphs, request, config)?;
        let dwell = config.dwell();
        if !(self.tables.matches(graphs) && self.tables.dwell == dwell) {
            self.tables = Tables::new(graphs, dwell);
        }
        Ok(())
    }

    /// Plans `request` into `out` (its buffers are reused, so a warmed-up planner and plan do
    /// not allocate): one [`PartPlan`](super::PartPlan) per part that moves, in part order. See
    /// [`super::plan`].
    pub fn plan_into(
        &mut self,
        graphs: &GraphSet,
        request: &PlanRequest<'_>,
        config: &SearchConfig,
        out: &mut TransitionPlan,
    ) -> Result<PlanCost, SearchError> {
        self.prepare(graphs, request, config)?;
        self.scratch.plan_into(&self.tables, graphs, request, config, out, PlanLayout::Moved)
    }

    /// The cost of a whole-body request (every part at `(clip, frame)`), without building the
    /// plan: the cheap entry point for evaluations (TBF, response, LM).
    pub fn evaluate_whole_body(
        &mut self,
        graphs: &GraphSet,
        clip: usize,
        frame: u32,
        target_behaviour: usize,
        config: &SearchConfig,
    ) -> Result<PlanCost, SearchError> {
        let mut cursors = std::mem::take(&mut self.scratch.cursors);
        cursors.clear();
        cursors.resize(graphs.parts().len(), (clip, frame));
        let r = self.search(graphs, &cursors, target_behaviour, config);
        self.scratch.cursors = cursors;
        r
    }

    /// Options per part the planner keeps room for between searches: twice the nodes of its
    /// largest part graph, within 1,024..=16,384.
    #[must_use]
    pub fn retained_options(&self) -> usize {
        self.scratch.retained
    }

    fn search(
        &mut self,
        graphs: &GraphSet,
        cursors: &[(usize, u32)],
        target: usize,
        config: &SearchConfig,
    ) -> Result<PlanCost, SearchError> {
        self.prepare(graphs, &PlanRequest::whole_body(cursors, target), config)?;
        let all = PartMask::all(graphs.parts().len());
        self.scratch.fit(&self.tables);
        self.scratch.mask = all;
        self.scratch.search(&self.tables, graphs, cursors, target, config)
    }
}
