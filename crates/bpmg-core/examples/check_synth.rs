//! Reads a `bpmg synth` BVH and prints what the layering check of issue 17 asks: the hips'
//! ground speed over time, how many frames each hand is above the head, and the motion's
//! quality (pops against the source clips of the data folder).
//!
//! ```sh
//! bpmg synth --data ../shared/mocap/bandai-layers --script "walk@0,wave_both_hands:arms@1.5,walk:arms@5" --duration 8 -o /tmp/out.bvh
//! cargo run --release -p bpmg-core --example check_synth -- /tmp/out.bvh ../shared/mocap/bandai-layers
//! ```

use bpmg_core::MotionSet;
use bpmg_core::metrics::{QualityConfig, SourceQuality, quality::measure_positions};
use glam::Vec3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, bvh, data] = args.as_slice() else {
        return Err("usage: check_synth OUT.bvh DATA_DIR".into());
    };
    let out = MotionSet::load_files(&[bvh.into()])?.set;
    let src = MotionSet::load_dir(data.as_ref())?.set.resampled(60.0);
    let skel = out.skeleton();
    let clip = out.clips().first().ok_or("no clip in the file")?;
    let n = skel.len();
    let joint = |s: &str| skel.find(s).ok_or_else(|| format!("no joint `{s}`"));
    let (hips, head, hand_l, hand_r) = (joint("Hips")?, joint("Head")?, joint("Hand_L")?, joint("Hand_R")?);
    let mut pos = vec![Vec3::ZERO; n];
    let mut all = Vec::with_capacity(clip.frames() * n);
    let mut trans: Vec<Vec3> = skel.joints().iter().map(|j| j.offset).collect();
    let (mut up_l, mut up_r) = (0, 0);
    for f in 0..clip.frames() {
        trans[skel.root()] = clip.root_translation(f);
        skel.local_to_model_positions(clip.rotations(f), &trans, &mut pos);
        up_l += usize::from(pos[hand_l].y > pos[head].y);
        up_r += usize::from(pos[hand_r].y > pos[head].y);
        all.extend_from_slice(&pos);
    }
    let fps = clip.fps();
    let ground = |f: usize| {
        let p = all[f * n + hips];
        Vec3::new(p.x, 0.0, p.z)
    };
    let seconds = clip.frames().saturating_sub(1) as f32 / fps;
    for (a, b) in [(0.0, 1.5), (1.5, 5.0), (5.0, seconds), (0.0, seconds)] {
        let (fa, fb) = ((a * fps) as usize, ((b * fps) as usize).min(clip.frames() - 1));
        let d: f32 = (fa..fb).map(|f| (ground(f + 1) - ground(f)).length()).sum();
        println!("hips ground speed {a:.1}–{b:.1} s: {:.1} file units/s", d / (b - a));
    }
    println!("frames with a hand above the head: left {up_l}, right {up_r} (of {})", clip.frames());
    let config = QualityConfig::default();
    let q = measure_positions(&all, n, fps, &SourceQuality::of(&src, &config), &config);
    println!("quality: {q:?}");
    Ok(())
}
