//! Builds BPMG (four parts) and SMG together on the CMU clips, or on a large data set made of
//! many perturbed copies of them, and prints the time and statistics. Used to measure the scale
//! target (`/usr/bin/time -v cargo run --release --example scale_build -- --frames 100000`).
//!
//! Arguments: `--frames N` (total frames, default: the CMU clips once), `--generated` (the
//! generated database of `bpmg generate --frames N`, turning clips and several speeds, instead
//! of copies of the CMU clips), `--threshold T`,
//! `--threads N` (rayon pool size), `--sweep` (connectivity over thresholds 0.02..0.40),
//! `--no-prune` (scan the full grid), `--compare` (also build the full grid and check that the
//! graphs are the same, byte for byte), `--reference` (also time the reference path).

use std::time::Instant;

use bpmg_core::generate::{GenerateConfig, generate_database};
use bpmg_core::graph::{Backend, BuildConfig, BuildProgress, GraphBuilder};
use bpmg_core::{Clip, MotionSet, Segmentation};
use glam::Quat;

fn arg<T: std::str::FromStr>(args: &[String], name: &str) -> Option<T> {
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|v| v.parse().ok())
}

/// Copies of the clips, each time-warped (resampled to another rate, then labelled back to
/// 60 fps) and with a small constant rotation offset on every joint, so that no two copies are
/// identical.
fn enlarge(set: &MotionSet, frames: usize) -> MotionSet {
    let skeleton = set.skeleton();
    let mut clips = Vec::new();
    let mut total = 0;
    let mut k = 0u32;
    while total < frames {
        for c in set.clips() {
            if total >= frames {
                break;
            }
            // A deterministic spread of speeds in [0.85, 1.15] and offsets of up to ~3°.
            let phase = (k as f32 * 0.618_034).fract();
            let warped = c.resampled(skeleton, 60.0 * (0.85 + 0.3 * phase));
            let offset = Quat::from_rotation_z(0.05 * (phase - 0.5));
            let rotations: Vec<Quat> = warped.all_rotations().iter().map(|q| offset * *q).collect();
            let clip = Clip::new(
                format!("{}#{k}", c.name),
                c.behaviour.clone(),
                60.0,
                warped.joint_count(),
                warped.root_translations().to_vec(),
                rotations,
                warped.translation_tracks().to_vec(),
            )
            .expect("a perturbed copy of a valid clip is valid");
            total += clip.frames();
            clips.push(clip);
            k += 1;
        }
    }
    MotionSet::new(skeleton.clone(), clips).expect("same skeleton")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let set = if args.iter().any(|a| a == "--generated") {
        let config = GenerateConfig { turns: true, ..GenerateConfig::default() };
        generate_database(&config, arg(&args, "--frames").unwrap_or(0)).expect("generated database")
    } else {
        let Some(dir) = bpmg_testing::cmu_dir() else { return };
        let set = MotionSet::load_dir(&dir).expect("CMU clips load").set.resampled(60.0);
        match arg::<usize>(&args, "--frames") {
            Some(n) => enlarge(&set, n),
            None => set,
        }
    };
    if let Some(n) = arg::<usize>(&args, "--threads") {
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global().expect("first pool");
    }
    let segmentation = Segmentation::paper(set.skeleton()).expect("CMU names");
    let config =
        BuildConfig { threshold: arg(&args, "--threshold").unwrap_or(0.1), ..BuildConfig::default() };
    println!(
        "{} clips, {} frames, {} threads",
        set.clips().len(),
        set.total_frames(),
        rayon::current_num_threads()
    );
    if args.iter().any(|a| a == "--sweep") {
        println!("threshold  bpmg  smg  bpmg-pure");
        for k in 1..=20 {
            let threshold = 0.02 * k as f32;
            let c = BuildConfig { threshold, ..config.clone() };
            let builder = GraphBuilder::new(&set, &segmentation).config(c.clone());
            let (b, s) = builder.build_with_smg().expect("build");
            let pure = BuildConfig { include_whole_body: false, ..c };
            let p = builder.config(pure).build().expect("build");
            println!(
                "{threshold:9.2}  {:4}  {:3}  {:9}",
                b.connected_behaviours().len(),
                s.connected_behaviours().len(),
                p.connected_behaviours().len()
            );
        }
        return;
    }
    let t = Instant::now();
    // Prints when each stage starts, so a slow stage shows in the output.
    let last = std::sync::Mutex::new(None);
    let (skipped, tiles) = (std::sync::atomic::AtomicUsize::new(0), std::sync::atomic::AtomicUsize::new(0));
    let stages = |p: BuildProgress| {
        if p.stage == bpmg_core::graph::BuildStage::Distances {
            skipped.fetch_max(p.skipped, std::sync::atomic::Ordering::Relaxed);
            tiles.store(p.total, std::sync::atomic::Ordering::Relaxed);
        }
        let mut last = last.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if *last != Some(p.stage) {
            println!("  {:?} from {:.3} s", p.stage, t.elapsed().as_secs_f64());
            *last = Some(p.stage);
        }
    };
    let backend = if args.iter().any(|a| a == "--no-prune") { Backend::FullGrid } else { Backend::Tiled };
    let builder = GraphBuilder::new(&set, &segmentation).config(config).backend(backend);
    let (bpmg, smg) = builder.clone().progress(&stages).build_with_smg().expect("build");
    println!(
        "tiled build (BPMG + SMG, {}): {:.3} s; tiles skipped: {} of {}",
        if backend == Backend::Tiled { "pruned" } else { "full grid" },
        t.elapsed().as_secs_f64(),
        skipped.load(std::sync::atomic::Ordering::Relaxed),
        tiles.load(std::sync::atomic::Ordering::Relaxed),
    );
    if args.iter().any(|a| a == "--compare") {
        let t = Instant::now();
        let (fb, fs) = builder.clone().backend(Backend::FullGrid).build_with_smg().expect("build");
        let bytes = |g: &bpmg_core::GraphSet| {
            let mut out = Vec::new();
            g.save(&mut out).expect("serialise");
            out
        };
        let same = bytes(&fb) == bytes(&bpmg) && bytes(&fs) == bytes(&smg);
        println!("full grid build: {:.3} s (same bytes: {same})", t.elapsed().as_secs_f64());
        assert!(same, "pruning changed the graphs");
    }
    if args.iter().any(|a| a == "--reference") {
        let t = Instant::now();
        let (rb, rs) = builder.backend(Backend::Reference).build_with_smg().expect("build");
        println!(
            "reference build: {:.3} s (same graphs: {})",
            t.elapsed().as_secs_f64(),
            rb.parts()
                .iter()
                .zip(bpmg.parts())
                .chain(rs.parts().iter().zip(smg.parts()))
                .all(|(a, b)| a.in_component() == b.in_component()
                    && a.transitions().len() == b.transitions().len())
        );
    }
    print!("{}", bpmg.stats_table());
    print!("{}", smg.stats_table());
}
