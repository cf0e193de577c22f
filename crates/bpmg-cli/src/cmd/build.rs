//! `bpmg build`: build body part motion graphs (and/or the standard motion graph) from a data
//! folder, print the statistics table, and save the graph file. `bpmg info FILE.bpmg` prints a
//! saved file's statistics through [`print_graph_file_info`].

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Context as _;
use bpmg_core::graph::{BuildConfig, BuildProgress, BuildStage, GraphBuilder, GraphSet};
use bpmg_core::{MotionSet, Segmentation};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Which graphs to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Body part motion graphs (four parts).
    Bpmg,
    /// The standard (whole-body) motion graph.
    Smg,
    /// Both, sharing the whole-body scan.
    Both,
}

/// Arguments of `bpmg build`.
#[derive(Debug, clap::Args)]
pub struct BuildArgs {
    /// Data folder of BVH/glTF clips (optionally with behaviours.toml). Default: the embedded
    /// assets/locomotion.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Candidate threshold on the window distance, as a fraction of rest height.
    #[arg(long, default_value_t = BuildConfig::default().threshold)]
    pub threshold: f32,
    /// Blend window W in frames (at 60 fps).
    #[arg(long, default_value_t = BuildConfig::default().window)]
    pub window: usize,
    /// Which graphs to build.
    #[arg(long, value_enum, default_value_t = Method::Both)]
    pub method: Method,
    /// Leave out the whole-body candidates from the part graphs (the paper's pure per-part
    /// graphs).
    #[arg(long)]
    pub no_whole_body: bool,
    /// Compaction limits.
    #[command(flatten)]
    pub compaction: super::CompactionArgs,
    /// Coverage floor.
    #[command(flatten)]
    pub coverage: super::CoverageArgs,
    /// Output graph file. With `--method both`, the SMG graphs go to the same name with
    /// `.smg` before the extension (`graphs.bpmg` → `graphs.smg.bpmg`).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// A progress bar on stderr fed by the builder's reports (hidden when stderr is not a terminal).
fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} ({elapsed})")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar
}

/// The path of the SMG file next to `path`.
fn smg_path(path: &Path) -> PathBuf {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("graphs");
    let ext = path.extension().and_then(|s| s.to_str()).unwrap_or("bpmg");
    path.with_file_name(format!("{stem}.smg.{ext}"))
}

/// Runs `bpmg build`.
pub fn run(args: &BuildArgs) -> anyhow::Result<()> {
    let config = args.coverage.apply(args.compaction.apply(BuildConfig {
        threshold: args.threshold,
        window: args.window,
        include_whole_body: !args.no_whole_body,
        ..BuildConfig::default()
    }));
    config.validate().context("invalid build parameters")?;
    let data = args.data.clone().unwrap_or_else(super::default_data_dir);
    let loaded =
        MotionSet::load_dir(&data).with_context(|| format!("loading clips from {}", data.display()))?;
    for w in &loaded.warnings {
        eprintln!("warning: {}: {}", w.path.display(), w.message);
    }
    let set = loaded.set.resampled(config.fps);
    let segmentation = Segmentation::paper(set.skeleton())
        .with_context(|| format!("splitting the skeleton of {} into body parts", data.display()))?;

    let started = Instant::now();
    let (bpmg, smg) = build_graphs(&set, &segmentation, &config, args.method)?;
    eprintln!(
        "built in {:.2} s ({} clips, {} frames at {} fps)",
        started.elapsed().as_secs_f64(),
        set.clips().len(),
        set.total_frames(),
        config.fps
    );
    for (name, graphs) in [("BPMG", &bpmg), ("SMG", &smg)] {
        if let Some(g) = graphs {
            println!("== {name} ==");
            print!("{}", g.stats_table());
            super::warn_coverage_gaps(name, g);
        }
    }
    if let Some(out) = &args.output {
        save(out, bpmg.as_ref(), smg.as_ref())?;
    }
    Ok(())
}

