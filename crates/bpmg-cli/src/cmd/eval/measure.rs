//! The measurements `bpmg eval` makes beyond the sweep: smoothness and quality on the runtime
//! character, and the search and build variants. They return data; [`super::report`] formats it.

use std::sync::Arc;

use anyhow::Context;
use bpmg_core::metrics::{EvalConfig, Method, SmoothnessConfig, evaluate_sweep, measure_smoothness};
use bpmg_core::runtime::{BlendMode, CharacterConfig};
use bpmg_core::search::SearchConfig;
use bpmg_core::{BuildConfig, MotionSet, Segmentation};

use super::report::{MatchingRun, SmoothnessRun, Variant};

/// Plays every request at each method's threshold (`thresholds`, Table 2's) on the runtime
/// character, once per blend mode, with `character`'s settings (its search is `eval`'s).
pub fn smoothness(
    set: &MotionSet,
    segmentation: &Segmentation,
    eval: &EvalConfig,
    thresholds: &[(Method, f32)],
    config: &SmoothnessConfig,
    character: &CharacterConfig,
) -> anyhow::Result<Vec<SmoothnessRun>> {
    let motion = Arc::new(set.clone());
    let mut runs = Vec::new();
    for &(m, t) in thresholds {
        let build = BuildConfig { threshold: t, ..eval.build.clone() };
        // Motion matching has no graphs: its quality is measured on its own.
        let Some(builder) = m.builder(set, segmentation, &build) else { continue };
        let graphs = Arc::new(builder.build()?);
        for blend in [BlendMode::Crossfade, BlendMode::Inertialize] {
            let character = CharacterConfig { blend, ..*character };
            let s = measure_smoothness(Arc::clone(&graphs), Arc::clone(&motion), character, config)
                .with_context(|| format!("measuring the smoothness of {} ({})", m.key(), blend.key()))?;
            runs.push((m, blend, t, s));
        }
    }
    Ok(runs)
}

/// The layering table on BPMG graphs at `threshold` (see [`bpmg_core::metrics::measure_layering`]).
pub fn layering(
    set: &MotionSet,
    segmentation: &Segmentation,
    eval: &EvalConfig,
    threshold: f32,
    character: CharacterConfig,
) -> anyhow::Result<Vec<bpmg_core::metrics::LayeringRow>> {
    use bpmg_core::metrics::{LayeringConfig, QualityConfig, measure_layering};
    let build = BuildConfig { threshold, ..eval.build.clone() };
    let graphs = bpmg_core::GraphBuilder::new(set, segmentation).config(build).build()?;
    let rows = measure_layering(
        Arc::new(graphs),
        Arc::new(set.clone()),
        character,
        &LayeringConfig::default(),
        &QualityConfig::default(),
    )
    .context("measuring the layering table")?;
    Ok(rows)
}

/// The search variants DESIGN.md names, at each of `thresholds` (deduplicated).
pub fn variants(
    set: &MotionSet,
    segmentation: &Segmentation,
    base: &EvalConfig,
    thresholds: &[f32],
) -> anyhow::Result<Vec<Variant>> {
    let mut thresholds = thresholds.to_vec();
    thresholds.sort_by(f32::total_cmp);
    thresholds.dedup();
    let search = |s: SearchConfig| EvalConfig { search: s, ..base.clone() };
    let window =
        |w: usize| EvalConfig { build: BuildConfig { window: w, ..base.build.clone() }, ..base.clone() };
    let list: Vec<(String, EvalConfig)> = vec![
        ("base".into(), base.clone()),
        ("max_rate 1.5".into(), search(SearchConfig { max_rate: 1.5, ..base.search })),
        ("Wt 10".into(), search(SearchConfig { time_window: 10, ..base.search })),
        ("Wt 40".into(), search(SearchConfig { time_window: 40, ..base.search })),
        ("W 5".into(), window(5)),
        ("W 20".into(), window(20)),
    ];
    let mut out = Vec::with_capacity(list.len());
    for (name, config) in list {
        eprintln!("variant {name}");
        let rows = evaluate_sweep(set, segmentation, &config, &thresholds)
            .with_context(|| format!("variant {name}"))?;
        out.push(Variant { name, config, rows });
    }
    Ok(out)
}

/// Builds motion matching's feature database on `set` and plays every request on its
/// character (see [`bpmg_core::metrics::evaluate_matching`]).
pub fn matching(
    set: &MotionSet,
    character: bpmg_core::runtime::MatchingConfig,
    config: bpmg_core::metrics::MatchingEvalConfig,
) -> anyhow::Result<MatchingRun> {
    use bpmg_core::matching::{Database, DatabaseConfig};
    let database = DatabaseConfig::default();
    let started = std::time::Instant::now();
    let db = Database::build(set, &database).context("building the motion-matching database")?;
    let build_s = started.elapsed().as_secs_f64();
    let (rows, memory_bytes) = (db.rows(), db.memory_bytes());
    let quality = bpmg_core::metrics::QualityConfig::default();
    let eval = bpmg_core::metrics::evaluate_matching(
        Arc::new(db),
        Arc::new(set.clone()),
        character,
        &config,
        &quality,
    )
    .context("evaluating motion matching")?;
    Ok(MatchingRun { database, character, config, rows, memory_bytes, build_s, eval })
}
