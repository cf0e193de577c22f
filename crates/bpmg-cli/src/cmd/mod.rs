//! One module per subcommand.

pub mod build;
pub mod eval;
pub mod generate;
pub mod info;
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

/// The embedded default data set: `assets/locomotion` under the current folder if it exists
/// there, else under the workspace this binary was built from.
pub fn default_data_dir() -> PathBuf {
    let local = PathBuf::from("assets/locomotion");
    if local.is_dir() {
        return local;
    }
    let built = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/locomotion");
    if built.is_dir() { built } else { local }
}
