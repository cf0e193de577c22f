//! `bpmg eval`: the paper's Table 1 (TBF, response, per-part response, connectivity per
//! threshold and method) and Table 2 (behaviour-to-behaviour LM and response), the comparison
//! on the requests both methods serve, the motion-quality table (per method and blend mode), and optionally the search
//! variants; as text, JSON, CSV and a chart.

mod measure;
mod plot;
mod report;
mod schema;
mod steering;

use std::path::PathBuf;

use anyhow::Context;
use bpmg_core::metrics::{EvalConfig, Method, SmoothnessConfig, choose_thresholds, evaluate_sweep};
use bpmg_core::runtime::CharacterConfig;
use bpmg_core::search::SearchConfig;
use bpmg_core::{BuildConfig, MotionSet, Segmentation};

/// Which methods `bpmg eval` compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodChoice {
    /// SMG and BPMG, BPMG in both graph variants (rows `smg`, `bpmg`, `bpmg_paper`), and
    /// motion matching (rows `mm`).
    Both,
    /// The standard motion graph only.
    Smg,
    /// BPMG only, both variants (`bpmg`: per-part + whole-body candidates; `bpmg_paper`:
    /// per-part only).
    Bpmg,
}

impl MethodChoice {
    fn methods(self) -> Vec<Method> {
        match self {
            MethodChoice::Both => Method::GRAPHS.to_vec(),
            MethodChoice::Smg => vec![Method::Smg],
            MethodChoice::Bpmg => vec![Method::Bpmg, Method::BpmgPaper],
        }
    }
}

/// Arguments of `bpmg eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// Data folder (BVH/glTF files, optional behaviours.toml). Default: assets/locomotion, or
    /// with `--steering` the steerable assets/turning.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Thresholds to sweep, in fractions of rest height (comma-separated). Default: at least
    /// 6 values chosen from the data, from the first transitions between behaviours to past
    /// where SMG connects every behaviour.
    #[arg(long, value_delimiter = ',')]
    pub thresholds: Vec<f32>,
    /// Methods to evaluate.
    #[arg(long, value_enum, default_value_t = MethodChoice::Both)]
    pub method: MethodChoice,
    /// Blend window W in frames (also the window of the frame distance).
    #[arg(long, default_value_t = 10)]
    pub window: usize,
    /// Compaction limits.
    #[command(flatten)]
    pub compaction: super::CompactionArgs,
    /// Coverage floor (the "covered" column of Table 1 and each method's covering threshold).
    #[command(flatten)]
    pub coverage: super::CoverageArgs,
    /// Time window Wt of the search, in frames.
    #[arg(long, default_value_t = 20)]
    pub time_window: u32,
    /// Slowest playback rate of a transition path.
    #[arg(long, default_value_t = 0.5)]
    pub min_rate: f32,
    /// Fastest playback rate of a transition path (above 1 is an experiment).
    #[arg(long, default_value_t = 1.0)]
    pub max_rate: f32,
    /// Longest transition searched, in frames.
    #[arg(long, default_value_t = 180)]
    pub horizon: u32,
    /// Frame rate the clips are resampled to (the paper uses 60).
    #[arg(long, default_value_t = 60.0)]
    pub fps: f32,
    /// Fewest frames between two jumps of a part on a transition path (1: no dwell, the
    /// paper's search; the blend window, 10, is the value to try).
    #[arg(long, default_value_t = 1)]
    pub dwell: u32,
    /// Time window of loop plans in the quality table, frames (0: a loop's parts leave and
    /// arrive together).
    #[arg(long, default_value_t = 0)]
    pub loop_window: u32,
    /// Half-life of the inertialization spring in seconds (quality table).
    #[arg(long, default_value_t = 0.1)]
    pub halflife: f32,
    /// Frames over which playback-rate changes ramp (quality table; 0: at once).
    #[arg(long, default_value_t = 8.0)]
    pub rate_ramp: f32,
    /// Measure smoothness on every N-th request frame (1: all).
    #[arg(long, default_value_t = 1)]
    pub smoothness_stride: usize,
    /// Skip the smoothness measurement.
    #[arg(long)]
    pub no_smoothness: bool,
    /// Also measure the search variants (max rate 1.5; Wt 10 and 40; W 5 and 20) at each
    /// method's Table 2 threshold and SMG's.
    #[arg(long)]
    pub variants: bool,
    /// Leave motion matching (the `mm` rows) out.
    #[arg(long)]
    pub no_mm: bool,
    /// Also measure the layering table (BPMG at its covering threshold, the tools' default):
    /// for each base
    /// behaviour and each layer behaviour (over the parts the manifest lets it drive, else the
    /// arms), the layered request's response and time, and the motion's quality while layered
    /// beside the base alone.
    #[arg(long)]
    pub layering: bool,
    /// Measure steering instead of the tables: a seeded stick scenario (a new heading every
    /// 1.5–4 s, changes uniform in ±180°, speeds over the gaits' range) per method (BPMG and
    /// SMG at their covering thresholds, MM), with heading error, turn time, speed error, warp
    /// share and motion quality, and a 4 m circle and figure eight followed at two gaits (the
    /// root's distance from the path); `--json` writes both, `--csv` the scenario rows.
    #[arg(long)]
    pub steering: bool,
    /// Seconds of the steering scenario.
    #[arg(long, default_value_t = 120.0)]
    pub steering_seconds: f32,
    /// Seed of the steering scenario.
    #[arg(long, default_value_t = 1)]
    pub steering_seed: u64,
    /// Write the results as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write Table 1 as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw response and TBF against threshold (.svg or .png); with `--steering`, the goal's
    /// heading against the facing over the stick scenario, one panel per method.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// The paper's behaviour order (C1 normal walk, C2 run, C3 long-step walk, C4 slow walk), used
