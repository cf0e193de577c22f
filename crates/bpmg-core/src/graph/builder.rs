//! [`GraphBuilder`]: the one entry point of the offline build, from a motion set to an immutable
//! [`GraphSet`] (the runtime form), in the manner of ozz-animation's offline builders.

use std::borrow::Cow;

use super::auto::{ThresholdRange, lowest_connecting};
use super::build::{
    Backend, BuildError, BuildProgress, FloorMap, Job, ShardScanError, Tuning, check_shards, run, run_shard,
};
use super::shard::{PartialScan, Shard};
use super::{BuildConfig, Connectivity, GraphSet};
use crate::motion::MotionSet;
use crate::parts::Segmentation;

/// How a build picks its threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
enum ThresholdChoice {
    /// [`BuildConfig::threshold`] as it is.
    Fixed,
    /// The lowest multiple of the range's step at which every behaviour is connected.
    LowestConnecting(ThresholdRange),
}

/// Builds the graphs of a motion set: the one way to make a [`GraphSet`] from motion.
///
/// The builder starts from the motion and the method, and every other choice has a default:
///
/// | choice | set by | default |
/// | --- | --- | --- |
/// | method: BPMG (one graph per body part) or SMG (one whole-body graph) | [`new`](Self::new) / [`whole_body`](Self::whole_body) | — |
/// | build parameters (window, frame rate, feature weights, the whole-body union) | [`config`](Self::config) | [`BuildConfig::default`] |
/// | compaction | [`BuildConfig::max_per_target`], [`BuildConfig::max_per_node`] ([`BuildConfig::uncompacted`] turns it off) | on (4 per target clip, 10 per frame) |
/// | threshold | [`threshold`](Self::threshold), or [`lowest_connecting`](Self::lowest_connecting) to find it from the data | [`BuildConfig::threshold`] |
/// | what the threshold search asks of every behaviour | [`connectivity`](Self::connectivity) | [`Connectivity::Covered`] ([`BuildConfig::coverage_floor`] of its frames in every part it plays in) |
/// | SMG too, sharing the whole-body distance scan | [`build_with_smg`](Self::build_with_smg) instead of [`build`](Self::build) | — |
/// | distance implementation | [`backend`](Self::backend) | [`Backend::Tiled`] |
/// | progress reports | [`progress`](Self::progress) | none |
///
/// The clips must be at [`BuildConfig::fps`] ([`MotionSet::resampled`]); the builder checks its
/// inputs ([`BuildConfig::validate_for`]) and returns a [`BuildError`] for what it cannot use.
///
/// ```no_run
/// use bpmg_core::graph::{GraphBuilder, ThresholdRange};
/// use bpmg_core::{BuildConfig, MotionSet, Segmentation};
///
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let motion = MotionSet::load_dir("assets/locomotion".as_ref())?.set.resampled(60.0);
/// let parts = Segmentation::paper(motion.skeleton())?;
/// // BPMG at a chosen threshold (a fraction of rest height).
/// let bpmg = GraphBuilder::new(&motion, &parts).threshold(0.2).build()?;
/// // BPMG and SMG at once, without compaction (the whole-body scan is shared).
/// let (bpmg_full, smg_full) = GraphBuilder::new(&motion, &parts)
///     .config(BuildConfig { threshold: 0.2, ..BuildConfig::default() }.uncompacted())
///     .build_with_smg()?;
/// // SMG at the lowest threshold at which every behaviour is reachable.
/// let smg = GraphBuilder::whole_body(&motion).lowest_connecting(ThresholdRange::default()).build()?;
/// println!("SMG connects at {}", smg.config().threshold);
/// # let _ = (bpmg, bpmg_full, smg_full);
/// # Ok(())
/// # }
/// ```
#[derive(Clone)]
#[must_use = "a builder does nothing until `build` or `build_with_smg` is called"]
pub struct GraphBuilder<'a> {
    motion: &'a MotionSet,
    segmentation: Cow<'a, Segmentation>,
    config: BuildConfig,
    threshold: ThresholdChoice,
    connectivity: Connectivity,
    backend: Backend,
    progress: Option<&'a (dyn Fn(BuildProgress) + Sync)>,
}

impl std::fmt::Debug for GraphBuilder<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraphBuilder")
            .field("segmentation", &self.segmentation)
            .field("config", &self.config)
            .field("threshold", &self.threshold)
            .field("connectivity", &self.connectivity)
            .field("backend", &self.backend)
            .field("progress", &self.progress.is_some())
            .finish_non_exhaustive()
    }
}

