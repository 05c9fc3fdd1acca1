//! A frozen gather state: the hitpoints (with N, R², τ) and the iteration whose photons the
//! gather reads. Every timed gather of a benchmark runs on one such state and leaves it as it
//! was, so rungs are compared on the same work (same hitpoints, radii and photons).

use crate::types::Hitpoint;
use serde::Serialize;

/// Hitpoints and the photon iteration a gather reads.
#[derive(Clone, Debug)]
pub struct GatherState {
    /// The hitpoints with their progressive state (N, R², τ), in the order `prepare` takes them.
    pub hitpoints: Vec<Hitpoint>,
    /// The iteration whose photons are gathered: photon path i of iteration k is traced from
    /// (seed, k, i) on both backends, so this names the photons exactly.
    pub iteration: u32,
    /// How the state was reached (e.g. "R0" or "after 8 iterations of grid-thread on opencl").
    pub label: String,
}

impl GatherState {
    /// The initial state: every hitpoint at radius `r0`, N = 0, τ = 0, iteration 0's photons.
    pub fn initial(hitpoints: &[Hitpoint], r0: f32) -> Self {
        let mut hitpoints = hitpoints.to_vec();
        for h in &mut hitpoints {
            h.pos_r2[3] = r0 * r0;
            h.normal_n[3] = 0.0;
            h.tau = [0.0; 3];
        }
        GatherState {
            hitpoints,
            iteration: 0,
            label: "R0".into(),
        }
    }

    /// Every `k`-th hitpoint with its state unchanged (the slow rungs' subset at large sizes).
    pub fn subset(&self, k: usize) -> Self {
        GatherState {
            hitpoints: self.hitpoints.iter().step_by(k.max(1)).copied().collect(),
            iteration: self.iteration,
            label: format!("{} (every {}th hitpoint)", self.label, k.max(1)),
        }
    }

    /// What a report says about the state.
    pub fn summary(&self) -> StateSummary {
        let n = self.hitpoints.len().max(1) as f64;
        let mean = |f: &dyn Fn(&Hitpoint) -> f64| self.hitpoints.iter().map(f).sum::<f64>() / n;
        StateSummary {
            label: self.label.clone(),
            iteration: self.iteration,
            hitpoints: self.hitpoints.len(),
            mean_radius: mean(&|h| (h.pos_r2[3] as f64).sqrt()),
            mean_n: mean(&|h| h.normal_n[3] as f64),
        }
    }
}

/// A frozen state as bench.json and bench.md report it.
#[derive(Clone, Debug, Serialize)]
pub struct StateSummary {
    /// How the state was reached.
    pub label: String,
    /// The photon iteration gathered.
    pub iteration: u32,
    /// Hitpoints.
    pub hitpoints: usize,
    /// Mean radius R over the hitpoints.
    pub mean_radius: f64,
    /// Mean accumulated photon count N.
    pub mean_n: f64,
}

/// What loading a frozen state cost: its photon pass and its sort (or kd-tree build).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct FreezeTimes {
    /// Photon pass (ms).
    pub photon_ms: f64,
    /// Photon sort and grid binning, or the kd-tree build (ms).
    pub sort_ms: f64,
    /// Photons stored by the pass.
    pub photons_stored: u64,
    /// Rays the photon pass traced (the same on both backends).
    pub photon_rays: u64,
}
