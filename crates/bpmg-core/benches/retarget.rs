//! The cost of retargeting a pose onto the user's own character: `Retargeter::apply` (world
//! rotations copied, the hips placed, both legs solved by two-bone IK) and the skinning
//! matrices, per pose, beside a character's own `tick` on the same machine and data (the CMU
//! walk and run, the 31-joint skeleton, onto Mixamo's 65-joint Xbot; onto the CMU skeleton
//! itself when Xbot is absent).

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;

use bpmg_core::retarget::{RetargetConfig, RetargetMap, Retargeter, RoleTable, TargetSkeleton};
use bpmg_core::runtime::{Character, CharacterConfig};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let Some((set, graphs, _)) = common::cmu() else { return };
    let (set, graphs) = (Arc::new(set), Arc::new(graphs));
    let target = match bpmg_testing::xbot() {
        Some(x) => bpmg_core::io::gltf::read_character(&x).unwrap().skeleton,
        None => TargetSkeleton::from_skeleton(set.skeleton()).unwrap(),
    };
    let map = Arc::new(RetargetMap::new(&set, target, &RoleTable::default(), &RoleTable::default()).unwrap());
    let mut character =
        Character::new(Arc::clone(&graphs), Arc::clone(&set), CharacterConfig::default(), "walk").unwrap();
    // A second of poses to retarget, walking.
    let poses: Vec<Vec<glam::Affine3A>> = (0..60)
        .map(|_| {
            character.tick(1.0 / 60.0);
            character.pose().model_transforms().to_vec()
        })
        .collect();
    let mut onto = Retargeter::new(Arc::clone(&map), RetargetConfig::default());
    let mut skin = vec![glam::Mat4::IDENTITY; map.target().skin_joints().len()];
    let mut group = c.benchmark_group("retarget");
    let mut k = 0;
    group.bench_function("apply", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            onto.apply(&poses[k], 1.0 / 60.0).len()
        });
    });
    group.bench_function("apply_and_skin_matrices", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            onto.apply(&poses[k], 1.0 / 60.0);
            onto.skin_matrices(&mut skin);
        });
    });
    let mut no_lock =
        Retargeter::new(Arc::clone(&map), RetargetConfig { foot_lock: false, ..RetargetConfig::default() });
    group.bench_function("apply_without_foot_locks", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            no_lock.apply(&poses[k], 1.0 / 60.0).len()
        });
    });
    group.bench_function("character_tick", |b| b.iter(|| character.tick(1.0 / 60.0).len()));
    group.finish();
}

criterion_group! { name = benches; config = Criterion::default().sample_size(30); targets = bench }
criterion_main!(benches);
