//! `bpmg generate`: the procedural locomotion data set.

use std::path::PathBuf;

use anyhow::Context;
use bpmg_core::generate::{GenerateConfig, generate_locomotion};

/// Arguments of `bpmg generate`.
#[derive(Debug, clap::Args)]
pub struct GenerateArgs {
    /// Folder to write the BVH files and behaviours.toml into (created if missing).
    #[arg(long, short = 'o')]
    pub out: PathBuf,
    /// Seed of the per-cycle variation; the same seed gives the same files.
    #[arg(long, default_value_t = GenerateConfig::default().seed)]
    pub seed: u64,
    /// Gait cycles per clip.
    #[arg(long, default_value_t = GenerateConfig::default().cycles)]
    pub cycles: usize,
    /// Frame rate of the written clips.
    #[arg(long, default_value_t = GenerateConfig::default().fps)]
    pub fps: f32,
}

/// Runs `bpmg generate`.
pub fn run(args: &GenerateArgs) -> anyhow::Result<()> {
    let config = GenerateConfig { seed: args.seed, cycles: args.cycles, fps: args.fps };
    let set = generate_locomotion(&config).context("generating locomotion")?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut order = Vec::new();
    for clip in set.clips() {
        let path = args.out.join(format!("{}.bvh", clip.name));
        bpmg_core::io::bvh::write_file(&path, set.skeleton(), clip)?;
        eprintln!("wrote {} ({} frames at {} fps)", path.display(), clip.frames(), clip.fps());
        order.push(format!("{:?}", clip.behaviour));
    }
    let manifest = format!(
        "# Written by `bpmg generate --seed {} --cycles {} --fps {}`.\n# Behaviour order: keys 1-{} in the viewer.\norder = [{}]\n",
        args.seed,
        args.cycles,
        args.fps,
        order.len(),
        order.join(", ")
    );
    let manifest_path = args.out.join(bpmg_core::io::MANIFEST_FILE);
    std::fs::write(&manifest_path, manifest)
        .with_context(|| format!("writing {}", manifest_path.display()))?;
    Ok(())
}
