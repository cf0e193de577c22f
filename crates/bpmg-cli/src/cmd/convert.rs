//! `bpmg convert`: any readable motion (`.bvh`, `.gltf`/`.glb` animations, `.amc` on its `.asf`,
//! `.fbx` takes) to `.bvh` or `.glb`. One file in, one file out; folders in, a folder out (one file per clip,
//! and a `behaviours.toml` that keeps the input manifests' behaviour of each clip, their
//! `order` and their `[behaviours]` table).
//! The joints land where the reader put them: the writers export the skeleton and the clip as
//! read, resampled only when `--fps` asks; a clip that steps in place (Mixamo's "In Place")
//! gets its ground motion from its planted feet first, as the data folders load it
//! (`--root-motion`, or the folder manifest's `root_motion`).

use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use bpmg_core::io::{
    MANIFEST_FILE, Manifest, RootMotion, apply_root_motion, is_motion_file, read_motion_file_with,
};
use bpmg_core::{Clip, Skeleton};

/// The output format of a folder conversion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Biovision Hierarchy text.
    Bvh,
    /// Binary glTF with a skin and the animation.
    Glb,
}

impl Format {
    fn ext(self) -> &'static str {
        match self {
            Format::Bvh => "bvh",
            Format::Glb => "glb",
        }
    }
}

/// Arguments of `bpmg convert`.
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// Motion files (.bvh, .gltf, .glb, .amc, .fbx) or folders of them.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output: a `.bvh` or `.glb` file for one input file of one clip, else a folder (created
    /// if missing) that receives one file per clip.
    #[arg(short, long)]
    pub output: PathBuf,
    /// The ASF skeleton of `.amc` inputs. Default: a folder manifest's `skeleton`, else the only
    /// `.asf` beside the `.amc`, else `NN.asf` for `NN_MM.amc`.
    #[arg(long)]
    pub skeleton: Option<PathBuf>,
    /// Frame rate of `.amc` inputs (they do not say). Default: a folder manifest's `fps`, else
    /// 120 (CMU's).
    #[arg(long)]
    pub amc_fps: Option<f32>,
    /// Resample the output to this frame rate. Default: each clip's own.
    #[arg(long)]
    pub fps: Option<f32>,
    /// The format of a folder output.
    #[arg(long, value_enum, default_value_t = Format::Bvh)]
    pub format: Format,
    /// Where the ground motion comes from: `detect` (from the planted feet for clips that step
    /// in place, else the file's), `feet`, or `file`. Default: a folder manifest's
    /// `root_motion`, else `detect`.
    #[arg(long, value_enum)]
    pub root_motion: Option<RootMotionArg>,
}

/// `--root-motion`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RootMotionArg {
    /// From the feet where a clip steps in place.
    Detect,
    /// From the feet for every clip.
    Feet,
    /// As the file has it.
    File,
}

impl From<RootMotionArg> for RootMotion {
    fn from(arg: RootMotionArg) -> Self {
        match arg {
            RootMotionArg::Detect => RootMotion::Detect,
            RootMotionArg::Feet => RootMotion::Feet,
            RootMotionArg::File => RootMotion::File,
        }
    }
}

/// One file's clips with their ground motion as `policy` says, when the file stands Y up (a
/// file standing along another axis is converted as read: the detection reads heights along Y).
fn with_root_motion(
    path: &Path,
    skeleton: &Skeleton,
    mut clips: Vec<Clip>,
    policy: RootMotion,
) -> anyhow::Result<Vec<Clip>> {
    let mut evidence = bpmg_core::stance::UpEvidence::default();
    evidence.add(skeleton, &clips);
    if evidence.up().is_some_and(|up| up != bpmg_core::stance::UpAxis::Y) {
        return Ok(clips);
    }
    let measured = bpmg_core::stance::measure_rest(skeleton.clone(), &clips);
    let (_, warning) = apply_root_motion(path, &measured, &mut clips, policy)?;
    if let Some(w) = warning {
        eprintln!("{}: {}", w.path.display(), w.message);
    }
    Ok(clips)
}

/// The output file kind `path` names, if it names one.
fn file_format(path: &Path) -> Option<Format> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("bvh") => Some(Format::Bvh),
        Some("glb") => Some(Format::Glb),
        _ => None,
    }
}

