//! `bpmg info`: what a motion file, a data folder or a graph file holds.

use std::path::{Path, PathBuf};

use anyhow::Context;
use bpmg_core::{MotionSet, Segmentation};
use serde::Serialize;

/// Arguments of `bpmg info`.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// BVH/glTF/AMC/FBX files, data folders, or saved graph files (.bpmg).
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Also show how the motion maps onto a skinned character.
    #[command(flatten)]
    pub onto: super::onto::OntoArgs,
}

#[derive(Debug, Serialize)]
struct JointJson {
    name: String,
    parent: Option<usize>,
    part: Option<String>,
}

#[derive(Debug, Serialize)]
struct SkeletonJson {
    joints: Vec<JointJson>,
    motion_root: usize,
    /// The height thresholds are fractions of.
    rest_height: f32,
    /// How it was found: `zero_pose` (the skeleton stands in its zero-rotation pose) or
    /// `poses` (measured from the clips' poses).
    rest_height_source: bpmg_core::RestSource,
    /// Height of the zero-rotation pose.
    zero_pose_height: f32,
    /// Standing height measured from the poses (median over frames), if measured.
    pose_height: Option<f32>,
    /// Frames the pose measurement used.
    pose_frames: usize,
    /// Joints above the motion root (a static file root): not body, kept for I/O.
    above_root: Vec<usize>,
    /// The length unit, where the files say it (ASF: `:units length`); lengths are kept in
    /// the files' units.
    units: Option<String>,
}

#[derive(Debug, Serialize)]
struct ClipJson {
    path: String,
    name: String,
    behaviour: String,
    frames: usize,
    fps: f32,
    duration_s: f32,
    /// Where its ground motion comes from: `file`, or `feet` (rebuilt from the planted feet:
    /// the clip steps in place, or the manifest says `root_motion = "feet"`).
    root_motion: &'static str,
}

/// What an FBX file among the inputs holds.
#[derive(Debug, Serialize)]
struct FbxJson {
    path: String,
    #[serde(flatten)]
    summary: bpmg_core::io::fbx::FbxSummary,
}

#[derive(Debug, Serialize)]
struct InfoJson {
    skeleton: SkeletonJson,
    /// The FBX files read: takes, units and axes.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    fbx: Vec<FbxJson>,
    /// Behaviours in display order (the manifest's `order`, then first appearance).
    behaviours: Vec<String>,
    clips: Vec<ClipJson>,
}

fn is_graph_file(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("bpmg"))
}

/// Runs `bpmg info`.
pub fn run(args: &InfoArgs) -> anyhow::Result<()> {
    let (graphs, motion): (Vec<&PathBuf>, Vec<&PathBuf>) = args.paths.iter().partition(|p| is_graph_file(p));
    for path in graphs {
        super::build::print_graph_file_info(path)?;
    }
    if motion.is_empty() {
        return Ok(());
    }
    let sets = load_sets(&motion)?;
    let mut info = describe(&sets, motion[0]);
    info.skeleton.units = acclaim_units(motion[0])?;
    info.fbx = fbx_files(&motion)?;
    let onto = match &args.onto.onto {
        Some(character) => {
            let (c, map) = super::onto::map(&sets[0].0, character, args.onto.roles.as_deref())?;
            Some(super::onto::describe(&c, &map))
        }
        None => None,
    };
    if args.json {
        let mut value = serde_json::to_value(&info)?;
        if let Some(onto) = &onto {
            value["onto"] = serde_json::to_value(onto)?;
        }
        println!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        print_tables(&info);
        if let Some(onto) = &onto {
            println!();
            super::onto::print(onto);
        }
    }
    Ok(())
}

