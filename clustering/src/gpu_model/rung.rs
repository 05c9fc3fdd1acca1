//! The gather rungs the model counts, named as `ppmlab --gather` names them (src/gather_method.rs)
//! and mirroring kernels/gather_*.cl.

use serde::Serialize;

/// A rung of the gather ladder (kernels/gather_*.cl).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rung {
    /// gather_naive: every photon, from global memory, every lane (fillers too).
    Naive,
    /// gather_local: every photon, staged through local memory in tiles of W.
    Local,
    /// gather_sorted over hitpoints in pixel order: the lane's object's photon range.
    PhotonSorted,
    /// gather_sorted over the layout (one object per workgroup).
    HitpointSorted,
    /// gather_sorted_local: the group's object's photons, tiles of W.
    HitpointSortedLocal,
    /// gather_grid: the rows of cells the group's box overlaps, staged; a lane tests its cells.
    Grid,
    /// gather_grid_thread: the rows of cells each lane's sphere box overlaps, from global memory.
    GridThread,
}

impl Rung {
    /// Every rung, in ladder order.
    pub const ALL: [Rung; 7] = [
        Rung::Naive,
        Rung::Local,
        Rung::PhotonSorted,
        Rung::HitpointSorted,
        Rung::HitpointSortedLocal,
        Rung::Grid,
        Rung::GridThread,
    ];

    /// The command-line name (as `ppmlab --gather`).
    pub fn name(self) -> &'static str {
        match self {
            Rung::Naive => "naive",
            Rung::Local => "local",
            Rung::PhotonSorted => "photon-sorted",
            Rung::HitpointSorted => "hitpoint-sorted",
            Rung::HitpointSortedLocal => "hitpoint-sorted-local",
            Rung::Grid => "grid",
            Rung::GridThread => "grid-thread",
        }
    }

    /// Parses a command-line name.
    pub fn parse(s: &str) -> Option<Rung> {
        Rung::ALL.into_iter().find(|r| r.name() == s)
    }

    /// True when the rung runs over the layout's slots (else over the hitpoints in order,
    /// padded to whole workgroups: src/cl/mod.rs `prepare`).
    pub fn uses_layout(self) -> bool {
        matches!(
            self,
            Rung::HitpointSorted | Rung::HitpointSortedLocal | Rung::Grid | Rung::GridThread
        )
    }

    /// True for the rungs that stage photons through local memory.
    pub fn stages(self) -> bool {
        matches!(self, Rung::Local | Rung::HitpointSortedLocal | Rung::Grid)
    }

    /// True when the inner loop's trip count is the same for every work-item of a workgroup by
    /// construction (naive: all photons; local and hitpoint-sorted-local: the tile), so a CPU
    /// OpenCL compiler (PoCL) can vectorise it across work-items.
    pub fn uniform_inner_loop(self) -> bool {
        matches!(self, Rung::Naive | Rung::Local | Rung::HitpointSortedLocal)
    }
}

impl std::fmt::Display for Rung {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
