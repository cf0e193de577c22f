//! Writes the seed corpora of the fuzz targets into `<out>/<target>/` (default `fuzz/corpus`).
//!
//! Seeds are made at run time from the shared CMU clips and glTF samples (`../shared`, found as
//! the tests find them) and from the project's own files and generators, so nothing of the
//! shared data is committed. BVH clips are cut to their first frames: a short seed mutates
//! faster and reaches the same parser states.
//!
//! `seed --wrap IN OUT` writes the graph file that a `graph_file` fuzz input stands for.

use std::fs;
use std::path::{Path, PathBuf};

use bpmg_core::generate::{GenerateConfig, generate_locomotion};
use bpmg_core::graph::file::HEADER_LEN;
use bpmg_core::graph::{BuildConfig, GraphBuilder};
use bpmg_core::{Segmentation, io};
use bpmg_testing as testing;
use serde_json::Value;

/// Motion lines kept in a cut BVH seed.
const SEED_FRAMES: usize = 3;

mod graph_wrap;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<_> = std::env::args_os().skip(1).collect();
    // `seed --wrap IN OUT`: the graph file a `graph_file` fuzz input stands for, for
    // tests/regressions/graph_file/.
    if args.len() == 3 && args[0] == "--wrap" {
        let file = graph_wrap::file_of_input(&fs::read(&args[1])?).ok_or("empty input")?;
        fs::write(&args[2], file)?;
        return Ok(());
    }
    let root = testing::workspace_root();
    let out = args.first().map_or_else(|| root.join("fuzz/corpus"), PathBuf::from);
    let dir = |t: &str| -> std::io::Result<PathBuf> {
        let d = out.join(t);
        fs::create_dir_all(&d)?;
        Ok(d)
    };
    let mut counts = Vec::new();

    // BVH: the CMU clips, the generated assets and the project's broken files, cut short.
    let bvh = dir("bvh")?;
    let mut n = 0;
    let mut sources = Vec::new();
    if let Some(m) = testing::mocap_dir() {
        sources.extend(files(&m.join("cmu"), "bvh"));
        sources.extend(files(&m.join("cmu/extra"), "bvh"));
    }
    sources.extend(files(&root.join("assets/locomotion"), "bvh"));
    sources.extend(files(&root.join("tests/regressions/bvh"), "bvh"));
    for src in &sources {
        let bytes = fs::read(src)?;
        let cut = cut_bvh(&bytes, SEED_FRAMES);
        fs::write(bvh.join(format!("{n:03}_{}", file_name(src))), cut)?;
        n += 1;
    }
    // The writer's own output for a generated clip, a few frames long.
    let set = generate_locomotion(&GenerateConfig { seed: 3, cycles: 1, fps: 30.0, turns: false })?;
    let walk = set.clips()[0].slice(0..4);
    fs::write(bvh.join("writer_walk.bvh"), io::bvh::to_string(set.skeleton(), &walk))?;
    counts.push(("bvh", n + 1));

    // ASF/AMC: subject 16's skeleton (mode byte 0), and its skeleton with each of a few trials
    // cut to 3 frames (mode byte 1, `ASF \0 AMC`), and the trials alone on the fixed skeleton.
    let acclaim = dir("acclaim")?;
    let mut n = 0;
    if let Some(m) = testing::mocap_dir() {
        let asf = fs::read(m.join("cmu16/16.asf")).unwrap_or_default();
        if !asf.is_empty() {
            fs::write(acclaim.join("asf_16"), [&[0u8][..], &asf].concat())?;
            n += 1;
        }
        for amc in files(&m.join("cmu16"), "amc").iter().step_by(8) {
            let text = String::from_utf8_lossy(&fs::read(amc)?).into_owned();
            // Up to the fourth frame number: the header and three frames.
            let cut = text.lines().scan(0, |frames, l| {
                *frames += usize::from(l.trim().bytes().all(|b| b.is_ascii_digit()) && !l.trim().is_empty());
                (*frames <= SEED_FRAMES).then(|| format!("{l}\n"))
            });
            let cut: String = cut.collect();
            fs::write(
                acclaim.join(format!("pair_{}", file_name(amc))),
                [&[1u8][..], &asf, &[0], cut.as_bytes()].concat(),
            )?;
            n += 1;
        }
    }
    fs::write(
        acclaim.join("fixed_amc"),
        [&[1u8][..], b":DEGREES\n1\nroot 0 1 2 3 4 5\nlfemur 1 2 3 0.5\nltibia 4 0.25\n"].concat(),
    )?;
    counts.push(("acclaim", n + 1));

    // glTF: the shared samples as they are, and a skinned .glb from the writer.
    let gltf = dir("gltf")?;
    let mut n = 0;
    if let Some(assets) = testing::assets_src_dir() {
        for src in files(&assets, "gltf").into_iter().chain(files(&assets, "glb")) {
            // Read and write rather than copy: the shared files are read-only, and a copy
            // would keep that, so that running this again could not replace it.
            fs::write(gltf.join(file_name(&src)), fs::read(&src)?)?;
            n += 1;
        }
    }
    let mut glb = Vec::new();
    io::gltf::write_glb(set.skeleton(), &walk, &mut glb)?;
    fs::write(gltf.join("writer_walk.glb"), &glb)?;
    n += 1;
    // The same files without meshes and textures, as .glb and as .gltf with a data: URI: the
    // skin and animation bytes are all the reader uses, and a seed of a few kB mutates a
    // hundred times faster than one of 160 kB.
    for src in files(&gltf, "glb") {
        let bytes = fs::read(&src)?;
        let stem = src.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        if let Some((json, bin)) = strip_glb(&bytes) {
            fs::write(gltf.join(format!("{stem}_stripped.glb")), glb_bytes(&json, &bin))?;
            let mut embedded = json;
            embedded["buffers"][0]["uri"] =
                format!("data:application/octet-stream;base64,{}", base64(&bin)).into();
            fs::write(gltf.join(format!("{stem}_stripped.gltf")), embedded.to_string())?;
            n += 2;
        }
    }
    counts.push(("gltf", n));

    // FBX: Mixamo's binary files (a clip in place, a skinned character).
    let fbx = dir("fbx")?;
    let mut n = 0;
    let shared = [testing::mixamo_dir().map(|d| d.join("Walking.fbx")), testing::ybot()];
    for src in shared.into_iter().flatten() {
        fs::write(fbx.join(file_name(&src)), fs::read(&src)?)?;
        n += 1;
    }
    counts.push(("fbx", n));

    // Graph files: graphs of the generated locomotion (one cycle per behaviour at 30 fps), as
    // a whole file (mode byte 0) and as a bare payload to be wrapped (mode byte 1).
    let graph = dir("graph_file")?;
    let seg = Segmentation::paper(set.skeleton())?;
    let mut written = 0;
    for (name, seg) in [("paper", seg), ("whole_body", Segmentation::whole_body(set.skeleton()))] {
        let config = BuildConfig { fps: 30.0, window: 5, threshold: 0.2, ..BuildConfig::default() };
        let graphs = GraphBuilder::new(&set, &seg).config(config).build()?;
        let mut file = Vec::new();
        graphs.save(&mut file)?;
        let payload = &file[HEADER_LEN..file.len() - 8];
        fs::write(graph.join(format!("{name}_file")), [&[0u8][..], &file].concat())?;
        fs::write(graph.join(format!("{name}_payload")), [&[1u8][..], payload].concat())?;
        written += 2;
    }
    counts.push(("graph_file", written));

    // Manifests: the generated assets' own, and one using every field.
    let manifest = dir("manifest")?;
    fs::write(manifest.join("locomotion.toml"), fs::read(root.join("assets/locomotion/behaviours.toml"))?)?;
    fs::write(
        manifest.join("every_field.toml"),
        "reference = \"walk.bvh\"\norder = [\"walk\", \"run\"]\nexclude = [\"warmup.bvh\"]\n\
         [clips]\n\"16_15_walk.bvh\" = \"walk\"\n\"fox.glb#Run\" = \"run\"\n",
    )?;
    fs::write(manifest.join("inline.toml"), "clips = { \"a.bvh\" = \"walk\" } # comment\n")?;
    counts.push(("manifest", 3));

    // Scripts, as `bpmg synth --script` takes them.
    let script = dir("script")?;
    for (i, s) in
        ["walk@0,run@1.5,slow_walk@4", " walk @ 0 , run@2e0", "long_step_walk@0.25"].iter().enumerate()
    {
        fs::write(script.join(format!("script_{i}")), s)?;
    }
    counts.push(("script", 3));

    // Steering scripts, as `bpmg synth --steer` takes them.
    let steer = dir("steer_script")?;
    for (i, s) in
        ["0@0,90@2,speed=run@4,-90@6", " 45 @ 0.5 , speed = 12.5 @ 1", "speed=walk@0"].iter().enumerate()
    {
        fs::write(steer.join(format!("steer_{i}")), s)?;
    }
    counts.push(("steer_script", 3));

    for (t, c) in counts {
        println!("{t}: {c} seeds in {}", out.join(t).display());
    }
    Ok(())
}

