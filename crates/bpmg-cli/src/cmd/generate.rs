//! `bpmg generate`: the procedural locomotion data set.

use std::path::PathBuf;

use anyhow::Context;
use bpmg_core::generate::{GenerateConfig, generate_database, generate_locomotion};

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
    /// Only the four straight clips (the paper's data; `assets/locomotion`), without each
    /// gait's veering (±40°) and right-angle (±90°) turning clips. The turning clips make the
    /// data steerable but its graphs dense: `bpmg eval`'s Table 1 on them takes minutes per
    /// threshold where the straight set takes seconds (`eval --steering` runs in seconds).
    #[arg(long)]
    pub straight: bool,
    /// A database of at least this many frames for scale work: copies of the set, each from
    /// its own seed (`--seed` + copy) at its own speed (every gait scaled by 0.85–1.15), the
    /// clips named `{clip}_{copy}` (`bpmg_core::generate::generate_database`).
    #[arg(long)]
    pub frames: Option<usize>,
}

/// Runs `bpmg generate`.
pub fn run(args: &GenerateArgs) -> anyhow::Result<()> {
    let config =
        GenerateConfig { seed: args.seed, cycles: args.cycles, fps: args.fps, turns: !args.straight };
    let set = match args.frames {
        Some(frames) => generate_database(&config, frames).context("generating the database")?,
        None => generate_locomotion(&config).context("generating locomotion")?,
    };
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut clips = Vec::new();
    for clip in set.clips() {
        let file = format!("{}.bvh", clip.name);
        let path = args.out.join(&file);
        bpmg_core::io::bvh::write_file(&path, set.skeleton(), clip)?;
        if args.frames.is_none() {
            eprintln!("wrote {} ({} frames at {} fps)", path.display(), clip.frames(), clip.fps());
        }
        if clip.name != clip.behaviour {
            clips.push(format!("{file:?} = {:?}", clip.behaviour));
        }
    }
    let order: Vec<String> = set.behaviours().iter().map(|b| format!("{b:?}")).collect();
    let mut manifest = format!(
        "# Written by `bpmg generate --seed {} --cycles {} --fps {}{}{}`.\n# Behaviour order: keys 1-{} in the viewer.\norder = [{}]\n# The skeleton's unit (CMU's ASF unit, 1/0.45 inch).\nmetres_per_unit = {}\n",
        args.seed,
        args.cycles,
        args.fps,
        if args.straight { " --straight" } else { "" },
        args.frames.map(|n| format!(" --frames {n}")).unwrap_or_default(),
        order.len(),
        order.join(", "),
        bpmg_core::generate::METRES_PER_UNIT
    );
    if !clips.is_empty() {
        manifest.push_str("# The turning clips belong to their gait.\n[clips]\n");
        for line in clips {
            manifest.push_str(&line);
            manifest.push('\n');
        }
    }
    let manifest_path = args.out.join(bpmg_core::io::MANIFEST_FILE);
    std::fs::write(&manifest_path, manifest)
        .with_context(|| format!("writing {}", manifest_path.display()))?;
    if args.frames.is_some() {
        eprintln!(
            "wrote {} clips ({} frames at {} fps) into {}",
            set.clips().len(),
            set.total_frames(),
            config.fps,
            args.out.display()
        );
    }
    Ok(())
}