/// when the data has those behaviours.
const PAPER_ORDER: [&str; 4] = ["walk", "run", "long_step_walk", "slow_walk"];

/// Runs `bpmg eval`.
pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let data = args.data.clone().unwrap_or_else(|| {
        if args.steering { super::default_steering_data_dir() } else { super::default_data_dir() }
    });
    let loaded = MotionSet::load_dir(&data).with_context(|| format!("reading {}", data.display()))?;
    for w in &loaded.warnings {
        eprintln!("warning: {}: {}", w.path.display(), w.message);
    }
    anyhow::ensure!(args.fps.is_finite() && args.fps > 0.0, "--fps must be a positive number");
    let mut set = loaded.set.resampled(args.fps);
    if PAPER_ORDER.iter().all(|b| set.behaviour_index(b).is_some()) {
        set.set_behaviour_order(&PAPER_ORDER.map(String::from));
    }
    let segmentation = Segmentation::paper(set.skeleton()).with_context(|| {
        format!("splitting the skeleton of {} into the paper's four parts", data.display())
    })?;
    let build = args.coverage.apply(args.compaction.apply(BuildConfig {
        window: args.window,
        fps: args.fps,
        ..BuildConfig::default()
    }));
    let config = EvalConfig {
        build,
        search: SearchConfig {
            time_window: args.time_window,
            min_rate: args.min_rate,
            max_rate: args.max_rate,
            horizon: args.horizon,
            min_dwell: args.dwell,
            ..SearchConfig::default()
        },
        methods: args.method.methods(),
    };
    config.build.validate().context("build configuration")?;
    config.search.validate().context("search configuration")?;
    if args.steering {
        return steering::run(args, &data, set, &segmentation, &config);
    }

    let started = std::time::Instant::now();
    let (thresholds, points) = if args.thresholds.is_empty() {
        let (t, p) =
            choose_thresholds(&set, &segmentation, &config.build, 6).context("choosing thresholds")?;
        (t, Some(p))
    } else {
        (args.thresholds.clone(), None)
    };
    eprintln!(
        "evaluating {} clips ({} frames at {} fps) at thresholds {:?}",
        set.clips().len(),
        set.total_frames(),
        args.fps,
        thresholds
    );
    let sweep = evaluate_sweep(&set, &segmentation, &config, &thresholds).context("evaluating")?;
    let mut out = report::Report::new(&data, &set, &config, points, sweep);
    if !args.no_smoothness {
        anyhow::ensure!(
            args.halflife.is_finite() && args.halflife > 0.0,
            "--halflife {} must be a positive number of seconds",
            args.halflife
        );
        anyhow::ensure!(
            args.rate_ramp.is_finite() && args.rate_ramp >= 0.0,
            "--rate-ramp {} must be a number of frames ≥ 0",
            args.rate_ramp
        );
        let character = CharacterConfig {
            search: config.search,
            halflife_s: args.halflife,
            rate_ramp_frames: args.rate_ramp,
            loop_time_window: Some(args.loop_window),
            ..CharacterConfig::default()
        };
        let smoothness =
            SmoothnessConfig { frame_stride: args.smoothness_stride.max(1), ..SmoothnessConfig::default() };
        let thresholds = out.table2_thresholds();
        let runs = measure::smoothness(&set, &segmentation, &config, &thresholds, &smoothness, &character)?;
        out.set_smoothness(smoothness, character, runs);
    }
    if args.method == MethodChoice::Both && !args.no_mm {
        anyhow::ensure!(
            args.halflife.is_finite() && args.halflife > 0.0,
            "--halflife {} must be a positive number of seconds",
            args.halflife
        );
        let config = bpmg_core::metrics::MatchingEvalConfig {
            horizon_frames: args.horizon,
            window_frames: args.window as u32,
            frame_stride: args.smoothness_stride.max(1),
            ..Default::default()
        };
        let character =
            bpmg_core::runtime::MatchingConfig { halflife_s: args.halflife, ..Default::default() };
        out.set_matching(measure::matching(&set, character, config)?);
    }
    if args.layering {
        // At the tools' default threshold: the lowest covering every behaviour.
        let bpmg = out.covering_thresholds().into_iter().find(|&(m, _)| m == Method::Bpmg);
        let Some((_, threshold)) = bpmg else {
            anyhow::bail!("--layering: no threshold of the sweep covers every behaviour for BPMG");
        };
        let character = CharacterConfig { search: config.search, ..CharacterConfig::default() };
        let rows = measure::layering(&set, &segmentation, &config, threshold, character)?;
        out.set_layering(threshold, rows);
    }
    if args.variants {
        let thresholds: Vec<f32> = out.table2_thresholds().iter().map(|&(_, t)| t).collect();
        out.set_variants(measure::variants(&set, &segmentation, &config, &thresholds)?);
    }
    eprintln!("done in {:.1} s", started.elapsed().as_secs_f64());
    print!("{}", out.text());
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&out.json())?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.csv {
        std::fs::write(path, out.csv()).with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        plot::write(path, &out.sweep, &config.methods)?;
    }
    Ok(())
}
