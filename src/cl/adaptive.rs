//! The grid-adaptive rung's grids on the device (clustering/src/adaptive_grid.rs): before each
//! photon sort, the workgroups' radius sums (kernels/grid_adapt.cl), the grids that follow R
//! derived from them on the host exactly as the GPU model derives them, and their headers
//! uploaded; the sort's cell keys and grid-thread's walk then read those. Other rungs gather on
//! the fixed grids of the division factor, restored when the rung changes.

use super::grid;
use super::util::ClResult;
use super::OpenClBackend;
use ocl::Event;
use ppmlab_clustering::adaptive_grid::{mean_radius, rung_grids};
use ppmlab_clustering::ObjectGrid;

/// Per workgroup: the f32 sum of its real hitpoints' radii and their count.
type GroupSums = Vec<(f32, u32)>;

/// The grids in force while the grid-adaptive rung runs.
pub(super) struct AdaptiveGrids {
    /// The grids of the last sort.
    pub(super) grids: Vec<ObjectGrid>,
    /// Their cells (the cell sort's keys).
    pub(super) cells: usize,
}

impl OpenClBackend {
    /// Sets the grids the next sort and gather use: those that follow the current radii for
    /// grid-adaptive (`stored`: the photons the pass stored, which set the cell cap), else the
    /// fixed grids. Returns the reduction's events.
    pub(super) fn set_grids_for_rung(&mut self, stored: usize) -> anyhow::Result<Vec<Event>> {
        if !self.s.gather.follows_r() {
            if self.adaptive.take().is_some() {
                let (headers, _) = grid::headers(&self.object_grids)?;
                self.grids.write(&headers).enq().cl()?;
            }
            return Ok(Vec::new());
        }
        let (sums, evs) = self.group_radius_sums()?;
        let mean = mean_radius(&self.group_objects, &sums, self.object_grids.len());
        if self.s.gather == crate::gather_method::GatherMethod::Scatter {
            self.host_bin_ms = self.list_for_scatter(&sums, &mean)?;
            return Ok(evs);
        }
        let grids = rung_grids(
            self.s.gather,
            &self.object_grids,
            &mean,
            self.s.cell_radii,
            stored,
        );
        let (headers, cells) = grid::headers(&grids)?;
        self.grids.write(&headers).enq().cl()?;
        self.ensure_range_starts(cells as usize)?;
        self.adaptive = Some(AdaptiveGrids {
            grids,
            cells: cells as usize,
        });
        Ok(evs)
    }

    /// The grids the last sort used (the fixed ones unless grid-adaptive ran).
    pub fn grids_in_use(&self) -> &[ObjectGrid] {
        match &self.adaptive {
            Some(a) => &a.grids,
            None => &self.object_grids,
        }
    }

    /// Per workgroup: the f32 sum of its real hitpoints' radii in slot order and their count.
    fn group_radius_sums(&self) -> anyhow::Result<(GroupSums, Vec<Event>)> {
        let hp = self.hp.as_ref().expect("prepared hitpoints");
        let w = self.s.workgroup;
        let groups = self.slots.len().div_ceil(w);
        if self.group_objects.len() != groups {
            anyhow::bail!("grid-adaptive needs the hitpoints laid out one object per workgroup");
        }
        let sums = self.buffer::<f32>(groups, None, "radius sums")?;
        let counts = self.buffer::<u32>(groups, None, "radius counts")?;
        let k = self
            .kernel("group_radius_sums")
            .arg(hp)
            .arg(self.slots.len() as u32)
            .arg(w as u32)
            .arg(&sums)
            .arg(&counts)
            .build()
            .cl()?;
        let ev = self.launch(&k, groups, w)?;
        let mut s = vec![0f32; groups];
        let mut c = vec![0u32; groups];
        sums.read(&mut s).enq().cl()?;
        counts.read(&mut c).enq().cl()?;
        Ok((s.into_iter().zip(c).collect(), vec![ev]))
    }
}
