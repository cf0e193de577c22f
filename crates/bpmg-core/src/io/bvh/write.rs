//! The BVH writer: ZYX rotation channels on every joint, position channels on the motion root
//! and on joints with translation tracks, values with 6 decimals (trailing zeros cut).

use std::borrow::Cow;
use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

use super::euler::to_zyx_degrees;
use crate::clip::Clip;
use crate::error::LoadError;
use crate::skeleton::Skeleton;

const ROTATIONS: &str = "Zrotation Yrotation Xrotation";

/// Writes `clip` on `skeleton` as BVH.
///
/// Joints are written depth first (children in index order), which is the skeleton's own order
/// for any skeleton read from BVH. Joint names are trimmed, and line breaks and braces in them
/// (which BVH cannot hold) become `_`.
///
/// # Errors
/// `InvalidInput` when the clip has another joint count than the skeleton; any error of `out`.
pub fn write(skeleton: &Skeleton, clip: &Clip, out: &mut impl Write) -> io::Result<()> {
    let n = skeleton.len();
    if clip.joint_count() != n {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("clip `{}` has {} joints, the skeleton {n}", clip.name, clip.joint_count()),
        ));
    }
    let root = skeleton.root();
    let tracks = clip.translation_tracks();
    let mut track_of = vec![None; n];
    for (k, t) in tracks.iter().enumerate() {
        if let Some(slot) = track_of.get_mut(t.joint) {
            *slot = Some(k);
        }
    }
    let positioned = |j: usize| j == root || track_of[j].is_some();
    let mut text = hierarchy(skeleton, &positioned);
    let _ = write!(text, "MOTION\nFrames: {}\nFrame Time: {}\n", clip.frames(), 1.0 / f64::from(clip.fps()));
    out.write_all(text.as_bytes())?;

    let order = depth_first(skeleton);
    for frame in 0..clip.frames() {
        text.clear();
        let rotations = clip.rotations(frame);
        for &j in &order {
            if j == root {
                push_vec(&mut text, clip.root_translation(frame).to_array());
            } else if let Some(k) = track_of[j] {
                push_vec(&mut text, tracks[k].values[frame].to_array());
            }
            for angle in to_zyx_degrees(rotations[j]) {
                text.push(' ');
                push_number(&mut text, angle);
            }
        }
        text.push('\n');
        // Each line starts with the space that `push_vec` and the angles put before a value.
        out.write_all(&text.as_bytes()[1..])?;
    }
    Ok(())
}

/// The `HIERARCHY` section: every joint depth first with its offset and channels (positions
/// too where `positioned(joint)`), and its end sites.
fn hierarchy(skeleton: &Skeleton, positioned: &dyn Fn(usize) -> bool) -> String {
    let mut text = String::with_capacity(64 * skeleton.len());
    text.push_str("HIERARCHY\n");
    // Open(j) writes a joint's head and queues its children and then Close(j), which writes
    // its end sites and closing brace: an explicit stack, so deep chains cost no call stack.
    let mut stack = vec![Step::Open(0, 0)];
    while let Some(step) = stack.pop() {
        match step {
            Step::Open(j, depth) => {
                let joint = skeleton.joint(j);
                let keyword = if depth == 0 { "ROOT" } else { "JOINT" };
                indent(&mut text, depth);
                let _ = writeln!(text, "{keyword} {}", bvh_name(&joint.name));
                indent(&mut text, depth);
                text.push_str("{\n");
                indent(&mut text, depth + 1);
                text.push_str("OFFSET");
                push_vec(&mut text, joint.offset.to_array());
                text.push('\n');
                indent(&mut text, depth + 1);
                if positioned(j) {
                    let _ = writeln!(text, "CHANNELS 6 Xposition Yposition Zposition {ROTATIONS}");
                } else {
                    let _ = writeln!(text, "CHANNELS 3 {ROTATIONS}");
                }
                stack.push(Step::Close(j, depth));
                let children = skeleton.children(j);
                stack.extend(children.into_iter().rev().map(|c| Step::Open(c, depth + 1)));
            }
            Step::Close(j, depth) => {
                for site in &skeleton.joint(j).end_sites {
                    indent(&mut text, depth + 1);
                    text.push_str("End Site\n");
                    indent(&mut text, depth + 1);
                    text.push_str("{\n");
                    indent(&mut text, depth + 2);
                    text.push_str("OFFSET");
                    push_vec(&mut text, site.to_array());
                    text.push('\n');
                    indent(&mut text, depth + 1);
                    text.push_str("}\n");
                }
                indent(&mut text, depth);
                text.push_str("}\n");
            }
        }
    }
    text
}

/// The BVH text of `clip` on `skeleton`.
///
/// # Panics
/// If `clip.joint_count() != skeleton.len()` (the clip belongs to another skeleton).
#[must_use]
pub fn to_string(skeleton: &Skeleton, clip: &Clip) -> String {
    let mut bytes = Vec::new();
    if let Err(e) = write(skeleton, clip, &mut bytes) {
        panic!("bvh::to_string: {e}");
    }
    String::from_utf8(bytes).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

/// Writes `clip` on `skeleton` to a BVH file at `path`.
pub fn write_file(path: &Path, skeleton: &Skeleton, clip: &Clip) -> Result<(), LoadError> {
    let io = |source| LoadError::Io { path: path.to_owned(), source };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut out = io::BufWriter::new(file);
    write(skeleton, clip, &mut out).map_err(io)?;
    out.flush().map_err(io)
}

#[derive(Clone, Copy, Debug)]
enum Step {
    Open(usize, usize),
    Close(usize, usize),
}

/// Joint indices in the order BVH lists them: depth first, children in index order.
fn depth_first(skeleton: &Skeleton) -> Vec<usize> {
    let mut children = vec![Vec::new(); skeleton.len()];
    for j in 1..skeleton.len() {
        if let Some(p) = skeleton.parent(j) {
            children[p].push(j);
        }
    }
    let mut order = Vec::with_capacity(skeleton.len());
    let mut stack = vec![0];
    while let Some(j) = stack.pop() {
        order.push(j);
        stack.extend(children[j].iter().rev());
    }
    order
}

fn bvh_name(name: &str) -> Cow<'_, str> {
    let name = name.trim();
    if name.chars().any(|c| c.is_control() || c == '{' || c == '}') {
        Cow::Owned(
            name.chars().map(|c| if c.is_control() || c == '{' || c == '}' { '_' } else { c }).collect(),
        )
    } else {
        Cow::Borrowed(name)
    }
}

fn indent(text: &mut String, depth: usize) {
    text.extend(std::iter::repeat_n('\t', depth));
}

fn push_vec(text: &mut String, v: [f32; 3]) {
    for c in v {
        text.push(' ');
        push_number(text, f64::from(c));
    }
}

/// `value` with 6 decimals, trailing zeros and a negative zero cut (`17.2871`, `0`, `-4.5`).
fn push_number(text: &mut String, value: f64) {
    let start = text.len();
    let _ = write!(text, "{value:.6}");
    while text.ends_with('0') {
        text.pop();
    }
    if text.ends_with('.') {
        text.pop();
    }
    if &text[start..] == "-0" {
        text.truncate(start);
        text.push('0');
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_exact_to_six_decimals() {
        let mut s = String::new();
        for v in [17.2871, 0.0, -0.0000001, -4.5, 1e7, 0.1234567] {
            s.push(' ');
            push_number(&mut s, v);
        }
        assert_eq!(s, " 17.2871 0 0 -4.5 10000000 0.123457");
        assert_eq!(bvh_name(" a{b}\nc "), "a_b__c");
    }
}