/// Runs `bpmg convert`.
pub fn run(args: &ConvertArgs) -> anyhow::Result<()> {
    for (flag, fps) in [("--fps", args.fps), ("--amc-fps", args.amc_fps)] {
        if let Some(f) = fps
            && !(f.is_finite() && f > 0.0 && f <= 10_000.0)
        {
            bail!("{flag} {f} is not a frame rate between 0 and 10000");
        }
    }
    // Every input file with the manifest settings of its folder, and the manifests.
    let mut files: Vec<(PathBuf, Option<PathBuf>, Option<f32>, RootMotion)> = Vec::new();
    let given = args.root_motion.map(RootMotion::from);
    let mut manifests: Vec<Manifest> = Vec::new();
    for input in &args.inputs {
        if input.is_dir() {
            let (manifest, _) = Manifest::read_in(input)?;
            let mut found: Vec<PathBuf> = std::fs::read_dir(input)
                .with_context(|| format!("reading {}", input.display()))?
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.is_file() && is_motion_file(p))
                .collect();
            found.sort();
            if found.is_empty() {
                bail!("{}: no .bvh, .gltf, .glb, .amc or .fbx files found", input.display());
            }
            let skeleton =
                args.skeleton.clone().or_else(|| manifest.skeleton.as_ref().map(|s| input.join(s)));
            for f in found {
                if manifest.exclude.iter().any(|x| f.file_name().and_then(|n| n.to_str()) == Some(x.as_str()))
                {
                    continue;
                }
                files.push((
                    f,
                    skeleton.clone(),
                    args.amc_fps.or(manifest.fps),
                    given.unwrap_or(manifest.root_motion),
                ));
            }
            manifests.push(manifest);
        } else {
            files.push((input.clone(), args.skeleton.clone(), args.amc_fps, given.unwrap_or_default()));
        }
    }
    let single = args.inputs.len() == 1 && !args.inputs[0].is_dir();
    match file_format(&args.output) {
        Some(format) => {
            if !single {
                bail!(
                    "{}: a .{} output takes one input file; give a folder as the output to convert several",
                    args.output.display(),
                    format.ext()
                );
            }
            let (path, skeleton, fps, root_motion) = &files[0];
            let (skel, clips) = read_motion_file_with(path, skeleton.as_deref(), *fps)?;
            let clips = with_root_motion(path, &skel, clips, *root_motion)?;
            let [clip] = clips.as_slice() else {
                let names: Vec<&str> = clips.iter().map(|c| c.name.as_str()).collect();
                bail!(
                    "{} holds {} animations ({}); give a folder as the output to write one file each",
                    path.display(),
                    clips.len(),
                    names.join(", ")
                );
            };
            write(&args.output, format, &skel, clip, args.fps)?;
        }
        None => {
            std::fs::create_dir_all(&args.output)
                .with_context(|| format!("creating the folder {}", args.output.display()))?;
            let mut written = std::collections::BTreeSet::new();
            // Output file name → behaviour, as the input manifests label the clips.
            let mut labels = toml::Table::new();
            for (path, skeleton, fps, root_motion) in &files {
                let (skel, clips) = read_motion_file_with(path, skeleton.as_deref(), *fps)?;
                let clips = with_root_motion(path, &skel, clips, *root_motion)?;
                let file = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
                for clip in &clips {
                    let anim = clip.name.split_once('#').map(|(_, a)| format!("{file}#{a}"));
                    let behaviour = manifests
                        .iter()
                        .find_map(|m| {
                            anim.as_ref().and_then(|k| m.clips.get(k)).or_else(|| m.clips.get(file))
                        })
                        .unwrap_or(&clip.behaviour);
                    let name: String = clip
                        .name
                        .chars()
                        .map(|c| if c.is_alphanumeric() || "-_.".contains(c) { c } else { '_' })
                        .collect();
                    let out = args.output.join(format!("{name}.{}", args.format.ext()));
                    if !written.insert(out.clone()) {
                        bail!("{}: two clips would be written to this file", out.display());
                    }
                    write(&out, args.format, &skel, clip, args.fps)?;
                    labels.insert(
                        format!("{name}.{}", args.format.ext()),
                        toml::Value::String(behaviour.clone()),
                    );
                }
            }
            if !manifests.is_empty() {
                write_manifest(&args.output, &manifests, labels)?;
            }
        }
    }
    Ok(())
}

/// Writes the output folder's manifest: every clip's behaviour, the inputs' behaviour order and
/// their `[behaviours]` specs (the first input's where two name the same behaviour).
fn write_manifest(out: &Path, manifests: &[Manifest], clips: toml::Table) -> anyhow::Result<()> {
    let mut order: Vec<String> = Vec::new();
    let mut specs = toml::Table::new();
    for m in manifests {
        for b in &m.order {
            if !order.contains(b) {
                order.push(b.clone());
            }
        }
        for (b, spec) in &m.behaviours {
            if !specs.contains_key(b) {
                specs.insert(b.clone(), toml::Value::try_from(spec)?);
            }
        }
    }
    let mut table = toml::Table::new();
    if !order.is_empty() {
        table
            .insert("order".into(), toml::Value::Array(order.into_iter().map(toml::Value::String).collect()));
    }
    table.insert("clips".into(), toml::Value::Table(clips));
    if !specs.is_empty() {
        table.insert("behaviours".into(), toml::Value::Table(specs));
    }
    let path = out.join(MANIFEST_FILE);
    let text = format!(
        "# Written by `bpmg convert` from the input folders' manifests.\n{}",
        toml::to_string(&table)?
    );
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

fn write(
    out: &Path,
    format: Format,
    skeleton: &Skeleton,
    clip: &Clip,
    fps: Option<f32>,
) -> anyhow::Result<()> {
    let resampled;
    let clip = match fps {
        Some(f) if (f - clip.fps()).abs() > 1e-6 * f => {
            resampled = clip.resampled(skeleton, f);
            &resampled
        }
        _ => clip,
    };
    match format {
        Format::Bvh => bpmg_core::io::bvh::write_file(out, skeleton, clip)?,
        Format::Glb => bpmg_core::io::gltf::write_glb_file(out, skeleton, clip)?,
    }
    eprintln!("wrote {} ({} frames at {} fps)", out.display(), clip.frames(), clip.fps());
    Ok(())
}