impl<'a> GraphBuilder<'a> {
    /// Body part motion graphs: one graph per part of `segmentation` (e.g.
    /// [`Segmentation::paper`]). With the default [`BuildConfig::include_whole_body`], every part
    /// graph also takes the whole-body candidates, so BPMG can always do what SMG does.
    pub fn new(motion: &'a MotionSet, segmentation: &'a Segmentation) -> Self {
        Self::with_segmentation(motion, Cow::Borrowed(segmentation))
    }

    /// The standard motion graph: one whole-body graph ([`Segmentation::whole_body`]).
    pub fn whole_body(motion: &'a MotionSet) -> Self {
        Self::with_segmentation(motion, Cow::Owned(Segmentation::whole_body(motion.skeleton())))
    }

    fn with_segmentation(motion: &'a MotionSet, segmentation: Cow<'a, Segmentation>) -> Self {
        Self {
            motion,
            segmentation,
            config: BuildConfig::default(),
            threshold: ThresholdChoice::Fixed,
            connectivity: Connectivity::default(),
            backend: Backend::default(),
            progress: None,
        }
    }

    /// The build parameters, threshold included (replacing an earlier
    /// [`threshold`](Self::threshold)).
    pub fn config(mut self, config: BuildConfig) -> Self {
        self.config = config;
        self
    }

    /// Builds at `threshold` (a fraction of rest height, > 0), replacing
    /// [`BuildConfig::threshold`] and an earlier [`lowest_connecting`](Self::lowest_connecting).
    pub fn threshold(mut self, threshold: f32) -> Self {
        self.config.threshold = threshold;
        self.threshold = ThresholdChoice::Fixed;
        self
    }

    /// Builds at the lowest multiple of `range.step` in `[range.min, range.max]` at which every
    /// behaviour of the motion set is connected as [`connectivity`](Self::connectivity) says —
    /// by default *covered*: at least [`BuildConfig::coverage_floor`] of its frames in the
    /// component of every part graph it plays in, in every graph the build returns (SMG's too
    /// with [`build_with_smg`](Self::build_with_smg)); the graph sets carry that threshold in
    /// their [`GraphSet::config`]. When even `range.max` does not connect them, the build fails
    /// with [`BuildError::NotConnected`].
    ///
    /// Connectivity grows with the threshold (more candidates, a component that only grows), so
    /// a bisection finds it in about log2((max − min) / step) builds.
    /// [`ThresholdRange::for_data`] widens the default range to the data's distances.
    pub fn lowest_connecting(mut self, range: ThresholdRange) -> Self {
        self.threshold = ThresholdChoice::LowestConnecting(range);
        self
    }

    /// What the threshold search of [`lowest_connecting`](Self::lowest_connecting) asks of
    /// every behaviour: [`Connectivity::Covered`] (the default) or the paper's
    /// [`Connectivity::AnyFrame`].
    pub fn connectivity(mut self, connectivity: Connectivity) -> Self {
        self.connectivity = connectivity;
        self
    }

    /// The window-distance implementation (the tiled fast path by default; the reference for
    /// tests and benches). Both give the same graphs.
    pub fn backend(mut self, backend: Backend) -> Self {
        self.backend = backend;
        self
    }

    /// Reports progress to `progress`, from worker threads (each build of a
    /// [`lowest_connecting`](Self::lowest_connecting) search reports its own stages).
    pub fn progress(mut self, progress: &'a (dyn Fn(BuildProgress) + Sync)) -> Self {
        self.progress = Some(progress);
        self
    }

    /// Builds the graphs of the method chosen by [`new`](Self::new) or
    /// [`whole_body`](Self::whole_body).
    ///
    /// # Errors
    /// A [`BuildError`] for parameters or motion the builder cannot use, or
    /// [`BuildError::NotConnected`] from a [`lowest_connecting`](Self::lowest_connecting)
    /// search that finds no threshold.
    pub fn build(&self) -> Result<GraphSet, BuildError> {
        self.build_reusing(&FloorMap::default())
    }

    /// [`build`](Self::build), the probes of a threshold search sharing what they learn of
    /// the tiles (`floors`).
    fn build_reusing(&self, floors: &FloorMap) -> Result<GraphSet, BuildError> {
        match self.threshold {
            ThresholdChoice::Fixed => self.build_at(&self.config, None),
            ThresholdChoice::LowestConnecting(range) => lowest_connecting(
                range,
                |threshold| self.build_at(&self.at(threshold), Some(floors)),
                |graphs| graphs.meets(self.connectivity),
            ),
        }
    }

