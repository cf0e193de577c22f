//! One module per subcommand.

pub mod build;
pub mod convert;
pub mod eval;
pub mod generate;
pub mod info;
pub mod onto;
pub mod synth;

use std::path::PathBuf;

use bpmg_core::BuildConfig;

/// The compaction flags `bpmg build` and `bpmg eval` share.
#[derive(Debug, Clone, clap::Args)]
pub struct CompactionArgs {
    /// Compaction: own transitions kept per node and target clip (0: no limit).
    #[arg(long, default_value_t = BuildConfig::default().max_per_target)]
    pub max_per_target: usize,
    /// Compaction: own transitions kept per node (0: no limit).
    #[arg(long, default_value_t = BuildConfig::default().max_per_node)]
    pub max_per_node: usize,
    /// Keep every transition candidate (both compaction limits off), to measure what
    /// compaction saves and changes.
    #[arg(long)]
    pub no_compaction: bool,
}

impl CompactionArgs {
    /// `config` with these limits (both off with `--no-compaction`).
    #[must_use]
    pub fn apply(&self, config: BuildConfig) -> BuildConfig {
        let config =
            BuildConfig { max_per_target: self.max_per_target, max_per_node: self.max_per_node, ..config };
        if self.no_compaction { config.uncompacted() } else { config }
    }
}

/// The coverage flags `bpmg build`, `synth` and `eval` share.
#[derive(Debug, Clone, clap::Args)]
pub struct CoverageArgs {
    /// Coverage floor: the share of a behaviour's frames (0 to 1) every part graph it plays in
    /// must keep for the behaviour to count as covered. A default threshold is the lowest at
    /// which every behaviour is covered; the build warns about every behaviour that is not.
    #[arg(long, default_value_t = BuildConfig::default().coverage_floor)]
    pub coverage_floor: f32,
}

impl CoverageArgs {
    /// `config` with this floor.
    #[must_use]
    pub fn apply(&self, config: BuildConfig) -> BuildConfig {
        BuildConfig { coverage_floor: self.coverage_floor, ..config }
    }
}

/// Prints one warning line on stderr for every behaviour `graphs` (`label`: BPMG or SMG) does
/// not cover.
pub fn warn_coverage_gaps(label: &str, graphs: &bpmg_core::GraphSet) {
    for gap in graphs.coverage_gaps() {
        eprintln!("warning: {label}: {gap}");
    }
}

/// The embedded default data set: `assets/locomotion` (the four straight clips the paper's
/// tables are measured on) under the current folder if it exists there, else under the
/// workspace this binary was built from.
pub fn default_data_dir() -> PathBuf {
    embedded_dir("assets/locomotion")
}

/// The embedded steerable data set, the default of every steering command (`eval --steering`,
/// `synth --steer` / `--path`): `assets/turning`, the same gaits with their veering and
/// right-angle turning clips (`bpmg generate`'s default), found as [`default_data_dir`] is.
/// A separate folder because its graphs are dense: Table 1 on it takes minutes per threshold.
pub fn default_steering_data_dir() -> PathBuf {
    embedded_dir("assets/turning")
}

fn embedded_dir(relative: &str) -> PathBuf {
    let local = PathBuf::from(relative);
    if local.is_dir() {
        return local;
    }
    let built = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(relative);
    if built.is_dir() { built } else { local }
}
