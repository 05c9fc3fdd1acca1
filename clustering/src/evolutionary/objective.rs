//! What the evolutionary search minimises. Both objectives are sums over workgroups of a
//! per-group *part*, so a variation is scored by re-costing only the groups it changes:
//!
//! * [`ProxyObjective`] — the grid cells (or photons in them) a group's box grown by its
//!   largest radius overlaps, × W, plus a filler penalty, per real hitpoint (the search's
//!   original fitness);
//! * [`ModelObjective`] — the GPU model's predicted time of a rung for a profile: the parts are
//!   each group's exact counters (`gpu_model::count`), the total is their sum and the score is
//!   its price (`gpu_model::predicted_ms`).

use crate::gather_method::GatherMethod;
use crate::gpu_model::count::count_groups;
use crate::gpu_model::ideal::lit_pairs_per_site;
use crate::gpu_model::{predicted_ms, Counters, GpuProfile, Launch, PhotonTables, StateView};
use crate::grid::ObjectGrid;
use crate::layout::{HitpointSite, FILLER};
use crate::stats::{group_cell_range, PhotonCellCounts, PhotonSite};
use std::borrow::Cow;

/// A fitness that is a function of a sum over workgroups (lower is better).
pub trait Objective: Sync {
    /// One group's contribution.
    type Part: Clone + Send + Sync;
    /// The sum of the parts.
    type Total: Clone + Send + Sync;
    /// The parts of groups `(object, members)`; an empty group contributes nothing.
    fn parts(&self, groups: &[(u32, &[u32])]) -> Vec<Self::Part>;
    /// The total of no group.
    fn zero(&self) -> Self::Total;
    /// Adds a part.
    fn add(&self, t: &mut Self::Total, p: &Self::Part);
    /// Removes a part that is in `t`.
    fn sub(&self, t: &mut Self::Total, p: &Self::Part);
    /// The fitness of a total.
    fn score(&self, t: &Self::Total) -> f64;
}

/// Cells (or photons) scanned × W plus a filler penalty, per real hitpoint.
pub struct ProxyObjective<'a> {
    pub(crate) sites: &'a [HitpointSite],
    pub(crate) grids: Vec<ObjectGrid>,
    pub(crate) photons: Option<&'a PhotonCellCounts>,
    pub(crate) w: usize,
    pub(crate) filler_weight: f64,
}

impl ProxyObjective<'_> {
    fn group_cost(&self, object: u32, m: &[u32]) -> f64 {
        if m.is_empty() {
            return 0.0;
        }
        let grid = &self.grids[object as usize];
        let (lo, hi) = group_cell_range(grid, self.sites, m);
        let c = match self.photons {
            Some(p) => p.count_in(object, lo, hi) as f64,
            None => ObjectGrid::range_len(lo, hi) as f64,
        };
        self.w as f64 * c + self.filler_weight * (self.w - m.len()) as f64
    }
}

impl Objective for ProxyObjective<'_> {
    type Part = f64;
    type Total = f64;
    fn parts(&self, groups: &[(u32, &[u32])]) -> Vec<f64> {
        groups.iter().map(|&(o, m)| self.group_cost(o, m)).collect()
    }
    fn zero(&self) -> f64 {
        0.0
    }
    fn add(&self, t: &mut f64, p: &f64) {
        *t += p;
    }
    fn sub(&self, t: &mut f64, p: &f64) {
        *t -= p;
    }
    fn score(&self, t: &f64) -> f64 {
        t / self.sites.len().max(1) as f64
    }
}

/// What the model objective prices: a layout rung on a profile, with one iteration's photons
/// (traced for the purpose before the layout exists) and the device's per-object grids.
#[derive(Clone, Debug)]
pub struct ModelTarget {
    /// The profile whose predicted time is minimised.
    pub profile: GpuProfile,
    /// The rung (one that runs over the layout: hitpoint-sorted, hitpoint-sorted-local, grid,
    /// grid-thread).
    pub rung: GatherMethod,
    /// Price the hand-written squared distance (else the builtin `distance()`).
    pub manual: bool,
    /// The iteration's photons.
    pub photons: Vec<PhotonSite>,
    /// The per-object grids, indexed by object id (as the device's).
    pub grids: Vec<ObjectGrid>,
}

/// The GPU model's predicted time of [`ModelTarget`]'s rung over the layout, in ms.
pub struct ModelObjective<'a> {
    sites: &'a [HitpointSite],
    radius2: Vec<f32>,
    target: &'a ModelTarget,
    tables: PhotonTables,
    hits: Vec<u32>,
    w: usize,
    simd: usize,
}

impl<'a> ModelObjective<'a> {
    /// Prepares the range tables and the photons that count per hitpoint (R² = the sites'
    /// radius squared) for counting groups of `w` slots.
    pub fn new(
        sites: &'a [HitpointSite],
        target: &'a ModelTarget,
        w: usize,
    ) -> Result<Self, String> {
        let radius2: Vec<f32> = sites.iter().map(|s| s.radius * s.radius).collect();
        let state = StateView {
            sites,
            radius2: &radius2,
            photons: &target.photons,
            grids: &target.grids,
        };
        state.validate().map_err(|e| e.to_string())?;
        let tables =
            PhotonTables::with_cells(&target.photons, &target.grids).map_err(|e| e.to_string())?;
        let hits = lit_pairs_per_site(sites, &radius2, &target.photons, &target.grids);
        Ok(ModelObjective {
            sites,
            radius2,
            target,
            tables,
            hits,
            w,
            simd: target.profile.compute.simd_width as usize,
        })
    }
}

impl Objective for ModelObjective<'_> {
    type Part = Counters;
    type Total = Counters;
    fn parts(&self, groups: &[(u32, &[u32])]) -> Vec<Counters> {
        let live: Vec<usize> = (0..groups.len())
            .filter(|&i| !groups[i].1.is_empty())
            .collect();
        let mut slots = Vec::with_capacity(live.len() * self.w);
        for &i in &live {
            slots.extend_from_slice(groups[i].1);
            slots.resize(slots.len().div_ceil(self.w).max(1) * self.w, FILLER);
        }
        let launch = Launch {
            state: StateView {
                sites: self.sites,
                radius2: &self.radius2,
                photons: &self.target.photons,
                grids: &self.target.grids,
            },
            rung: self.target.rung,
            slots: Cow::Owned(slots),
            group_objects: live.iter().map(|&i| groups[i].0).collect(),
            workgroup: self.w,
            simd: self.simd,
        };
        let counted = count_groups(&launch, &self.tables, &self.hits);
        let mut out = vec![Counters::default(); groups.len()];
        for (i, c) in live.into_iter().zip(counted) {
            out[i] = c;
        }
        out
    }
    fn zero(&self) -> Counters {
        Counters {
            rung: self.target.rung.name().to_string(),
            workgroup: self.w as u64,
            simd: self.simd as u64,
            photons: self.target.photons.len() as u64,
            ..Default::default()
        }
    }
    fn add(&self, t: &mut Counters, p: &Counters) {
        t.add_work(p);
    }
    fn sub(&self, t: &mut Counters, p: &Counters) {
        t.sub_work(p);
    }
    fn score(&self, t: &Counters) -> f64 {
        let p = &self.target.profile;
        predicted_ms(t, self.target.rung, self.target.manual, p).unwrap_or(f64::INFINITY)
    }
}
