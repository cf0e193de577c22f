//! `bpmg eval --steering`: the stick scenario of `bpmg_core::metrics::steering` on BPMG, SMG
//! (each at the lowest threshold that covers every behaviour) and motion matching, as a table,
//! JSON, CSV and a plot of the goal's heading against the facing over time.

use std::io::Write as _;
use std::sync::Arc;

use anyhow::Context;
use bpmg_core::graph::ThresholdRange;
use bpmg_core::matching::{Database, DatabaseConfig};
use bpmg_core::metrics::steering::Steered;
use bpmg_core::metrics::{EvalConfig, PathRow, SteeringConfig, SteeringRow, measure_path, measure_steering};
use bpmg_core::runtime::{Character, CharacterConfig, MatchingCharacter, MatchingConfig, SteerPath};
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
    /// Metres per file unit of the paths: the data's, or a body of 1.75 m where it does not say.
    metres_per_unit: f32,
    /// Whether `metres_per_unit` was assumed.
    metres_assumed: bool,
    paths: &'a [PathRow],
}

/// The paths followed: a circle of 4 m radius and a figure eight of two 4 m loops.
const PATH_RADIUS_M: f32 = 4.0;

/// The gaits the paths are followed at: `walk` and `jog` when the data has them, else its
/// slowest gait and the one in the middle.
fn path_gaits(motion: &MotionSet) -> Vec<(String, f32)> {
    let gaits = bpmg_core::runtime::Gaits::measure(motion);
    let named: Vec<(String, f32)> =
        gaits.all().iter().map(|&(b, s)| (motion.behaviours()[b].clone(), s)).collect();
    let pick = |want: &str, fallback: usize| {
        named.iter().find(|g| g.0 == want).or_else(|| named.get(fallback)).cloned()
    };
    let mut out: Vec<(String, f32)> =
        [pick("walk", 0), pick("jog", named.len() / 2)].into_iter().flatten().collect();
    out.dedup_by(|a, b| a.0 == b.0);
    out
}

/// The behaviour a steered character starts in: the slowest gait's.
fn start_behaviour(motion: &MotionSet) -> anyhow::Result<String> {
    let gaits = bpmg_core::runtime::Gaits::measure(motion);
    let &(b, _) =
        gaits.all().first().context("the data has no behaviour that loops (every one is a one-shot)")?;
    Ok(motion.behaviours()[b].clone())
}

/// Each path at each gait, from a fresh copy of `proto`.
fn follow_paths<C: Steered + Clone>(
    method: &str,
    proto: &C,
    paths: &[(&str, SteerPath)],
    gaits: &[(String, f32)],
    radius: f32,
    fps: f32,
    unit: f32,
) -> Vec<PathRow> {
    let mut rows = Vec::new();
    for (path_name, path) in paths {
        for (_, speed) in gaits {
            let mut c = proto.clone();
            rows.push(measure_path(
                method,
                path_name,
                &mut c,
                path,
                (*speed, 0.5 * radius),
                fps,
                120.0,
                unit,
            ));
        }
    }
    rows
}

/// Runs `bpmg eval --steering` on `set`, read from `data`.
pub fn run(
    args: &super::EvalArgs,
    data: &std::path::Path,
    set: MotionSet,
    segmentation: &Segmentation,
    config: &EvalConfig,
) -> anyhow::Result<()> {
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
    let mut path_rows = Vec::new();
    let (unit, assumed) = motion.metres_per_unit_or_assumed();
    let radius = PATH_RADIUS_M / unit;
    let paths = [
        ("circle:4", SteerPath::circle(glam::Vec2::ZERO, radius, 96).map_err(anyhow::Error::msg)?),
        ("eight:4", SteerPath::figure_eight(glam::Vec2::ZERO, radius, 96).map_err(anyhow::Error::msg)?),
    ];
    let gaits = path_gaits(&motion);
    // Each path run starts from a fresh copy of the character the stick scenario starts from.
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
        let proto = c.clone();
        let row = measure_steering(name, &mut c, &motion, fps, &scenario);
        path_rows.extend(follow_paths(name, &proto, &paths, &gaits, radius, fps, unit));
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
        let proto = c.clone();
        rows.push(measure_steering("mm", &mut c, &motion, fps, &scenario));
        path_rows.extend(follow_paths("mm", &proto, &paths, &gaits, radius, fps, unit));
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
    let units = if assumed {
        format!(
            "the data does not say its unit: a body of {} m, 1 m = {:.2} file units",
            bpmg_core::motion::ASSUMED_BODY_HEIGHT_M,
            1.0 / unit
        )
    } else {
        format!(
            "1 m = {:.2} file units, a body of {:.2} m",
            1.0 / unit,
            unit * motion.skeleton().rest_height()
        )
    };
    println!("paths ({units}); distance of the root from the path, metres, after 2 s");
    println!("{:<6} {:<9} {:>8} {:>8} {:>8} {:>8}", "method", "path", "speed", "mean", "max", "covered");
    for r in &path_rows {
        println!(
            "{:<6} {:<9} {:>8.2} {:>8.2} {:>8.2} {:>7.0}%",
            r.method,
            r.path,
            r.speed * unit,
            r.mean_distance,
            r.max_distance,
            100.0 * r.covered
        );
    }
    if let Some(path) = &args.json {
        let doc = Document {
            data: data.display().to_string(),
            fps,
            scenario,
            source_acc_p99_max: acc,
            source_jerk_p99_max: jerk,
            source_skate_mean: source.mean_skate(),
            rows: &rows,
            metres_per_unit: unit,
            metres_assumed: assumed,
            paths: &path_rows,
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
    if let Some(path) = &args.plot {
        super::plot::steering(path, &rows)?;
    }
    Ok(())
}
