//! glTF reader and writer through the public API: the Khronos samples in `../shared/assets-src`,
//! write → read round trips, malformed files, and the Khronos validator on written files.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use std::path::{Path, PathBuf};

use bpmg_core::clip::TranslationTrack;
use bpmg_core::io::gltf::{SAMPLE_FPS, parse, read_file, write_glb, write_glb_file};
use bpmg_core::{Clip, Joint, LoadError, Skeleton};
use glam::{Quat, Vec3};
use serde_json::Value;

fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
}

/// The GLB JSON chunk, split by hand so that the test does not share the reader's code.
fn glb_json(bytes: &[u8]) -> Value {
    assert_eq!(&bytes[..4], b"glTF");
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    assert_eq!(&bytes[16..20], b"JSON");
    serde_json::from_slice(&bytes[20..20 + len]).unwrap()
}

/// The GLB binary chunk.
fn glb_bin(bytes: &[u8]) -> &[u8] {
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let at = 20 + json_len;
    let len = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    assert_eq!(&bytes[at + 4..at + 8], b"BIN\0");
    &bytes[at + 8..at + 8 + len]
}

fn assert_quat_near(a: Quat, b: Quat, tol: f32, what: &str) {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    let d = (Vec3::new(a.x - b.x, a.y - b.y, a.z - b.z).abs().max_element()).max((a.w - b.w).abs());
    assert!(d <= tol, "{what}: {a:?} vs {b:?} (difference {d})");
}

fn gltf_message(result: Result<(Skeleton, Vec<Clip>), LoadError>) -> String {
    match result {
        Err(LoadError::Gltf { message, .. }) => message,
        Err(other) => panic!("expected a glTF error, got {other}"),
        Ok((s, c)) => panic!("expected an error, read {} joints and {} clips", s.len(), c.len()),
    }
}

#[test]
fn fox_has_24_joints_and_three_clips_as_long_as_its_keys() {
    let Some(dir) = bpmg_testing::assets_src_dir() else {
        eprintln!("notice: ../shared/assets-src not found; skipping");
        return;
    };
    let path = dir.join("Fox.glb");
    let (skeleton, clips) = read_file(&path).expect("Fox.glb reads");
    assert_eq!(skeleton.len(), 24);
    assert_eq!(skeleton.joint(0).name, "_rootJoint");
    assert_eq!(skeleton.joint(1).name, "b_Root_00");
    assert!(skeleton.find("b_RightFoot02_022").is_some());
    for (j, joint) in skeleton.joints().iter().enumerate().skip(1) {
        assert!(joint.parent.is_some_and(|p| p < j));
    }
    // The independent reading: the last key time of each animation, from the JSON.
    let json = glb_json(&std::fs::read(&path).unwrap());
    let ends: Vec<(String, f64)> = json["animations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            let end = a["samplers"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| json["accessors"][s["input"].as_u64().unwrap() as usize]["max"][0].as_f64().unwrap())
                .fold(0.0, f64::max);
            (a["name"].as_str().unwrap().to_owned(), end)
        })
        .collect();
    let names: Vec<&str> = clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Fox#Survey", "Fox#Walk", "Fox#Run"]);
    let behaviours: Vec<&str> = clips.iter().map(|c| c.behaviour.as_str()).collect();
    assert_eq!(behaviours, ["survey", "walk", "run"]);
    for ((clip, (name, end)), nominal) in clips.iter().zip(&ends).zip([3.42, 0.71, 1.16]) {
        assert_eq!(clip.fps(), SAMPLE_FPS);
        assert_eq!(clip.joint_count(), 24);
        let sampled = (clip.frames() - 1) as f64 / f64::from(clip.fps());
        assert!((sampled - end).abs() <= 1.0 / 60.0 + 1e-6, "{name}: {sampled} s sampled, last key {end} s");
        assert!((end - nominal).abs() < 0.01, "{name}: last key {end} s, README says {nominal} s");
    }
    // The fox walks: the motion root moves or some joint turns within the clip.
    let walk = &clips[1];
    let turned = (0..skeleton.len())
        .any(|j| walk.rotations(0)[j].dot(walk.rotations(walk.frames() / 2)[j]).abs() < 0.999);
    assert!(turned, "the walk clip should rotate some joint");
}

