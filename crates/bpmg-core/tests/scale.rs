//! Builds that grow with what they keep: pruning and sharding give the full grid's graphs, byte
//! for byte, on generated data (with its turning clips, several speeds), the CMU clips and the
//! Bandai clips, at several thresholds.
#![allow(clippy::unwrap_used)]

use bpmg_core::generate::{GenerateConfig, generate_database};
use bpmg_core::graph::shard::{PartialScan, Shard};
use bpmg_core::graph::{Backend, BuildConfig, BuildError, BuildProgress, BuildStage, GraphBuilder, GraphSet};
use bpmg_core::{MotionSet, Segmentation};

fn bytes(g: &GraphSet) -> Vec<u8> {
    let mut out = Vec::new();
    g.save(&mut out).unwrap();
    out
}

/// The data sets: two generated copies (two speeds, with turns), and the shared CMU and Bandai
/// clips where present (required under `CI=true`).
fn sets() -> Vec<(String, MotionSet)> {
    let config = GenerateConfig { cycles: 2, turns: true, ..GenerateConfig::default() };
    let mut sets = vec![("generated".to_owned(), generate_database(&config, 4000).unwrap())];
    for (name, dir) in [("cmu", bpmg_testing::cmu_dir()), ("bandai", bpmg_testing::bandai_dir())] {
        if let Some(dir) = dir {
            sets.push((name.to_owned(), MotionSet::load_dir(&dir).unwrap().set.resampled(60.0)));
        }
    }
    sets
}

/// Pruned builds give the full grid's bytes (BPMG and SMG), and skip tiles at low thresholds.
#[test]
fn pruning_changes_no_byte() {
    for (name, set) in sets() {
        let seg = Segmentation::paper(set.skeleton()).unwrap();
        let mut skipped_somewhere = false;
        for threshold in [0.06, 0.12, 0.25] {
            let config = BuildConfig { threshold, ..BuildConfig::default() };
            let skipped = std::sync::atomic::AtomicUsize::new(0);
            let report = |p: BuildProgress| {
                assert!(p.skipped <= p.done && p.done <= p.total, "{p:?}");
                if p.stage == BuildStage::Distances {
                    skipped.fetch_max(p.skipped, std::sync::atomic::Ordering::Relaxed);
                }
            };
            let builder = GraphBuilder::new(&set, &seg).config(config);
            let (pb, ps) = builder.clone().progress(&report).build_with_smg().unwrap();
            let (fb, fs) = builder.clone().backend(Backend::FullGrid).build_with_smg().unwrap();
            assert!(bytes(&pb) == bytes(&fb), "{name} at {threshold}: BPMG");
            assert!(bytes(&ps) == bytes(&fs), "{name} at {threshold}: SMG");
            skipped_somewhere |= skipped.into_inner() > 0;
        }
        assert!(skipped_somewhere, "{name}: pruning skips some tile at the low thresholds");
    }
}

/// A threshold search (whose probes reuse what they learn of the tiles) finds the full grid's
/// threshold and graphs.
#[test]
fn a_threshold_search_reuses_tiles_and_finds_the_same_graphs() {
    let (_, set) = sets().remove(0);
    let seg = Segmentation::paper(set.skeleton()).unwrap();
    let range = bpmg_core::graph::ThresholdRange { min: 0.02, max: 0.4, step: 0.01 };
    let builder = GraphBuilder::new(&set, &seg).lowest_connecting(range);
    let pruned = builder.clone().build().unwrap();
    let full = builder.backend(Backend::FullGrid).build().unwrap();
    assert_eq!(pruned.config().threshold, full.config().threshold);
    assert!(bytes(&pruned) == bytes(&full));
}

