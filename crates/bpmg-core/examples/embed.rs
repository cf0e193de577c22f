//! Embedding bpmg in an engine: load a folder of clips, build the graphs, create characters,
//! request behaviours, tick at a variable rate, read joint transforms.
//!
//! ```text
//! cargo run --release -p bpmg-core --example embed [DATA_DIR]
//! ```
//!
//! DATA_DIR defaults to the embedded `assets/locomotion` (try `../shared/mocap/cmu`).

use std::path::PathBuf;
use std::sync::Arc;

use bpmg_core::graph::{BuildError, GraphBuilder, ThresholdRange};
use bpmg_core::runtime::{Character, CharacterConfig, Crowd, Event};
use bpmg_core::{MotionSet, Segmentation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/locomotion"),
        PathBuf::from,
    );

    // 1. Load every BVH/glTF file of the folder and resample to the graphs' 60 fps.
    let motion = MotionSet::load_dir(&dir)?.set.resampled(60.0);

    // 2. Build one graph per body part (offline work: save it with `GraphSet::save_file` and
    //    load it at start-up in a shipped game). The threshold is a fraction of rest height;
    //    `lowest_connecting` picks the lowest one at which every behaviour is reachable (and
    //    when none is, the default threshold is used).
    let parts = Segmentation::paper(motion.skeleton())?;
    let builder = GraphBuilder::new(&motion, &parts);
    let graphs = match builder.clone().lowest_connecting(ThresholdRange::default()).build() {
        Err(BuildError::NotConnected { .. }) => builder.build()?,
        built => built?,
    };
    println!("threshold {:.3}", graphs.config().threshold);
    let graphs = Arc::new(graphs);
    let motion = Arc::new(motion);
    println!("behaviours: {}", graphs.behaviours().join(", "));

    // 3. Characters are caller-owned; clones share the graphs and the motion.
    let first = graphs.behaviours()[0].clone();
    let hero = Character::new(Arc::clone(&graphs), Arc::clone(&motion), CharacterConfig::default(), &first)?;
    let mut crowd = Crowd::new(vec![hero.clone(); 4]);
    let mut hero = hero;

    // 4. A game loop at a varying frame rate, switching behaviour every second.
    let mut t = 0.0f32;
    let mut next_switch = 1.0;
    let mut k = 1;
    while t < 5.0 {
        let dt = if (t * 10.0) as i32 % 2 == 0 { 1.0 / 144.0 } else { 1.0 / 30.0 };
        t += dt;
        if t >= next_switch {
            let target = &graphs.behaviours()[k % graphs.behaviours().len()];
            match hero.request(target) {
                Ok(plan) => println!(
                    "{t:5.2} s: request {target}: response {} frames, transition {} frames",
                    plan.response, plan.time
                ),
                // An unreachable behaviour is not fatal: the character keeps playing.
                Err(e) => println!("{t:5.2} s: {e}"),
            }
            k += 1;
            next_switch += 1.0;
        }
        for event in hero.tick(dt) {
            match event {
                Event::PartStarted { part } => {
                    println!("{t:5.2} s: {} starts", graphs.segmentation().parts()[*part as usize].name)
                }
                Event::PartFinished { part } => {
                    println!("{t:5.2} s: {} is in", graphs.segmentation().parts()[*part as usize].name)
                }
                Event::Arrived { behaviour } => {
                    println!("{t:5.2} s: now {}", graphs.behaviours()[*behaviour as usize])
                }
                // Layers (`request_parts`): some parts arrived; the others play on.
                Event::PartsArrived { behaviour, parts } => {
                    println!(
                        "{t:5.2} s: {} parts now {}",
                        parts.len(),
                        graphs.behaviours()[*behaviour as usize]
                    )
                }
            }
        }
        crowd.tick(dt);
    }

    // 5. Read the pose: world transforms per joint, ready for skinning or debug drawing.
    let head = motion.skeleton().find("Head").unwrap_or(0);
    let m = hero.pose().model_transforms()[head];
    println!("head at {:?}, root at {:?}", m.translation, hero.pose().root_transform().translation);
    Ok(())
}
