//! `bpmg build`: build body part motion graphs (and/or the standard motion graph) from a data
//! folder, print the statistics table, and save the graph file. `bpmg info FILE.bpmg` prints a
//! saved file's statistics through [`print_graph_file_info`].

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::Context as _;
use bpmg_core::graph::shard::{PartialScan, Shard};
use bpmg_core::graph::{Backend, BuildConfig, BuildProgress, BuildStage, GraphBuilder, GraphSet};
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
    /// Scan the full grid of window distances: no tile is skipped by the lower bound that
    /// proves it holds no transition (the graphs are the same, byte for byte; for comparison).
    #[arg(long)]
    pub no_prune: bool,
    /// Scan only share K of N of the grid (`0/4` … `3/4`) and write it to `--output` as a
    /// partial file, for `bpmg merge` to join with the other shares into the graph file. Every
    /// share needs the same data and parameters.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<bpmg_core::graph::shard::Shard>,
    /// Output graph file. With `--method both`, the SMG graphs go to the same name with
    /// `.smg` before the extension (`graphs.bpmg` → `graphs.smg.bpmg`). With `--shard`, the
    /// partial file.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Arguments of `bpmg merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The build's data folder and parameters, as every shard was given them.
    #[command(flatten)]
    pub build: BuildArgs,
    /// The partial files of every shard (`bpmg build --shard K/N -o FILE`), in any order.
    #[arg(required = true, value_name = "PARTIAL")]
    pub partials: Vec<PathBuf>,
}

/// A progress bar on stderr fed by the builder's reports (hidden when stderr is not a terminal).
fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} ({elapsed}, {eta} left)")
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

/// The configuration, motion set and segmentation `args` ask for.
fn prepare(args: &BuildArgs) -> anyhow::Result<(BuildConfig, MotionSet, Segmentation)> {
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
    Ok((config, set, segmentation))
}

/// The builder of `method` on `set`.
fn builder<'a>(
    set: &'a MotionSet,
    segmentation: &'a Segmentation,
    config: &BuildConfig,
    method: Method,
    no_prune: bool,
) -> GraphBuilder<'a> {
    let builder = match method {
        Method::Smg => GraphBuilder::whole_body(set),
        Method::Bpmg | Method::Both => GraphBuilder::new(set, segmentation),
    };
    builder.config(config.clone()).backend(if no_prune { Backend::FullGrid } else { Backend::Tiled })
}

/// Runs `bpmg build`.
pub fn run(args: &BuildArgs) -> anyhow::Result<()> {
    let (config, set, segmentation) = prepare(args)?;
    if let Some(shard) = args.shard {
        return scan_shard(args, shard, &set, &segmentation, &config);
    }
    let started = Instant::now();
    let (bpmg, smg) = build_graphs(&set, &segmentation, &config, args.method, args.no_prune)?;
    eprintln!(
        "built in {:.2} s ({} clips, {} frames at {} fps)",
        started.elapsed().as_secs_f64(),
        set.clips().len(),
        set.total_frames(),
        config.fps
    );
    report_and_save(bpmg.as_ref(), smg.as_ref(), args.output.as_deref())
}

/// Scans one shard of the build `args` describes into its partial file.
fn scan_shard(
    args: &BuildArgs,
    shard: Shard,
    set: &MotionSet,
    segmentation: &Segmentation,
    config: &BuildConfig,
) -> anyhow::Result<()> {
    let out = args.output.as_ref().context("--shard needs --output, the partial file to write")?;
    let started = Instant::now();
    let (bar, report, skipped) = progress();
    let file = std::fs::File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let transitions = builder(set, segmentation, config, args.method, args.no_prune)
        .progress(&report)
        .scan_shard_into(shard, args.method == Method::Both, &mut w)
        .with_context(|| format!("scanning shard {shard} into {}", out.display()))?;
    std::io::Write::flush(&mut w).with_context(|| format!("writing {}", out.display()))?;
    bar.finish_and_clear();
    let size = std::fs::metadata(out).with_context(|| format!("reading {}", out.display()))?.len();
    println!(
        "shard {shard}: scanned in {:.2} s ({}), {} transitions; wrote {}: {}",
        started.elapsed().as_secs_f64(),
        skipped.summary(),
        transitions,
        out.display(),
        file_size(size)
    );
    Ok(())
}

