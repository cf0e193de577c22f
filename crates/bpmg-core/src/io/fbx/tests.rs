#![allow(clippy::unwrap_used)]

use std::path::Path;

use glam::{DAffine3, DQuat, DVec3, EulerRot, Vec3};

use super::*;

/// FBX time units per second.
const KTIME: i64 = 46_186_158_000;

/// An ASCII FBX 7.4 file: a chain `Hips -> Knee -> Foot` in centimetres, Y up, 30 fps, with a
/// pre- and a post-rotation on the knee, and a take `walk` of one second whose curves move the
/// hips along X (0 to 100 cm) and turn them about Y (0 to 90°). `bones: false` makes the
/// models plain nulls; `take: false` leaves the take without curves.
fn ascii_fbx(bones: bool, take: bool) -> String {
    let kind = if bones { "LimbNode" } else { "Null" };
    let attr = if bones {
        r#"NodeAttribute: 1001, "NodeAttribute::", "LimbNode" { TypeFlags: "Skeleton" }
	NodeAttribute: 1002, "NodeAttribute::", "LimbNode" { TypeFlags: "Skeleton" }
	NodeAttribute: 1003, "NodeAttribute::", "LimbNode" { TypeFlags: "Skeleton" }"#
    } else {
        ""
    };
    let attr_links =
        if bones { "C: \"OO\",1001,2001\n\tC: \"OO\",1002,2002\n\tC: \"OO\",1003,2003" } else { "" };
    let curves = if take {
        format!(
            r#"AnimationCurveNode: 3003, "AnimCurveNode::T", "" {{
		Properties70:  {{
			P: "d|X", "Number", "", "A",0
			P: "d|Y", "Number", "", "A",100
			P: "d|Z", "Number", "", "A",0
		}}
	}}
	AnimationCurve: 3004, "AnimCurve::", "" {{
		Default: 0
		KeyVer: 4008
		KeyTime: *2 {{ a: 0,{KTIME} }}
		KeyValueFloat: *2 {{ a: 0,100 }}
		KeyAttrFlags: *1 {{ a: 264 }}
		KeyAttrDataFloat: *4 {{ a: 0,0,0,0 }}
		KeyAttrRefCount: *1 {{ a: 2 }}
	}}
	AnimationCurveNode: 3005, "AnimCurveNode::R", "" {{
		Properties70:  {{
			P: "d|X", "Number", "", "A",0
			P: "d|Y", "Number", "", "A",0
			P: "d|Z", "Number", "", "A",0
		}}
	}}
	AnimationCurve: 3006, "AnimCurve::", "" {{
		Default: 0
		KeyVer: 4008
		KeyTime: *2 {{ a: 0,{KTIME} }}
		KeyValueFloat: *2 {{ a: 0,90 }}
		KeyAttrFlags: *1 {{ a: 264 }}
		KeyAttrDataFloat: *4 {{ a: 0,0,0,0 }}
		KeyAttrRefCount: *1 {{ a: 2 }}
	}}"#
        )
    } else {
        String::new()
    };
    let curve_links = if take {
        "C: \"OO\",3003,3002\n\tC: \"OP\",3003,2001, \"Lcl Translation\"\n\tC: \"OP\",3004,3003, \"d|X\"\n\tC: \"OO\",3005,3002\n\tC: \"OP\",3005,2001, \"Lcl Rotation\"\n\tC: \"OP\",3006,3005, \"d|Y\""
    } else {
        ""
    };
    format!(
        r#"; FBX 7.4.0 project file
FBXHeaderExtension:  {{
	FBXHeaderVersion: 1003
	FBXVersion: 7400
	Creator: "bpmg test"
}}
GlobalSettings:  {{
	Version: 1000
	Properties70:  {{
		P: "UpAxis", "int", "Integer", "",1
		P: "UpAxisSign", "int", "Integer", "",1
		P: "FrontAxis", "int", "Integer", "",2
		P: "FrontAxisSign", "int", "Integer", "",1
		P: "CoordAxis", "int", "Integer", "",0
		P: "CoordAxisSign", "int", "Integer", "",1
		P: "UnitScaleFactor", "double", "Number", "",1
		P: "TimeMode", "enum", "", "",6
	}}
}}
Objects:  {{
	{attr}
	Model: 2001, "Model::Hips", "{kind}" {{
		Version: 232
		Properties70:  {{
			P: "Lcl Translation", "Lcl Translation", "", "A",0,100,0
		}}
	}}
	Model: 2002, "Model::Knee", "{kind}" {{
		Version: 232
		Properties70:  {{
			P: "RotationActive", "bool", "", "",1
			P: "PreRotation", "Vector3D", "Vector", "",0,0,90
			P: "PostRotation", "Vector3D", "Vector", "",0,30,0
			P: "Lcl Translation", "Lcl Translation", "", "A",0,-50,0
			P: "Lcl Rotation", "Lcl Rotation", "", "A",10,0,0
		}}
	}}
	Model: 2003, "Model::Foot", "{kind}" {{
		Version: 232
		Properties70:  {{
			P: "Lcl Translation", "Lcl Translation", "", "A",50,0,20
		}}
	}}
	AnimationStack: 3001, "AnimStack::walk", "" {{
		Properties70:  {{
			P: "LocalStart", "KTime", "Time", "",0
			P: "LocalStop", "KTime", "Time", "",{KTIME}
		}}
	}}
	AnimationLayer: 3002, "AnimLayer::BaseLayer", "" {{
	}}
	{curves}
}}
Connections:  {{
	C: "OO",2001,0
	C: "OO",2002,2001
	C: "OO",2003,2002
	{attr_links}
	C: "OO",3002,3001
	{curve_links}
}}
"#
    )
}

