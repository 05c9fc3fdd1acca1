//! The in-radius limit's yardstick (issue 12): naive's tests per second, measured apart from the
//! naive rung's own timing. The limit is the ideal pairs at that rate, so it is only as steady as
//! the rate: one long naive gather (a 1/16 subset at 1920×1080, ≈ 15 s) once put it 2.2× off in a
//! noisy run. Here the rate is the median of several short naive gathers of a small subset of the
//! same state (same radii and photons), half timed before the state's rungs and half after, so
//! it brackets them in time; every sample is kept.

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
/// Gathers timed before the rungs, and as many after.
pub const SAMPLES_EACH_SIDE: usize = 3;

/// Naive's rate on one state, as measured for the limit.
#[derive(Clone, Debug, Serialize)]
pub struct NaiveRate {
    /// Every k-th real hitpoint of the state was gathered.
    pub subset: usize,
    /// Tests per second of each timed gather, in the order timed (before, then after).
    pub samples_per_s: Vec<f64>,
    /// Their median: the limit's rate.
    pub median_per_s: f64,
}

impl NaiveRate {
    /// How far a rung's "× limit" moves over the samples, as factors of its ratio at the median
    /// rate: (slowest sample / median, fastest / median). A faster naive means a lower limit and
    /// a larger ratio, so the ratio spans [ratio × slowest / median, ratio × fastest / median]:
    /// what the limit's own noise leaves undecided.
    pub fn ratio_factors(&self) -> (f64, f64) {
        let (lo, hi) = crate::stats::min_max(&self.samples_per_s);
        let m = self.median_per_s.max(f64::MIN_POSITIVE);
        (lo / m, hi / m)
    }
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

    /// Times `SAMPLES_EACH_SIDE` naive gathers of the subset on `b` (which is left set to naive
    /// and frozen on the subset: the caller sets and freezes its next rung).
    pub fn sample(&mut self, b: &mut OpenClBackend) -> anyhow::Result<()> {
        b.set_gather(GatherMethod::Naive);
        let f = b.freeze(&self.state, &self.layout)?;
        // naive tests every stored photon for every real hitpoint (bench::counting::analytic).
        let tests = f.photons_stored as f64 * self.state.hitpoints.len() as f64;
        for _ in 0..SAMPLES_EACH_SIDE {
            let ms = b.gather_frozen()?;
            self.samples.push(tests / (ms.max(1e-9) * 1e-3));
        }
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
    use super::NaiveRate;

    #[test]
    fn ratio_factors_span_the_samples_around_the_median() {
        let r = NaiveRate {
            subset: 8,
            samples_per_s: vec![4.0e8, 1.0e9, 2.0e9],
            median_per_s: 1.0e9,
        };
        assert_eq!(r.ratio_factors(), (0.4, 2.0));
        // A rung at 2.6× the median-rate limit spans 1.04–5.2× over these samples.
        let (lo, hi) = r.ratio_factors();
        assert!((2.6 * lo - 1.04).abs() < 1e-12 && (2.6 * hi - 5.2).abs() < 1e-12);
    }
}
