//! Ticks a crowd of characters at 60 Hz with seeded random behaviour requests and prints one
//! JSON line: characters, character-ticks per second, heap bytes per character after warm-up,
//! the crowd's scratch, peak RSS, and the plan latency a request costs (p50, p99).
//!
//! ```text
//! cargo run --release -p bpmg-core --example crowd -- [--data DIR] [--characters N]
//!     [--seconds S] [--seed N] [--request-rate P] [--method bpmg|smg] [--threads T] [--far F]
//! ```
//!
//! `--data` defaults to the CMU clips (`BPMG_MOCAP_DIR`/cmu); `--request-rate` is the chance per
//! character and tick of a request (default 0.05, 5 % of ticks); `--far` the fraction of the
//! crowd ticked at the lower level of detail, foot locking switched off
//! (`Character::set_foot_lock`; default 0). The graphs are built at the
//! lowest threshold connecting every behaviour. The first second is warm-up: heap and speed are
//! measured over the rest. Heap is counted by `bpmg_testing::alloc::Counting`.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use bpmg_core::graph::{GraphBuilder, ThresholdRange};
use bpmg_core::runtime::{Character, CharacterConfig, Crowd};
use bpmg_core::{MotionSet, Segmentation};

#[global_allocator]
static GLOBAL: bpmg_testing::alloc::Counting = bpmg_testing::alloc::Counting;

/// Peak resident set size in bytes (Linux `VmHWM`), if the system says.
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// xorshift64*: a small seeded generator (no dependency).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (mut data, mut characters, mut seconds, mut seed) = (None::<PathBuf>, 1000usize, 10.0f64, 1u64);
    let (mut rate, mut method, mut threads, mut far) = (0.05f64, "bpmg".to_owned(), None::<usize>, 0.0f64);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--data" => data = Some(PathBuf::from(value()?)),
            "--characters" => characters = value()?.parse()?,
            "--seconds" => seconds = value()?.parse()?,
            "--seed" => seed = value()?.parse()?,
            "--request-rate" => rate = value()?.parse()?,
            "--method" => method = value()?,
            "--threads" => threads = Some(value()?.parse()?),
            "--far" => far = value()?.parse()?,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    if !(0.0..=1.0).contains(&far) {
        return Err(format!("--far {far}: a fraction from 0 to 1").into());
    }
    if let Some(t) = threads {
        rayon::ThreadPoolBuilder::new().num_threads(t).build_global()?;
    }
    let data = match data {
        Some(d) => d,
        None => bpmg_testing::cmu_dir().ok_or("no CMU clips; pass --data DIR")?,
    };
    let motion = Arc::new(MotionSet::load_dir(&data)?.set.resampled(60.0));
    let seg = match method.as_str() {
        "bpmg" => Segmentation::paper(motion.skeleton())?,
        "smg" => Segmentation::whole_body(motion.skeleton()),
        other => return Err(format!("--method {other}: bpmg or smg").into()),
    };
    let graphs = GraphBuilder::new(&motion, &seg).lowest_connecting(ThresholdRange::default()).build()?;
    let threshold = graphs.config().threshold;
    let behaviours = graphs.behaviours().to_vec();
    let hero = Character::new(Arc::new(graphs), motion, CharacterConfig::default(), &behaviours[0])?;

    let live_before = bpmg_testing::alloc::live_bytes();
    let mut crowd = Crowd::new(vec![hero.clone(); characters]);
    drop(hero);
    // Spread the crowd over the clips, as a game would.
    let clips = crowd.characters[0].graphs().clips().len();
    let mut rng = Rng(seed.max(1));
    let near = characters - (far * characters as f64).round() as usize;
    for c in &mut crowd.characters[near..] {
        c.set_foot_lock(false);
    }
    for c in &mut crowd.characters {
        let clip = (rng.next() % clips as u64) as usize;
        let frames = c.graphs().clips()[clip].frames;
        let _ = c.warp(clip, (rng.next() % u64::from(frames.max(1))) as u32);
    }
    let ticks = (seconds * 60.0).round() as usize;
    let warm_up = 60.min(ticks / 2);
    let mut latencies = Vec::new();
    let (mut failed, mut measured_ticks) = (0usize, 0usize);
    let mut tick_time = 0.0f64;
    let mut heap_after_warm_up = 0i64;
    for t in 0..ticks {
        if t == warm_up {
            heap_after_warm_up = bpmg_testing::alloc::live_bytes() - live_before;
        }
        for k in 0..characters {
            if rng.unit() < rate {
                let b = &behaviours[(rng.next() % behaviours.len() as u64) as usize];
                let started = Instant::now();
                let r = crowd.request(k, b);
                if t >= warm_up {
                    latencies.push(started.elapsed().as_secs_f64() * 1e6);
                }
                failed += usize::from(r.is_err());
            }
        }
        let started = Instant::now();
        crowd.tick(1.0 / 60.0);
        if t >= warm_up {
            tick_time += started.elapsed().as_secs_f64();
            measured_ticks += 1;
        }
    }
    let heap_end = bpmg_testing::alloc::live_bytes() - live_before;
    let (scratch_count, scratch_bytes) = crowd.scratch_usage();
    latencies.sort_by(f64::total_cmp);
    let per_character = |heap: i64| (heap.max(0) as usize).saturating_sub(scratch_bytes) / characters.max(1);
    println!(
        "{{\"method\":\"{method}\",\"threshold\":{threshold},\"characters\":{characters},\"threads\":{},\"seconds\":{seconds},\
\"far\":{far},\"ticks_per_second\":{:.0},\"heap_bytes_per_character\":{},\"heap_bytes_per_character_at_warm_up\":{},\
\"scratch_buffers\":{scratch_count},\"scratch_bytes\":{scratch_bytes},\"peak_rss_bytes\":{},\"requests\":{},\"failed_requests\":{failed},\
\"plan_latency_us_p50\":{:.1},\"plan_latency_us_p99\":{:.1}}}",
        rayon::current_num_threads(),
        (measured_ticks * characters) as f64 / tick_time.max(1e-9),
        per_character(heap_end),
        per_character(heap_after_warm_up),
        peak_rss().map_or_else(|| "null".to_owned(), |b| b.to_string()),
        latencies.len(),
        percentile(&latencies, 0.5),
        percentile(&latencies, 0.99),
    );
    Ok(())
}
