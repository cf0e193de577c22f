//! Reads a `bpmg synth` BVH and prints what the layering check asks: the hips' ground speed,
//! frames with each hand above the head, and pops against the source clips of `--data`.
use bpmg_core::MotionSet;
use bpmg_core::metrics::{QualityConfig, SourceQuality, quality::measure_positions};
use glam::Vec3;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (bvh, data) = (&args[1], &args[2]);
    let out = MotionSet::load_files(&[bvh.into()]).unwrap().set;
    let src = MotionSet::load_dir(data.as_ref()).unwrap().set.resampled(60.0);
    let skel = out.skeleton();
    let clip = &out.clips()[0];
    let n = skel.len();
    let joint = |s: &str| skel.joints().iter().position(|j| j.name == s).unwrap();
    let (hips, head, hl, hr) = (joint("Hips"), joint("Head"), joint("Hand_L"), joint("Hand_R"));
    let mut pos = vec![Vec3::ZERO; n];
    let mut all = Vec::new();
    let mut trans: Vec<Vec3> = skel.joints().iter().map(|j| j.offset).collect();
    let (mut up_l, mut up_r) = (0, 0);
    let mut first_up = None;
    for f in 0..clip.frames() {
        for (j, t) in trans.iter_mut().enumerate() {
            if j == skel.root() {
                *t = clip.root_translation(f);
            }
        }
        skel.local_to_model_positions(clip.rotations(f), &trans, &mut pos);
        if pos[hl].y > pos[head].y {
            up_l += 1;
        }
        if pos[hr].y > pos[head].y {
            up_r += 1;
            first_up.get_or_insert(f);
        }
        all.extend_from_slice(&pos);
    }
    let fps = clip.fps();
    let ground = |f: usize| {
        let p = all[f * n + hips];
        Vec3::new(p.x, 0.0, p.z)
    };
    let scale = src.skeleton().rest_height() / skel.rest_height();
    for (a, b) in [(0.0, 1.5), (1.5, 5.0), (5.0, 8.0), (0.0, 8.0)] {
        let (fa, fb) = ((a * fps) as usize, ((b * fps) as usize).min(clip.frames() - 1));
        let d: f32 = (fa..fb).map(|f| (ground(f + 1) - ground(f)).length()).sum();
        println!(
            "hips ground speed {a}-{b} s: {:.3} units/s ({:.3} m/s if cm)",
            d / (b - a),
            d / (b - a) / 100.0
        );
    }
    println!(
        "frames with the left hand above the head: {up_l}, right: {up_r} (of {}), first right at {:?} s",
        clip.frames(),
        first_up.map(|f| f as f32 / fps)
    );
    let source = SourceQuality::of(&src, &QualityConfig::default());
    let q = measure_positions(&all, n, fps, &source, &QualityConfig::default());
    println!("quality: {q:?} (scale {scale})");
}