/// The units of the ASF skeleton the `.amc` files of `path` (a folder or a file) play on, if
/// any: the folder manifest's `skeleton`, else the folder rule.
fn acclaim_units(path: &Path) -> anyhow::Result<Option<String>> {
    let is_amc =
        |p: &Path| p.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("amc"));
    let (amc, given) = if path.is_dir() {
        let mut amcs: Vec<PathBuf> = std::fs::read_dir(path)
            .with_context(|| format!("reading {}", path.display()))?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| is_amc(p))
            .collect();
        amcs.sort();
        let given = bpmg_core::io::Manifest::read_in(path)?.0.skeleton.map(|s| path.join(s));
        (amcs.into_iter().next(), given)
    } else {
        (is_amc(path).then(|| path.to_path_buf()), None)
    };
    let Some(amc) = amc else { return Ok(None) };
    let asf_path = bpmg_core::io::skeleton_for_amc(&amc, given.as_deref())?;
    let asf = bpmg_core::io::acclaim::Asf::read_file(&asf_path)?;
    Ok(Some(format!("{} ({})", asf.describe_units(), asf_path.display())))
}

/// What each FBX file among `paths` (files, or files in folders) holds.
fn fbx_files(paths: &[&PathBuf]) -> anyhow::Result<Vec<FbxJson>> {
    let is_fbx =
        |p: &Path| p.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("fbx"));
    let mut files = Vec::new();
    for path in paths {
        if path.is_dir() {
            let mut inside: Vec<PathBuf> = std::fs::read_dir(path)
                .with_context(|| format!("reading {}", path.display()))?
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.is_file() && is_fbx(p))
                .collect();
            inside.sort();
            files.extend(inside);
        } else if is_fbx(path) {
            files.push(path.to_path_buf());
        }
    }
    files
        .into_iter()
        .map(|p| {
            let summary = bpmg_core::io::fbx::summary(&p)?;
            Ok(FbxJson { path: p.display().to_string(), summary })
        })
        .collect()
}

/// The motion set of every path (a folder or a file), checked to share one skeleton: the
/// first set's.
fn load_sets(motion: &[&PathBuf]) -> anyhow::Result<Vec<(MotionSet, Vec<bool>)>> {
    let mut sets = Vec::new();
    for path in motion {
        let loaded = if path.is_dir() {
            MotionSet::load_dir(path)
        } else {
            MotionSet::load_files(&[path.to_path_buf()])
        }
        .with_context(|| format!("reading {}", path.display()))?;
        sets.push((loaded.set, loaded.root_motion_from_feet));
    }
    let skeleton = sets[0].0.skeleton();
    for ((set, _), path) in sets.iter().zip(motion).skip(1) {
        if let Some(detail) = skeleton.topology_difference(set.skeleton()) {
            anyhow::bail!(
                "{} and {} have different skeletons: {detail}",
                motion[0].display(),
                path.display()
            );
        }
    }
    Ok(sets)
}

/// What `bpmg info` shows of `sets` (at least one, on one skeleton; `first` is where the
/// first came from): the skeleton with each joint's body part, the clips and the behaviours.
fn describe(sets: &[(MotionSet, Vec<bool>)], first: &Path) -> InfoJson {
    let skeleton = sets[0].0.skeleton();
    let segmentation = match Segmentation::paper(skeleton) {
        Ok(s) => Some(s),
        Err(e) => {
            eprintln!("note: {}: no body-part split: {e}", first.display());
            None
        }
    };
    let joints = skeleton
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| JointJson {
            name: j.name.clone(),
            parent: j.parent,
            part: segmentation.as_ref().map(|s| s.parts()[s.part_of(i)].name.clone()),
        })
        .collect();
    let clips = sets
        .iter()
        .flat_map(|(set, feet)| set.clips().iter().zip(set.sources()).zip(feet))
        .map(|((c, src), &feet)| ClipJson {
            path: src.display().to_string(),
            name: c.name.clone(),
            behaviour: c.behaviour.clone(),
            frames: c.frames(),
            fps: c.fps(),
            duration_s: c.duration_s(),
            root_motion: if feet { "feet" } else { "file" },
        })
        .collect();
    let mut behaviours: Vec<String> = Vec::new();
    for b in sets.iter().flat_map(|(s, _)| s.behaviours()) {
        if !behaviours.contains(b) {
            behaviours.push(b.clone());
        }
    }
    let rest = skeleton.rest_info();
    let skeleton = SkeletonJson {
        joints,
        motion_root: skeleton.root(),
        rest_height: skeleton.rest_height(),
        rest_height_source: rest.source,
        zero_pose_height: rest.zero_pose_height,
        pose_height: rest.pose_height,
        pose_frames: rest.pose_frames,
        above_root: (0..skeleton.len()).filter(|&j| skeleton.is_above_root(j)).collect(),
        units: None,
    };
    InfoJson { behaviours, skeleton, fbx: Vec::new(), clips }
}

