//! One module per subcommand.

pub mod build;
pub mod eval;
pub mod generate;
pub mod info;
pub mod synth;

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
