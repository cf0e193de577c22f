//! The runtime layer on its own: what an engine that ships prebuilt graphs compiles with
//! `bpmg-core = { default-features = false }` (glam, serde, postcard, rayon, thiserror and
//! tracing; no graph build, no glTF, no manifest reader, no evaluation).
//!
//! `scripts/test` runs this file with `--no-default-features`, so it must compile with the
//! runtime alone; the workspace run compiles it with every feature, where it also checks that
//! the graph file shipped with the default data is the one a build of that data writes today
//! and that reading the clips one by one gives the motion the folder loader gives.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use bpmg_core::MotionSet;
use bpmg_core::graph::GraphSet;
use bpmg_core::io::bvh;
use bpmg_core::runtime::{Character, CharacterConfig, Event};

/// The default data.
fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/locomotion")
}

/// The graph file shipped beside the default data.
fn shipped_graph_file() -> PathBuf {
    assets().join("graphs.bpmg")
}

/// The default data read as an engine without the folder loader would: each BVH file (sorted
/// by name, as the loader does), one behaviour per file stem, the viewer's key order, 60 fps.
fn motion_clip_by_clip() -> MotionSet {
    let mut files: Vec<PathBuf> = std::fs::read_dir(assets())
        .expect("the default data folder")
        .map(|e| e.expect("a folder entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    files.sort();
    let mut skeleton = None;
    let mut clips = Vec::new();
    for f in &files {
        let (s, c) = bvh::read_file(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        skeleton.get_or_insert(s);
        clips.push(c);
    }
    let mut set =
        MotionSet::new(skeleton.expect("BVH files in the default data"), clips).expect("one skeleton");
    set.set_behaviour_order(&["walk", "run", "long_step_walk", "slow_walk"].map(String::from));
    set.resampled(60.0)
}

#[test]
fn the_runtime_plays_shipped_graphs_without_the_build() {
    let motion = Arc::new(motion_clip_by_clip());
    let bytes = std::fs::read(shipped_graph_file()).expect("assets/locomotion/graphs.bpmg");
    let graphs = Arc::new(GraphSet::load_for(&bytes, motion.skeleton()).expect("the shipped graph file"));
    assert_eq!(graphs.covered_behaviours().len(), motion.behaviours().len(), "every behaviour covered");

    let mut hero =
        Character::new(graphs, motion.clone(), CharacterConfig::default(), "walk").expect("a character");
    let start = hero.pose().root_transform().translation;
    let plan = hero.request("run").expect("walk reaches run");
    let mut arrived = None;
    for tick in 0..600 {
        if hero.tick(1.0 / 60.0).iter().any(|e| matches!(e, Event::Arrived { .. })) {
            arrived = Some(tick);
            break;
        }
    }
    let arrived = arrived.expect("the character arrives in the run within 10 s");
    assert_eq!(hero.behaviour(), "run");
    assert!(arrived as f32 <= plan.time as f32 + 2.0, "arrived at tick {arrived}, planned {}", plan.time);
    let joints = hero.pose().model_transforms();
    assert_eq!(joints.len(), motion.skeleton().len());
    assert!(joints.iter().all(|m| m.is_finite()), "finite joint transforms");
    let travelled = (hero.pose().root_transform().translation - start).length();
    assert!(travelled > 0.0, "the root moved");
}

/// What the build writes for the default data today: the lowest threshold at which every
/// behaviour is covered, as the viewer and `bpmg synth` build it.
#[cfg(feature = "build")]
fn graph_file_built_now(motion: &MotionSet) -> Vec<u8> {
    use bpmg_core::graph::ThresholdRange;
    use bpmg_core::{BuildConfig, GraphBuilder, Segmentation};
    let parts = Segmentation::paper(motion.skeleton()).expect("the paper's parts");
    let range = ThresholdRange::for_data(motion, &parts, &BuildConfig::default());
    let graphs =
        GraphBuilder::new(motion, &parts).lowest_connecting(range).build().expect("a covering threshold");
    let mut bytes = Vec::new();
    graphs.save(&mut bytes).expect("writing to memory");
    bytes
}

#[cfg(feature = "build")]
#[test]
fn the_shipped_graph_file_is_what_the_build_writes() {
    let built = graph_file_built_now(&motion_clip_by_clip());
    let path = shipped_graph_file();
    if std::env::var_os("BPMG_BLESS").is_some() {
        std::fs::write(&path, &built).expect("writing the shipped graph file");
    }
    let shipped = std::fs::read(&path).unwrap_or_default();
    assert!(
        shipped == built,
        "{} ({} bytes) is not what the build writes now ({} bytes): when the build or the file \
         format changed on purpose, rewrite it with \
         `BPMG_BLESS=1 cargo test -p bpmg-core --test runtime_only` and commit it",
        path.display(),
        shipped.len(),
        built.len()
    );
}

#[cfg(feature = "import")]
#[test]
fn reading_clip_by_clip_gives_the_folder_loaders_motion() {
    let by_clip = motion_clip_by_clip();
    let folder = MotionSet::load_dir(&assets()).expect("the default data").set.resampled(60.0);
    assert_eq!(by_clip.behaviours(), folder.behaviours());
    // A manifest that gains behaviour specs (speeds, parts, one-shots) needs them here too.
    assert!(folder.behaviour_specs().is_empty(), "the default manifest sets only the order");
    assert_eq!(by_clip.skeleton().structure_hash(), folder.skeleton().structure_hash());
    assert_eq!(by_clip.clips().len(), folder.clips().len());
    for (a, b) in by_clip.clips().iter().zip(folder.clips()) {
        assert_eq!(a.behaviour, b.behaviour);
        assert_eq!(a.frames(), b.frames(), "{}", a.name);
        for f in 0..a.frames() {
            assert_eq!(a.root_translation(f), b.root_translation(f), "{} frame {f}", a.name);
            assert_eq!(a.rotations(f), b.rotations(f), "{} frame {f}", a.name);
        }
    }
}

#[test]
fn the_runtime_depends_on_six_crates() {
    // The `[dependencies]` table of this crate: every dependency outside this list must be
    // optional (turned on by a feature), so the runtime's list stays short.
    let manifest = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml")).unwrap();
    let table = manifest.split("\n[dependencies]\n").nth(1).expect("a [dependencies] table");
    let table = table.split("\n[").next().unwrap_or(table);
    let mut always = Vec::new();
    for line in table.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')) {
        let (name, spec) = line.split_once('=').unwrap_or_else(|| panic!("a dependency line: {line}"));
        let name = name.trim().trim_end_matches(".workspace");
        if !spec.contains("optional = true") {
            always.push(name.to_owned());
        }
    }
    always.sort();
    assert_eq!(always, ["glam", "postcard", "rayon", "serde", "thiserror", "tracing"]);
}