/// Files with extension `ext` in `dir`, sorted (none if the folder is absent).
fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext)))
        .collect();
    v.sort();
    v
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

/// The BVH text up to the frame time, then `frames` motion lines, with `Frames:` rewritten to
/// match. Text without a `MOTION` section (a broken file) is kept whole.
fn cut_bvh(bytes: &[u8], frames: usize) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes);
    let Some(m) = text.find("MOTION") else {
        return bytes.to_vec();
    };
    let mut lines = text[m..].lines();
    let mut out = text[..m].to_owned();
    let mut kept = Vec::new();
    for line in lines.by_ref() {
        if line.trim_start().starts_with("Frame Time") {
            kept.push(line.to_owned());
            break;
        }
        kept.push(line.to_owned());
    }
    let motion: Vec<&str> = lines.filter(|l| !l.trim().is_empty()).take(frames).collect();
    for line in kept {
        if line.trim_start().starts_with("Frames:") {
            out.push_str(&format!("Frames: {}\n", motion.len()));
        } else {
            out.push_str(&line);
            out.push('\n');
        }
    }
    for line in motion {
        out.push_str(line);
        out.push('\n');
    }
    out.into_bytes()
}

/// The JSON and BIN chunks of a `.glb`.
fn split_glb(bytes: &[u8]) -> Option<(Value, Vec<u8>)> {
    let u32_at = |o: usize| Some(u32::from_le_bytes(bytes.get(o..o + 4)?.try_into().ok()?) as usize);
    if bytes.get(..4)? != b"glTF" {
        return None;
    }
    let json_len = u32_at(12)?;
    let json: Value = serde_json::from_slice(bytes.get(20..20 + json_len)?).ok()?;
    let bin_at = 20 + json_len;
    let bin = match u32_at(bin_at) {
        Some(len) => bytes.get(bin_at + 8..bin_at + 8 + len)?.to_vec(),
        None => Vec::new(),
    };
    Some((json, bin))
}