fn deg(v: f64) -> f64 {
    v.to_radians()
}

/// The FBX transform formula without pivots: `T · Rpre · R · Rpost⁻¹`, Euler XYZ (X first).
fn fbx_local(t: DVec3, pre: DVec3, r: DVec3, post: DVec3) -> DAffine3 {
    let euler = |e: DVec3| DQuat::from_euler(EulerRot::ZYX, deg(e.z), deg(e.y), deg(e.x));
    DAffine3::from_rotation_translation(euler(pre) * euler(r) * euler(post).inverse(), t)
}

fn world_positions(skeleton: &Skeleton, clip: &Clip, frame: usize) -> Vec<Vec3> {
    let mut t = vec![Vec3::ZERO; skeleton.len()];
    let mut p = vec![Vec3::ZERO; skeleton.len()];
    clip.local_translations(skeleton, frame, &mut t);
    skeleton.local_to_model_positions(clip.rotations(frame), &t, &mut p);
    p
}

#[test]
fn ascii_fbx_pre_and_post_rotations_and_units() {
    let text = ascii_fbx(true, true);
    let (skeleton, clips) = parse(text.as_bytes(), Path::new("chain.fbx")).unwrap();
    let names: Vec<&str> = skeleton.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["Hips", "Knee", "Foot"]);
    assert_eq!(clips.len(), 1);
    let clip = &clips[0];
    assert_eq!(clip.name, "chain#walk");
    assert_eq!(clip.behaviour, "chain", "one take: the file stem");
    assert_eq!(clip.frames(), 31, "one second at 30 fps, both ends");
    assert!((clip.fps() - 30.0).abs() < 1e-6);
    for frame in [0, 10, 30] {
        let s = frame as f64 / 30.0;
        let hips = fbx_local(
            DVec3::new(100.0 * s, 100.0, 0.0),
            DVec3::ZERO,
            DVec3::new(0.0, 90.0 * s, 0.0),
            DVec3::ZERO,
        );
        let knee = hips
            * fbx_local(
                DVec3::new(0.0, -50.0, 0.0),
                DVec3::new(0.0, 0.0, 90.0),
                DVec3::new(10.0, 0.0, 0.0),
                DVec3::new(0.0, 30.0, 0.0),
            );
        let foot = knee * DAffine3::from_translation(DVec3::new(50.0, 0.0, 20.0));
        // Centimetres in the file, metres here.
        let expected = [hips, knee, foot].map(|m| (m.translation * 0.01).as_vec3());
        let got = world_positions(&skeleton, clip, frame);
        for (j, (e, g)) in expected.iter().zip(&got).enumerate() {
            assert!((*e - *g).length() < 1e-5, "frame {frame} joint {}: expected {e}, got {g}", names[j]);
        }
    }
}

