//! Measures motion quality on a long seeded request sequence, for both methods and both blend
//! modes, beside the source clips (see `bpmg_core::metrics::quality`).
//!
//! ```text
//! cargo run --release -p bpmg-core --example quality -- [--data DIR] [--seconds S] [--seed N]
//!     [--dwell FRAMES] [--halflife S] [--ramp FRAMES] [--interval MIN MAX] [--loop-window W] [--no-foot-lock] [--no-seams] [--phase-lock LIMIT] [--min-rate R] [--window W] [--threshold T] [--json]
//! ```
//!
//! `--data` defaults to the CMU clips (`BPMG_MOCAP_DIR`/cmu). Each method is built at the lowest
//! threshold that connects every behaviour unless `--threshold` is given.

use std::path::PathBuf;
use std::sync::Arc;

use bpmg_core::graph::{GraphBuilder, ThresholdRange};
use bpmg_core::metrics::{QualityConfig, SequenceConfig, SourceQuality, measure_sequence};
use bpmg_core::runtime::{BlendMode, CharacterConfig};
use bpmg_core::{MotionSet, Segmentation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut data: Option<PathBuf> = None;
    let mut seq = SequenceConfig::default();
    let mut character = CharacterConfig::default();
    let mut threshold: Option<f32> = None;
    let mut json = false;
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--data" => data = Some(PathBuf::from(value()?)),
            "--seconds" => seq.seconds = value()?.parse()?,
            "--seed" => seq.seed = value()?.parse()?,
            "--dwell" => character.search.min_dwell = value()?.parse()?,
            "--halflife" => character.halflife_s = value()?.parse()?,
            "--ramp" => character.rate_ramp_frames = value()?.parse()?,
            "--loop-window" => character.loop_time_window = Some(value()?.parse()?),
            "--loop-window-search" => character.loop_time_window = None,
            "--no-foot-lock" => character.foot_lock = false,
            "--no-seams" => character.ground_seams = false,
            "--phase-lock" => character.phase_lock = value()?.parse()?,
            "--min-rate" => character.search.min_rate = value()?.parse()?,
            "--window" => character.search.time_window = value()?.parse()?,
            "--interval" => {
                seq.min_interval_s = value()?.parse()?;
                seq.max_interval_s = value()?.parse()?;
            }
            "--threshold" => threshold = Some(value()?.parse()?),
            "--json" => json = true,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let data = match data {
        Some(d) => d,
        None => bpmg_testing::cmu_dir().ok_or("no CMU clips; pass --data DIR")?,
    };
    let set = Arc::new(MotionSet::load_dir(&data)?.set.resampled(60.0));
    let qc = QualityConfig::default();
    let source = SourceQuality::of(&set, &qc);
    if !json {
        println!(
            "{:<34} acc p99 {:>6.1}–{:<6.1} p99.9 {:>6.1}–{:<6.1} jerk p99 {:>7.0}–{:<7.0} skate {:.3}",
            format!("source clips ({})", source.clips.len()),
            source.smallest(|q| q.acc_p99),
            source.largest(|q| q.acc_p99),
            source.smallest(|q| q.acc_p999),
            source.largest(|q| q.acc_p999),
            source.smallest(|q| q.jerk_p99),
            source.largest(|q| q.jerk_p99),
            source.mean_skate().unwrap_or(0.0)
        );
    }
    for (name, seg) in
        [("bpmg", Segmentation::paper(set.skeleton())?), ("smg", Segmentation::whole_body(set.skeleton()))]
    {
        let builder = GraphBuilder::new(&set, &seg);
        let graphs = match threshold {
            Some(threshold) => builder.threshold(threshold).build()?,
            None => builder.lowest_connecting(ThresholdRange::default()).build()?,
        };
        let graphs = Arc::new(graphs);
        for blend in [BlendMode::Crossfade, BlendMode::Inertialize] {
            let cfg = CharacterConfig { blend, ..character };
            let m = measure_sequence(Arc::clone(&graphs), Arc::clone(&set), cfg, &seq, &qc)?;
            let q = &m.quality;
            if json {
                println!(
                    "{}",
                    serde_json::json!({"method": name, "blend": blend.key(), "threshold": graphs.config().threshold,
                        "requests": m.requests, "failed": m.failed, "mean_response": m.mean_response,
                        "mean_time": m.mean_time, "quality": q})
                );
            } else {
                println!(
                    "{:<34} acc p99 {:>13.1} p99.9 {:>13.1} jerk p99 {:>15.0} skate {:.3}  pops {:>5}  T {:.1} resp {:.1} ({} req, {} failed)",
                    format!("{name} @{:.3} {}", graphs.config().threshold, blend.key()),
                    q.acc_p99,
                    q.acc_p999,
                    q.jerk_p99,
                    q.skate.unwrap_or(0.0),
                    q.pops,
                    m.mean_time,
                    m.mean_response,
                    m.requests,
                    m.failed
                );
            }
        }
    }
    Ok(())
}
