//! `--onto X.glb` (or `X.fbx`): the user's own character, for `bpmg info` and `bpmg synth`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use bpmg_core::io::gltf::{SkinnedCharacter, TargetAnimation, skinned_glb, write_character_glb};
use bpmg_core::io::read_character;
use bpmg_core::retarget::{RetargetConfig, RetargetMap, Retargeter, RoleTable};
use bpmg_core::{Clip, MotionSet};
use serde::Serialize;

/// The options that name a character to retarget onto.
#[derive(Debug, Clone, clap::Args)]
pub struct OntoArgs {
    /// A skinned glTF (`.glb`/`.gltf`) or FBX (`.fbx`) character to retarget the motion onto (its joints found
    /// by their roles: hips, spine, arms, legs …).
    #[arg(long, value_name = "FILE")]
    pub onto: Option<PathBuf>,
    /// A TOML table naming the character's joints where the automatic roles are wrong
    /// (`left_hand = "hand_l"`, `spine = ["spine_01", "spine_02"]`; roles: hips, spine, neck,
    /// head, left_/right_ clavicle, upper_arm, lower_arm, hand, upper_leg, lower_leg, foot,
    /// toe).
    #[arg(long, value_name = "FILE", requires = "onto")]
    pub roles: Option<PathBuf>,
}

/// The character of `--onto` and the map from `motion` onto it.
pub fn map(
    motion: &MotionSet,
    onto: &Path,
    roles: Option<&Path>,
) -> anyhow::Result<(SkinnedCharacter, RetargetMap)> {
    let character =
        read_character(onto).with_context(|| format!("reading the character {}", onto.display()))?;
    let table = match roles {
        Some(path) => {
            let text =
                std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
            RoleTable::from_toml(&text, &path.display().to_string())?
        }
        None => RoleTable::default(),
    };
    let map = RetargetMap::new(motion, character.skeleton.clone(), &RoleTable::default(), &table)
        .with_context(|| format!("mapping the motion onto {}", onto.display()))?;
    Ok((character, map))
}

/// One row of the map as `bpmg info --onto` prints it.
#[derive(Debug, Serialize)]
pub struct MapRow {
    /// The role (`left_upper_arm`, `spine`, …).
    pub role: String,
    /// The character's joint.
    pub target: String,
    /// The motion's joint it follows (two for a chain of another length, with the weight).
    pub source: String,
}

/// The map as `bpmg info --onto` shows it.
#[derive(Debug, Serialize)]
pub struct MapJson {
    /// The character file.
    pub character: String,
    /// Its joints.
    pub joints: usize,
    /// Its skinned meshes and their vertices.
    pub meshes: Vec<(String, usize)>,
    /// Target units per source unit.
    pub scale: f32,
    /// Role by role.
    pub roles: Vec<MapRow>,
    /// The character's joints that keep their bind pose.
    pub unmapped: Vec<String>,
}

/// Describes `map` (of `character`).
pub fn describe(character: &SkinnedCharacter, map: &RetargetMap) -> MapJson {
    let target = map.target();
    let role_of: std::collections::HashMap<usize, &str> =
        map.target_roles().entries().into_iter().map(|(r, j)| (j, r)).collect();
    let roles = map
        .pairs()
        .into_iter()
        .map(|(t, a, b, w)| MapRow {
            role: role_of.get(&t).copied().unwrap_or("?").to_owned(),
            target: target.joints()[t].name.clone(),
            source: if a == b || w <= 0.0 {
                map.source_name(a).to_owned()
            } else {
                format!("{} → {} ({:.0} %)", map.source_name(a), map.source_name(b), 100.0 * w)
            },
        })
        .collect();
    MapJson {
        character: character.path.display().to_string(),
        joints: target.len(),
        meshes: character.meshes.iter().map(|m| (m.name.clone(), m.positions.len())).collect(),
        scale: map.scale(),
        roles,
        unmapped: map.unmapped().into_iter().map(|j| target.joints()[j].name.clone()).collect(),
    }
}

