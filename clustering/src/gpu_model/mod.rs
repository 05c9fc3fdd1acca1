//! A counted SIMT execution model of the gather rungs: for a frozen gather state (hitpoints
//! with R, one iteration's photons, the per-object grids), a layout and a rung, count exactly
//! — per warp of S lanes, following the kernel's loops — the trips of every lane, the issued
//! lane-slots, staging through local memory and global-memory segments ([`count`]); then price
//! them for a GPU ([`price`], after Hong & Kim, ISCA 2009) or for PoCL on a CPU ([`cpu_price`]),
//! from a profile ([`profile`]). docs/gpu-model.md documents the model and its equations.
//!
//! ```text
//! state + layout + rung ──count──▶ Counters ──price(profile)──▶ predicted ms
//! ```

pub mod agreement;
pub mod costs;
pub mod count;
pub mod counters;
pub mod cpu_price;
pub mod fit;
pub mod ideal;
pub mod occupancy;
pub mod price;
pub mod profile;
pub mod segments;
pub mod staged;
pub mod state;

pub use crate::gather_method::GatherMethod;
pub use costs::KernelVariant;
pub use counters::{Counters, Loads, MemoryCounts};
pub use cpu_price::cpu_price;
pub use price::{price, price_kernels, Prediction, PriceError, Regime};
pub use profile::{GpuProfile, ProfileError, ProfileKind};
pub use staged::{grid_staged, predicted_grid_tests, predicted_grid_tests_sparse};
pub use state::{Launch, PhotonTables, StateError, StateView};

use crate::layout::WorkgroupLayout;

/// The predicted ms of `counters` of `rung` on profile `p`: [`price`] for a GPU profile,
/// [`cpu_price`] for a `cpu-simd` one.
pub fn predicted_ms(
    counters: &Counters,
    rung: GatherMethod,
    manual: bool,
    p: &GpuProfile,
) -> Result<f64, PriceError> {
    match p.kind {
        ProfileKind::Gpu => price(counters, rung, manual, p).map(|d| d.ms),
        ProfileKind::CpuSimd => Ok(cpu_price(counters, rung, manual, p)),
    }
}

/// A state prepared for counting any rung: the sort's range tables and the ideal per site.
pub struct Model<'a> {
    state: StateView<'a>,
    tables: PhotonTables,
    hits: Vec<u32>,
    cell_radii: f32,
}

impl<'a> Model<'a> {
    /// Validates `state`, builds the object and cell range tables and counts the photons that
    /// count for every hitpoint.
    pub fn new(state: StateView<'a>) -> Result<Self, StateError> {
        state.validate()?;
        let tables = PhotonTables::with_cells(state.photons, state.grids)?;
        let hits =
            ideal::lit_pairs_per_site(state.sites, state.radius2, state.photons, state.grids);
        Ok(Model {
            state,
            tables,
            hits,
            cell_radii: crate::adaptive_grid::DEFAULT_CELL_RADII,
        })
    }

    /// The grid-adaptive rung's cell width in mean radii (default
    /// [`crate::adaptive_grid::DEFAULT_CELL_RADII`]), as the backend was given it.
    pub fn with_cell_radii(mut self, cell_radii: f32) -> Self {
        self.cell_radii = cell_radii;
        self
    }

    /// The grids `rung` (one that follows R: [`GatherMethod::follows_r`]) gathers on over
    /// `layout`: the state's object boxes re-divided by the hitpoints' mean radii, their rows
    /// shaped for the rung (`adaptive_grid::layout_grids_for`), as the backend derives them.
    pub fn grids_following_r(
        &self,
        layout: &WorkgroupLayout,
        rung: GatherMethod,
    ) -> Vec<crate::grid::ObjectGrid> {
        let s = &self.state;
        crate::adaptive_grid::layout_grids_for(
            rung,
            s.grids,
            layout,
            s.sites,
            self.cell_radii,
            s.photons.len(),
        )
    }

    /// The state.
    pub fn state(&self) -> &StateView<'a> {
        &self.state
    }

    /// Photons that count, per site.
    pub fn hits(&self) -> &[u32] {
        &self.hits
    }

    /// The sort's range tables.
    pub fn tables(&self) -> &PhotonTables {
        &self.tables
    }

    /// Counts `rung` over `layout` (its slots for the layout rungs, else the hitpoints in
    /// order padded to whole workgroups of `layout.workgroup`) with warps of `simd` lanes.
    pub fn count(
        &self,
        rung: GatherMethod,
        layout: &'a WorkgroupLayout,
        simd: usize,
    ) -> Result<Counters, StateError> {
        if rung.follows_r() {
            // grid-thread's walk on the grids that follow R, with their own cell ranges.
            let grids = self.grids_following_r(layout, rung);
            let state = StateView {
                grids: &grids,
                ..self.state
            };
            let tables = PhotonTables::with_cells(state.photons, &grids)?;
            let launch = Launch::new(state, rung, layout, simd)?;
            return Ok(count::count(&launch, &tables, &self.hits));
        }
        let launch = Launch::new(self.state, rung, layout, simd)?;
        Ok(count::count(&launch, &self.tables, &self.hits))
    }
}
