//! `graph_build`: BPMG (four parts) and SMG built together from the CMU clips at 60 fps, the
//! tiled fast path against the plain reference in the same run, and the fast path on one
//! rayon thread (for the parallel speed-up). Targets: fast ≥ 20× the reference, whole build
//! under 1 s on two cores.

use std::hint::black_box;
use std::time::Duration;

use bpmg_core::graph::{Backend, GraphBuilder};
use bpmg_core::{MotionSet, Segmentation};
use criterion::{Criterion, criterion_group, criterion_main};

fn graph_build(c: &mut Criterion) {
    let Some(dir) = bpmg_testing::cmu_dir() else { return };
    let set = MotionSet::load_dir(&dir).expect("CMU clips load").set.resampled(60.0);
    let segmentation = Segmentation::paper(set.skeleton()).expect("CMU names");
    let build = |backend| {
        GraphBuilder::new(black_box(&set), &segmentation).backend(backend).build_with_smg().expect("build")
    };
    let mut group = c.benchmark_group("graph_build");
    group.sample_size(20).measurement_time(Duration::from_secs(5));
    group.bench_function("cmu_bpmg_smg_tiled", |b| b.iter(|| build(Backend::Tiled)));
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    group.bench_function("cmu_bpmg_smg_tiled_1_thread", |b| b.iter(|| one.install(|| build(Backend::Tiled))));
    group.sample_size(10).measurement_time(Duration::from_secs(10));
    group.bench_function("cmu_bpmg_smg_reference", |b| b.iter(|| build(Backend::Reference)));
    group.finish();
}

criterion_group!(benches, graph_build);
criterion_main!(benches);