#[test]
fn simple_skin_rotation_matches_hand_computed_slerp() {
    let Some(dir) = bpmg_testing::assets_src_dir() else {
        eprintln!("notice: ../shared/assets-src not found; skipping");
        return;
    };
    let (skeleton, clips) = read_file(&dir.join("SimpleSkin.gltf")).expect("SimpleSkin.gltf reads");
    assert_eq!(skeleton.len(), 2);
    assert_eq!(skeleton.joint(0).name, "node1");
    assert_eq!(skeleton.joint(1).name, "node2");
    assert_eq!(skeleton.parent(1), Some(0));
    assert!((skeleton.joint(0).offset - Vec3::Y).length() < 1e-6);
    assert_eq!(skeleton.joint(1).offset, Vec3::ZERO);
    assert_eq!(clips.len(), 1);
    let clip = &clips[0];
    assert_eq!(clip.name, "SimpleSkin#0");
    assert_eq!(clip.behaviour, "SimpleSkin");
    assert_eq!(clip.frames(), 331, "5.5 s at 60 fps, both ends included");
    assert!(((clip.frames() - 1) as f32 / clip.fps() - 5.5).abs() < 1e-5);
    // The file's keys 1 and 2 (t = 0.5 s and 1.0 s) for node 2 are (0, 0, 0.383, 0.924) and
    // (0, 0, 0.707, 0.707): rotations about Z by half-angles atan2(0.383, 0.924) and π/4.
    let h1 = 0.383f32.atan2(0.924);
    let h2 = std::f32::consts::FRAC_PI_4;
    let about_z = |half: f32| Quat::from_xyzw(0.0, 0.0, half.sin(), half.cos());
    assert_quat_near(clip.rotations(30)[1], about_z(h1), 1e-5, "t = 0.5 s is key 1");
    // t = 0.75 s lies halfway between keys 1 and 2; slerp halves the angle between them.
    assert_quat_near(clip.rotations(45)[1], about_z(0.5 * (h1 + h2)), 1e-5, "t = 0.75 s");
    // t = 7/60 s is 7/30 of the way from key 0 (identity) to key 1.
    assert_quat_near(clip.rotations(7)[1], about_z(h1 * 7.0 / 30.0), 1e-5, "t = 7/60 s");
    // Node 1 has no channel and keeps its rest rotation; the root does not move.
    assert!(clip.rotations(45)[0].abs_diff_eq(Quat::IDENTITY, 1e-6));
    assert!(clip.root_translations().iter().all(|t| (*t - Vec3::Y).length() < 1e-6));
}

/// A small skeleton with a rest rotation and an end site, and a clip that moves every joint
/// and carries a translation track.
fn sample_motion(frames: usize, fps: f32) -> (Skeleton, Clip) {
    let mut left = Joint::new("LeftLeg", Some(0), Vec3::new(1.0, -4.0, 0.0));
    left.end_sites.push(Vec3::new(0.0, -4.0, 0.5));
    let spine = Joint {
        rest_rotation: Quat::from_rotation_x(0.3),
        ..Joint::new("Spine", Some(0), Vec3::new(0.0, 3.0, 0.0))
    };
    let mut head = Joint::new("Head", Some(1), Vec3::new(0.0, 4.0, 0.0));
    head.end_sites.push(Vec3::new(0.0, 1.5, 0.0));
    let joints = vec![
        Joint::new("Hips", None, Vec3::new(0.0, 9.0, 0.0)),
        spine,
        head,
        left,
        Joint::new("RightLeg", Some(0), Vec3::new(-1.0, -4.0, 0.0)),
    ];
    let skeleton = Skeleton::new(joints, 0).unwrap();
    let mut rotations = Vec::new();
    for f in 0..frames {
        let t = f as f32 / fps;
        for j in 0..skeleton.len() {
            let q = Quat::from_euler(
                glam::EulerRot::ZYX,
                0.7 * t + j as f32,
                0.4 * (3.0 * t).sin(),
                0.2 * j as f32,
            );
            // Alternate signs: the same rotations, as files may store them.
            rotations.push(if (f + j) % 3 == 0 { -q } else { q });
        }
    }
    let root = (0..frames)
        .map(|f| Vec3::new(0.1 * f as f32, 9.0 + 0.2 * (f as f32).sin(), -0.05 * f as f32))
        .collect();
    let track = TranslationTrack {
        joint: 1,
        values: (0..frames).map(|f| Vec3::new(0.0, 3.0 + 0.01 * f as f32, 0.0)).collect(),
    };
    let clip = Clip::new("sample", "walk", fps, skeleton.len(), root, rotations, vec![track]).unwrap();
    (skeleton, clip)
}

