//! The model's input — a frozen gather state as plain data — and the device's view of it: the
//! slots a rung runs over and the photon range tables the sort builds (kernels/sort.cl).

use crate::gather_method::GatherMethod;
use crate::grid::ObjectGrid;
use crate::layout::{HitpointSite, WorkgroupLayout, FILLER};
use crate::stats::PhotonSite;
use std::borrow::Cow;

/// A frozen gather state as the model reads it (ppmlab's `pipeline::GatherState` in plain
/// partitioner data): hitpoints with their current radii, one iteration's photons and the
/// per-object grids, as the device holds them.
#[derive(Clone, Copy, Debug)]
pub struct StateView<'a> {
    /// Hitpoints in the order given to the backend's `prepare`; `radius` must be
    /// `sqrt(radius2)` in f32, as the kernels compute r = sqrt(pos_r2.w).
    pub sites: &'a [HitpointSite],
    /// R² per hitpoint as the device holds it (pos_r2.w); the in-radius test uses it.
    pub radius2: &'a [f32],
    /// The iteration's photons (any order: the model rebuilds the sort's ranges).
    pub photons: &'a [PhotonSite],
    /// The per-object grids, indexed by object id: one per scene object, as the device's
    /// GridHeaders (src/cl/grid.rs) — their order fixes the global cell numbering.
    pub grids: &'a [ObjectGrid],
}

/// Why a state cannot be counted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// `radius2` and `sites` differ in length.
    #[error("{radii} squared radii for {sites} hitpoints; expected one per hitpoint")]
    RadiusCount {
        /// Sites.
        sites: usize,
        /// Squared radii.
        radii: usize,
    },
    /// A hitpoint or photon names an object without a grid.
    #[error("{what} {index} lies on object {object}, but only {grids} object grids were given")]
    UnknownObject {
        /// "hitpoint" or "photon".
        what: &'static str,
        /// Its index.
        index: usize,
        /// Its object.
        object: u32,
        /// Grids given.
        grids: usize,
    },
    /// The layout is for another workgroup size or misses hitpoints.
    #[error("layout: {0}")]
    Layout(String),
    /// The grids have more cells than the device's sort can number.
    #[error("the object grids need {cells} cells; expected at most {max} (use a smaller division factor)")]
    TooManyCells {
        /// Cells needed.
        cells: u64,
        /// Largest supported.
        max: u64,
    },
    /// A rung the model does not count (scatter, grid-packet): it counts launches of one
    /// work-item per hitpoint slot.
    #[error("the GPU model counts launches of one work-item per hitpoint slot; {rung} is launched over {} and is not modelled", rung.launched_over())]
    NotModelled {
        /// The rung.
        rung: GatherMethod,
    },
    /// Workgroup or SIMD width of zero.
    #[error("{what} must be at least 1")]
    Zero {
        /// Which size.
        what: &'static str,
    },
}

impl<'a> StateView<'a> {
    /// Checks lengths and object ids.
    pub fn validate(&self) -> Result<(), StateError> {
        if self.radius2.len() != self.sites.len() {
            return Err(StateError::RadiusCount {
                sites: self.sites.len(),
                radii: self.radius2.len(),
            });
        }
        let n = self.grids.len();
        if let Some((i, s)) = self
            .sites
            .iter()
            .enumerate()
            .find(|(_, s)| s.object as usize >= n)
        {
            return Err(StateError::UnknownObject {
                what: "hitpoint",
                index: i,
                object: s.object,
                grids: n,
            });
        }
        if let Some((i, p)) = self
            .photons
            .iter()
            .enumerate()
            .find(|(_, p)| p.object as usize >= n)
        {
            return Err(StateError::UnknownObject {
                what: "photon",
                index: i,
                object: p.object,
                grids: n,
            });
        }
        Ok(())
    }
}

/// The slots a rung runs over: the layout's for the layout rungs, else the hitpoints in order
/// padded with fillers to whole workgroups (src/cl/mod.rs `prepare`).
pub fn launch_slots<'l>(
    rung: GatherMethod,
    layout: &'l WorkgroupLayout,
    n_sites: usize,
) -> Result<Cow<'l, [u32]>, StateError> {
    let w = layout.workgroup;
    if w == 0 {
        return Err(StateError::Zero { what: "workgroup" });
    }
    if rung.needs_layout() {
        let real = layout.slots.iter().filter(|&&s| s != FILLER).count();
        if real != n_sites
            || layout
                .slots
                .iter()
                .any(|&s| s != FILLER && s as usize >= n_sites)
        {
            return Err(StateError::Layout(format!(
                "it holds {real} hitpoints, the state {n_sites}; expected every hitpoint once"
            )));
        }
        Ok(Cow::Borrowed(&layout.slots))
    } else {
        let mut v: Vec<u32> = (0..n_sites as u32).collect();
        v.resize(n_sites.div_ceil(w) * w, FILLER);
        Ok(Cow::Owned(v))
    }
}

