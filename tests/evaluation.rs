//! The paper's claims (Tables 1 and 2) as properties of our run on the real CMU clips, not as
//! copied numbers: BPMG connects all four behaviours at a lower threshold than SMG; wherever
//! both connect them all, BPMG's mean response is at most half of SMG's and its TBF is lower.
//! The same claims on the Bandai Namco clips (another studio's skeleton layout), where both
//! methods must also connect at thresholds in the CMU range. Plus the runtime cross-check of
//! the smoothness measurement.
//!
//! The sweep is the one `bpmg eval` chooses from the data (first transitions between behaviours
//! to 15% past SMG's full connectivity, plus each method's full-connectivity point).

use std::sync::Arc;

use bpmg_core::metrics::{
    EvalConfig, Method, SmoothnessConfig, choose_thresholds, common_summaries, connectivity_points,
    evaluate_requests, evaluate_sweep, measure_smoothness,
};
use bpmg_core::runtime::CharacterConfig;
use bpmg_core::{BuildConfig, MotionSet, Segmentation};

fn cmu_set() -> Option<MotionSet> {
    let dir = bpmg_testing::cmu_dir()?;
    let mut set = MotionSet::load_dir(&dir).expect("CMU clips load").set.resampled(60.0);
    set.set_behaviour_order(&["walk", "run", "long_step_walk", "slow_walk"].map(String::from));
    assert_eq!(set.behaviours().len(), 4, "the four behaviours of the paper");
    Some(set)
}

/// The Bandai Namco clips (another studio's layout: static room root, bones along X, 30 fps).
fn bandai_set() -> Option<MotionSet> {
    let dir = bpmg_testing::bandai_dir()?;
    let set = MotionSet::load_dir(&dir).expect("Bandai clips load").set.resampled(60.0);
    assert_eq!(set.behaviours().len(), 3, "walk, run, slow walk");
    Some(set)
}

#[test]
fn bpmg_connects_sooner_responds_faster_and_transitions_quicker_than_smg() {
    let Some(set) = cmu_set() else { return };
    check_claims(&set);
}

/// On another studio's layout the same claims hold, and both methods connect every behaviour
/// at thresholds in the range the CMU clips need (fractions of the standing height).
#[test]
fn the_claims_hold_on_the_bandai_clips_at_cmu_like_thresholds() {
    let Some(set) = bandai_set() else { return };
    let (smg_all, bpmg_all) = check_claims(&set);
    for (method, t) in [("SMG", smg_all), ("BPMG", bpmg_all)] {
        assert!((0.1..=0.5).contains(&t), "{method} connects every Bandai behaviour at {t}, outside 0.1–0.5");
    }
}