/// Shards merged give the single build's bytes, for one and four shards, with and without SMG
/// and without the whole-body union; bad sets of shards are refused with what is wrong.
#[test]
fn shards_merge_into_the_same_bytes() {
    for (name, set) in sets().into_iter().take(2) {
        let seg = Segmentation::paper(set.skeleton()).unwrap();
        for config in [
            BuildConfig { threshold: 0.2, ..BuildConfig::default() },
            BuildConfig { threshold: 0.3, include_whole_body: false, ..BuildConfig::default() },
        ] {
            let builder = GraphBuilder::new(&set, &seg).config(config.clone());
            let (b, s) = builder.build_with_smg().unwrap();
            let alone = builder.build().unwrap();
            for count in [1, 4] {
                let scans = |smg: bool| -> Vec<PartialScan> {
                    (0..count)
                        .map(|k| builder.scan_shard(Shard::new(k, count).unwrap(), smg).unwrap())
                        .collect()
                };
                let with = scans(true);
                let (mb, ms) = builder.merge_shards_with_smg(&with).unwrap();
                assert!(bytes(&mb) == bytes(&b), "{name}, {config:?}, {count} shards: BPMG");
                assert!(bytes(&ms) == bytes(&s), "{name}, {config:?}, {count} shards: SMG");
                let mut reversed = scans(false);
                reversed.reverse();
                assert!(bytes(&builder.merge_shards(&reversed).unwrap()) == bytes(&alone), "{name}, {count}");
                // Through the file format.
                let reread: Vec<PartialScan> = with
                    .iter()
                    .map(|p| {
                        let mut out = Vec::new();
                        p.save(&mut out).unwrap();
                        PartialScan::load(&out).unwrap()
                    })
                    .collect();
                assert!(reread == with, "the partial files read back");
                if count > 1 {
                    let err = |shards: &[PartialScan]| match builder.merge_shards_with_smg(shards) {
                        Err(BuildError::Shards(why)) => why,
                        other => panic!("{other:?}"),
                    };
                    assert!(err(&with[1..]).contains("missing shard(s) 0/"), "{}", err(&with[1..]));
                    let twice = [with.clone(), vec![with[0].clone()]].concat();
                    assert!(err(&twice).contains("given twice"));
                    // Scans of the method without SMG, or of another threshold, are another build's.
                    assert!(err(&scans(false)).contains("other data, parameters or method"));
                    let other = builder.clone().threshold(config.threshold + 0.01);
                    let theirs: Vec<PartialScan> = (0..count)
                        .map(|k| other.scan_shard(Shard::new(k, count).unwrap(), true).unwrap())
                        .collect();
                    assert!(err(&theirs).contains("other data"));
                }
            }
        }
    }
}

/// The scale database: copies of the generated set, each at its own speed, named apart, and
/// just past the frames asked for; too many frames are refused.
#[test]
fn the_generated_database_has_copies_at_several_speeds() {
    use bpmg_core::generate::{GenerateError, MAX_DATABASE_FRAMES, generate_locomotion};
    let config = GenerateConfig { cycles: 2, turns: true, ..GenerateConfig::default() };
    let one = generate_locomotion(&config).unwrap();
    let db = generate_database(&config, 3 * one.total_frames()).unwrap();
    assert!(db.total_frames() >= 3 * one.total_frames());
    assert!(db.total_frames() < 5 * one.total_frames(), "at most one copy more than needed");
    assert_eq!(db.behaviours(), one.behaviours());
    let names: std::collections::HashSet<&str> = db.clips().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names.len(), db.clips().len(), "clip names are unique");
    for c in one.clips() {
        assert!(names.contains(c.name.as_str()), "copy 0 keeps the name {}", c.name);
    }
    // Ground speed of each copy's straight walk: the copies differ by up to ±15 %.
    let speed = |name: &str| {
        let c = db.clips().iter().find(|c| c.name == name).unwrap();
        let r = c.root_translations();
        (r[r.len() - 1] - r[0]).with_y(0.0).length() / (c.frames() - 1) as f32
    };
    let (s0, s1, s2) = (speed("walk"), speed("walk_1"), speed("walk_2"));
    for s in [s1, s2] {
        assert!((s / s0 - 1.0).abs() > 0.02 && (s / s0 - 1.0).abs() < 0.2, "{s0} {s1} {s2}");
    }
    assert!((s1 - s2).abs() > 0.02 * s0, "the copies have their own speeds: {s1} {s2}");
    assert!(matches!(
        generate_database(&config, MAX_DATABASE_FRAMES + 1),
        Err(GenerateError::DatabaseTooLarge { .. })
    ));
}