/// A `.glb` of `json` and `bin` (chunks padded to four bytes as the format requires).
fn glb_bytes(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut j = json.to_string().into_bytes();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::with_capacity(total);
    for v in [0x4654_6c67_u32, 2, total as u32, j.len() as u32, 0x4e4f_534a] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x004e_4942_u32.to_le_bytes());
    out.extend_from_slice(&b);
    out
}

/// `glb` with only what the reader uses: nodes, skins, animations and the accessors they name,
/// their bytes packed into a new single buffer. `None` when the file is not a GLB this
/// understands (then it is not worth a stripped seed).
fn strip_glb(glb: &[u8]) -> Option<(Value, Vec<u8>)> {
    let (mut json, bin) = split_glb(glb)?;
    let obj = json.as_object_mut()?;
    for key in ["meshes", "materials", "textures", "images", "samplers"] {
        obj.remove(key);
    }
    for node in obj.get_mut("nodes")?.as_array_mut()? {
        node.as_object_mut()?.remove("mesh");
    }
    let accessors = obj.get("accessors")?.as_array()?.clone();
    let views = obj.get("bufferViews")?.as_array()?.clone();
    let mut keep: Vec<usize> = Vec::new();
    let remap = |old: &mut Value, keep: &mut Vec<usize>| -> Option<()> {
        let i = old.as_u64()? as usize;
        let at = keep.iter().position(|&k| k == i).unwrap_or_else(|| {
            keep.push(i);
            keep.len() - 1
        });
        *old = at.into();
        Some(())
    };
    for skin in obj.get_mut("skins").and_then(Value::as_array_mut).into_iter().flatten() {
        if let Some(m) = skin.get_mut("inverseBindMatrices") {
            remap(m, &mut keep)?;
        }
    }
    for anim in obj.get_mut("animations").and_then(Value::as_array_mut).into_iter().flatten() {
        for sampler in anim.get_mut("samplers")?.as_array_mut()? {
            remap(sampler.get_mut("input")?, &mut keep)?;
            remap(sampler.get_mut("output")?, &mut keep)?;
        }
    }
    let mut new_bin = Vec::new();
    let mut new_views = Vec::new();
    let mut new_accessors = Vec::new();
    // Views shared by several accessors are copied once.
    let mut copied: Vec<(u64, usize)> = Vec::new();
    for &a in &keep {
        let mut accessor = accessors.get(a)?.clone();
        if let Some(v) = accessor.get("bufferView").and_then(Value::as_u64) {
            if let Some(&(_, at)) = copied.iter().find(|(old, _)| *old == v) {
                accessor["bufferView"] = at.into();
                new_accessors.push(accessor);
                continue;
            }
            copied.push((v, new_views.len()));
            let mut view = views.get(v as usize)?.clone();
            let offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
            let len = view.get("byteLength")?.as_u64()? as usize;
            while !new_bin.len().is_multiple_of(4) {
                new_bin.push(0);
            }
            view["byteOffset"] = new_bin.len().into();
            view["buffer"] = 0.into();
            new_bin.extend_from_slice(bin.get(offset..offset + len)?);
            accessor["bufferView"] = new_views.len().into();
            new_views.push(view);
        }
        new_accessors.push(accessor);
    }
    obj.insert("accessors".into(), new_accessors.into());
    obj.insert("bufferViews".into(), new_views.into());
    obj.insert("buffers".into(), serde_json::json!([{ "byteLength": new_bin.len() }]));
    Some((json, new_bin))
}

/// Standard base64 with padding.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(A[(n >> (18 - 6 * k)) as usize & 63] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}
