//! What a gather compiled with test counting reports (kernels/gather_common.h, COUNT_TESTS):
//! distance tests, the photons that counted, and the photons staged through local memory; and
//! their summary in stats.json.

use serde::{Deserialize, Serialize};

/// Counters of one gather, summed over the real hitpoints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TestCounts {
    /// Distance tests performed for real hitpoints.
    pub tests: u64,
    /// Photons that counted by the photon rule (within R, same object, lit side): the ideal
    /// number of tests, the in-radius limit.
    pub hits: u64,
    /// Real hitpoints.
    pub hitpoints: u64,
    /// Σ over workgroups of photons staged through local memory × W: the distance tests the
    /// layout implies when every lane tests every staged photon (0 for rungs that stage nothing;
    /// for grid-packet with the packet box, Σ over real lanes of the photons its packet read).
    pub staged: u64,
}

impl TestCounts {
    /// Per real hitpoint: (tests, staged, ideal).
    pub fn per_hitpoint(&self) -> (f64, f64, f64) {
        let n = self.hitpoints.max(1) as f64;
        (
            self.tests as f64 / n,
            self.staged as f64 / n,
            self.hits as f64 / n,
        )
    }
}

/// The counters of a render, as stats.json reports them (with `--count-tests`): every figure is
/// per real hitpoint and per iteration; `last_*` are the last iteration's gather, `mean_*` the
/// mean over the iterations.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CountSummary {
    /// Iterations counted.
    pub iterations: u32,
    /// Distance tests per real hitpoint in the last iteration.
    pub last_tests_per_hitpoint: f64,
    /// Photons staged per workgroup × W, per real hitpoint, in the last iteration (0 for rungs
    /// that stage nothing; for grid-packet, the photons its packets read and compare with their
    /// boxes, charged to each real lane).
    pub last_staged_per_hitpoint: f64,
    /// Photons that counted (the ideal) per real hitpoint in the last iteration.
    pub last_ideal_per_hitpoint: f64,
    /// last tests / last ideal.
    pub last_tests_over_ideal: Option<f64>,
    /// Mean over iterations of the distance tests per real hitpoint.
    pub mean_tests_per_hitpoint: f64,
    /// Mean over iterations of the staged photons × W per real hitpoint.
    pub mean_staged_per_hitpoint: f64,
    /// Mean over iterations of the ideal per real hitpoint.
    pub mean_ideal_per_hitpoint: f64,
    /// mean tests / mean ideal.
    pub mean_tests_over_ideal: Option<f64>,
}

impl CountSummary {
    /// The summary of per-iteration counts (None when there are none).
    pub fn of(series: &[TestCounts]) -> Option<Self> {
        let last = series.last()?;
        let k = series.len() as f64;
        let per: Vec<(f64, f64, f64)> = series.iter().map(|c| c.per_hitpoint()).collect();
        let mean = |f: fn(&(f64, f64, f64)) -> f64| per.iter().map(f).sum::<f64>() / k;
        let (lt, ls, li) = last.per_hitpoint();
        let (mt, ms, mi) = (mean(|p| p.0), mean(|p| p.1), mean(|p| p.2));
        let ratio = |t: f64, i: f64| (i > 0.0).then(|| t / i);
        Some(CountSummary {
            iterations: series.len() as u32,
            last_tests_per_hitpoint: lt,
            last_staged_per_hitpoint: ls,
            last_ideal_per_hitpoint: li,
            last_tests_over_ideal: ratio(lt, li),
            mean_tests_per_hitpoint: mt,
            mean_staged_per_hitpoint: ms,
            mean_ideal_per_hitpoint: mi,
            mean_tests_over_ideal: ratio(mt, mi),
        })
    }
}