/// The `(bpmg, smg)` graphs `method` asks for, with a progress bar while they build.
fn build_graphs(
    set: &MotionSet,
    segmentation: &Segmentation,
    config: &BuildConfig,
    method: Method,
) -> anyhow::Result<(Option<GraphSet>, Option<GraphSet>)> {
    let bar = progress_bar();
    let stage = Mutex::new(None::<BuildStage>);
    let report = |p: BuildProgress| {
        // The builder reports from worker threads; the bar is thread-safe, the stage label
        // needs the lock.
        if let Ok(mut s) = stage.lock()
            && *s != Some(p.stage)
        {
            *s = Some(p.stage);
            bar.set_message(match p.stage {
                BuildStage::Features => "features",
                BuildStage::Distances => "distances",
                BuildStage::Graphs => "graphs",
            });
            bar.set_length(p.total as u64);
        }
        bar.set_position(p.done as u64);
    };
    let graphs = match method {
        Method::Both => {
            let builder = GraphBuilder::new(set, segmentation);
            let (b, s) = builder.config(config.clone()).progress(&report).build_with_smg()?;
            (Some(b), Some(s))
        }
        Method::Bpmg => {
            let builder = GraphBuilder::new(set, segmentation);
            (Some(builder.config(config.clone()).progress(&report).build()?), None)
        }
        Method::Smg => {
            let builder = GraphBuilder::whole_body(set);
            (None, Some(builder.config(config.clone()).progress(&report).build()?))
        }
    };
    bar.finish_and_clear();
    Ok(graphs)
}

/// Saves the built graphs to `out` (SMG next to it when both were built) and says how large
/// each file is.
fn save(out: &Path, bpmg: Option<&GraphSet>, smg: Option<&GraphSet>) -> anyhow::Result<()> {
    let mut written = Vec::new();
    match (bpmg, smg) {
        (Some(b), Some(s)) => {
            let smg_out = smg_path(out);
            b.save_file(out).with_context(|| format!("writing {}", out.display()))?;
            s.save_file(&smg_out).with_context(|| format!("writing {}", smg_out.display()))?;
            written.extend([out.to_path_buf(), smg_out]);
        }
        (Some(g), None) | (None, Some(g)) => {
            g.save_file(out).with_context(|| format!("writing {}", out.display()))?;
            written.push(out.to_path_buf());
        }
        (None, None) => {}
    }
    for path in written {
        let size = std::fs::metadata(&path).with_context(|| format!("reading {}", path.display()))?.len();
        println!("wrote {}: {}", path.display(), file_size(size));
    }
    Ok(())
}

/// A byte count for people: bytes and MB (10^6 bytes).
fn file_size(bytes: u64) -> String {
    format!("{bytes} bytes ({:.2} MB)", bytes as f64 / 1e6)
}

/// `bpmg info FILE.bpmg`: the header and statistics of a saved graph file.
pub fn print_graph_file_info(path: &Path) -> anyhow::Result<()> {
    let started = Instant::now();
    let graphs =
        GraphSet::load_file(path).with_context(|| format!("reading graph file {}", path.display()))?;
    let load_s = started.elapsed().as_secs_f64();
    let size = std::fs::metadata(path).with_context(|| format!("reading {}", path.display()))?.len();
    println!(
        "{}: {} graph(s), skeleton {:#018x}, {}, loaded in {:.3} s",
        path.display(),
        graphs.parts().len(),
        graphs.skeleton_hash(),
        file_size(size),
        load_s
    );
    let parts: Vec<&str> = graphs.parts().iter().map(|g| g.part.as_str()).collect();
    println!("parts: {}", parts.join(", "));
    print!("{}", graphs.stats_table());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smg_file_name_sits_next_to_the_output() {
        assert_eq!(smg_path(Path::new("out/g.bpmg")), PathBuf::from("out/g.smg.bpmg"));
        assert_eq!(smg_path(Path::new("g")), PathBuf::from("g.smg.bpmg"));
    }
}
