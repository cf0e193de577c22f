//! Motion quality on real capture: a long seeded sequence of behaviour requests on the CMU
//! clips, measured by the crate's own quality measure (`metrics::quality`), against the
//! targets of the transition-quality work: BPMG with the default blending moves about as
//! smoothly as the source clips, no worse than SMG with the same blending, and never pops.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use bpmg_core::graph::{GraphBuilder, ThresholdRange};
use bpmg_core::metrics::{QualityConfig, SequenceConfig, measure_sequence};
use bpmg_core::runtime::{BlendMode, CharacterConfig};
use bpmg_core::{GraphSet, MotionSet, Segmentation};

fn connected(set: &MotionSet, seg: &Segmentation) -> Arc<GraphSet> {
    Arc::new(
        GraphBuilder::new(set, seg).lowest_connecting(ThresholdRange::default()).build().expect("connects"),
    )
}

#[test]
fn bpmg_moves_like_its_sources_on_the_cmu_clips() {
    let Some(dir) = bpmg_testing::cmu_dir() else { return };
    let set = Arc::new(MotionSet::load_dir(&dir).unwrap().set.resampled(60.0));
    let bpmg = connected(&set, &Segmentation::paper(set.skeleton()).unwrap());
    let smg = connected(&set, &Segmentation::whole_body(set.skeleton()));
    let seq = SequenceConfig { seconds: 60.0, seed: 1, ..SequenceConfig::default() };
    let qc = QualityConfig::default();
    let run = |g: &Arc<GraphSet>, blend| {
        let config = CharacterConfig { blend, ..CharacterConfig::default() };
        measure_sequence(Arc::clone(g), Arc::clone(&set), config, &seq, &qc).unwrap()
    };
    let b = run(&bpmg, BlendMode::Inertialize);
    let s = run(&smg, BlendMode::Inertialize);
    let src = &b.source;
    let (acc, jerk) = (src.largest(|q| q.acc_p99), src.largest(|q| q.jerk_p99));
    let skate = src.mean_skate().unwrap();
    eprintln!(
        "sources: acc p99 ≤ {acc:.1}, jerk p99 ≤ {jerk:.0}, skate {skate:.3}\n\
         BPMG @{:.3}: {:?} (T {:.1}, response {:.1}, {} of {} failed)\n\
         SMG  @{:.3}: {:?} (T {:.1}, response {:.1}, {} of {} failed)",
        bpmg.config().threshold,
        b.quality,
        b.mean_time,
        b.mean_response,
        b.failed,
        b.requests,
        smg.config().threshold,
        s.quality,
        s.mean_time,
        s.mean_response,
        s.failed,
        s.requests,
    );
    assert!(b.requests >= 30 && b.failed * 10 <= b.requests, "most requests are served");
    let q = &b.quality;
    assert!(q.acc_p99 <= 1.2 * acc, "BPMG acc p99 {} > 1.2 × the sources' {acc}", q.acc_p99);
    // No rougher than SMG with the same blending (35.1 against 38.9 at the time of writing:
    // phase locking and ground-relative seams; 52 before them, 3.3× SMG with the crossfade).
    assert!(q.acc_p99 <= s.quality.acc_p99, "BPMG acc p99 {} > SMG's {}", q.acc_p99, s.quality.acc_p99);
    assert!(q.jerk_p99 <= 1.5 * jerk, "BPMG jerk p99 {} > 1.5 × the sources' {jerk}", q.jerk_p99);
    let k = q.skate.unwrap();
    assert!(k <= 1.1 * skate, "BPMG foot skate {k} > the sources' {skate} + 10 %");
    // Never a pop. The CMU run clip turns its hips 0.11 and 0.14 rad in frames 82–84 (five
    // times its usual step) and the lower back turns back, steadying the head: with the trunk
    // a frame and a half out of step with the lower body, or in another clip, the two turns no
    // longer cancel (3 pops before phase locking and seams; the crossfade had 211).
    assert_eq!(q.pops, 0, "BPMG pops");
    // BPMG keeps its speed: it answers in well under half of SMG's response.
    assert!(
        b.mean_response <= 0.5 * s.mean_response,
        "response {} vs SMG {}",
        b.mean_response,
        s.mean_response
    );
}

#[test]
fn bpmg_moves_like_its_sources_on_the_generated_set() {
    let set = Arc::new(
        bpmg_core::generate::generate_locomotion(&bpmg_core::generate::GenerateConfig::default()).unwrap(),
    );
    let bpmg = connected(&set, &Segmentation::paper(set.skeleton()).unwrap());
    let smg = connected(&set, &Segmentation::whole_body(set.skeleton()));
    let seq = SequenceConfig { seconds: 60.0, seed: 1, ..SequenceConfig::default() };
    let qc = QualityConfig::default();
    let run = |g: &Arc<GraphSet>| {
        measure_sequence(Arc::clone(g), Arc::clone(&set), CharacterConfig::default(), &seq, &qc).unwrap()
    };
    let (b, s) = (run(&bpmg), run(&smg));
    let src = &b.source;
    let (acc, jerk) = (src.largest(|q| q.acc_p99), src.largest(|q| q.jerk_p99));
    let skate = src.mean_skate().unwrap();
    eprintln!(
        "sources: acc p99 ≤ {acc:.1}, jerk p99 ≤ {jerk:.0}, skate {skate:.3}\nBPMG: {:?}\nSMG: {:?}",
        b.quality, s.quality
    );
    let q = &b.quality;
    assert!(q.acc_p99 <= 1.2 * acc, "BPMG acc p99 {} > 1.2 × the sources' {acc}", q.acc_p99);
    assert!(q.acc_p99 <= s.quality.acc_p99, "BPMG acc p99 {} > SMG's {}", q.acc_p99, s.quality.acc_p99);
    assert!(q.jerk_p99 <= 1.5 * jerk, "BPMG jerk p99 {} > 1.5 × the sources' {jerk}", q.jerk_p99);
    assert_eq!(q.pops, 0, "BPMG pops");
    let k = q.skate.unwrap();
    assert!(k <= 1.1 * skate, "BPMG foot skate {k} > the sources' {skate} + 10 %");
    assert!(
        b.mean_response <= 0.5 * s.mean_response,
        "response {} vs SMG {}",
        b.mean_response,
        s.mean_response
    );
}
