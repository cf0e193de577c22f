//! `bpmg eval --steering`: the stick scenario of `bpmg_core::metrics::steering` on BPMG, SMG
//! (each at the lowest threshold that covers every behaviour) and motion matching, as a table,
//! JSON and CSV.

use std::io::Write as _;
use std::sync::Arc;

use anyhow::Context;
use bpmg_core::graph::ThresholdRange;
use bpmg_core::matching::{Database, DatabaseConfig};
use bpmg_core::metrics::{EvalConfig, SteeringConfig, SteeringRow, measure_steering};
use bpmg_core::runtime::{Character, CharacterConfig, MatchingCharacter, MatchingConfig};
use bpmg_core::{GraphBuilder, MotionSet, Segmentation};

/// What `--json` writes.
#[derive(serde::Serialize)]
struct Document<'a> {
    data: String,
    fps: f32,
    scenario: SteeringConfig,
    /// The sources' quality: the largest acceleration p99 and jerk p99 of any clip, the mean
    /// skate.
    source_acc_p99_max: f32,
    source_jerk_p99_max: f32,
    source_skate_mean: Option<f32>,
    rows: &'a [SteeringRow],
}

/// The behaviour a steered character starts in: the slowest gait's.
fn start_behaviour(motion: &MotionSet) -> anyhow::Result<String> {
    let gaits = bpmg_core::runtime::Gaits::measure(motion);
    let &(b, _) =
        gaits.all().first().context("the data has no behaviour that loops (every one is a one-shot)")?;
    Ok(motion.behaviours()[b].clone())
}

pub fn run(
    args: &super::EvalArgs,
    set: MotionSet,
    segmentation: &Segmentation,
    config: &EvalConfig,
) -> anyhow::Result<()> {
    let data = args.data.clone().unwrap_or_else(super::super::default_data_dir);
    anyhow::ensure!(
        args.steering_seconds.is_finite() && args.steering_seconds >= 1.0,
        "--steering-seconds must be at least 1"
    );
    let scenario = SteeringConfig {
        seconds: args.steering_seconds,
        seed: args.steering_seed,
        ..SteeringConfig::default()
    };
    let motion = Arc::new(set);
    let start = start_behaviour(&motion)?;
    let fps = args.fps;
    let character = CharacterConfig { search: config.search, ..CharacterConfig::default() };
    let mut rows = Vec::new();
    for (name, parts) in
        [("bpmg", segmentation.clone()), ("smg", Segmentation::whole_body(motion.skeleton()))]
    {
        let started = std::time::Instant::now();
        let range = ThresholdRange::for_data(&motion, &parts, &config.build);
        let graphs = GraphBuilder::new(&motion, &parts)
            .config(config.build.clone())
            .lowest_connecting(range)
            .build()
            .with_context(|| format!("building the {name} graphs"))?;
        let threshold = graphs.config().threshold;
        let mut c = Character::new(Arc::new(graphs), Arc::clone(&motion), character, &start)
            .with_context(|| format!("a {name} character"))?;
        let ready = started.elapsed();
        let row = measure_steering(name, &mut c, &motion, fps, &scenario);
        eprintln!(
            "{name}: threshold {threshold:.3}, built in {:.1} s, {} s steered in {:.1} s",
            ready.as_secs_f64(),
            scenario.seconds,
            (started.elapsed() - ready).as_secs_f64()
        );
        rows.push(row);
    }
    if !args.no_mm {
        let started = std::time::Instant::now();
        let db =
            Database::build(&motion, &DatabaseConfig::default()).context("the motion-matching database")?;
        let mut c =
            MatchingCharacter::new(Arc::new(db), Arc::clone(&motion), MatchingConfig::default(), &start)
                .context("a motion-matching character")?;
        rows.push(measure_steering("mm", &mut c, &motion, fps, &scenario));
        eprintln!("mm: {} s steered in {:.1} s", scenario.seconds, started.elapsed().as_secs_f64());
    }
    let source = bpmg_core::metrics::quality::SourceQuality::of(&motion, &Default::default());
    let (acc, jerk) = (source.largest(|q| q.acc_p99), source.largest(|q| q.jerk_p99));
    println!(
        "steering: {} s, a new heading every {}–{} s (seed {}), at {} fps; headings in degrees, turn times in seconds",
        scenario.seconds, scenario.min_interval_s, scenario.max_interval_s, scenario.seed, fps
    );
    println!(
        "{:<6} {:>9} {:>9} {:>7} {:>9} {:>9} {:>8} {:>6} {:>9} {:>9} {:>7} {:>5}",
        "method",
        "err mean",
        "err p95",
        "turns",
        "turn med",
        "turn p90",
        "speed",
        "warp",
        "acc p99",
        "jerk p99",
        "skate",
        "pops"
    );
    let opt = |x: Option<f32>| x.map_or("-".to_owned(), |v| format!("{v:.2}"));
    for r in &rows {
        println!(
            "{:<6} {:>9.1} {:>9.1} {:>7} {:>9} {:>9} {:>7.0}% {:>5.0}% {:>9.1} {:>9.0} {:>7} {:>5}",
            r.method,
            r.heading_error_mean_deg,
            r.heading_error_p95_deg,
            format!("{}/{}", r.turns_done, r.turns),
            opt(r.turn_time_median_s),
            opt(r.turn_time_p90_s),
            100.0 * r.speed_error,
            100.0 * r.warp_share,
            r.quality.acc_p99,
            r.quality.jerk_p99,
            opt(r.quality.skate),
            r.quality.pops
        );
    }
    println!(
        "{:<6} {:>9} {:>9} {:>7} {:>9} {:>9} {:>8} {:>6} {:>9.1} {:>9.0} {:>7} {:>5}",
        "source",
        "",
        "",
        "",
        "",
        "",
        "",
        "",
        acc,
        jerk,
        opt(source.mean_skate()),
        ""
    );
    if let Some(path) = &args.json {
        let doc = Document {
            data: data.display().to_string(),
            fps,
            scenario,
            source_acc_p99_max: acc,
            source_jerk_p99_max: jerk,
            source_skate_mean: source.mean_skate(),
            rows: &rows,
        };
        let text = serde_json::to_string_pretty(&doc).context("writing JSON")?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.csv {
        let mut out = Vec::new();
        writeln!(
            out,
            "method,heading_error_mean_deg,heading_error_p95_deg,turns,turns_done,turn_time_median_s,turn_time_p90_s,speed_error,warp_share,acc_p99,jerk_p99,skate,pops"
        )?;
        let o = |x: Option<f32>| x.map_or(String::new(), |v| v.to_string());
        for r in &rows {
            writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                r.method,
                r.heading_error_mean_deg,
                r.heading_error_p95_deg,
                r.turns,
                r.turns_done,
                o(r.turn_time_median_s),
                o(r.turn_time_p90_s),
                r.speed_error,
                r.warp_share,
                r.quality.acc_p99,
                r.quality.jerk_p99,
                o(r.quality.skate),
                r.quality.pops
            )?;
        }
        std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
