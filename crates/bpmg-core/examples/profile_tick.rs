//! A small driver for profiling `Character::tick` (e.g. under `valgrind --tool=callgrind`):
//! `N` BPMG characters on the CMU clips, spread over phases and behaviours, ticked `TICKS`
//! times at 60 Hz one after another (no thread pool), then a checksum of the poses.
//!
//! ```text
//! cargo run --release -p bpmg-core --example profile_tick [N] [TICKS]
//! ```

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use bpmg_core::runtime::{Character, CharacterConfig};
use bpmg_core::{GraphBuilder, GraphSet, MotionSet, Segmentation};

#[inline(never)]
fn tick_all(chars: &mut [Character], ticks: usize) -> usize {
    let mut events = 0;
    for _ in 0..ticks {
        for ch in chars.iter_mut() {
            events += ch.tick(1.0 / 60.0).len();
        }
    }
    events
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(100);
    let ticks: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(100);
    let dir = bpmg_testing::cmu_dir().ok_or("the CMU clips are needed")?;
    let set = MotionSet::load_dir(&dir)?.set.resampled(60.0);
    let cache = std::env::temp_dir().join("bpmg_profile_bpmg.bpmg");
    let bpmg = if cache.exists() {
        GraphSet::load_file(&cache)?
    } else {
        let seg = Segmentation::paper(set.skeleton())?;
        let bpmg = GraphBuilder::new(&set, &seg).threshold(0.105).build()?;
        bpmg.save_file(Path::new(&cache))?;
        bpmg
    };
    let proto = Character::new(Arc::new(bpmg), Arc::new(set), CharacterConfig::default(), "walk")?;
    let behaviours = proto.graphs().behaviours().to_vec();
    let mut chars: Vec<Character> = (0..n).map(|_| proto.clone()).collect();
    for (k, ch) in chars.iter_mut().enumerate() {
        ch.tick((k % 97) as f32 / 60.0);
        let _ = ch.request(&behaviours[k % behaviours.len()]);
    }
    tick_all(&mut chars, 120);
    let t0 = Instant::now();
    let events = tick_all(&mut chars, ticks);
    let dt = t0.elapsed().as_secs_f64();
    let mut sum = 0.0f64;
    for ch in &chars {
        for m in ch.model_transforms() {
            sum += f64::from(m.translation.x + m.translation.y + m.translation.z);
        }
    }
    println!(
        "{n} characters × {ticks} ticks: {:.0} character-ticks/s (one thread), {events} events, checksum {sum:.6}",
        (n * ticks) as f64 / dt
    );
    Ok(())
}