#[test]
fn fast_world_transforms_match_the_scene_evaluation() {
    let text = ascii_fbx(true, true);
    let scene = load(text.as_bytes(), Path::new("chain.fbx"), false).unwrap();
    let bones = Bones::find(&scene, Path::new("chain.fbx")).unwrap();
    let stack = &scene.anim_stacks[0];
    let mut fast = vec![DAffine3::IDENTITY; bones.nodes.len()];
    let mut reference = fast.clone();
    for k in 0..=10 {
        let t = k as f64 / 10.0;
        bones.world_at(&stack.anim, t, &mut fast);
        bones.world_at_reference(&scene, &stack.anim, t, &mut reference, Path::new("chain.fbx")).unwrap();
        for (a, b) in fast.iter().zip(&reference) {
            assert!(a.abs_diff_eq(*b, 1e-9), "at {t} s: {a:?} vs {b:?}");
        }
    }
}

#[test]
fn walking_fbx_fast_path_matches_the_reference() {
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    let path = dir.join("Walking.fbx");
    let bytes = std::fs::read(&path).unwrap();
    let scene = load(&bytes, &path, false).unwrap();
    let bones = Bones::find(&scene, &path).unwrap();
    assert!(bones.plain_inheritance);
    assert_eq!(bones.nodes.len(), 65);
    let stack = &scene.anim_stacks[0];
    let mut fast = vec![DAffine3::IDENTITY; bones.nodes.len()];
    let mut reference = fast.clone();
    for f in 0..32 {
        let t = f as f64 / 30.0;
        bones.world_at(&stack.anim, t, &mut fast);
        bones.world_at_reference(&scene, &stack.anim, t, &mut reference, &path).unwrap();
        for (j, (a, b)) in fast.iter().zip(&reference).enumerate() {
            assert!(a.abs_diff_eq(*b, 1e-9), "frame {f} bone {}: {a:?} vs {b:?}", bones.names[j]);
        }
    }
}

fn message(result: Result<(Skeleton, Vec<Clip>), LoadError>) -> String {
    match result {
        Err(LoadError::Fbx { path, message }) => {
            assert_eq!(path, Path::new("bad.fbx"));
            message
        }
        Err(other) => panic!("expected an FBX error, got {other}"),
        Ok(_) => panic!("expected an error"),
    }
}

#[test]
fn errors_name_what_is_wrong() {
    let bad = Path::new("bad.fbx");
    assert!(message(parse(b"", bad)).contains("empty"));
    assert!(message(parse(b"HIERARCHY\nROOT Hips", bad)).contains("not an FBX file"));
    assert!(message(parse(ascii_fbx(false, true).as_bytes(), bad)).contains("no skeleton"));
    let no_curves = message(parse(ascii_fbx(true, false).as_bytes(), bad));
    assert!(no_curves.contains("`walk` has no animation curves"), "{no_curves}");
    let long = ascii_fbx(true, true).replace(
        &format!("\"LocalStop\", \"KTime\", \"Time\", \"\",{KTIME}"),
        &format!("\"LocalStop\", \"KTime\", \"Time\", \"\",{}", KTIME * 10_000),
    );
    let long = message(parse(long.as_bytes(), bad));
    assert!(long.contains("spans 300001 frames") && long.contains("frames per key"), "{long}");
    let mut truncated = b"Kaydara FBX Binary  \0\x1a\0".to_vec();
    truncated.extend_from_slice(&7400u32.to_le_bytes());
    truncated.extend_from_slice(&[0xff; 40]);
    assert!(message(parse(&truncated, bad)).contains("not a readable FBX file"));
}

#[test]
fn truncated_and_corrupted_walking_fbx_never_panic() {
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    let bytes = std::fs::read(dir.join("Walking.fbx")).unwrap();
    let bad = Path::new("bad.fbx");
    for cut in [30, 1000, bytes.len() / 2, bytes.len() - 10] {
        let _ = parse(&bytes[..cut], bad);
    }
    let mut state = 0x2545_f491_4f6c_dd1du64;
    for _ in 0..20 {
        let mut corrupt = bytes.clone();
        for _ in 0..50 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let at = (state as usize) % corrupt.len();
            corrupt[at] = (state >> 32) as u8;
        }
        if let Ok((skeleton, clips)) = parse(&corrupt, bad) {
            for clip in &clips {
                assert_eq!(clip.joint_count(), skeleton.len());
            }
        }
    }
}