fn print_tables(info: &InfoJson) {
    let s = &info.skeleton;
    println!(
        "skeleton: {} joints, motion root `{}`, rest height {:.3}",
        s.joints.len(),
        s.joints[s.motion_root].name,
        s.rest_height
    );
    let measured = s.pose_height.map_or_else(
        || "no poses measured".to_owned(),
        |h| format!("the poses measure {h:.3} (median head-to-foot height over {} frames)", s.pose_frames),
    );
    match s.rest_height_source {
        bpmg_core::RestSource::ZeroPose => println!(
            "  rest height from the zero-rotation pose, which stands ({measured}); thresholds are fractions of it"
        ),
        bpmg_core::RestSource::Poses => println!(
            "  rest height measured from the poses: {measured}; the zero-rotation pose is {:.3} tall and does not stand; thresholds are fractions of it",
            s.zero_pose_height
        ),
    }
    if let Some(units) = &s.units {
        println!("  {units}");
    }
    if !s.above_root.is_empty() {
        let names: Vec<&str> = s.above_root.iter().map(|&j| s.joints[j].name.as_str()).collect();
        println!("  above the motion root (static, not body; kept in files): {}", names.join(", "));
    }
    for f in &info.fbx {
        let fbx = &f.summary;
        println!(
            "  {}: {} by {}; file unit {} m, up {}, {} fps; read in metres, Y up",
            f.path, fbx.format, fbx.creator, fbx.file_unit_m, fbx.file_up, fbx.fps
        );
        for t in &fbx.takes {
            println!(
                "    take `{}`: {:.3}–{:.3} s, {} frames{}",
                t.name,
                t.start_s,
                t.end_s,
                t.frames,
                if t.animates_skeleton { "" } else { " (no curves on the skeleton: skipped)" }
            );
        }
    }
    let width = s.joints.iter().map(|j| j.name.len()).max().unwrap_or(4).max(5);
    println!("  {:>3}  {:<width$}  {:<width$}  part", "#", "joint", "parent");
    for (i, j) in s.joints.iter().enumerate() {
        let parent = j.parent.map_or("-", |p| s.joints[p].name.as_str());
        println!("  {i:>3}  {:<width$}  {parent:<width$}  {}", j.name, j.part.as_deref().unwrap_or("-"));
    }
    println!();
    let bw = info.clips.iter().map(|c| c.behaviour.len()).max().unwrap_or(9).max(9);
    println!("behaviours: {}", info.behaviours.join(", "));
    println!("clips: {}", info.clips.len());
    println!(
        "  {:<bw$}  {:>7}  {:>7}  {:>9}  {:<11}  path",
        "behaviour", "frames", "fps", "duration", "root motion"
    );
    for c in &info.clips {
        let root = if c.root_motion == "feet" { "from feet" } else { "file" };
        println!(
            "  {:<bw$}  {:>7}  {:>7.2}  {:>8.3}s  {root:<11}  {}",
            c.behaviour, c.frames, c.fps, c.duration_s, c.path
        );
    }
    if info.clips.iter().any(|c| c.root_motion == "feet") {
        println!(
            "  (from feet: ground motion rebuilt from the planted feet, as the clip steps in place in its file or the manifest asks)"
        );
    }
}
