//! One module per subcommand.

pub mod generate;
pub mod info;

use std::path::PathBuf;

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

/// `bpmg info FILE.bpmg`.
pub fn graph_file_info(path: &std::path::Path) -> anyhow::Result<()> {
    anyhow::bail!("{}: graph files are not supported yet", path.display())
}