    /// Builds BPMG (the graphs of the segmentation) and SMG (the whole-body graph) together,
    /// scanning the whole-body distance once for both. Returns `(bpmg, smg)`.
    ///
    /// # Errors
    /// As [`build`](Self::build).
    pub fn build_with_smg(&self) -> Result<(GraphSet, GraphSet), BuildError> {
        let floors = FloorMap::default();
        match self.threshold {
            ThresholdChoice::Fixed => self.pair_at(&self.config, None),
            // Every part graph holds every SMG transition, so it keeps at least what SMG keeps
            // of a behaviour (where its largest component holds SMG's), and SMG's own
            // threshold is the answer: the search needs only SMG's builds. Checked, and the
            // full search run where it does not hold.
            ThresholdChoice::LowestConnecting(_) if self.config.include_whole_body => {
                let smg = self.smg().build_reusing(&floors)?;
                let pair = self.pair_at(smg.config(), Some(&floors))?;
                if pair.0.meets(self.connectivity) {
                    return Ok(pair);
                }
                self.pair_search(&floors)
            }
            ThresholdChoice::LowestConnecting(_) => self.pair_search(&floors),
        }
    }

    /// The lowest threshold of the range at which both BPMG and SMG meet the connectivity.
    fn pair_search(&self, floors: &FloorMap) -> Result<(GraphSet, GraphSet), BuildError> {
        match self.threshold {
            ThresholdChoice::Fixed => self.pair_at(&self.config, Some(floors)),
            ThresholdChoice::LowestConnecting(range) => lowest_connecting(
                range,
                |threshold| self.pair_at(&self.at(threshold), Some(floors)),
                |(bpmg, smg)| bpmg.meets(self.connectivity) && smg.meets(self.connectivity),
            ),
        }
    }

    /// The configuration at `threshold`.
    fn at(&self, threshold: f32) -> BuildConfig {
        BuildConfig { threshold, ..self.config.clone() }
    }

