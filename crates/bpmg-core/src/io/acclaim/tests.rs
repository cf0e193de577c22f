#![allow(clippy::unwrap_used)]

use std::path::Path;

use glam::{Quat, Vec3};

use super::*;

/// A root, a two-bone leg (the femur turned by its axis) and a spine bone, in degrees.
const ASF: &str = "# test skeleton
:version 1.10
:name test
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
  anything goes here
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lfemur
     direction 0 -1 0
     length 4
     axis 0 0 20  XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-inf inf)
  end
  begin
     id 2
     name ltibia
     direction 0 -1 0
     length 3
     axis 0 0 0 XYZ
    dof rx
    limits (-10 170)
  end
  begin
     id 3
     name lowerback
     direction 0 1 0
     length 2
     axis 0 0 0 XYZ
  end
:hierarchy
  begin
    root lfemur lowerback
    lfemur ltibia
  end
";

fn asf() -> Asf {
    Asf::parse(ASF.as_bytes(), Path::new("t.asf")).unwrap()
}

fn amc(frames: &[&str]) -> String {
    let mut s = String::from(":FULLY-SPECIFIED\n:DEGREES\n");
    for (k, f) in frames.iter().enumerate() {
        s.push_str(&format!("{}\n{f}", k + 1));
    }
    s
}

const FRAME: &str = "root 1 2 3 0 90 0\nlfemur 10 0 0\nltibia 45\n";

#[test]
fn the_skeleton_starts_each_bone_at_its_parents_end() {
    let a = asf();
    let s = a.skeleton();
    let names: Vec<&str> = s.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["root", "lfemur", "ltibia", "lowerback"]);
    assert_eq!(s.root(), 0);
    // The root's children start at the root; the tibia at the femur's end.
    assert_eq!(s.joints()[1].offset, Vec3::ZERO);
    assert_eq!(s.joints()[3].offset, Vec3::ZERO);
    assert!((s.joints()[2].offset - Vec3::new(0.0, -4.0, 0.0)).length() < 1e-6);
    // Leaves carry their own end.
    assert!((s.joints()[2].end_sites[0] - Vec3::new(0.0, -3.0, 0.0)).length() < 1e-6);
    assert!((s.joints()[3].end_sites[0] - Vec3::new(0.0, 2.0, 0.0)).length() < 1e-6);
    assert!(s.joints()[1].end_sites.is_empty());
    assert_eq!(a.length_unit(), 0.45);
    assert!(a.describe_units().contains("5.64 cm"), "{}", a.describe_units());
}

#[test]
fn a_bone_turns_by_c_m_c_inverse_with_the_first_axis_first() {
    let a = asf();
    let clip = a.parse_amc(amc(&[FRAME]).as_bytes(), Path::new("t_01.amc"), 120.0).unwrap();
    assert_eq!(
        (clip.frames(), clip.fps(), clip.name.as_str(), clip.behaviour.as_str()),
        (1, 120.0, "t_01", "t_01")
    );
    assert_eq!(clip.root_translation(0), Vec3::new(1.0, 2.0, 3.0));
    let r = clip.rotations(0);
    // Root: RX 0, RY 90, RZ 0 about world axes (C = identity).
    assert!(r[0].angle_between(Quat::from_rotation_y(90f32.to_radians())) < 1e-6);
    // Femur: C = Rz(20°), M = Rx(10°): C · M · C⁻¹.
    let c = Quat::from_rotation_z(20f32.to_radians());
    let expected = c * Quat::from_rotation_x(10f32.to_radians()) * c.inverse();
    assert!(r[1].angle_between(expected) < 1e-6);
    assert!(r[2].angle_between(Quat::from_rotation_x(45f32.to_radians())) < 1e-6);
    assert_eq!(r[3], Quat::IDENTITY);
    // Order: `rx ry rz` is Rz · Ry · Rx (x turns first).
    let b = a.parse_amc(
        amc(&["root 0 0 0 30 40 50\nlfemur 0 0 0\nltibia 0\n"]).as_bytes(),
        Path::new("o.amc"),
        120.0,
    );
    let q = b.unwrap().rotations(0)[0];
    let zyx = Quat::from_rotation_z(50f32.to_radians())
        * Quat::from_rotation_y(40f32.to_radians())
        * Quat::from_rotation_x(30f32.to_radians());
    assert!(q.angle_between(zyx) < 1e-5);
    // Radians in the header.
    let rad = ":RADIANS\n1\nroot 0 0 0 0 1.5707963 0\nlfemur 0 0 0\nltibia 0\n";
    let q = a.parse_amc(rad.as_bytes(), Path::new("r.amc"), 60.0).unwrap().rotations(0)[0];
    assert!(q.angle_between(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2)) < 1e-6);
}