fn write_to_vec(skeleton: &Skeleton, clip: &Clip) -> Vec<u8> {
    let mut bytes = Vec::new();
    write_glb(skeleton, clip, &mut bytes).unwrap();
    bytes
}

#[test]
fn write_then_read_gives_the_same_skeleton_and_poses() {
    let (skeleton, clip) = sample_motion(25, 60.0);
    let bytes = write_to_vec(&skeleton, &clip);
    let (read, clips) = parse(&bytes, Path::new("out/round.glb"), None).expect("written file reads");
    assert_eq!(read.len(), skeleton.len());
    for (a, b) in read.joints().iter().zip(skeleton.joints()) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.parent, b.parent);
        assert!((a.offset - b.offset).length() < 1e-5, "{}: offset {} vs {}", a.name, a.offset, b.offset);
        assert_quat_near(a.rest_rotation, b.rest_rotation, 1e-6, &a.name);
    }
    assert_eq!(read.root(), 0);
    assert_eq!(clips.len(), 1);
    let back = &clips[0];
    assert_eq!(back.name, "round#sample");
    assert_eq!(back.frames(), clip.frames());
    for f in 0..clip.frames() {
        assert!((back.root_translation(f) - clip.root_translation(f)).length() < 1e-4, "frame {f}");
        for j in 0..skeleton.len() {
            assert_quat_near(
                back.rotations(f)[j],
                clip.rotations(f)[j],
                1e-4,
                &format!("frame {f} joint {j}"),
            );
        }
    }
    assert_eq!(back.translation_tracks().len(), 1);
    assert_eq!(back.translation_tracks()[0].joint, 1);
    for (a, b) in back.translation_tracks()[0].values.iter().zip(&clip.translation_tracks()[0].values) {
        assert!((*a - *b).length() < 1e-4);
    }
}

#[test]
fn a_30_fps_clip_is_read_back_at_60_fps_with_its_frames_on_even_samples() {
    let (skeleton, clip) = sample_motion(11, 30.0);
    let (_, clips) = parse(&write_to_vec(&skeleton, &clip), Path::new("slow.glb"), None).unwrap();
    let back = &clips[0];
    assert_eq!(back.frames(), 21);
    for f in 0..clip.frames() {
        assert!((back.root_translation(2 * f) - clip.root_translation(f)).length() < 1e-4);
        for j in 0..skeleton.len() {
            assert_quat_near(back.rotations(2 * f)[j], clip.rotations(f)[j], 1e-4, &format!("frame {f}"));
        }
    }
    // Odd samples lie between two keys: LINEAR slerp of the neighbours.
    let mid = bpmg_core::clip::slerp_short(clip.rotations(3)[2], clip.rotations(4)[2], 0.5);
    assert_quat_near(back.rotations(7)[2], mid, 1e-4, "halfway sample");
}

#[test]
fn a_static_top_joint_above_a_moving_hips_keeps_the_hips_as_motion_root() {
    let joints = vec![
        Joint::new("Root", None, Vec3::ZERO),
        Joint::new("Hips", Some(0), Vec3::new(0.0, 9.0, 0.0)),
        Joint::new("Leg", Some(1), Vec3::new(0.0, -9.0, 0.0)),
    ];
    let skeleton = Skeleton::new(joints, 1).unwrap();
    let frames = 6;
    let rotations = (0..frames)
        .flat_map(|f| {
            [Quat::IDENTITY, Quat::from_rotation_y(0.1 * f as f32), Quat::from_rotation_x(0.2 * f as f32)]
        })
        .collect();
    let root = (0..frames).map(|f| Vec3::new(f as f32, 9.0, 0.0)).collect();
    let clip = Clip::new("c", "walk", 60.0, 3, root, rotations, vec![]).unwrap();
    let (read, clips) = parse(&write_to_vec(&skeleton, &clip), Path::new("r.glb"), None).unwrap();
    assert_eq!(read.root(), 1, "the moving child is the motion root");
    assert!((clips[0].root_translation(5) - Vec3::new(5.0, 9.0, 0.0)).length() < 1e-5);
    assert!(clips[0].translation_tracks().is_empty());
}