/// Prints [`describe`] as a table.
pub fn print(info: &MapJson) {
    let vertices: usize = info.meshes.iter().map(|m| m.1).sum();
    println!(
        "character {}: {} joints, {} skinned mesh(es) of {vertices} vertices; scale {:.5} (its units per the motion's)",
        info.character,
        info.joints,
        info.meshes.len(),
        info.scale
    );
    println!("{:<16} {:<28} follows", "role", "joint");
    for r in &info.roles {
        println!("{:<16} {:<28} {}", r.role, r.target, r.source);
    }
    println!("keep their bind pose ({}): {}", info.unmapped.len(), info.unmapped.join(", "));
}

/// Writes `clip` (on `motion`'s skeleton, root motion in the world) retargeted onto the
/// character of `onto` as its own `.glb`: its meshes, materials and skin, the motion on its
/// joints. A `.glb` character is written back with everything it holds; an `.fbx` (or `.gltf`)
/// one as a new `.glb` of its skinned meshes (base colours, no textures).
pub fn write(
    args: &OntoArgs,
    motion_skeleton: &bpmg_core::Skeleton,
    clip: &Clip,
    output: &Path,
) -> anyhow::Result<()> {
    let Some(onto) = &args.onto else { anyhow::bail!("no --onto character") };
    // The map reads standing heights from the motion it retargets: the synthesised clip.
    let set = MotionSet::new(motion_skeleton.clone(), vec![clip.clone()]).context("the synthesised clip")?;
    let (character, map) = map(&set, onto, args.roles.as_deref())?;
    let map = Arc::new(map);
    let target = map.target().clone();
    let mut animation = TargetAnimation {
        name: clip.name.clone(),
        fps: clip.fps(),
        translated: map.target_roles().hips,
        animated: (0..target.len()).map(|j| map.is_driven(j)).collect(),
        ..TargetAnimation::default()
    };
    let mut onto_pose = Retargeter::new(Arc::clone(&map), RetargetConfig::default());
    let n = motion_skeleton.len();
    let (mut r, mut t, mut model) =
        (vec![glam::Quat::IDENTITY; n], vec![glam::Vec3::ZERO; n], vec![glam::Affine3A::IDENTITY; n]);
    let hips = map.target_roles().hips;
    let mut path = (glam::Vec3::ZERO, glam::Vec3::ZERO);
    for f in 0..clip.frames() {
        clip.sample(motion_skeleton, f as f32, &mut r, &mut t);
        motion_skeleton.local_to_model(&r, &t, &mut model);
        let world = onto_pose.apply(&model, 1.0 / clip.fps());
        let at = glam::Vec3::from(world[hips].translation);
        if f == 0 {
            path.0 = at;
        }
        path.1 = at;
        animation.rotations.extend_from_slice(onto_pose.local_rotations());
        animation.translations.push(onto_pose.local_translations()[animation.translated]);
    }
    let is_glb = onto.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    if is_glb {
        // The character's own file, its materials and textures kept.
        write_character_glb(onto, &target, &animation, output)?;
    } else {
        // An FBX (or .gltf) character: a new .glb of its meshes, skin and the motion.
        let glb = skinned_glb(&character, &animation, output)?;
        std::fs::write(output, glb).with_context(|| format!("writing {}", output.display()))?;
    }
    let travel = path.1 - path.0;
    eprintln!(
        "wrote {} ({} on {} joints of {}, {} frames; the hips travel {:.2} units at {:.2} units/s)",
        output.display(),
        clip.name,
        animation.animated.iter().filter(|&&a| a).count(),
        onto.display(),
        clip.frames(),
        glam::Vec2::new(travel.x, travel.z).length(),
        glam::Vec2::new(travel.x, travel.z).length() / clip.duration_s().max(1e-6)
    );
    Ok(())
}
