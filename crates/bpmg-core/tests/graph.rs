//! Graph building through the public API: the fast build against the reference (compaction
//! included) on real CMU clips and generated data, compaction and pruning, connectivity over thresholds, serialisation and the
//! errors for bad configs and bad files.

use bpmg_core::generate::{GenerateConfig, generate_locomotion};
use bpmg_core::graph::file::{FORMAT_VERSION, HEADER_LEN};
use bpmg_core::graph::{
    Backend, BuildConfig, BuildError, CandidateSource, GraphBuilder, GraphFileError, GraphSet, PartGraph,
};
use bpmg_core::parts::{Anchor, Part};
use bpmg_core::{Clip, Joint, MotionSet, Segmentation, Skeleton};
use glam::{Quat, Vec3};

/// A small skeleton and two periodic clips (walk-like and run-like) on it.
fn synthetic_set(fps: f32) -> (MotionSet, Segmentation) {
    let s = Skeleton::new(
        vec![
            Joint::new("Hips", None, Vec3::new(0.0, 1.0, 0.0)),
            Joint::new("LeftUpLeg", Some(0), Vec3::new(0.1, -0.1, 0.0)),
            Joint::new("LeftLeg", Some(1), Vec3::new(0.0, -0.45, 0.0)),
            Joint::new("LeftFoot", Some(2), Vec3::new(0.0, -0.45, 0.0)),
            Joint::new("Spine", Some(0), Vec3::new(0.0, 0.2, 0.0)),
            Joint::new("Head", Some(4), Vec3::new(0.0, 0.5, 0.0)),
        ],
        0,
    )
    .expect("skeleton");
    let clip = |name: &str, frames: usize, rate: f32, speed: f32| {
        let root = (0..frames)
            .map(|f| Vec3::new(0.0, 1.0 + 0.02 * (rate * f as f32).sin(), speed * f as f32))
            .collect();
        let rot = (0..frames)
            .flat_map(|f| {
                let t = rate * f as f32;
                [
                    Quat::from_rotation_y(0.05 * t.sin()),
                    Quat::from_rotation_x(0.6 * t.sin()),
                    Quat::from_rotation_x(0.4 * (1.0 + t.cos())),
                    Quat::IDENTITY,
                    Quat::from_rotation_z(0.1 * t.cos()),
                    Quat::from_rotation_x(0.05 * t.sin()),
                ]
            })
            .collect();
        Clip::new(name, name, fps, 6, root, rot, vec![]).expect("clip")
    };
    let set = MotionSet::new(
        s.clone(),
        vec![clip("walk", 150, 0.1, 0.02), clip("run", 90, 0.16, 0.05), clip("walk2", 120, 0.105, 0.021)],
    )
    .expect("set");
    let part = |name: &str, joints: Vec<usize>, anchor| Part {
        name: name.into(),
        feature_joints: joints.clone(),
        joints,
        anchor,
    };
    let seg = Segmentation::new(
        &s,
        vec![part("lower_body", vec![0, 1, 2, 3], Anchor::Ground), part("trunk", vec![4, 5], Anchor::Root)],
    )
    .expect("segmentation");
    (set, seg)
}

#[test]
fn bad_configs_are_typed_errors() {
    let (set, seg) = synthetic_set(60.0);
    let check = |config: BuildConfig, want: fn(&BuildError) -> bool| {
        let e = GraphBuilder::new(&set, &seg).config(config).build().expect_err("bad config");
        assert!(want(&e), "{e:?}");
        assert!(!e.to_string().is_empty());
    };
    let base = BuildConfig::default();
    for threshold in [0.0, -0.1, f32::NAN, f32::INFINITY] {
        check(BuildConfig { threshold, ..base.clone() }, |e| matches!(e, BuildError::Threshold(_)));
    }
    check(BuildConfig { window: 0, ..base.clone() }, |e| matches!(e, BuildError::Window(0)));
    check(BuildConfig { window: 70_000, ..base.clone() }, |e| matches!(e, BuildError::Window(_)));
    check(BuildConfig { window: 150, ..base.clone() }, |e| {
        matches!(e, BuildError::WindowTooLong { longest: 150, .. })
    });
    check(BuildConfig { fps: f32::NAN, ..base.clone() }, |e| matches!(e, BuildError::Fps(_)));
    check(BuildConfig { fps: 30.0, ..base.clone() }, |e| matches!(e, BuildError::FrameRate { .. }));
    check(BuildConfig { velocity_weight_s: -1.0, ..base.clone() }, |e| {
        matches!(e, BuildError::Weight { .. })
    });
    check(BuildConfig { minimum_radius: Some(0), ..base.clone() }, |e| matches!(e, BuildError::Radius));
    let empty = MotionSet::new(set.skeleton().clone(), vec![]).expect("empty set");
    assert!(matches!(GraphBuilder::new(&empty, &seg).config(base.clone()).build(), Err(BuildError::NoClips)));
    // A segmentation for a bigger skeleton.
    let other = Skeleton::new(
        (0..8usize).map(|k| Joint::new(format!("j{k}"), k.checked_sub(1), Vec3::Y)).collect(),
        0,
    )
    .expect("skeleton");
    let big = Segmentation::whole_body(&other);
    assert!(matches!(
        GraphBuilder::new(&set, &big).config(base).build(),
        Err(BuildError::Segmentation { .. })
    ));
}