/// Largest number of grid cells the model (like the device's counting sort) numbers.
pub const MAX_CELLS: u64 = u32::MAX as u64 / 2;

/// The photon sort's range tables: photons ordered by object (obj_start) or by global cell
/// (cell_start; object-major, so it also orders by object). Exclusive prefix sums, one entry
/// more than keys, exactly as kernels/sort.cl's histogram and scan.
#[derive(Clone, Debug)]
pub struct PhotonTables {
    /// obj_start[o]..obj_start[o + 1]: object o's photons in the object-sorted array.
    pub obj_start: Vec<u32>,
    /// First global cell of each object's grid (src/cl/grid.rs `headers`).
    pub cell_base: Vec<u32>,
    /// cell_start[k]..cell_start[k + 1]: global cell k's photons (empty unless built by
    /// [`PhotonTables::with_cells`]).
    pub cell_start: Vec<u32>,
}

impl PhotonTables {
    /// The object ranges only.
    pub fn by_object(photons: &[PhotonSite], n_objects: usize) -> Self {
        let mut hist = vec![0u32; n_objects + 1];
        for p in photons {
            hist[p.object as usize] += 1;
        }
        PhotonTables {
            obj_start: exclusive_scan(&hist[..n_objects]),
            cell_base: Vec::new(),
            cell_start: Vec::new(),
        }
    }

    /// Object and cell ranges (the key of a photon: its object's first cell + the linear index
    /// of `ObjectGrid::cell_of`, as sort_keys in kernels/sort.cl).
    pub fn with_cells(photons: &[PhotonSite], grids: &[ObjectGrid]) -> Result<Self, StateError> {
        let mut t = Self::by_object(photons, grids.len());
        let mut base = Vec::with_capacity(grids.len());
        let mut total = 0u64;
        for g in grids {
            base.push(total as u32);
            total += g.cell_count() as u64;
            if total >= MAX_CELLS {
                return Err(StateError::TooManyCells {
                    cells: total,
                    max: MAX_CELLS,
                });
            }
        }
        let mut hist = vec![0u32; total as usize];
        for p in photons {
            let g = &grids[p.object as usize];
            hist[(base[p.object as usize] + g.linear_index(g.cell_of(p.position))) as usize] += 1;
        }
        t.cell_start = exclusive_scan(&hist);
        t.cell_base = base;
        Ok(t)
    }

    /// Photons of object `o`.
    #[inline]
    pub fn object_range(&self, o: u32) -> (u32, u32) {
        (self.obj_start[o as usize], self.obj_start[o as usize + 1])
    }
}

/// The exclusive prefix sums of `h` with the total appended (`h.len() + 1` entries): the
/// range starts of a histogram, as kernels/sort.cl scans them.
pub(crate) fn exclusive_scan(h: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(h.len() + 1);
    let mut s = 0u32;
    for &v in h {
        out.push(s);
        s += v;
    }
    out.push(s);
    out
}

/// One launch as the device runs it: the state, the slots, W and S.
#[derive(Clone, Debug)]
pub struct Launch<'a> {
    /// The state.
    pub state: StateView<'a>,
    /// GatherMethod.
    pub rung: GatherMethod,
    /// Slots (site index or FILLER), a multiple of `workgroup` long.
    pub slots: Cow<'a, [u32]>,
    /// The layout's groups' objects (layout rungs), else empty.
    pub group_objects: Vec<u32>,
    /// Workgroup size W.
    pub workgroup: usize,
    /// SIMD width S.
    pub simd: usize,
}

impl<'a> Launch<'a> {
    /// Validates the state and builds the launch of `rung` over `layout` with warps of `simd`.
    pub fn new(
        state: StateView<'a>,
        rung: GatherMethod,
        layout: &'a WorkgroupLayout,
        simd: usize,
    ) -> Result<Self, StateError> {
        state.validate()?;
        if simd == 0 {
            return Err(StateError::Zero { what: "SIMD width" });
        }
        if !rung.gpu_modelled() {
            return Err(StateError::NotModelled { rung });
        }
        let slots = launch_slots(rung, layout, state.sites.len())?;
        let group_objects = if rung.needs_layout() {
            layout.groups.iter().map(|g| g.object).collect()
        } else {
            Vec::new()
        };
        Ok(Launch {
            state,
            rung,
            slots,
            group_objects,
            workgroup: layout.workgroup,
            simd,
        })
    }

    /// Number of workgroups.
    pub fn workgroups(&self) -> usize {
        self.slots.len() / self.workgroup
    }

    /// Slots of workgroup `g`.
    #[inline]
    pub fn group(&self, g: usize) -> &[u32] {
        &self.slots[g * self.workgroup..(g + 1) * self.workgroup]
    }

    /// The slot ranges (within the workgroup) of its warps: consecutive runs of S slots; a
    /// last partial warp when S does not divide W (its missing lanes idle).
    pub fn warps(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        let (w, s) = (self.workgroup, self.simd);
        (0..w.div_ceil(s)).map(move |k| k * s..((k + 1) * s).min(w))
    }
}