#[test]
fn translation_and_length_dofs_move_the_bones() {
    let text = ASF.replace("    dof rx\n    limits (-10 170)\n", "    dof rx tx l\n");
    let a = Asf::parse(text.as_bytes(), Path::new("t.asf")).unwrap();
    // The tibia's tx moves it along its axis frame; its `l` has no child to move (a leaf).
    let clip = a.parse_amc(
        amc(&["root 0 0 0 0 0 0\nlfemur 0 0 0\nltibia 0 0.5 2\n"]).as_bytes(),
        Path::new("m.amc"),
        120.0,
    );
    let clip = clip.unwrap();
    let track = clip.translation_tracks().iter().find(|t| t.joint == 2).unwrap();
    assert!((track.values[0] - Vec3::new(0.5, -4.0, 0.0)).length() < 1e-6, "{:?}", track.values[0]);
    // A femur that lengthens moves the tibia along the femur's direction.
    let text = ASF
        .replace("    dof rx ry rz\n", "    dof rx ry rz l\n")
        .replace("    limits (-160.0 20.0)\n           (-70.0 70.0)\n           (-inf inf)\n", "");
    let a = Asf::parse(text.as_bytes(), Path::new("t.asf")).unwrap();
    let clip = a.parse_amc(
        amc(&["root 0 0 0 0 0 0\nlfemur 0 0 0 1.5\nltibia 0\n"]).as_bytes(),
        Path::new("l.amc"),
        120.0,
    );
    let track = clip.unwrap().translation_tracks().iter().find(|t| t.joint == 2).unwrap().clone();
    assert!((track.values[0] - Vec3::new(0.0, -5.5, 0.0)).length() < 1e-6, "{:?}", track.values[0]);
}

fn asf_error(text: &str) -> String {
    Asf::parse(text.as_bytes(), Path::new("bad.asf")).unwrap_err().to_string()
}

fn amc_error(text: &str) -> String {
    asf().parse_amc(text.as_bytes(), Path::new("bad.amc"), 120.0).unwrap_err().to_string()
}

#[test]
fn malformed_asf_files_name_the_line_the_bone_and_what_was_expected() {
    // Truncated inside a bone block.
    let cut = &ASF[..ASF.find("name ltibia").unwrap()];
    let e = asf_error(cut);
    assert!(
        e.starts_with("bad.asf:") && e.contains("unexpected end of file, expected `end` of the bone block"),
        "{e}"
    );
    // No hierarchy at all.
    let e = asf_error(&ASF[..ASF.find(":hierarchy").unwrap()]);
    assert!(e.contains("no `:hierarchy` section"), "{e}");
    // A cycle: two bones each the other's child, not reached from the root.
    let cycle = ASF.replace("    lfemur ltibia\n", "    lfemur ltibia\n    ltibia lfemur\n");
    let e = asf_error(&cycle);
    assert!(e.contains("bone `lfemur` is listed as a child of `root` and of `ltibia`"), "{e}");
    let cycle = ASF.replace(
        "    root lfemur lowerback\n    lfemur ltibia\n",
        "    root lowerback\n    lfemur ltibia\n    ltibia lfemur\n",
    );
    let e = asf_error(&cycle);
    assert!(e.contains("has no parent in the hierarchy"), "{e}");
    // A bone without a parent.
    let orphan = ASF.replace("    lfemur ltibia\n", "");
    let e = asf_error(&orphan);
    assert!(e.contains("bone `ltibia` has no parent in the hierarchy"), "{e}");
    // Located at the bone's `begin`, two lines above its name.
    let line = ASF.lines().position(|l| l.contains("name ltibia")).unwrap() + 1 - 2;
    assert!(e.starts_with(&format!("bad.asf:{line}:")), "{e}");
    // An unknown bone in the hierarchy, with its line and column.
    let e = asf_error(&ASF.replace("    lfemur ltibia\n", "    lfemur lshin\n"));
    let line = ASF.lines().position(|l| l == "    lfemur ltibia").unwrap() + 1;
    assert!(e.starts_with(&format!("bad.asf:{line}:12: `lshin` is not a bone")), "{e}");
    // NaN, a bad dof, a bad axis order, a bad angle unit, a missing field, bad limits.
    let e = asf_error(&ASF.replace("length 4", "length nan"));
    assert!(e.contains("`nan` is not a finite number"), "{e}");
    let e = asf_error(&ASF.replace("dof rx\n", "dof rq\n"));
    assert!(e.contains("bone `ltibia`: `rq` is not a degree of freedom"), "{e}");
    let e = asf_error(&ASF.replace("axis 0 0 20  XYZ", "axis 0 0 20  XYX"));
    assert!(e.contains("`XYX` is not an axis order"), "{e}");
    let e = asf_error(&ASF.replace("angle deg", "angle grad"));
    assert!(e.contains("`grad` is not an angle unit"), "{e}");
    let e = asf_error(&ASF.replace("     length 3\n", ""));
    assert!(e.contains("bone `ltibia` has no `length`"), "{e}");
    let e = asf_error(&ASF.replace("    limits (-10 170)\n", "    limits (-10 170) (0 1)\n"));
    assert!(e.contains("bone `ltibia`: `limits` gives 2 ranges for 1 degrees of freedom"), "{e}");
    let e = asf_error(&ASF.replace("name lowerback", "name lfemur"));
    assert!(e.contains("a second bone is called `lfemur`"), "{e}");
    assert!(asf_error("\u{ff}\u{fe}").contains("bad.asf"));
    assert!(
        Asf::parse(&[0xff, 0xfe, 0x00], Path::new("b.asf"))
            .unwrap_err()
            .to_string()
            .contains("not valid UTF-8")
    );
}