#[test]
fn synthetic_build_prunes_and_reports() {
    let (set, seg) = synthetic_set(60.0);
    let config = BuildConfig { threshold: 0.08, ..BuildConfig::default() };
    let progress = std::sync::Mutex::new(Vec::new());
    let report = |p| progress.lock().expect("lock").push(p);
    let (bpmg, smg) = GraphBuilder::new(&set, &seg)
        .config(config.clone())
        .progress(&report)
        .build_with_smg()
        .expect("build");
    let progress = progress.into_inner().expect("lock");
    assert!(progress.iter().all(|p| p.done <= p.total));
    assert!(!progress.is_empty());
    assert_eq!(bpmg.parts().len(), 2);
    assert_eq!(smg.parts().len(), 1);
    for g in bpmg.parts().iter().chain(smg.parts()) {
        let st = &g.stats;
        assert_eq!(st.frames_total, 360);
        assert_eq!(st.frames_kept, g.in_component().iter().filter(|&&k| k).count());
        assert_eq!(st.transitions_kept, g.transitions().len());
        let by_pair: usize = st.transitions_by_behaviour.iter().flatten().sum();
        assert_eq!(by_pair, st.transitions_kept);
        // Every kept edge has both ends in the component; every kept node has a way on.
        for t in g.transitions() {
            assert!(
                g.contains(t.from_clip as usize, t.from_frame) && g.contains(t.to_clip as usize, t.to_frame)
            );
            assert_eq!(t.blend_frames, 10);
            assert!(t.to_frame as usize + 9 < set.clips()[t.to_clip as usize].frames());
        }
        for node in 0..g.node_count() {
            let (c, f) = g.node_clip_frame(node);
            if g.contains(c, f) {
                assert!(g.has_successor(c, f) || !g.transitions_from(c, f).is_empty(), "dead end at {c}:{f}");
            }
        }
    }
    // The parts took the whole-body candidates; SMG has only its own.
    assert!(bpmg.parts().iter().any(|g| g.stats.candidates_whole_body > 0));
    assert!(smg.parts()[0].transitions().iter().all(|t| t.source == CandidateSource::Part));
    // The union makes every part at least as connected as SMG at this threshold.
    for g in bpmg.parts() {
        assert!(g.stats.frames_kept >= smg.parts()[0].stats.frames_kept.min(1));
    }
    // Without the union, no whole-body edges.
    let pure = BuildConfig { include_whole_body: false, ..config };
    let p = GraphBuilder::new(&set, &seg).config(pure).build().expect("build");
    assert!(p.parts().iter().all(|g| g.stats.candidates_whole_body == 0));
    assert!(p.parts().iter().flat_map(|g| g.transitions()).all(|t| t.source == CandidateSource::Part));
    assert!(bpmg.stats_table().contains("lower_body"));
}