/// Checks the paper's claims on `set`; returns where SMG and BPMG connect every behaviour.
fn check_claims(set: &MotionSet) -> (f32, f32) {
    let set = set.clone();
    let seg = Segmentation::paper(set.skeleton()).expect("named parts");
    let config = EvalConfig { methods: vec![Method::Smg, Method::Bpmg], ..EvalConfig::default() };
    let points = connectivity_points(&set, &seg, &config.build, &config.methods).expect("builds");
    let all = |m: Method| points.all_connected.iter().find(|(x, _)| *x == m).and_then(|(_, t)| *t);
    let (smg_all, bpmg_all) = (all(Method::Smg), all(Method::Bpmg));
    eprintln!("full connectivity: SMG at {smg_all:?}, BPMG at {bpmg_all:?}");
    let bpmg_all = bpmg_all.expect("BPMG connects every behaviour below the data's bound");
    let smg_all = smg_all.expect("SMG connects every behaviour below the data's bound");
    assert!(bpmg_all < smg_all, "BPMG connects all behaviours at {bpmg_all}, SMG at {smg_all}: not lower");
    // The claim holds with coverage too (half of every behaviour in every part), not on slivers:
    // each method covers no earlier than it connects, and BPMG covers first.
    let covers = |m: Method| points.all_covered.iter().find(|(x, _)| *x == m).and_then(|(_, t)| *t);
    let (smg_cov, bpmg_cov) = (covers(Method::Smg), covers(Method::Bpmg));
    eprintln!("full coverage: SMG at {smg_cov:?}, BPMG at {bpmg_cov:?}");
    let (smg_cov, bpmg_cov) = (smg_cov.expect("SMG covers"), bpmg_cov.expect("BPMG covers"));
    assert!(smg_cov >= smg_all && bpmg_cov >= bpmg_all, "covered before connected");
    assert!(bpmg_cov < smg_cov, "BPMG covers all behaviours at {bpmg_cov}, SMG at {smg_cov}: not lower");
    let behaviours = set.behaviours().len();

    let (thresholds, _) = choose_thresholds(&set, &seg, &config.build, 6).expect("builds");
    assert!(thresholds.contains(&smg_all) && thresholds.len() >= 6, "{thresholds:?}");
    let sweep = evaluate_sweep(&set, &seg, &config, &thresholds).expect("sweep");
    let mut checked = 0;
    for row in &sweep {
        let (smg, bpmg) = (row.get(Method::Smg).expect("smg"), row.get(Method::Bpmg).expect("bpmg"));
        let (s, b) = (&smg.summary, &bpmg.summary);
        eprintln!(
            "threshold {:.3}: SMG TBF {:?} response {:?} ({} served, {} unreachable) · BPMG TBF {:?} response {:?} ({} served, {} unreachable)",
            row.threshold,
            s.tbf,
            s.response,
            s.served,
            s.unreachable,
            b.tbf,
            b.response,
            b.served,
            b.unreachable
        );
        if s.connected < behaviours || b.connected < behaviours {
            continue;
        }
        checked += 1;
        let (s_resp, b_resp) = (s.response.expect("SMG serves"), b.response.expect("BPMG serves"));
        let (s_tbf, b_tbf) = (s.tbf.expect("SMG serves"), b.tbf.expect("BPMG serves"));
        assert!(
            b_resp <= 0.5 * s_resp,
            "threshold {}: BPMG response {b_resp} > half of SMG's {s_resp}",
            row.threshold
        );
        assert!(b_tbf < s_tbf, "threshold {}: BPMG TBF {b_tbf} not below SMG's {s_tbf}", row.threshold);
        // Unreachable requests are counted, never averaged in.
        assert_eq!(s.served + s.unreachable, s.requests);
        assert_eq!(b.served + b.unreachable, b.requests);
        let (cs, cb) = common_summaries(&smg.requests, &bpmg.requests);
        eprintln!(
            "  common requests ({}): SMG TBF {:?} response {:?} · BPMG TBF {:?} response {:?}",
            cs.served, cs.tbf, cs.response, cb.tbf, cb.response
        );
        assert_eq!(cs.served, cb.served);
    }
    assert!(checked > 0, "no threshold of the sweep connects every behaviour for both methods");
    (smg_all, bpmg_all)
}

#[test]
fn smoothness_plays_the_same_plans_as_the_metrics() {
    let Some(set) = cmu_set() else { return };
    let seg = Segmentation::paper(set.skeleton()).expect("CMU names");
    let build = BuildConfig { threshold: 0.2, ..BuildConfig::default() };
    let graphs = Method::Bpmg.builder(&set, &seg, &build).expect("a graph method").build().expect("build");
    let search = EvalConfig::default().search;
    let requests = evaluate_requests(&graphs, &search).expect("requests");
    let config = SmoothnessConfig { frame_stride: 16, ..SmoothnessConfig::default() };
    let character = CharacterConfig { search, ..CharacterConfig::default() };
    let s = measure_smoothness(Arc::new(graphs), Arc::new(set), character, &config).expect("smoothness");
    assert!(!s.samples.is_empty());
    assert_eq!(s.feet.joints.len(), 4, "ankles and toes of both legs");
    // The character plans from a whole-body state exactly as the metrics do.
    for sample in &s.samples {
        let r = requests
            .requests
            .iter()
            .find(|r| (r.clip, r.frame, r.target) == (sample.clip, sample.frame, sample.target))
            .expect("the same request frame");
        let served = r.served.as_ref().expect("the metrics serve what the character served");
        assert_eq!((served.time, served.response), (sample.time, sample.response));
        assert!(sample.transition.max_acceleration.is_finite() && sample.source.max_acceleration.is_finite());
        assert!(sample.transition.samples > sample.time);
    }
    // Mocap feet do touch the ground: the source windows have contacts.
    assert!(s.skating.source.count > 0);
    eprintln!(
        "BPMG at 0.2, {} transitions: max acceleration mean {:.1} p95 {:.1} (source {:.1} / {:.1}) h/s²; skating mean {:.3} p95 {:.3} (source {:.3} / {:.3}) h/s",
        s.samples.len(),
        s.max_acceleration.transition.mean,
        s.max_acceleration.transition.p95,
        s.max_acceleration.source.mean,
        s.max_acceleration.source.p95,
        s.skating.transition.mean,
        s.skating.transition.p95,
        s.skating.source.mean,
        s.skating.source.p95
    );
}