#[test]
fn malformed_amc_files_name_the_line_the_bone_and_what_was_expected() {
    // A bone the ASF lacks, with the ASF named.
    let e = amc_error(&amc(&["root 0 0 0 0 0 0\nlfemur 0 0 0\nltibia 0\nrfemur 1 2 3\n"]));
    assert!(e.starts_with("bad.amc:7:1: `rfemur` is not a bone of the skeleton (in t.asf)"), "{e}");
    // A wrong number of values, naming the dofs.
    let e = amc_error(&amc(&["root 0 0 0 0 0 0\nlfemur 0 0\nltibia 0\n"]));
    assert!(
        e.contains("bad.amc:5:1: bone `lfemur` has 3 degrees of freedom (rx ry rz), the line has 2 values"),
        "{e}"
    );
    // NaN and huge values.
    let e = amc_error(&amc(&["root 0 0 0 0 0 0\nlfemur 0 NaN 0\nltibia 0\n"]));
    assert!(e.contains("bad.amc:5:10: `NaN` is not a finite number"), "{e}");
    let e = amc_error(&amc(&["root 0 0 0 0 0 0\nlfemur 0 1e12 0\nltibia 0\n"]));
    assert!(e.contains("larger in magnitude than the limit"), "{e}");
    // Frames out of sequence, and a frame number past the limit (10⁹ frames claimed).
    let text = format!(":DEGREES\n1\n{FRAME}3\n{FRAME}");
    let e = amc_error(&text);
    assert!(e.contains("frame number 3 is out of sequence: expected 2"), "{e}");
    let e = amc_error(&format!(":DEGREES\n1000000000\n{FRAME}"));
    assert!(e.contains("frame 1000000000 is more than the limit of"), "{e}");
    // A bone missing from a frame, a bone twice, a bone line before any frame, no frames.
    let e = amc_error(&amc(&["root 0 0 0 0 0 0\nlfemur 0 0 0\n", FRAME]));
    assert!(e.contains("frame 1 has no line for bone `ltibia`"), "{e}");
    let e = amc_error(&amc(&["root 0 0 0 0 0 0\nlfemur 0 0 0\nlfemur 0 0 0\nltibia 0\n"]));
    assert!(e.contains("frame 1 has a second line for bone `lfemur`"), "{e}");
    let e = amc_error(":DEGREES\nroot 0 0 0 0 0 0\n");
    assert!(e.contains("bad.amc:2:1: a bone line before the first frame number"), "{e}");
    let e = amc_error(":FULLY-SPECIFIED\n:DEGREES\n");
    assert!(e.contains("the motion has no frames"), "{e}");
    let e = amc_error(&amc(&["root 0 0 0 0 0 0\nlfemur 0 0 0\nltibia 0\nlowerback 1\n"]));
    assert!(e.contains("bone `lowerback` has no degrees of freedom"), "{e}");
    // A truncated file: the last frame lacks bones.
    let full = amc(&[FRAME, FRAME]);
    let e = amc_error(&full[..full.len() - "ltibia 45\n".len()]);
    assert!(e.contains("frame 2 has no line for bone `ltibia`"), "{e}");
}

#[test]
fn no_input_makes_the_readers_panic() {
    // Every prefix of a valid pair and a few byte flips: errors or clips, never a panic.
    let a = asf();
    let good = amc(&[FRAME, FRAME]);
    for cut in 0..ASF.len() {
        if ASF.is_char_boundary(cut) {
            let _ = Asf::parse(&ASF.as_bytes()[..cut], Path::new("cut.asf"));
        }
    }
    for cut in 0..good.len() {
        let _ = a.parse_amc(&good.as_bytes()[..cut], Path::new("cut.amc"), 120.0);
    }
    for (k, b) in [b'(', b')', b':', b'#', b'9', b' ', b'\n', 0xff].into_iter().enumerate() {
        let mut bytes = ASF.as_bytes().to_vec();
        for i in (k..bytes.len()).step_by(37) {
            bytes[i] = b;
            let _ = Asf::parse(&bytes, Path::new("flip.asf"));
        }
    }
}
