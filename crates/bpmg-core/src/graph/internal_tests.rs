//! Tests of the build internals (features, window distances, candidates), which are not part
//! of the public API: candidate detection on a synthetic case with known minima, and the tiled
//! distances against the reference on the CMU clips.

#![allow(clippy::unwrap_used)]

use crate::distance::{Prepared, reference, window_distance_grid};
use crate::features::{self, PartFeatures};
use crate::graph::BuildConfig;
use crate::graph::candidates::{self, Candidate, CandidateParams, TILE};
use crate::{MotionSet, Segmentation};

/// A deterministic pseudo-random value in [0, 1).
fn noise(seed: u64) -> f32 {
    let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(0x632b_e59b_d9b3_e7d5);
    x ^= x >> 31;
    x = x.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x ^= x >> 29;
    (x >> 40) as f32 / (1u64 << 24) as f32
}

/// Two clips of random 3-D features, with exact copies of windows placed at known spots: a
/// window of `a` copied into `b` (twice, once across the tile border) and once into `a` itself.
/// Every other frame of `b` lies two units away (and the three axes of `a` are independent),
/// so under a tight threshold exactly these pairs are candidates.
fn known_minima(window: usize) -> (PartFeatures, Vec<(u32, u32, u32, u32)>) {
    let (na, nb) = (TILE + 60, TILE + 40);
    let mut a: Vec<[f32; 3]> =
        (0..na).map(|f| [noise(3 * f as u64), noise(3 * f as u64 + 1), noise(3 * f as u64 + 2)]).collect();
    let far = |f: usize| 2.0 + noise(7 * f as u64 + 5);
    let mut b: Vec<[f32; 3]> = (0..nb).map(|f| [far(f), far(f + 1000), -far(f + 2000)]).collect();
    let copies = [(5usize, 3usize), (TILE + 1, TILE - 1)];
    for &(i, j) in &copies {
        b[j..j + window].copy_from_slice(&a[i..i + window]);
    }
    // Within `a`: frames 150.. repeat frames 40.. .
    let (src, dst) = (40usize, 150usize);
    let w: Vec<[f32; 3]> = a[src..src + window].to_vec();
    a[dst..dst + window].copy_from_slice(&w);
    let values: Vec<f32> = a.iter().chain(&b).flatten().copied().collect();
    let f = PartFeatures::from_rows("synthetic", 3, &[na, nb], values).expect("shape");
    let mut expected = vec![(0, src as u32, 0, dst as u32)];
    expected.extend(copies.iter().map(|&(i, j)| (0, i as u32, 1, j as u32)));
    expected.sort_unstable();
    (f, expected)
}

#[test]
fn candidates_of_a_synthetic_case_with_known_minima() {
    for window in [4, 10] {
        let (f, expected) = known_minima(window);
        let params = CandidateParams { window, threshold: 0.05, radius: window / 2 };
        let fast = candidates::find(&[&f], &params, &|_, _| {}).remove(0);
        let keys: Vec<_> = fast.iter().map(Candidate::key).collect();
        assert_eq!(keys, expected, "window {window}");
        assert!(fast.iter().all(|c| c.distance == 0.0));
        let slow = candidates::find_reference(&[&f], &params).remove(0);
        assert_eq!(slow, fast);
        // Exact copies pass any positive threshold, and nothing else comes close to them.
        let tight = CandidateParams { threshold: 1e-6, ..params };
        assert_eq!(candidates::find(&[&f], &tight, &|_, _| {}).remove(0), fast);
        // A loose threshold adds chance minima between random frames, never loses the copies.
        let loose = CandidateParams { threshold: 0.5, ..params };
        let many: Vec<_> =
            candidates::find(&[&f], &loose, &|_, _| {}).remove(0).iter().map(Candidate::key).collect();
        assert!(many.len() > expected.len() && expected.iter().all(|k| many.contains(k)));
        assert_eq!(
            candidates::find_reference(&[&f], &loose)
                .remove(0)
                .iter()
                .map(Candidate::key)
                .collect::<Vec<_>>(),
            many
        );
    }
}

/// The CMU clips at 60 fps with the paper's segmentation, or `None` when the data is absent.
fn cmu() -> Option<(MotionSet, Segmentation)> {
    let dir = bpmg_testing::cmu_dir()?;
    let set = MotionSet::load_dir(&dir).expect("CMU clips load").set.resampled(60.0);
    let seg = Segmentation::paper(set.skeleton()).expect("paper segmentation of CMU names");
    Some((set, seg))
}

#[test]
fn cmu_fast_distances_match_reference() {
    let Some((set, seg)) = cmu() else { return };
    let config = BuildConfig::default();
    let mut parts = features::compute(&set, &seg, config.feature_weights());
    parts.extend(features::compute(
        &set,
        &Segmentation::whole_body(set.skeleton()),
        config.feature_weights(),
    ));
    for f in &parts {
        assert!(f.dim() > 0, "part {} has features", f.part);
        let p = Prepared::new(f);
        for (a, b) in [(0, 0), (0, 1), (2, 3), (3, 1)] {
            let fast = window_distance_grid(&p, a, b, config.window, TILE);
            let slow = reference::window_distance_grid(f, a, b, config.window);
            assert_eq!(fast.len(), slow.len());
            let worst = fast.iter().zip(&slow).map(|(x, y)| (f64::from(*x) - y).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-4, "part {} clips {a},{b}: max difference {worst}", f.part);
        }
    }
}

#[test]
fn where_a_clip_was_captured_does_not_change_its_features() {
    // The same walk, once more 4 m across and 7 m back in the room: the features are anchored
    // on the body (the ground frame under the root, the root, a joint), so they are the same.
    let set = crate::generate::generate_locomotion(&crate::generate::GenerateConfig::default()).unwrap();
    let root = set.skeleton().root();
    let mut moved = set.clips()[0].clone();
    let shift = glam::Vec3::new(400.0, 0.0, -700.0) / crate::generate::METRES_PER_UNIT / 100.0;
    moved.transform_root_motion(root, glam::Affine3A::from_translation(shift));
    let here = MotionSet::new(set.skeleton().clone(), vec![set.clips()[0].clone()]).unwrap();
    let there = MotionSet::new(set.skeleton().clone(), vec![moved]).unwrap();
    let config = BuildConfig::default();
    for seg in [Segmentation::paper(here.skeleton()).unwrap(), Segmentation::whole_body(here.skeleton())] {
        for (a, b) in features::compute(&here, &seg, config.feature_weights()).iter().zip(features::compute(
            &there,
            &seg,
            config.feature_weights(),
        )) {
            let worst = a.values().iter().zip(b.values()).map(|(x, y)| (x - y).abs()).fold(0.0_f32, f32::max);
            assert!(worst < 1e-3, "{}: features differ by {worst} between two places in the room", a.part);
        }
    }
}
