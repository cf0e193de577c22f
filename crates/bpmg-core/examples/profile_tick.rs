//! A small driver for profiling `Character::tick` (e.g. under `valgrind --tool=callgrind`):
//! `N` BPMG characters on the CMU clips, spread over phases and behaviours, ticked `TICKS`
//! times at 60 Hz as a [`Crowd`] on one worker thread (its chunks one after another), then a
//! checksum of the poses.
//!
//! ```text
//! cargo run --release -p bpmg-core --example profile_tick [N] [TICKS] [OPTION...]
//! ```
//!
//! Options switch parts of the runtime off, to see what each costs: `--no-foot-lock`,
//! `--no-seams`, `--no-phase-lock`, `--crossfade`; `--floor` ticks the `tick` bench's floor
//! instead (per character: sample one clip at a fractional frame, forward kinematics).

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use bpmg_core::runtime::{Character, CharacterConfig, Crowd};
use bpmg_core::{GraphBuilder, GraphSet, MotionSet, Segmentation};

#[path = "../benches/common/floor.rs"]
mod floor;
use floor::Sampler;

#[inline(never)]
fn tick_all(crowd: &mut Crowd, ticks: usize) {
    for _ in 0..ticks {
        crowd.tick(1.0 / 60.0);
    }
}

#[inline(never)]
fn tick_all_floor(set: &MotionSet, samplers: &mut [Sampler], ticks: usize) {
    for _ in 0..ticks {
        for s in samplers.iter_mut() {
            s.tick(set);
        }
    }
}

/// The `tick` bench's floor, `n` samplers ticked 120 + `ticks` times (as `tick_all` is).
fn run_floor(set: &MotionSet, n: usize, ticks: usize) -> Result<(), Box<dyn std::error::Error>> {
    let mut samplers: Vec<Sampler> = (0..n).map(|k| Sampler::new(set, k)).collect();
    tick_all_floor(set, &mut samplers, 120);
    let t0 = Instant::now();
    tick_all_floor(set, &mut samplers, ticks);
    let dt = t0.elapsed().as_secs_f64();
    let sum: f64 = samplers.iter().flat_map(|s| &s.model).map(|m| f64::from(m.translation.x)).sum();
    println!(
        "floor, {n} samplers × {ticks} ticks: {:.0} ticks/s (one thread), checksum {sum:.6}",
        (n * ticks) as f64 / dt
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(100);
    let ticks: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(100);
    let mut config = CharacterConfig::default();
    let mut floor = false;
    for option in args {
        match option.as_str() {
            "--floor" => floor = true,
            "--no-foot-lock" => config.foot_lock = false,
            "--no-seams" => config.ground_seams = false,
            "--no-phase-lock" => config.phase_lock = 0.0,
            "--crossfade" => config.blend = bpmg_core::runtime::BlendMode::Crossfade,
            other => return Err(format!("unknown option `{other}`").into()),
        }
    }
    let dir = bpmg_testing::cmu_dir().ok_or("the CMU clips are needed")?;
    let set = MotionSet::load_dir(&dir)?.set.resampled(60.0);
    if floor {
        return run_floor(&set, n, ticks);
    }
    let cache = std::env::temp_dir().join("bpmg_profile_bpmg.bpmg");
    let bpmg = if cache.exists() {
        GraphSet::load_file(&cache)?
    } else {
        let seg = Segmentation::paper(set.skeleton())?;
        let bpmg = GraphBuilder::new(&set, &seg).threshold(0.105).build()?;
        bpmg.save_file(Path::new(&cache))?;
        bpmg
    };
    let proto = Character::new(Arc::new(bpmg), Arc::new(set), config, "walk")?;
    let behaviours = proto.graphs().behaviours().to_vec();
    let mut crowd = Crowd::new((0..n).map(|_| proto.clone()).collect());
    for k in 0..n {
        crowd.characters[k].tick((k % 97) as f32 / 60.0);
        let _ = crowd.request(k, &behaviours[k % behaviours.len()]);
    }
    // One worker thread: the crowd's chunks tick one after another, as on one core.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let dt = pool.install(|| {
        tick_all(&mut crowd, 120);
        let t0 = Instant::now();
        tick_all(&mut crowd, ticks);
        t0.elapsed().as_secs_f64()
    });
    let mut sum = 0.0f64;
    for ch in &crowd.characters {
        for m in ch.pose().model_transforms() {
            sum += f64::from(m.translation.x + m.translation.y + m.translation.z);
        }
    }
    println!(
        "{n} characters × {ticks} ticks: {:.0} character-ticks/s (one thread), checksum {sum:.6}",
        (n * ticks) as f64 / dt
    );
    Ok(())
}
