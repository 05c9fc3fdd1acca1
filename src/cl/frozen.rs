//! The frozen gather state on the OpenCL device: the state's hitpoints in the layout, one
//! iteration's photons traced and sorted once, and a device copy of the hitpoint buffer that
//! every timed gather is restored from, so that repeated gathers read the same radii.

use super::util::events_ms;
use super::util::ClResult;
use super::{Backend, OpenClBackend};
use crate::pipeline::Gathered;
use crate::pipeline::{FreezeTimes, GatherState};
use ppmlab_clustering::WorkgroupLayout;

/// What the device holds of a frozen state beyond the live buffers.
pub(super) struct Frozen {
    /// The state's hitpoint slots as uploaded.
    pub(super) hitpoints: ocl::Buffer<crate::types::Hitpoint>,
    /// Photons stored by the state's photon pass (already sorted in the photon buffers).
    pub(super) photons: usize,
}

impl OpenClBackend {
    /// See [`Backend::freeze`].
    pub(super) fn freeze_state(
        &mut self,
        state: &GatherState,
        layout: &WorkgroupLayout,
    ) -> anyhow::Result<FreezeTimes> {
        self.frozen = None;
        self.prepare(&state.hitpoints, layout)?;
        let (pev, sev, n) = self.photons_for(state.iteration)?;
        let hp = self.hp.as_ref().expect("prepared hitpoints");
        let copy = self.buffer::<crate::types::Hitpoint>(hp.len(), None, "frozen hitpoints")?;
        hp.cmd().copy(&copy, None, None).enq().cl()?;
        self.queue.finish().cl()?;
        self.frozen = Some(Frozen {
            hitpoints: copy,
            photons: n,
        });
        self.note_peak();
        Ok(FreezeTimes {
            photon_ms: events_ms(&pev)?,
            sort_ms: events_ms(&sev)? + self.host_bin_ms,
            photons_stored: n as u64,
            photon_rays: self.last_photon_rays,
        })
    }

    /// Copies the frozen hitpoints back into the live buffer (untimed) and returns the photon
    /// count.
    pub(super) fn restore(&mut self) -> anyhow::Result<usize> {
        let f = self
            .frozen
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("OpenCL backend: freeze a state first"))?;
        let hp = self.hp.as_ref().expect("prepared hitpoints");
        f.hitpoints.cmd().copy(hp, None, None).enq().cl()?;
        self.queue.finish().cl()?;
        Ok(f.photons)
    }

    /// See [`Backend::gather_frozen`]: the gather's own device time (event profiling).
    pub(super) fn gather_frozen_ms(&mut self) -> anyhow::Result<f64> {
        let n = self.restore()?;
        self.gather_launch(n, 0)
    }

    /// See [`Backend::frozen_result`].
    pub(super) fn frozen_gathered(&mut self) -> anyhow::Result<Vec<Gathered>> {
        let n = self.restore()?;
        self.gather_launch(n, 1)?;
        self.read_gathered()
    }
}