#[test]
fn written_file_has_a_skin_with_inverse_bind_matrices_and_a_bounded_skinned_mesh() {
    let (skeleton, clip) = sample_motion(5, 60.0);
    let bytes = write_to_vec(&skeleton, &clip);
    let json = glb_json(&bytes);
    let bin = glb_bin(&bytes);
    let floats = |accessor: &Value| -> Vec<f32> {
        let view = &json["bufferViews"][accessor["bufferView"].as_u64().unwrap() as usize];
        let start = view["byteOffset"].as_u64().unwrap() as usize;
        let len = view["byteLength"].as_u64().unwrap() as usize;
        bin[start..start + len].chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect()
    };
    let skin = &json["skins"][0];
    assert_eq!(skin["joints"].as_array().unwrap().len(), skeleton.len());
    let ibm = floats(&json["accessors"][skin["inverseBindMatrices"].as_u64().unwrap() as usize]);
    // Rest model transforms by hand: every rest rotation is identity except the spine's, and
    // nothing below the spine but the head.
    let spine = Quat::from_rotation_x(0.3);
    let rest = [
        glam::Mat4::from_translation(Vec3::new(0.0, 9.0, 0.0)),
        glam::Mat4::from_rotation_translation(spine, Vec3::new(0.0, 12.0, 0.0)),
        glam::Mat4::from_rotation_translation(
            spine,
            Vec3::new(0.0, 12.0, 0.0) + spine * Vec3::new(0.0, 4.0, 0.0),
        ),
        glam::Mat4::from_translation(Vec3::new(1.0, 5.0, 0.0)),
        glam::Mat4::from_translation(Vec3::new(-1.0, 5.0, 0.0)),
    ];
    for (j, m) in rest.iter().enumerate() {
        let inverse = glam::Mat4::from_cols_slice(&ibm[16 * j..16 * j + 16]);
        assert!((inverse * *m).abs_diff_eq(glam::Mat4::IDENTITY, 1e-5), "joint {j}");
    }
    let primitive = &json["meshes"][0]["primitives"][0];
    let position = &json["accessors"][primitive["attributes"]["POSITION"].as_u64().unwrap() as usize];
    let positions = floats(position);
    let (min, max) = (&position["min"], &position["max"]);
    for p in positions.chunks_exact(3) {
        for c in 0..3 {
            assert!(p[c] >= min[c].as_f64().unwrap() as f32 && p[c] <= max[c].as_f64().unwrap() as f32);
        }
    }
    // The capsules reach past the head's end site by their radius (2 % of the rest height):
    // between r·cos(0.3) (the pole, along the tilted bone) and r (the sphere's top).
    let r = 0.02 * skeleton.rest_height();
    let tip_y = 12.0 + (4.0 + 1.5) * 0.3f32.cos();
    let top = max[1].as_f64().unwrap() as f32;
    assert!(
        top >= tip_y + r * 0.3f32.cos() - 1e-4 && top <= tip_y + r + 1e-4,
        "{max}, tip at {tip_y}, r {r}"
    );
    // Sideways the left foot capsule reaches x = 1 + r at most, and at least 1 + r·cos(45°).
    let side = max[0].as_f64().unwrap() as f32;
    assert!(side >= 1.0 + r * 0.7 && side <= 1.0 + r + 1e-4, "{max}");
    let weights = floats(&json["accessors"][primitive["attributes"]["WEIGHTS_0"].as_u64().unwrap() as usize]);
    assert!(weights.chunks_exact(4).all(|w| (w.iter().sum::<f32>() - 1.0).abs() < 1e-6));
    let animation = &json["animations"][0];
    assert_eq!(
        animation["channels"].as_array().unwrap().len(),
        skeleton.len() + 2,
        "rotations, root, one track"
    );
    let input = &json["accessors"][animation["samplers"][0]["input"].as_u64().unwrap() as usize];
    assert_eq!(input["max"][0].as_f64().unwrap() as f32, 4.0 / 60.0);
}

#[test]
fn external_buffers_are_read_relative_to_the_base_folder() {
    let Some(dir) = bpmg_testing::assets_src_dir() else {
        eprintln!("notice: ../shared/assets-src not found; skipping");
        return;
    };
    // SimpleSkin with its data: URIs moved to .bin files beside the .gltf.
    let mut json: Value =
        serde_json::from_slice(&std::fs::read(dir.join("SimpleSkin.gltf")).unwrap()).unwrap();
    let out = bpmg_testing::ScratchDir::new("gltf-external");
    for (i, buffer) in json["buffers"].as_array_mut().unwrap().iter_mut().enumerate() {
        let uri = buffer["uri"].as_str().unwrap();
        let data = decode_base64(uri.split_once(',').unwrap().1);
        let name = format!("buffer {i}.bin");
        std::fs::write(out.join(&name), data).unwrap();
        buffer["uri"] = Value::from(name.replace(' ', "%20"));
    }
    let text = serde_json::to_vec(&json).unwrap();
    let path = out.join("skin.gltf");
    std::fs::write(&path, &text).unwrap();
    let (skeleton, clips) = read_file(&path).expect("external buffers read");
    assert_eq!(skeleton.len(), 2);
    assert_eq!(clips[0].frames(), 331);
    let message = gltf_message(parse(&text, &path, None));
    assert!(message.contains("external"), "{message}");
}

