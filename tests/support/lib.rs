//! Helpers shared by the cross-crate integration tests in `tests/`. The tests themselves read
//! the real CMU clips through [`bpmg_core::testing::cmu_dir`], which skips with a notice when
//! `../shared/mocap` is absent and fails under `CI=true`.

/// Relative difference `|a − b| / max(|a|, |b|, 1e-12)`.
#[must_use]
pub fn relative_difference(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-12)
}