/// Runs `bpmg merge`: joins the partial files of every shard into the graph file(s) the single
/// build writes.
pub fn run_merge(args: &MergeArgs) -> anyhow::Result<()> {
    if let Some(shard) = args.build.shard {
        anyhow::bail!("`bpmg merge` joins every shard; --shard {shard} belongs to `bpmg build`");
    }
    let (config, set, segmentation) = prepare(&args.build)?;
    let mut scans = Vec::with_capacity(args.partials.len());
    for path in &args.partials {
        scans.push(PartialScan::load_file(path).with_context(|| format!("reading {}", path.display()))?);
    }
    let started = Instant::now();
    let b = &args.build;
    let builder = builder(&set, &segmentation, &config, b.method, b.no_prune);
    let (bpmg, smg) = match b.method {
        Method::Both => {
            let (x, y) = builder.merge_shards_with_smg(&scans)?;
            (Some(x), Some(y))
        }
        Method::Bpmg => (Some(builder.merge_shards(&scans)?), None),
        Method::Smg => (None, Some(builder.merge_shards(&scans)?)),
    };
    eprintln!("merged {} shards in {:.2} s", scans.len(), started.elapsed().as_secs_f64());
    report_and_save(bpmg.as_ref(), smg.as_ref(), b.output.as_deref())
}

/// Prints each built graph set's statistics and coverage warnings, then saves them to `out`.
fn report_and_save(
    bpmg: Option<&GraphSet>,
    smg: Option<&GraphSet>,
    out: Option<&Path>,
) -> anyhow::Result<()> {
    for (name, graphs) in [("BPMG", bpmg), ("SMG", smg)] {
        if let Some(g) = graphs {
            println!("== {name} ==");
            print!("{}", g.stats_table());
            super::warn_coverage_gaps(name, g);
        }
    }
    if let Some(out) = out {
        save(out, bpmg, smg)?;
    }
    Ok(())
}

/// The tiles pruning skipped, of all, as the distance stage last reported them.
#[derive(Debug, Default)]
struct Skipped {
    skipped: AtomicUsize,
    total: AtomicUsize,
}

impl Skipped {
    fn summary(&self) -> String {
        let (s, t) = (self.skipped.load(Ordering::Relaxed), self.total.load(Ordering::Relaxed));
        format!("{s} of {t} tiles pruned, {:.1} %", 100.0 * s as f64 / t.max(1) as f64)
    }
}

/// A progress bar on stderr and the reporter that feeds it: the stage, units done of all, and
/// in the distance stage the share of tiles pruning skipped.
fn progress() -> (ProgressBar, impl Fn(BuildProgress) + Sync, std::sync::Arc<Skipped>) {
    let bar = progress_bar();
    let skipped = std::sync::Arc::new(Skipped::default());
    let stage = Mutex::new(None::<BuildStage>);
    let (b, k) = (bar.clone(), skipped.clone());
    let report = move |p: BuildProgress| {
        // The builder reports from worker threads; the bar is thread-safe, the stage label
        // needs the lock.
        if let Ok(mut s) = stage.lock()
            && *s != Some(p.stage)
        {
            *s = Some(p.stage);
            if p.stage != BuildStage::Distances {
                b.set_message(match p.stage {
                    BuildStage::Features => "features",
                    _ => "graphs",
                });
            }
        }
        if p.stage == BuildStage::Distances {
            k.skipped.fetch_max(p.skipped, Ordering::Relaxed);
            k.total.store(p.total, Ordering::Relaxed);
            b.set_message(format!(
                "distances, {:.0} % pruned",
                100.0 * p.skipped as f64 / p.done.max(1) as f64
            ));
        }
        b.set_length(p.total as u64);
        b.set_position(p.done as u64);
    };
    (bar, report, skipped)
}

/// The `(bpmg, smg)` graphs `method` asks for, with a progress bar while they build.
fn build_graphs(
    set: &MotionSet,
    segmentation: &Segmentation,
    config: &BuildConfig,
    method: Method,
    no_prune: bool,
) -> anyhow::Result<(Option<GraphSet>, Option<GraphSet>)> {
    let (bar, report, skipped) = progress();
    let builder = builder(set, segmentation, config, method, no_prune).progress(&report);
    let graphs = match method {
        Method::Both => {
            let (b, s) = builder.build_with_smg()?;
            (Some(b), Some(s))
        }
        Method::Bpmg => (Some(builder.build()?), None),
        Method::Smg => (None, Some(builder.build()?)),
    };
    bar.finish_and_clear();
    eprintln!("distances: {}", skipped.summary());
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