#[test]
fn graph_files_round_trip_and_bad_files_are_errors() {
    let (set, seg) = synthetic_set(60.0);
    let g = GraphBuilder::new(&set, &seg).threshold(0.08).build().expect("build");
    let mut bytes = Vec::new();
    g.save(&mut bytes).expect("save");
    assert_eq!(&bytes[..8], b"BPMG\0GRF");
    let back = GraphSet::load(&bytes).expect("load");
    assert_eq!(back, g);
    assert!(GraphSet::load_for(&bytes, set.skeleton()).is_ok());
    let dir = std::env::temp_dir().join(format!("bpmg-graph-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("g.bpmg");
    g.save_file(&path).expect("save file");
    assert_eq!(GraphSet::load_file(&path).expect("load file"), g);
    std::fs::remove_dir_all(&dir).ok();
    assert!(matches!(GraphSet::load_file(&dir.join("missing.bpmg")), Err(GraphFileError::Io { .. })));

    let mut wrong_magic = bytes.clone();
    wrong_magic[0] = b'X';
    assert!(matches!(GraphSet::load(&wrong_magic), Err(GraphFileError::BadMagic)));
    assert!(matches!(GraphSet::load(b"hello"), Err(GraphFileError::BadMagic)));
    let mut version = bytes.clone();
    version[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    assert!(
        matches!(GraphSet::load(&version), Err(GraphFileError::Version { found, .. }) if found == FORMAT_VERSION + 1)
    );
    // A file of the previous format (a real one, written by the version-1 builder): refused
    // before its payload is decoded, with both versions named.
    let old =
        std::fs::read(bpmg_testing::workspace_root().join("tests/regressions/graph_file/version_1_smg.bpmg"))
            .expect("the version-1 file");
    let e = GraphSet::load(&old).expect_err("an old file");
    assert!(matches!(e, GraphFileError::Version { found: 1, expected: FORMAT_VERSION }), "{e:?}");
    let message = e.to_string();
    assert!(
        message.contains("version 1") && message.contains(&format!("version {FORMAT_VERSION}")),
        "{message}"
    );
    // The round trip keeps every field, the per-graph blend length and distance step included.
    for (x, y) in back.parts().iter().zip(g.parts()) {
        assert_eq!((x.blend_frames(), x.distance_step()), (y.blend_frames(), y.distance_step()));
        assert!(x.transitions().iter().all(|t| t.blend_frames == x.blend_frames()));
    }
    for len in [0, 4, 8, HEADER_LEN - 1, HEADER_LEN, bytes.len() / 2, bytes.len() - 1] {
        assert!(
            matches!(GraphSet::load(&bytes[..len]), Err(GraphFileError::Truncated { .. })),
            "length {len}"
        );
    }
    let mut trailing = bytes.clone();
    trailing.push(0);
    assert!(matches!(GraphSet::load(&trailing), Err(GraphFileError::TrailingBytes(1))));
    // Flip one bit anywhere in the payload: the checksum catches it.
    for at in [HEADER_LEN, HEADER_LEN + 7, bytes.len() / 2, bytes.len() - 9] {
        let mut corrupt = bytes.clone();
        corrupt[at] ^= 0x10;
        assert!(matches!(GraphSet::load(&corrupt), Err(GraphFileError::Checksum { .. })), "byte {at}");
    }
    let other = Skeleton::new(vec![Joint::new("x", None, Vec3::ZERO), Joint::new("y", Some(0), Vec3::Y)], 0)
        .expect("skeleton");
    assert!(matches!(GraphSet::load_for(&bytes, &other), Err(GraphFileError::SkeletonMismatch { .. })));
}

/// The CMU clips at 60 fps with the paper's segmentation, or `None` when the data is absent.
fn cmu() -> Option<(MotionSet, Segmentation)> {
    let dir = bpmg_testing::cmu_dir()?;
    let set = MotionSet::load_dir(&dir).expect("CMU clips load").set.resampled(60.0);
    let seg = Segmentation::paper(set.skeleton()).expect("paper segmentation of CMU names");
    Some((set, seg))
}

/// The tiled build (which compacts each clip's transitions as soon as they are complete, in
/// two rounds for the reverse ones) against the reference build (whole grids, then the
/// brute-force compaction filter [`compact_reference`] over the whole unpruned edge list, then
/// the component): the same graphs, the same statistics, for compaction on (the defaults), off,
/// and tight. Returns the summed transitions compaction dropped per configuration.
fn check_fast_build_matches_reference(set: &MotionSet, seg: &Segmentation, thresholds: &[f32]) -> Vec<usize> {
    let configs = [
        BuildConfig::default(),
        BuildConfig::default().uncompacted(),
        BuildConfig { max_per_target: 1, max_per_node: 2, ..BuildConfig::default() },
    ];
    let mut dropped = vec![0; configs.len()];
    for &threshold in thresholds {
        for (k, base) in configs.iter().enumerate() {
            let config = BuildConfig { threshold, ..base.clone() };
            let builder = GraphBuilder::new(set, seg).config(config.clone());
            let fast = builder.build_with_smg().expect("fast build");
            let slow = builder.backend(Backend::Reference).build_with_smg().expect("reference build");
            let pairs =
                fast.0.parts().iter().zip(slow.0.parts()).chain(fast.1.parts().iter().zip(slow.1.parts()));
            for (x, y) in pairs {
                let at = format!("part {} at {threshold}, {config:?}", x.part);
                assert_eq!(x.in_component(), y.in_component(), "{at}");
                assert_eq!(x.transitions().len(), y.transitions().len(), "{at}");
                for (s, t) in x.transitions().iter().zip(y.transitions()) {
                    assert_eq!(
                        (s.from_clip, s.from_frame, s.to_clip, s.to_frame, s.source),
                        (t.from_clip, t.from_frame, t.to_clip, t.to_frame, t.source),
                        "{at}"
                    );
                    assert!((s.distance - t.distance).abs() < 1e-4, "{at}");
                }
                assert_eq!(x.stats, y.stats, "{at}");
                dropped[k] += x.stats.pruned_per_target + x.stats.pruned_per_node;
            }
        }
    }
    assert_eq!(dropped[1], 0, "compaction off drops nothing");
    assert!(dropped[2] > dropped[0], "tight limits drop more: {dropped:?}");
    dropped
}

#[test]
fn cmu_fast_build_matches_reference() {
    let Some((set, seg)) = cmu() else { return };
    let dropped = check_fast_build_matches_reference(&set, &seg, &[0.05, 0.15, 0.3]);
    assert!(dropped[0] > 0, "the default limits drop transitions on the CMU clips: {dropped:?}");
}

#[test]
fn generated_fast_build_matches_reference() {
    let set =
        generate_locomotion(&GenerateConfig { cycles: 2, ..GenerateConfig::default() }).expect("generate");
    let seg = Segmentation::paper(set.skeleton()).expect("paper segmentation");
    check_fast_build_matches_reference(&set, &seg, &[0.1, 0.3]);
}

/// Every node of `g`'s component reaches every other one over the stored edges (successors
/// and transitions, what a runtime can follow), and no stored edge leaves the component.
fn assert_strongly_connected(g: &PartGraph, at: &str) {
    let nodes = g.node_count();
    let mut edges: Vec<(usize, usize)> = Vec::new();
    for n in 0..nodes {
        let (c, f) = g.node_clip_frame(n);
        if g.has_successor(c, f) {
            edges.push((n, n + 1));
        }
        for t in g.transitions_from(c, f) {
            assert!(
                g.contains(c, f) && g.contains(t.to_clip as usize, t.to_frame),
                "{at}: an edge leaves the component"
            );
            edges.push((n, g.node(t.to_clip as usize, t.to_frame)));
        }
    }
    let mut forward: Vec<Vec<usize>> = vec![Vec::new(); nodes];
    let mut backward: Vec<Vec<usize>> = vec![Vec::new(); nodes];
    for &(a, b) in &edges {
        forward[a].push(b);
        backward[b].push(a);
    }
    let Some(start) = g.in_component().iter().position(|&k| k) else { return };
    for adjacency in [&forward, &backward] {
        let mut seen = vec![false; nodes];
        let mut stack = vec![start];
        seen[start] = true;
        while let Some(n) = stack.pop() {
            for &m in &adjacency[n] {
                if !seen[m] {
                    seen[m] = true;
                    stack.push(m);
                }
            }
        }
        assert_eq!(seen, g.in_component(), "{at}: the component is not what the stored edges connect");
    }
}

/// After compaction the component is computed on what was kept, so every kept node can reach
/// every other; the parts keep the whole-body transitions (BPMG can do what SMG does);
/// compaction keeps the limits; and the graphs shrink.
#[test]
fn cmu_compacted_graphs_are_strongly_connected_and_keep_the_whole_body_transitions() {
    let Some((set, seg)) = cmu() else { return };
    for (threshold, max_per_target, max_per_node) in [(0.3, 1, 2), (0.3, 4, 10), (0.2, 1, 1)] {
        let config = BuildConfig { threshold, max_per_target, max_per_node, ..BuildConfig::default() };
        let (bpmg, smg) =
            GraphBuilder::new(&set, &seg).config(config.clone()).build_with_smg().expect("build");
        let (full_bpmg, full_smg) = GraphBuilder::new(&set, &seg)
            .config(config.clone().uncompacted())
            .build_with_smg()
            .expect("build");
        let at = |g: &PartGraph| format!("{} at {threshold}, limits {max_per_target}/{max_per_node}", g.part);
        for g in bpmg.parts().iter().chain(smg.parts()) {
            assert_strongly_connected(g, &at(g));
        }
        for (g, full) in
            bpmg.parts().iter().chain(smg.parts()).zip(full_bpmg.parts().iter().chain(full_smg.parts()))
        {
            assert!(g.transitions().len() <= full.transitions().len(), "{}", at(g));
            if max_per_node <= 3 {
                // Tight limits drop something from every graph.
                assert!(
                    g.stats.pruned_per_target + g.stats.pruned_per_node > 0,
                    "{}: nothing dropped",
                    at(g)
                );
                assert!(g.transitions().len() < full.transitions().len(), "{}", at(g));
            }
        }
        // The limits, on graphs without whole-body transitions (which count against none): per
        // node `max_per_node` and at most one more per other behaviour; per node and target clip
        // `max_per_target`, more than W frames apart.
        let pure = GraphBuilder::new(&set, &seg)
            .config(BuildConfig { include_whole_body: false, ..config.clone() })
            .build()
            .expect("build");
        let behaviours = bpmg.behaviours().len();
        for g in pure.parts().iter().chain(smg.parts()) {
            assert_strongly_connected(g, &at(g));
            for node in 0..g.node_count() {
                let (c, f) = g.node_clip_frame(node);
                let row = g.transitions_from(c, f);
                assert!(row.len() < max_per_node + behaviours, "{}: node {node}", at(g));
                for clip in 0..set.clips().len() as u32 {
                    let into: Vec<u32> =
                        row.iter().filter(|t| t.to_clip == clip).map(|t| t.to_frame).collect();
                    assert!(into.len() <= max_per_target, "{}: node {node}", at(g));
                    for (k, x) in into.iter().enumerate() {
                        assert!(
                            into[..k].iter().all(|y| y.abs_diff(*x) > config.window as u32),
                            "{}: node {node}",
                            at(g)
                        );
                    }
                }
            }
        }
        // Every SMG transition whose ends lie in a part's component is in that part's graph.
        for g in bpmg.parts() {
            for t in smg.parts()[0].transitions() {
                if g.contains(t.from_clip as usize, t.from_frame)
                    && g.contains(t.to_clip as usize, t.to_frame)
                {
                    let same =
                        |u: &&bpmg_core::Transition| (u.to_clip, u.to_frame) == (t.to_clip, t.to_frame);
                    assert!(
                        g.transitions_from(t.from_clip as usize, t.from_frame).iter().any(|u| same(&u)),
                        "{}: lost the whole-body transition {t:?}",
                        at(g)
                    );
                }
            }
        }
        // The file holds the compacted graphs exactly.
        for graphs in [&bpmg, &smg] {
            let mut bytes = Vec::new();
            graphs.save(&mut bytes).expect("save");
            assert_eq!(&GraphSet::load(&bytes).expect("load"), graphs);
        }
    }
}

#[test]
fn cmu_connectivity_grows_with_threshold() {
    let Some((set, seg)) = cmu() else { return };
    let (mut last_bpmg, mut last_smg) = (0, 0);
    let mut rows = Vec::new();
    for k in 1..=20 {
        let threshold = 0.02 * k as f32;
        let config = BuildConfig { threshold, ..BuildConfig::default() };
        let (bpmg, smg) = GraphBuilder::new(&set, &seg).config(config).build_with_smg().expect("build");
        let (b, s) = (bpmg.connected_behaviours().len(), smg.connected_behaviours().len());
        assert!(b >= last_bpmg && s >= last_smg, "connectivity fell at threshold {threshold}: {rows:?}");
        (last_bpmg, last_smg) = (b, s);
        rows.push((threshold, b, s));
    }
    eprintln!("threshold, BPMG, SMG connected behaviours: {rows:?}");
    // A loose threshold connects more than a tight one.
    assert!(last_bpmg > rows[0].1 && last_smg >= rows[0].2);
}

/// A writer that takes `room` bytes and then fails, like a full disk.
struct FullDisk {
    room: usize,
    taken: Vec<u8>,
}

impl std::io::Write for FullDisk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.taken.len() + buf.len() > self.room {
            return Err(std::io::Error::other("no space left"));
        }
        self.taken.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn saving_streams_the_payload_and_reports_a_failing_writer() {
    let (set, seg) = synthetic_set(60.0);
    let g = GraphBuilder::new(&set, &seg).threshold(0.08).build().expect("build");
    let mut bytes = Vec::new();
    g.save(&mut bytes).expect("save");
    // Enough room: the same bytes as into a Vec.
    let mut roomy = FullDisk { room: bytes.len(), taken: Vec::new() };
    g.save(&mut roomy).expect("save with just enough room");
    assert_eq!(roomy.taken, bytes);
    // Too little room anywhere (header, payload, checksum): an error, never a panic or a file
    // that claims to be whole.
    for room in [0, HEADER_LEN - 1, HEADER_LEN + 1, bytes.len() / 2, bytes.len() - 1] {
        let mut disk = FullDisk { room, taken: Vec::new() };
        assert!(matches!(g.save(&mut disk), Err(GraphFileError::Write(_))), "room {room}");
        assert!(GraphSet::load(&disk.taken).is_err(), "room {room}");
    }
}