    /// What `run` does for this builder at `config`.
    fn job<'j>(
        &'j self,
        config: &'j BuildConfig,
        union: bool,
        want_smg: bool,
        floors: Option<&'j FloorMap>,
    ) -> Job<'j> {
        Job {
            floors,
            shards: None,
            set: self.motion,
            segmentation: &self.segmentation,
            config,
            backend: self.backend,
            union,
            want_smg,
            tuning: Tuning::default(),
            progress: self.progress.unwrap_or(&NO_PROGRESS),
        }
    }

    fn build_at(&self, config: &BuildConfig, floors: Option<&FloorMap>) -> Result<GraphSet, BuildError> {
        let (union, want_smg) = self.method(config, false);
        Ok(run(&self.job(config, union, want_smg, floors))?.0)
    }

    fn pair_at(
        &self,
        config: &BuildConfig,
        floors: Option<&FloorMap>,
    ) -> Result<(GraphSet, GraphSet), BuildError> {
        let (union, want_smg) = self.method(config, true);
        match run(&self.job(config, union, want_smg, floors))? {
            (bpmg, Some(smg)) => Ok((bpmg, smg)),
            // `run` always returns the whole-body set when asked for it; the fallback is
            // unreachable but keeps this path free of panics.
            (bpmg, None) => Ok((bpmg, self.smg().build_at(config, floors)?)),
        }
    }

    /// Scans shard `shard` of the grid ([`super::shard`]): the share of every feature set that
    /// [`build`](Self::build) (or, `with_smg`, [`build_with_smg`](Self::build_with_smg)) scans,
    /// for [`merge_shards`](Self::merge_shards) (or
    /// [`merge_shards_with_smg`](Self::merge_shards_with_smg)) on the same data and
    /// configuration to join. The shards of one build may run anywhere, in any order.
    ///
    /// # Errors
    /// As [`build`](Self::build); a threshold search is not sharded ([`BuildError::Shards`]).
    pub fn scan_shard(&self, shard: Shard, with_smg: bool) -> Result<PartialScan, BuildError> {
        if !matches!(self.threshold, ThresholdChoice::Fixed) {
            return Err(BuildError::Shards("a threshold search cannot be sharded: give a threshold".into()));
        }
        let (union, want_smg) = self.method(&self.config, with_smg);
        let mut scan = PartialScan { fingerprint: 0, shard, parts: Vec::new() };
        let mut head = |fingerprint, sets| {
            scan.fingerprint = fingerprint;
            scan.parts.reserve(sets);
            Ok::<(), BuildError>(())
        };
        let mut parts = Vec::new();
        run_shard(&self.job(&self.config, union, want_smg, None), shard, &mut head, &mut |p| {
            parts.push(p);
            Ok(())
        })?;
        scan.parts = parts;
        Ok(scan)
    }

    /// [`scan_shard`](Self::scan_shard) straight into `w` in the partial file format, each
    /// feature set written as soon as it is scanned, so the shard holds one set's transitions
    /// at a time. Returns the transitions written.
    ///
    /// # Errors
    /// As [`scan_shard`](Self::scan_shard) ([`ShardScanError::Build`]), or a write error
    /// ([`ShardScanError::File`]).
    pub fn scan_shard_into(
        &self,
        shard: Shard,
        with_smg: bool,
        w: &mut impl std::io::Write,
    ) -> Result<usize, ShardScanError> {
        if !matches!(self.threshold, ThresholdChoice::Fixed) {
            return Err(
                BuildError::Shards("a threshold search cannot be sharded: give a threshold".into()).into()
            );
        }
        let (union, want_smg) = self.method(&self.config, with_smg);
        let writer = std::cell::RefCell::new(w);
        let mut head = |fingerprint, sets| {
            super::shard::write_head(&mut **writer.borrow_mut(), fingerprint, shard, sets)
                .map_err(ShardScanError::from)
        };
        let mut transitions = 0;
        let mut emit = |p: super::shard::SharePart| {
            transitions += p.edges.iter().map(Vec::len).sum::<usize>();
            super::shard::write_block(&mut **writer.borrow_mut(), &p).map_err(ShardScanError::from)
        };
        run_shard(&self.job(&self.config, union, want_smg, None), shard, &mut head, &mut emit)?;
        Ok(transitions)
    }

    /// The graphs [`build`](Self::build) makes, from the partial scans of all its shards
    /// ([`scan_shard`](Self::scan_shard) with `with_smg` false), byte for byte.
    ///
    /// # Errors
    /// [`BuildError::Shards`] when the scans are not every shard of this build once (another
    /// data set, configuration or method, a shard missing or given twice); else as
    /// [`build`](Self::build).
    pub fn merge_shards(&self, shards: &[PartialScan]) -> Result<GraphSet, BuildError> {
        Ok(self.merge(shards, false)?.0)
    }

    /// The graphs [`build_with_smg`](Self::build_with_smg) makes, from the partial scans of all
    /// its shards ([`scan_shard`](Self::scan_shard) with `with_smg` true). Returns
    /// `(bpmg, smg)`.
    ///
    /// # Errors
    /// As [`merge_shards`](Self::merge_shards).
    pub fn merge_shards_with_smg(&self, shards: &[PartialScan]) -> Result<(GraphSet, GraphSet), BuildError> {
        match self.merge(shards, true)? {
            (bpmg, Some(smg)) => Ok((bpmg, smg)),
            (_, None) => Err(BuildError::Shards("the merge made no whole-body graph".into())),
        }
    }

    fn merge(
        &self,
        shards: &[PartialScan],
        with_smg: bool,
    ) -> Result<(GraphSet, Option<GraphSet>), BuildError> {
        if !matches!(self.threshold, ThresholdChoice::Fixed) {
            return Err(BuildError::Shards("a threshold search cannot be sharded: give a threshold".into()));
        }
        let (union, want_smg) = self.method(&self.config, with_smg);
        let mut job = self.job(&self.config, union, want_smg, None);
        check_shards(&job, shards)?;
        job.shards = Some(shards);
        run(&job)
    }

    /// `(union, want_smg)` of a build at `config` ([`build_at`](Self::build_at) or, `with_smg`,
    /// [`pair_at`](Self::pair_at)).
    fn method(&self, config: &BuildConfig, with_smg: bool) -> (bool, bool) {
        if with_smg {
            (config.include_whole_body, true)
        } else {
            (config.include_whole_body && !self.segmentation.is_whole_body(), false)
        }
    }

    /// This builder with the whole-body segmentation (SMG).
    fn smg(&self) -> Self {
        let whole = Segmentation::whole_body(self.motion.skeleton());
        Self { segmentation: Cow::Owned(whole), ..self.clone() }
    }
}

/// The progress reporter of a builder that was given none.
static NO_PROGRESS: fn(BuildProgress) = |_| {};
