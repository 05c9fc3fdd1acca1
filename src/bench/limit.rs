//! The in-radius limit's yardstick (issue 12): naive's tests per second, measured apart from the
//! naive rung's own timing. The limit is the ideal pairs at that rate, so it is only as steady as
//! the rate: one long naive gather (a 1/16 subset at 1920×1080, ≈ 15 s) once put it 2.2× off in a
//! noisy run. Here the rate is timed by short naive gathers of a small subset of the same state
//! (same radii and photons): one before the state's first round of rungs and one after each
//! round, so every round is bracketed by two; the limit is the ideal pairs at their median rate,
//! and each timed gather of a rung also gets the ratio to the limit of its own round
//! ([`paired_ratios`]), so a slow spell that falls on one round moves both sides of its ratio.
//! Every sample is kept.

use crate::backend::Backend;
use crate::cl::OpenClBackend;
use crate::gather_method::GatherMethod;
use crate::pipeline::{build_layout, GatherState};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::stats::median;
use ppmlab_clustering::{Registry, WorkgroupLayout};
use serde::Serialize;

/// Real hitpoints the subset keeps (about; every k-th): 128 workgroups of 64, ≈ 2 s per gather
/// at 180 000 photons on PoCL here. With 2048 (32 workgroups) one run's six samples spread
/// 0.29–1.02 G tests/s; with 8192 two runs' spread 0.61–0.79 and 0.69–0.89 (1920×1080, cornell).
pub const SUBSET_HITPOINTS: usize = 8192;

/// Naive's rate on one state, as measured for the limit.
#[derive(Clone, Debug, Serialize)]
pub struct NaiveRate {
    /// Every k-th real hitpoint of the state was gathered.
    pub subset: usize,
    /// Tests per second of each timed gather, in the order timed: before the first round, then
    /// after each round.
    pub samples_per_s: Vec<f64>,
    /// Their median: the limit's rate.
    pub median_per_s: f64,
}

/// Each timed gather's ratio to the limit of its own round: gather r of a rung (its round r;
/// `series_ms` in round order, as measured and scaled) lies between naive's samples r and r + 1,
/// so its limit is the ideal pairs (`ideal_pairs`, all real hitpoints) at their mean rate. A
/// gather without two samples around it gets none.
pub fn paired_ratios(series_ms: &[f64], samples_per_s: &[f64], ideal_pairs: f64) -> Vec<f64> {
    series_ms
        .iter()
        .enumerate()
        .filter_map(|(r, &ms)| {
            let (a, b) = (samples_per_s.get(r)?, samples_per_s.get(r + 1)?);
            let limit_ms = ideal_pairs / (0.5 * (a + b)) * 1e3;
            Some(ms / limit_ms)
        })
        .collect()
}

/// A state's subset and layout, ready to time naive on.
pub struct RateProbe {
    subset: usize,
    state: GatherState,
    layout: WorkgroupLayout,
    samples: Vec<f64>,
}

impl RateProbe {
    /// The subset of `state` that keeps about `keep` real hitpoints (every k-th, k = hitpoints /
    /// keep, at least 1; the bench keeps [`SUBSET_HITPOINTS`]) and its layout under settings `s`.
    pub fn new(
        scene: &Scene,
        s: &RenderSettings,
        registry: &Registry,
        state: &GatherState,
        keep: usize,
    ) -> anyhow::Result<Self> {
        let subset = (state.hitpoints.len() / keep.max(1)).max(1);
        let state = if subset > 1 {
            state.subset(subset)
        } else {
            state.clone()
        };
        let layout = build_layout(scene, s, &state.hitpoints, registry)?.0;
        Ok(Self {
            subset,
            state,
            layout,
            samples: Vec::new(),
        })
    }

    /// Times one naive gather of the subset on `b` (which is left set to naive and frozen on the
    /// subset: the caller sets and freezes its next rung). The gather takes seconds, beyond
    /// `rounds::WARM_UP_BELOW_MS`, so it is timed on its fresh freeze as the rounds would.
    pub fn sample(&mut self, b: &mut OpenClBackend) -> anyhow::Result<()> {
        b.set_gather(GatherMethod::Naive);
        let f = b.freeze(&self.state, &self.layout)?;
        // naive tests every stored photon for every real hitpoint (bench::counting::analytic).
        let tests = f.photons_stored as f64 * self.state.hitpoints.len() as f64;
        let ms = b.gather_frozen()?;
        self.samples.push(tests / (ms.max(1e-9) * 1e-3));
        Ok(())
    }

    /// The rate measured so far (None before any sample).
    pub fn rate(&self) -> Option<NaiveRate> {
        (!self.samples.is_empty()).then(|| NaiveRate {
            subset: self.subset,
            samples_per_s: self.samples.clone(),
            median_per_s: median(&self.samples),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::paired_ratios;

    #[test]
    fn each_gather_is_paired_with_the_mean_rate_of_the_samples_around_it() {
        // 1e9 ideal pairs: at 1e9 tests/s the limit is 1000 ms, at 2e9 500 ms.
        let samples = [1.0e9, 1.0e9, 3.0e9];
        let r = paired_ratios(&[2000.0, 1000.0, 7.0], &samples, 1.0e9);
        // Round 0 between 1e9 and 1e9: 2000 / 1000; round 1 between 1e9 and 3e9 (mean 2e9):
        // 1000 / 500; round 2 has no sample after it.
        assert_eq!(r, vec![2.0, 2.0]);
        assert!(paired_ratios(&[5.0], &[1.0e9], 1.0).is_empty());
    }
}