fn decode_base64(text: &str) -> Vec<u8> {
    let alphabet = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut bits = 0u32;
    let mut n = 0;
    let mut out = Vec::new();
    for c in text.bytes().filter(|&c| c != b'=') {
        bits = (bits << 6) | alphabet.iter().position(|&a| a == c).unwrap() as u32;
        n += 6;
        if n >= 8 {
            n -= 8;
            out.push((bits >> n) as u8);
        }
    }
    out
}

fn simple_skin_json() -> Option<Value> {
    let dir = bpmg_testing::assets_src_dir()?;
    Some(serde_json::from_slice(&std::fs::read(dir.join("SimpleSkin.gltf")).unwrap()).unwrap())
}

fn parse_json(json: &Value) -> Result<(Skeleton, Vec<Clip>), LoadError> {
    parse(&serde_json::to_vec(json).unwrap(), Path::new("broken.gltf"), None)
}

#[test]
fn malformed_files_give_errors_that_say_what_is_wrong() {
    let (skeleton, clip) = sample_motion(4, 60.0);
    let glb = write_to_vec(&skeleton, &clip);
    let p = Path::new("broken.glb");
    // Every truncation of a valid file.
    for len in 0..glb.len() {
        assert!(parse(&glb[..len], p, None).is_err(), "truncated to {len} bytes");
    }
    let mut bad_magic = glb.clone();
    bad_magic[..4].copy_from_slice(b"glTX");
    gltf_message(parse(&bad_magic, p, None));
    let mut bad_version = glb.clone();
    bad_version[4] = 1;
    assert!(gltf_message(parse(&bad_version, p, None)).contains("version"));
    let mut short_length = glb.clone();
    short_length[8..12].copy_from_slice(&4u32.to_le_bytes());
    assert!(gltf_message(parse(&short_length, p, None)).contains("length"));
    assert!(gltf_message(parse(b"{\"asset\": {\"version\": ", p, None)).contains("invalid glTF"));
    assert!(gltf_message(parse(b"\xff\xfe garbage", p, None)).contains("invalid glTF"));
    assert!(gltf_message(parse(b"", p, None)).contains("invalid glTF"));

    let Some(json) = simple_skin_json() else {
        eprintln!("notice: ../shared/assets-src not found; skipping the edited-sample cases");
        return;
    };
    type Edit = fn(&mut Value);
    let cases: [(&str, Edit, &str); 12] = [
        ("accessor past its view", |j| j["accessors"][6]["count"] = 100.into(), "do not fit"),
        ("view past its buffer", |j| j["bufferViews"][4]["byteLength"] = 4000.into(), "past the end"),
        ("buffer shorter than byteLength", |j| j["buffers"][3]["byteLength"] = 241.into(), "byteLength"),
        (
            "cubic spline",
            |j| j["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE".into(),
            "CUBICSPLINE",
        ),
        (
            "no skin",
            |j| {
                j.as_object_mut().unwrap().remove("skins");
                j["nodes"][0].as_object_mut().unwrap().remove("skin");
            },
            "no skin",
        ),
        (
            "bad base64",
            |j| j["buffers"][3]["uri"] = "data:application/octet-stream;base64,@@@@".into(),
            "base64",
        ),
        ("input count differs", |j| j["accessors"][5]["count"] = 11.into(), "output values"),
        (
            "input of the wrong type",
            |j| j["animations"][0]["samplers"][0]["input"] = 6.into(),
            "expected one of [Scalar]",
        ),
        ("rotation as VEC3", |j| j["accessors"][6]["type"] = "VEC3".into(), "expected one of [Vec4]"),
        (
            "node with two parents",
            |j| j["nodes"][2]["children"] = serde_json::json!([1]),
            "more than one parent",
        ),
        ("joint twice", |j| j["skins"][0]["joints"] = serde_json::json!([1, 2, 2]), "twice"),
        ("missing node", |j| j["skins"][0]["joints"] = serde_json::json!([1, 9]), "invalid glTF"),
    ];
    for (what, edit, expected) in cases {
        let mut broken = json.clone();
        edit(&mut broken);
        let message = gltf_message(parse_json(&broken));
        assert!(message.contains(expected), "{what}: `{message}` should contain `{expected}`");
    }
    // Decreasing key times: swap two keys of the input in the base64 payload.
    let mut broken = json.clone();
    let uri = broken["buffers"][3]["uri"].as_str().unwrap().to_owned();
    let mut data = decode_base64(uri.split_once(',').unwrap().1);
    data.swap(4, 8);
    data[4..8].copy_from_slice(&7.0f32.to_le_bytes());
    broken["buffers"][3]["uri"] =
        Value::from(format!("data:application/gltf-buffer;base64,{}", encode_base64(&data)));
    assert!(gltf_message(parse_json(&broken)).contains("increasing"));
}

fn encode_base64(data: &[u8]) -> String {
    let alphabet = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in data.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let v = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(alphabet[(v >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[test]
fn random_corruption_never_panics() {
    let (skeleton, clip) = sample_motion(3, 60.0);
    let mut inputs = vec![write_to_vec(&skeleton, &clip)];
    if let Some(json) = simple_skin_json() {
        inputs.push(serde_json::to_vec(&json).unwrap());
    }
    // A fixed-seed xorshift, so a failure reproduces.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut errors = 0;
    for input in &inputs {
        for _ in 0..1500 {
            let mut bytes = input.clone();
            for _ in 0..1 + next() % 4 {
                let at = (next() % bytes.len() as u64) as usize;
                bytes[at] = next() as u8;
            }
            // Reaching the next line for every corruption is the assertion.
            errors += usize::from(parse(&bytes, Path::new("fuzz.glb"), None).is_err());
        }
    }
    assert!(errors > 0, "some corruptions must be detected");
}

/// A CMU clip when the BVH reader can read it, else the hand-made sample.
fn validator_motion() -> (Skeleton, Clip, String) {
    if let Some(cmu) = bpmg_testing::cmu_dir() {
        match bpmg_core::io::bvh::read_file(&cmu.join("walk.bvh")) {
            Ok((skeleton, clip)) => {
                let clip = clip.slice(0..clip.frames().min(240));
                return (skeleton, clip, "CMU walk.bvh".into());
            }
            Err(e) => eprintln!(
                "notice: the BVH reader cannot read walk.bvh yet ({e}); validating a hand-made clip"
            ),
        }
    }
    let (s, c) = sample_motion(30, 60.0);
    (s, c, "hand-made sample".into())
}

#[test]
fn khronos_validator_reports_no_errors_on_a_written_file() {
    let tool = bpmg_testing::workspace_root().join("tools").join("gltf-validate");
    if !tool.join("node_modules").is_dir() {
        assert!(
            !ci(),
            "tools/gltf-validate/node_modules is missing: run `npm ci` there (CI must run the validator)"
        );
        eprintln!("notice: tools/gltf-validate/node_modules not found (run `npm install` there); skipping");
        return;
    }
    let mut motions = vec![validator_motion()];
    // The fox: rest rotations on every joint and bone tips from its mesh.
    if let Some(dir) = bpmg_testing::assets_src_dir() {
        let (skeleton, clips) = read_file(&dir.join("Fox.glb")).unwrap();
        motions.push((skeleton, clips[1].clone(), "Fox walk".into()));
    }
    for (i, (skeleton, clip, what)) in motions.into_iter().enumerate() {
        validate(&tool, &skeleton, &clip, &what, i);
    }
}

fn validate(tool: &Path, skeleton: &Skeleton, clip: &Clip, what: &str, i: usize) {
    let out: PathBuf = std::env::temp_dir().join(format!("bpmg-validate-{}-{i}.glb", std::process::id()));
    write_glb_file(&out, skeleton, clip).unwrap();
    let result = std::process::Command::new("node").arg(tool.join("validate.js")).arg(&out).output();
    let output = match result {
        Ok(output) => output,
        Err(e) => {
            assert!(!ci(), "cannot run node: {e}");
            eprintln!("notice: cannot run node ({e}); skipping");
            return;
        }
    };
    std::fs::remove_file(&out).unwrap();
    let report: Value = serde_json::from_slice(&output.stdout).expect("the validator prints a JSON report");
    let issues = &report["issues"];
    assert_eq!(issues["numErrors"], 0, "{what}: {}", serde_json::to_string_pretty(issues).unwrap());
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    eprintln!("validator on {what}: {}", String::from_utf8_lossy(&output.stderr).trim());
}
