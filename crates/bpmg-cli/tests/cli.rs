//! The `bpmg` binary as a user runs it: exit codes, stdout/stderr split, JSON shapes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bpmg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bpmg")).args(args).current_dir(workspace()).output().expect("run bpmg")
}

fn workspace() -> PathBuf {
    bpmg_testing::workspace_root()
}

/// A fresh folder for one test, removed when the test passes.
fn scratch(name: &str) -> bpmg_testing::ScratchDir {
    bpmg_testing::ScratchDir::new(&format!("cli-{name}"))
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn info_json(path: &Path) -> serde_json::Value {
    let out = bpmg(&["info", "--json", path.to_str().expect("UTF-8 path")]);
    assert!(out.status.success(), "bpmg info failed: {}", stderr(&out));
    serde_json::from_slice(&out.stdout).expect("info --json prints JSON on stdout")
}

#[test]
fn info_on_the_cmu_folder_lists_joints_with_parts_and_clips_as_stored() {
    let Some(cmu) = bpmg_testing::cmu_dir() else { return };
    let v = info_json(&cmu);
    let joints = v["skeleton"]["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 31);
    assert_eq!(joints[0]["name"], "Hips");
    assert!(joints[0]["parent"].is_null());
    let part_of = |name: &str| joints.iter().find(|j| j["name"] == name).unwrap()["part"].clone();
    assert_eq!(part_of("LeftToeBase"), "lower_body");
    assert_eq!(part_of("Neck1"), "trunk");
    assert_eq!(part_of("RThumb"), "right_arm");
    assert_eq!(part_of("LeftShoulder"), "left_arm");
    let clips = v["clips"].as_array().unwrap();
    assert_eq!(clips.len(), 4);
    let walk = clips.iter().find(|c| c["behaviour"] == "walk").unwrap();
    // As stored: 120 fps, no resampling; frames as the file's header says.
    assert_eq!(walk["frames"], 416);
    assert!((walk["fps"].as_f64().unwrap() - 120.0).abs() < 0.01);
    assert!((walk["duration_s"].as_f64().unwrap() - 416.0 / 120.0).abs() < 0.01);
    // The subject-8 clip is put on subject 16's skeleton, and the user is told on stderr.
    let out = bpmg(&["info", cmu.to_str().unwrap()]);
    assert!(out.status.success());
    assert!(stderr(&out).contains("long_step_walk.bvh"), "warning names the file: {}", stderr(&out));
    assert!(stdout(&out).contains("RightShoulder"));
}

#[test]
fn info_on_the_embedded_assets_lists_four_behaviours() {
    let v = info_json(&workspace().join("assets/locomotion"));
    let behaviours: Vec<&str> =
        v["clips"].as_array().unwrap().iter().map(|c| c["behaviour"].as_str().unwrap()).collect();
    assert_eq!(behaviours.len(), 4, "{behaviours:?}");
    for b in ["walk", "run", "long_step_walk", "slow_walk"] {
        assert!(behaviours.contains(&b), "{b} missing from {behaviours:?}");
    }
    assert_eq!(v["skeleton"]["joints"].as_array().unwrap().len(), 31);
}

#[test]
fn a_closed_stdout_ends_the_tool_quietly() {
    // `bpmg info … | head -0`: the reader is gone before the first line is written.
    let mut child = Command::new(env!("CARGO_BIN_EXE_bpmg"))
        .args(["info", "assets/locomotion"])
        .current_dir(workspace())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run bpmg");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("wait for bpmg");
    assert!(out.status.success(), "exit status {:?}: {}", out.status, stderr(&out));
    assert!(!stderr(&out).contains("panicked"), "no panic message: {}", stderr(&out));
}

#[test]
fn a_broken_file_exits_non_zero_with_one_line_naming_file_and_line() {
    let dir = scratch("broken");
    let file = dir.join("broken.bvh");
    std::fs::write(&file, "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 zero\n").unwrap();
    let out = bpmg(&["info", file.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = stderr(&out);
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "one line: {err}");
    assert!(lines[0].contains("broken.bvh:4:"), "names file and line: {err}");
    assert!(stdout(&out).is_empty());
    let out = bpmg(&["info", dir.join("missing.bvh").to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("missing.bvh"));
}

#[test]
fn generate_is_deterministic_and_matches_the_committed_assets() {
    // The committed default data is the straight set, file for file.
    let a = scratch("gen-a");
    let out = bpmg(&["generate", "--straight", "--out", a.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    for f in ["walk.bvh", "run.bvh", "long_step_walk.bvh", "slow_walk.bvh", "behaviours.toml"] {
        let written = std::fs::read(a.join(f)).unwrap();
        let committed = std::fs::read(workspace().join(format!("assets/locomotion/{f}")))
            .expect("assets/locomotion is committed");
        assert!(
            written == committed,
            "assets/locomotion/{f} is stale: rerun `bpmg generate --straight --out assets/locomotion`"
        );
    }
    let v = info_json(&a);
    assert_eq!(
        v["behaviours"],
        serde_json::json!(["walk", "run", "long_step_walk", "slow_walk"]),
        "manifest order"
    );
    // By default each gait also gets its four turning clips, which the manifest gives to it.
    let t = scratch("gen-turns");
    let out = bpmg(&["generate", "--out", t.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    for f in ["walk.bvh", "run.bvh", "long_step_walk.bvh", "slow_walk.bvh"] {
        assert_eq!(std::fs::read(t.join(f)).unwrap(), std::fs::read(a.join(f)).unwrap(), "{f}");
    }
    // The committed steerable data is that set, file for file, and holds nothing else.
    let mut written: Vec<String> = std::fs::read_dir(&*t)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    let mut committed: Vec<String> = std::fs::read_dir(workspace().join("assets/turning"))
        .expect("assets/turning is committed")
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    committed.sort();
    assert_eq!(written, committed, "the files of assets/turning");
    for f in &written {
        assert!(
            std::fs::read(t.join(f)).unwrap()
                == std::fs::read(workspace().join("assets/turning").join(f)).unwrap(),
            "assets/turning/{f} is stale: rerun `bpmg generate --out assets/turning`"
        );
    }
    let v = info_json(&t);
    assert_eq!(v["behaviours"], serde_json::json!(["walk", "run", "long_step_walk", "slow_walk"]));
    let clips = v["clips"].as_array().expect("clips");
    assert_eq!(clips.len(), 20);
    let turning: Vec<(&str, &str)> = clips
        .iter()
        .map(|c| (c["name"].as_str().unwrap_or(""), c["behaviour"].as_str().unwrap_or("")))
        .filter(|(n, _)| n.contains("_turn_") || n.contains("_veer_"))
        .collect();
    assert_eq!(turning.len(), 16, "{turning:?}");
    for (name, behaviour) in turning {
        assert!(name.starts_with(&format!("{behaviour}_")), "{name} belongs to {behaviour}");
    }
}

fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
}

/// Mean horizontal root speed (units/s) over frames `range` of a clip.
fn root_speed(clip: &bpmg_core::Clip, range: std::ops::Range<usize>) -> f32 {
    let a = clip.root_translation(range.start);
    let b = clip.root_translation(range.end);
    let d = glam::Vec2::new(b.x - a.x, b.z - a.z).length();
    d / ((range.end - range.start) as f32 / clip.fps())
}

#[test]
fn synth_writes_a_bvh_that_both_readers_accept_and_that_speeds_up_when_asked_to_run() {
    let dir = scratch("synth");
    let out = dir.join("out.bvh");
    let o = bpmg(
        &["synth", "--method", "bpmg", "--script", "walk@0,run@1.5,slow_walk@4", "--duration", "6", "-o"]
            .iter()
            .copied()
            .chain([out.to_str().unwrap()])
            .collect::<Vec<_>>(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (skeleton, clip) = bpmg_core::io::bvh::read_file(&out).expect("our reader reads the output");
    let (reference, _) =
        bpmg_core::io::bvh::read_file(&workspace().join("assets/locomotion/walk.bvh")).unwrap();
    assert!(skeleton.topology_difference(&reference).is_none(), "same joints, names and order as the input");
    assert_eq!(clip.frames(), 6 * 60 + 1);
    assert!((clip.fps() - 60.0).abs() < 1e-3);
    // Walking before the run request, running well after it: the root moves faster.
    let walk = root_speed(&clip, 10..80);
    let run = root_speed(&clip, 170..230);
    assert!(run > 1.5 * walk, "run {run} vs walk {walk} units/s");

    // An independent reader: Python's bvhio.
    let script = format!(
        "import bvhio\nb = bvhio.readAsBvh({:?})\nprint(b.FrameCount, len(b.Root.layout()), round(1.0 / b.FrameTime))\n",
        out.to_str().unwrap()
    );
    match Command::new("python3").args(["-c", &script]).output() {
        Ok(p) if p.status.success() => {
            let text = String::from_utf8_lossy(&p.stdout);
            assert_eq!(
                text.split_whitespace().collect::<Vec<_>>(),
                ["361", "31", "60"],
                "bvhio read: {text}"
            );
        }
        other => {
            assert!(!ci(), "bvhio must be installed in CI (scripts/setup): {other:?}");
            eprintln!("notice: python3 with bvhio not available; skipping the independent reader");
        }
    }
}

#[test]
fn synth_glb_passes_the_khronos_validator() {
    let validator = workspace().join("tools/gltf-validate");
    if !validator.join("node_modules").is_dir() {
        assert!(!ci(), "the glTF validator must be installed in CI (scripts/setup)");
        eprintln!("notice: tools/gltf-validate/node_modules missing; skipping");
        return;
    }
    let dir = scratch("synth-glb");
    let out = dir.join("out.glb");
    let o = bpmg(&[
        "synth",
        "--method",
        "smg",
        "--script",
        "walk@0,slow_walk@1",
        "--duration",
        "3",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = Command::new("node").arg(validator.join("validate.js")).arg(&out).output().expect("run node");
    assert!(v.status.success(), "validator: {}{}", stdout(&v), stderr(&v));
    let (skeleton, clips) = bpmg_core::io::gltf::read_file(&out).expect("our glTF reader reads it back");
    assert_eq!(skeleton.len(), 31);
    assert_eq!(clips.len(), 1);
}

#[test]
fn synth_rejects_an_unknown_behaviour_listing_the_known_ones() {
    let dir = scratch("synth-bad");
    let out = dir.join("x.bvh");
    let o = bpmg(&["synth", "--script", "walk@0,fly@1", "-o", out.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("`fly`") && err.contains("long_step_walk") && err.contains("slow_walk"), "{err}");
    assert!(!out.exists(), "nothing written on error");
}

#[test]
fn info_reports_how_the_rest_height_was_found() {
    if let Some(bandai) = bpmg_testing::bandai_dir() {
        let v = info_json(&bandai);
        let s = &v["skeleton"];
        assert_eq!(s["rest_height_source"], "poses", "{s}");
        let h = s["rest_height"].as_f64().unwrap();
        // The README: about 130 cm from toes to head joint in their poses.
        assert!((120.0..145.0).contains(&h), "{h}");
        assert_eq!(s["pose_height"].as_f64().unwrap(), h);
        assert!(s["zero_pose_height"].as_f64().unwrap() < 0.5 * h);
        assert_eq!(s["motion_root"], 1);
        assert_eq!(s["above_root"], serde_json::json!([0]));
        let out = bpmg(&["info", bandai.to_str().unwrap()]);
        let text = stdout(&out);
        assert!(text.contains("measured from the poses") && text.contains("joint_Root"), "{text}");
    }
    if let Some(cmu) = bpmg_testing::cmu_dir() {
        let v = info_json(&cmu);
        let s = &v["skeleton"];
        assert_eq!(s["rest_height_source"], "zero_pose", "{s}");
        assert_eq!(s["rest_height"], s["zero_pose_height"]);
        assert_eq!(s["above_root"], serde_json::json!([]));
    }
}

/// `bytes` (a GLB) with its JSON chunk replaced by `json`.
fn repack_glb(bytes: &[u8], json: &serde_json::Value) -> Vec<u8> {
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes")) as usize;
    let json_len = u32_at(12);
    let bin = &bytes[20 + json_len..];
    let mut text = serde_json::to_vec(json).expect("JSON");
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(bin);
    out
}

#[test]
fn scale_channels_give_one_warning_per_file_with_their_count() {
    let dir = scratch("scale-channels");
    let glb = dir.join("blender.glb");
    let out = bpmg(&["synth", "--script", "walk@0", "--duration", "1", "-o", glb.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let bytes = std::fs::read(&glb).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let mut json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    // Blender writes a scale channel for every bone: add one per rotation channel.
    let channels = json["animations"][0]["channels"].as_array().unwrap().clone();
    let rotations: Vec<serde_json::Value> =
        channels.iter().filter(|c| c["target"]["path"] == "rotation").cloned().collect();
    for c in &rotations {
        let mut s = c.clone();
        s["target"]["path"] = "scale".into();
        json["animations"][0]["channels"].as_array_mut().unwrap().push(s);
    }
    std::fs::write(&glb, repack_glb(&bytes, &json)).unwrap();
    let out = bpmg(&["info", glb.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("ignoring")).collect();
    assert_eq!(lines.len(), 1, "one warning for the file: {err}");
    let n = rotations.len();
    assert!(n > 10 && lines[0].contains(&format!("ignoring {n} animation channel(s)")), "{}", lines[0]);
    assert!(lines[0].contains(&format!("{n} scale")) && lines[0].contains("blender.glb"), "{}", lines[0]);
}

/// The number in the `edges` column of `part`'s row of a statistics table.
fn edges_of(table: &str, part: &str) -> usize {
    let row = table.lines().find(|l| l.starts_with(part)).unwrap_or_else(|| panic!("no row {part}: {table}"));
    row.split_whitespace().nth(7).and_then(|n| n.parse().ok()).expect("an edge count in the eighth column")
}

#[test]
fn build_reports_compaction_and_file_sizes_and_info_reads_them_back() {
    let dir = scratch("build");
    let out_file = dir.join("g.bpmg");
    let out = &out_file;
    let o = bpmg(&["build", "--method", "both", "--threshold", "0.3", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("compaction: 4 per node and target clip, 10 per node"), "{text}");
    assert!(text.contains("prun.tgt") && text.contains("prun.node"), "{text}");
    for path in [out_file.clone(), dir.join("g.smg.bpmg")] {
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(text.contains(&format!("wrote {}: {size} bytes", path.display())), "{text}");
    }
    let info = bpmg(&["info", out.to_str().unwrap()]);
    assert!(info.status.success(), "{}", stderr(&info));
    let shown = stdout(&info);
    let size = std::fs::metadata(&out_file).unwrap().len();
    assert!(shown.contains(&format!("{size} bytes")), "{shown}");
    // The same table as the build printed for BPMG.
    let bpmg_table = text.split("== SMG ==").next().unwrap();
    for part in ["lower_body", "trunk", "right_arm", "left_arm"] {
        assert_eq!(edges_of(&shown, part), edges_of(bpmg_table, part), "{part}");
    }
    // Without compaction: more edges and a larger file.
    let full = dir.join("full.bpmg");
    let o = bpmg(&[
        "build",
        "--method",
        "bpmg",
        "--threshold",
        "0.3",
        "--no-compaction",
        "-o",
        full.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let full_text = stdout(&o);
    assert!(full_text.contains("compaction: off"), "{full_text}");
    assert!(edges_of(&full_text, "trunk") > edges_of(bpmg_table, "trunk"), "{full_text}");
    assert!(std::fs::metadata(&full).unwrap().len() > size);
}

#[test]
fn an_old_graph_file_is_refused_naming_the_file_and_both_versions() {
    let old = workspace().join("tests/regressions/graph_file/version_1_smg.bpmg");
    let o = bpmg(&["info", old.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("version_1_smg.bpmg"), "{err}");
    assert!(err.contains("format version 1; this build reads version 3"), "{err}");
}

#[test]
fn synth_with_motion_matching_speeds_up_when_asked_to_run() {
    let dir = scratch("synth-mm");
    let out = dir.join("mm.bvh");
    let o = bpmg(&[
        "synth",
        "--method",
        "mm",
        "--script",
        "walk@0,run@1.5,slow_walk@4",
        "--duration",
        "6",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, clip) = bpmg_core::io::bvh::read_file(&out).expect("our reader reads the output");
    assert_eq!(clip.frames(), 6 * 60 + 1);
    let walk = root_speed(&clip, 10..80);
    let run = root_speed(&clip, 130..230);
    let slow = root_speed(&clip, 300..360);
    assert!(run > 1.5 * walk && slow < run, "walk {walk}, run {run}, slow walk {slow} units/s");
}

#[test]
fn eval_prints_motion_matching_beside_the_graph_methods() {
    let dir = scratch("eval-mm");
    let json = dir.join("eval.json");
    let o = bpmg(&["eval", "--thresholds", "0.3", "--no-smoothness", "--json", json.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let row = text.lines().find(|l| l.split_whitespace().nth(1) == Some("mm")).expect("an mm row in Table 1");
    assert!(row.contains("n/a"), "connectivity is no notion of motion matching: {row}");
    assert!(text.contains("Table 2 (mm"), "{text}");
    assert!(text.contains("mm inertialize"), "{text}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let mm = &v["motion_matching"];
    let served = mm["table1"]["served"].as_u64().unwrap();
    assert!(served > 0 && mm["table1"]["response"].as_f64().unwrap() <= 6.0, "{mm}");
    assert!(mm["quality"]["acc_p99"].as_f64().unwrap() > 0.0);
    // The graph methods' rows do not mention it.
    assert!(v["table1"].as_array().unwrap().iter().all(|r| r["method"] != "mm"));
}

#[test]
fn build_warns_about_every_behaviour_it_does_not_cover_and_info_reads_it_back() {
    let dir = scratch("build-coverage");
    let out = dir.join("g.bpmg");
    let o = bpmg(&["build", "--method", "bpmg", "--threshold", "0.04", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (text, err) = (stdout(&o), stderr(&o));
    let graphs = bpmg_core::GraphSet::load_file(&out).unwrap();
    let gaps = graphs.coverage_gaps();
    assert!(!gaps.is_empty(), "0.04 covers every behaviour of the assets: {text}");
    // One warning per behaviour not covered, naming the behaviour, the part and the share.
    for gap in &gaps {
        let line = format!(
            "warning: BPMG: behaviour `{}` is not covered: the {} graph keeps {:.1} % of its frames (floor 50 %)",
            gap.behaviour,
            gap.part,
            100.0 * gap.share
        );
        assert!(err.contains(&line), "{line} in {err}");
    }
    assert_eq!(err.matches("is not covered").count(), gaps.len(), "{err}");
    let covered = graphs.covered_behaviours().len();
    let summary = format!(
        "covered behaviours (at least 50 % of their frames in every part they play in): {covered} of 4"
    );
    assert!(text.contains(&summary), "{text}");
    let info = bpmg(&["info", out.to_str().unwrap()]);
    assert!(stdout(&info).contains(&summary), "{}", stdout(&info));
    // A lower floor covers more (or as many); a floor outside 0..=1 is refused.
    let o = bpmg(&["build", "--method", "bpmg", "--threshold", "0.04", "--coverage-floor", "0"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).matches("is not covered").count() <= gaps.len());
    let o = bpmg(&["build", "--coverage-floor", "1.5"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("coverage floor 1.5"), "{}", stderr(&o));
}

/// World joint positions of every frame.
fn world_positions(skeleton: &bpmg_core::Skeleton, clip: &bpmg_core::Clip) -> Vec<glam::Vec3> {
    let mut out = Vec::new();
    let (mut t, mut p) = (vec![glam::Vec3::ZERO; skeleton.len()], vec![glam::Vec3::ZERO; skeleton.len()]);
    for f in 0..clip.frames() {
        clip.local_translations(skeleton, f, &mut t);
        skeleton.local_to_model_positions(clip.rotations(f), &t, &mut p);
        out.extend_from_slice(&p);
    }
    out
}

#[test]
fn convert_writes_an_amc_as_bvh_and_glb_with_the_joints_where_the_reader_put_them() {
    let Some(dir) = bpmg_testing::cmu16_dir() else { return };
    let out = scratch("convert");
    let amc = dir.join("16_35.amc");
    let asf = bpmg_core::io::acclaim::Asf::read_file(&dir.join("16.asf")).unwrap();
    let source = asf.read_amc(&amc, 120.0).unwrap();
    let expected = world_positions(asf.skeleton(), &source);
    let bvh = out.join("16_35.bvh");
    let o = bpmg(&["convert", amc.to_str().unwrap(), "-o", bvh.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (skeleton, clip) = bpmg_core::io::bvh::read_file(&bvh).unwrap();
    assert_eq!((clip.frames(), clip.fps()), (source.frames(), 120.0));
    let worst = world_positions(&skeleton, &clip)
        .iter()
        .zip(&expected)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f32::max);
    assert!(worst < 1e-4 * asf.skeleton().rest_height(), "BVH joints {worst} off");
    // glb, at 60 fps: half the frames, every second one in place.
    let glb = out.join("16_35.glb");
    let o = bpmg(&["convert", amc.to_str().unwrap(), "-o", glb.to_str().unwrap(), "--fps", "60"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (skeleton, clips) = bpmg_core::io::gltf::read_file(&glb).unwrap();
    assert_eq!(clips.len(), 1);
    let got = world_positions(&skeleton, &clips[0]);
    let n = skeleton.len();
    assert_eq!(clips[0].frames(), source.frames().div_ceil(2));
    let worst = (0..clips[0].frames())
        .flat_map(|f| (0..n).map(move |j| (f, j)))
        .map(|(f, j)| (got[f * n + j] - expected[2 * f * n + j]).length())
        .fold(0.0, f32::max);
    assert!(worst < 1e-3 * asf.skeleton().rest_height(), "glb joints {worst} off");
    // A folder in, a folder out; several inputs to one file is an error.
    let folder = out.join("all");
    let o = bpmg(&["convert", dir.to_str().unwrap(), "-o", folder.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // 48 clips and a manifest that keeps the labels, the order and the one-shots.
    assert_eq!(std::fs::read_dir(&folder).unwrap().count(), 49);
    let (source, converted) = (
        bpmg_core::MotionSet::load_dir(&dir).unwrap().set,
        bpmg_core::MotionSet::load_dir(&folder).unwrap().set,
    );
    assert_eq!(converted.behaviours(), source.behaviours());
    let labels = |s: &bpmg_core::MotionSet| {
        s.clips().iter().map(|c| (c.name.clone(), c.behaviour.clone())).collect::<Vec<_>>()
    };
    assert_eq!(labels(&converted), labels(&source));
    assert_eq!(converted.behaviour_specs(), source.behaviour_specs());
    let o = bpmg(&[
        "convert",
        amc.to_str().unwrap(),
        dir.join("16_36.amc").to_str().unwrap(),
        "-o",
        bvh.to_str().unwrap(),
    ]);
    assert!(!o.status.success() && stderr(&o).contains("takes one input file"), "{}", stderr(&o));
    // An .amc without its skeleton names the file and what is missing.
    let lone = out.join("lone");
    std::fs::create_dir_all(&lone).unwrap();
    std::os::unix::fs::symlink(&amc, lone.join("16_35.amc")).unwrap();
    let o = bpmg(&["convert", lone.join("16_35.amc").to_str().unwrap(), "-o", bvh.to_str().unwrap()]);
    assert!(
        !o.status.success() && stderr(&o).contains("16_35.amc: no skeleton for this motion"),
        "{}",
        stderr(&o)
    );
    let o = bpmg(&[
        "convert",
        lone.join("16_35.amc").to_str().unwrap(),
        "--skeleton",
        dir.join("16.asf").to_str().unwrap(),
        "-o",
        bvh.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn eval_steering_writes_a_row_per_method_with_the_turns_done() {
    let dir = scratch("eval-steering");
    let json = dir.path().join("steering.json");
    let csv = dir.path().join("steering.csv");
    let plot = dir.path().join("steering.svg");
    let straight = workspace().join("assets/locomotion");
    let out = bpmg(&[
        "eval",
        "--steering",
        "--data",
        straight.to_str().unwrap(),
        "--steering-seconds",
        "30",
        "--json",
        json.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // The plot: a panel per method, goal and facing drawn as lines.
    let svg = std::fs::read_to_string(&plot).unwrap();
    for method in ["bpmg:", "smg:", "mm:"] {
        assert!(svg.contains(method), "no {method} panel in the plot");
    }
    assert!(svg.matches("<polyline").count() >= 6, "two lines per panel");
    let table = stdout(&out);
    for method in ["bpmg", "smg", "mm", "source"] {
        assert!(table.lines().any(|l| l.starts_with(method)), "no {method} row:\n{table}");
    }
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.iter().map(|r| r["method"].as_str().unwrap()).collect::<Vec<_>>(), ["bpmg", "smg", "mm"]);
    for r in rows {
        let turns = r["turns"].as_u64().unwrap();
        assert!(turns >= 3, "a 30 s scenario turns a few times: {r}");
        // Every method turns the body to half the goals or more before the next one comes (a
        // half turn at the correction's 60°/s takes 3 s; goals change every 1.5–4 s).
        assert!(r["turns_done"].as_u64().unwrap() * 2 >= turns, "{r}");
        if r["method"] != "mm" {
            assert_eq!(r["quality"]["pops"], 0, "{r}");
        }
        // The trace holds desired and actual headings for plots.
        assert!(r["trace"].as_array().unwrap().len() > 100);
    }
    // The paper's straight clips only: the graphs' correction does most turning.
    assert!(rows[0]["warp_share"].as_f64().unwrap() > 0.5, "{}", rows[0]);
    // Paths: a 4 m circle and a figure eight at two gaits, per method, each lap covered; the
    // graph characters keep their root within a quarter metre of the circle on average.
    let paths = v["paths"].as_array().unwrap();
    assert_eq!(paths.len(), 12, "{paths:?}");
    for p in paths {
        assert!(p["covered"].as_f64().unwrap() > 0.95, "{p}");
        if p["path"] == "circle:4" && p["method"] != "mm" {
            assert!(p["mean_distance"].as_f64().unwrap() < 0.25, "{p}");
        }
    }
    let csv = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(csv.starts_with("method,heading_error_mean_deg,"));
}

#[test]
fn eval_steering_on_the_default_turning_data_turns_through_the_captured_turns() {
    // Without --data, steering commands use the steerable assets/turning.
    let dir = scratch("eval-steering-turns");
    let json = dir.join("steering.json");
    let out = bpmg(&["eval", "--steering", "--steering-seconds", "60", "--json", json.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    for r in v["rows"].as_array().unwrap() {
        // On the straight default data the graphs' correction does nine tenths of the turning;
        // with veers and right-angle turns in the data, the clips do most of it.
        let warp = r["warp_share"].as_f64().unwrap();
        assert!(warp < 0.65, "{}: the correction does {warp} of the turning", r["method"]);
        assert!(r["turns_done"].as_u64().unwrap() * 2 >= r["turns"].as_u64().unwrap(), "{r}");
    }
}

/// Direction of horizontal root travel (yaw, atan2(x, z)) over frames `range` of a clip.
fn travel_yaw(clip: &bpmg_core::Clip, range: std::ops::Range<usize>) -> f32 {
    let a = clip.root_translation(range.start);
    let b = clip.root_translation(range.end);
    (b.x - a.x).atan2(b.z - a.z)
}

fn wrap(a: f32) -> f32 {
    (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

#[test]
fn synth_steer_turns_the_walk_left_by_the_scripted_heading_with_every_method() {
    let dir = scratch("synth-steer");
    for method in ["bpmg", "smg", "mm"] {
        let out = dir.join(format!("{method}.bvh"));
        let o = bpmg(&[
            "synth",
            "--method",
            method,
            "--steer",
            "0@0,90@2",
            "--duration",
            "7",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        let (_, clip) = bpmg_core::io::bvh::read_file(&out).expect("our reader reads the output");
        // Straight on before the turn (a step's sway aside), a quarter turn left well after it.
        let before = travel_yaw(&clip, 30..110);
        let after = travel_yaw(&clip, 330..420);
        let turned = wrap(after - before).to_degrees();
        assert!(
            (65.0..115.0).contains(&turned),
            "{method}: turned {turned}° (before {before}, after {after})"
        );
        let early = wrap(travel_yaw(&clip, 60..110) - travel_yaw(&clip, 10..60)).to_degrees();
        assert!(early.abs() < 25.0, "{method}: no turn before it is asked for: {early}°");
    }
    // A bad entry is named, and nothing is written.
    let out = dir.join("bad.bvh");
    let o = bpmg(&["synth", "--steer", "0@0,left@2", "-o", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("entry 1 (`left@2`)"), "{}", stderr(&o));
    assert!(!out.exists());
    let o = bpmg(&["synth", "--steer", "0@0,speed=fly@2", "-o", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("`fly` is not a gait") && stderr(&o).contains("slow_walk"), "{}", stderr(&o));
}

#[test]
fn synth_path_circle_keeps_the_body_near_the_circle_and_goes_round() {
    let dir = scratch("synth-path");
    let out = dir.join("circle.bvh");
    // Started in the walk (without --script, the slowest gait).
    let o = bpmg(&[
        "synth",
        "--path",
        "circle:3",
        "--script",
        "walk@0",
        "--duration",
        "12",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, clip) = bpmg_core::io::bvh::read_file(&out).expect("our reader reads the output");
    let ground = |f: usize| {
        let t = clip.root_translation(f);
        glam::Vec2::new(t.x, t.z)
    };
    // The heading turns one way all along: summed over half-second steps it passes a half turn.
    let mut turned = 0.0f32;
    let mut last = travel_yaw(&clip, 0..30);
    for f in (30..clip.frames() - 30).step_by(30) {
        let y = travel_yaw(&clip, f..f + 30);
        turned += wrap(y - last);
        last = y;
    }
    assert!(turned.to_degrees() > 180.0, "turned {}° in 12 s", turned.to_degrees());
    // The body keeps to a circle: distances from the centroid of the second half stay near
    // their mean (a 3 m radius, in the data's unit).
    let second: Vec<glam::Vec2> = (clip.frames() / 2..clip.frames()).map(ground).collect();
    let metre = 1.0 / bpmg_core::generate::METRES_PER_UNIT;
    let all: Vec<glam::Vec2> = (0..clip.frames()).map(ground).collect();
    let centre = all.iter().copied().sum::<glam::Vec2>() / all.len() as f32;
    let radii: Vec<f32> = second.iter().map(|p| (*p - centre).length() / metre).collect();
    let mean = radii.iter().sum::<f32>() / radii.len() as f32;
    assert!((2.0..4.0).contains(&mean), "mean radius {mean} m");
    assert!(radii.iter().all(|r| (r - mean).abs() < 1.0), "radius {mean} m ± more than 1 m: {radii:?}");
}

#[test]
fn synth_onto_xbot_writes_the_character_walking_and_it_validates() {
    let Some(xbot) = bpmg_testing::xbot() else { return };
    let dir = scratch("synth-onto");
    let out = dir.join("xbot.glb");
    let o = bpmg(&[
        "synth",
        "--method",
        "smg",
        "--script",
        "walk@0",
        "--duration",
        "3",
        "--onto",
        xbot.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The character's meshes, materials and skin come back unchanged, with one animation.
    let back = bpmg_core::io::gltf::read_character(&out).unwrap();
    let original = bpmg_core::io::gltf::read_character(&xbot).unwrap();
    assert_eq!(back.meshes, original.meshes);
    let (skeleton, clips) = bpmg_core::io::gltf::read_file(&out).unwrap();
    assert_eq!(clips.len(), 1);
    assert!(clips[0].duration_s() > 2.5, "{}", clips[0].duration_s());
    // It walks: the hips travel at a walker's pace in metres (Xbot's scene unit). The motion
    // reader leaves out the armature above the joints, so the hips' translations (in the
    // armature's centimetres, turned 90°) go through its transform here.
    assert_eq!(skeleton.joint(skeleton.root()).name, "mixamorig:Hips");
    let base = back.skeleton.base();
    let path = clips[0].root_translations();
    let (a, b) = (base.transform_point3(path[0]), base.transform_point3(path[path.len() - 1]));
    let speed = glam::Vec2::new(b.x - a.x, b.z - a.z).length() / clips[0].duration_s();
    assert!((0.8..2.0).contains(&speed), "Xbot walks at {speed} m/s");
    let validator = workspace().join("tools/gltf-validate");
    if validator.join("node_modules").is_dir() {
        let v = Command::new("node").arg(validator.join("validate.js")).arg(&out).output().expect("run node");
        assert!(v.status.success(), "validator: {}{}", stdout(&v), stderr(&v));
    } else {
        assert!(!ci(), "the glTF validator must be installed in CI (scripts/setup)");
    }
}

#[test]
fn synth_onto_ybot_fbx_writes_a_new_glb_that_validates() {
    let Some(ybot) = bpmg_testing::ybot() else { return };
    let dir = scratch("synth-onto-fbx");
    let out = dir.join("ybot.glb");
    let o = bpmg(&[
        "synth",
        "--method",
        "bpmg",
        "--script",
        "walk@0,run@1.5",
        "--duration",
        "3",
        "--onto",
        ybot.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The new file holds Y Bot's two meshes, every vertex skinned as in the FBX file.
    let back = bpmg_core::io::gltf::read_character(&out).unwrap();
    let original = bpmg_core::io::read_character(&ybot).unwrap();
    assert_eq!(back.meshes.len(), 2);
    for (a, b) in back.meshes.iter().zip(&original.meshes) {
        assert_eq!((a.positions.len(), &a.indices, &a.joints), (b.positions.len(), &b.indices, &b.joints));
        assert!(a.positions.iter().zip(&b.positions).all(|(p, q)| (*p - *q).length() < 1e-5));
    }
    assert!(back.skeleton.bind_mismatch() < 1e-3);
    // It travels as the motion does, in metres.
    let (skeleton, clips) = bpmg_core::io::gltf::read_file(&out).unwrap();
    assert_eq!(skeleton.joint(skeleton.root()).name, "mixamorig:Hips");
    let base = back.skeleton.base();
    let path = clips[0].root_translations();
    let (a, b) = (base.transform_point3(path[0]), base.transform_point3(path[path.len() - 1]));
    let speed = glam::Vec2::new(b.x - a.x, b.z - a.z).length() / clips[0].duration_s();
    assert!((0.8..4.0).contains(&speed), "Y Bot moves at {speed} m/s");
    let validator = workspace().join("tools/gltf-validate");
    if validator.join("node_modules").is_dir() {
        let v = Command::new("node").arg(validator.join("validate.js")).arg(&out).output().expect("run node");
        assert!(v.status.success(), "validator: {}{}", stdout(&v), stderr(&v));
    } else {
        assert!(!ci(), "the glTF validator must be installed in CI (scripts/setup)");
    }
}

#[test]
fn convert_gives_an_in_place_fbx_take_its_ground_motion_from_the_feet() {
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    let out = scratch("convert-fbx");
    let file = dir.join("Walking.fbx");
    let speed = |args: &[&str]| {
        let bvh = out.join("walking.bvh");
        let mut all = vec!["convert", file.to_str().unwrap(), "-o", bvh.to_str().unwrap()];
        all.extend_from_slice(args);
        let o = bpmg(&all);
        assert!(o.status.success(), "{}", stderr(&o));
        let (skeleton, clip) = bpmg_core::io::bvh::read_file(&bvh).unwrap();
        let path = clip.root_translations();
        assert_eq!(skeleton.root(), 0);
        let d = path[path.len() - 1] - path[0];
        (glam::Vec2::new(d.x, d.z).length() / clip.duration_s(), stderr(&o))
    };
    // Metres per second: the FBX reader works in metres and BVH keeps them.
    let (feet, said) = speed(&[]);
    assert!((0.9..1.7).contains(&feet), "{feet} m/s");
    assert!(said.contains("in place"), "{said}");
    let (file_speed, _) = speed(&["--root-motion", "file"]);
    assert!(file_speed < 0.1, "{file_speed} m/s");
}

#[test]
fn info_prints_an_fbx_files_takes_units_and_axes() {
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    let file = dir.join("Walking.fbx");
    let o = bpmg(&["info", file.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let fbx = &v["fbx"][0];
    assert_eq!(fbx["format"], "binary FBX 7700");
    assert!((fbx["file_unit_m"].as_f64().unwrap() - 0.01).abs() < 1e-9, "centimetres: {fbx}");
    assert_eq!(fbx["fps"], 30.0);
    assert_eq!(fbx["takes"][0]["name"], "mixamo.com");
    assert_eq!(fbx["takes"][0]["frames"], 32);
    assert_eq!(v["skeleton"]["joints"].as_array().unwrap().len(), 65);
    let o = bpmg(&["info", file.to_str().unwrap()]);
    assert!(stdout(&o).contains("take `mixamo.com`: 0.000–1.033 s, 32 frames"), "{}", stdout(&o));
}

#[test]
fn info_onto_prints_the_map_and_what_stays_unmapped() {
    let Some(xbot) = bpmg_testing::xbot() else { return };
    let data = workspace().join("assets/turning");
    let o = bpmg(&["info", data.to_str().unwrap(), "--onto", xbot.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let roles = v["onto"]["roles"].as_array().unwrap();
    let row =
        |role: &str| roles.iter().find(|r| r["role"] == role).unwrap_or_else(|| panic!("{role}: {roles:?}"));
    assert_eq!(row("left_upper_leg")["target"], "mixamorig:LeftUpLeg");
    assert_eq!(row("left_upper_leg")["source"], "LeftUpLeg");
    assert_eq!(row("right_hand")["target"], "mixamorig:RightHand");
    let unmapped = v["onto"]["unmapped"].as_array().unwrap();
    assert!(unmapped.iter().any(|u| u == "mixamorig:LeftHandIndex1"), "{unmapped:?}");
    assert_eq!(v["onto"]["joints"], 65);
}

#[test]
fn onto_errors_name_the_file_and_what_is_wrong() {
    let Some(xbot) = bpmg_testing::xbot() else { return };
    let dir = scratch("onto-errors");
    let data = workspace().join("assets/turning");
    // A glTF without a skin.
    let plain = dir.join("box.gltf");
    std::fs::write(
        &plain,
        r#"{"asset":{"version":"2.0"},"nodes":[{"name":"box"}],"scenes":[{"nodes":[0]}]}"#,
    )
    .unwrap();
    let o = bpmg(&["info", data.to_str().unwrap(), "--onto", plain.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("box.gltf") && stderr(&o).contains("no skin"), "{}", stderr(&o));
    // A role table naming a joint the character does not have.
    let roles = dir.join("roles.toml");
    std::fs::write(&roles, "left_hand = \"mixamorig:LeftPaw\"\n").unwrap();
    let o = bpmg(&[
        "info",
        data.to_str().unwrap(),
        "--onto",
        xbot.to_str().unwrap(),
        "--roles",
        roles.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("mixamorig:LeftPaw") && stderr(&o).contains("left_hand"), "{}", stderr(&o));
    // The character's own file is a .glb.
    let o = bpmg(&[
        "synth",
        "--script",
        "walk@0",
        "--onto",
        xbot.to_str().unwrap(),
        "-o",
        dir.join("x.bvh").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--onto"), "{}", stderr(&o));
}

/// A sharded build as a cluster runs it: `bpmg generate --frames` writes a database, four
/// `bpmg build --shard K/4` processes scan it side by side, `bpmg merge` joins their partial
/// files, and the graph files are the single build's, byte for byte (`--no-prune`'s too).
/// Bad merges fail naming what is wrong.
#[test]
fn four_shards_in_separate_processes_merge_into_the_single_build() {
    let dir = scratch("shards");
    let data = dir.path().join("data");
    let s = |p: &Path| p.to_str().expect("UTF-8 path").to_owned();
    let out = bpmg(&["generate", "--frames", "3000", "--cycles", "2", "-o", &s(&data)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("clips ("), "{}", stderr(&out));
    let common = ["--data", &s(&data), "--threshold", "0.2"];
    let single = dir.path().join("single.bpmg");
    let out = bpmg(&[&["build"][..], &common, &["-o", &s(&single)]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("tiles pruned"), "the build says what pruning skipped: {}", stderr(&out));
    let full = dir.path().join("full.bpmg");
    let out = bpmg(&[&["build"][..], &common, &["--no-prune", "-o", &s(&full)]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    let parts: Vec<PathBuf> = (0..4).map(|k| dir.path().join(format!("part-{k}.bpmgpart"))).collect();
    let children: Vec<std::process::Child> = parts
        .iter()
        .enumerate()
        .map(|(k, p)| {
            Command::new(env!("CARGO_BIN_EXE_bpmg"))
                .args([&["build"][..], &common, &["--shard", &format!("{k}/4"), "-o", &s(p)]].concat())
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("start a shard")
        })
        .collect();
    for child in children {
        let out = child.wait_with_output().expect("shard runs");
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(stdout(&out).contains("transitions; wrote"), "{}", stdout(&out));
    }
    let merged = dir.path().join("merged.bpmg");
    let mut args: Vec<String> = ["merge"].iter().chain(&common).map(|a| (*a).to_owned()).collect();
    args.extend(["-o".to_owned(), s(&merged)]);
    args.extend(parts.iter().rev().map(|p| s(p)));
    let out = bpmg(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(out.status.success(), "{}", stderr(&out));
    let read = |p: &Path| std::fs::read(p).expect("graph file");
    let smg = |p: &Path| p.with_file_name(format!("{}.smg.bpmg", p.file_stem().unwrap().to_str().unwrap()));
    assert!(read(&merged) == read(&single), "merged BPMG file is the single build's");
    assert!(read(&smg(&merged)) == read(&smg(&single)), "merged SMG file is the single build's");
    assert!(read(&full) == read(&single), "the full grid's BPMG file is the pruned build's");
    assert!(read(&smg(&full)) == read(&smg(&single)), "the full grid's SMG file is the pruned build's");
    // A shard missing, another threshold, a file that is no partial scan.
    let merge = |extra: &[&str], partials: &[&Path]| {
        let mut a: Vec<String> = ["merge", "--data", &s(&data)].iter().map(|x| (*x).to_owned()).collect();
        a.extend(extra.iter().map(|x| (*x).to_owned()));
        a.extend(partials.iter().map(|p| s(p)));
        let out = bpmg(&a.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(!out.status.success());
        stderr(&out)
    };
    let three: Vec<&Path> = parts[..3].iter().map(PathBuf::as_path).collect();
    assert!(merge(&["--threshold", "0.2"], &three).contains("missing shard(s) 3/4"));
    let all: Vec<&Path> = parts.iter().map(PathBuf::as_path).collect();
    assert!(merge(&["--threshold", "0.25"], &all).contains("other data, parameters or method"));
    let e = merge(&["--threshold", "0.2"], &[&single]);
    assert!(e.contains("single.bpmg") && e.contains("not a bpmg partial scan"), "{e}");
}
