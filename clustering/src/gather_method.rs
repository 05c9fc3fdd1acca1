//! The gather variants of the paper's acceleration ladder (§3), selectable by name: what the
//! OpenCL backend runs (kernels/gather_*.cl) and what the GPU model counts (`gpu_model`).

use serde::{Deserialize, Serialize};

/// Slots per packet of the grid-packet rung by default: its kernel's vector width (float16, one
/// AVX-512 register of f32 on PoCL). Its workgroup size must be a multiple. The GPU model and
/// the packet statistics (`packet`, `bisection-packets`) count packets of this width.
pub const PACKET_LANES: usize = 16;

/// The packet widths grid-packet's kernel is built for (`--packet-lanes`: float4, float8 and
/// float16 lanes). Narrower packets have smaller ±R boxes, so fewer tests per hitpoint, and walk
/// their rows for fewer hitpoints.
pub const PACKET_LANE_WIDTHS: [usize; 3] = [4, 8, 16];

/// A rung of the acceleration ladder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GatherMethod {
    /// Every photon, from global memory.
    Naive,
    /// Photons in tiles staged through local memory.
    Local,
    /// Only the hitpoint's object's photons (photon sort).
    PhotonSorted,
    /// Hitpoints laid out by object with fillers, one object per workgroup.
    HitpointSorted,
    /// The same with local-memory tiles.
    HitpointSortedLocal,
    /// Per-object uniform grid; a workgroup stages the cells overlapping its hitpoints' box.
    Grid,
    /// The same grid, each hitpoint visiting only the cells its own sphere overlaps.
    GridThread,
    /// Beyond the paper: grid-thread's walk on grids re-divided every iteration into cells that
    /// follow the objects' current radii (`adaptive_grid`).
    GridAdaptive,
    /// Beyond the paper: hitpoint packets on the grids that follow R. One work-item gathers
    /// [`PACKET_LANES`] consecutive slots of a layout group in vector lanes: it walks the rows
    /// of cells their ±R boxes overlap once, decodes each photon's side word once, and tests
    /// that photon against every lane at a time (the photon-map analogue of ray packets).
    GridPacket,
    /// Beyond the paper, inexact: stochastic spatial hashing (Hachisuka & Jensen 2010) on the
    /// grids that follow R with cells of 2 R, one seeded photon per cell standing for all of
    /// its photons.
    StochasticHash,
    /// Beyond the paper: photon-driven scatter (smallppm / pbrt-v3 SPPM): each photon visits
    /// the one cell of a hitpoint grid (`hitpoint_grid`) that lists every hitpoint whose ±R box
    /// overlaps it and adds itself to those within R, by fixed-point atomics (exact sums,
    /// deterministic in any order).
    Scatter,
}

impl GatherMethod {
    /// Every rung, in ladder order.
    pub const ALL: [GatherMethod; 11] = [
        Self::Naive,
        Self::Local,
        Self::PhotonSorted,
        Self::HitpointSorted,
        Self::HitpointSortedLocal,
        Self::Grid,
        Self::GridThread,
        Self::GridAdaptive,
        Self::GridPacket,
        Self::StochasticHash,
        Self::Scatter,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Naive => "naive",
            Self::Local => "local",
            Self::PhotonSorted => "photon-sorted",
            Self::HitpointSorted => "hitpoint-sorted",
            Self::HitpointSortedLocal => "hitpoint-sorted-local",
            Self::Grid => "grid",
            Self::GridThread => "grid-thread",
            Self::GridAdaptive => "grid-adaptive",
            Self::GridPacket => "grid-packet",
            Self::StochasticHash => "stochastic-hash",
            Self::Scatter => "scatter",
        }
    }

    /// Parses a command-line name; an unknown one lists the valid names.
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|g| g.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown gather '{s}'; expected one of: {}",
                    Self::ALL.map(|g| g.name()).join(", ")
                )
            })
    }

    /// True when the variant needs hitpoints laid out one object per workgroup.
    pub fn needs_layout(self) -> bool {
        matches!(
            self,
            Self::HitpointSorted
                | Self::HitpointSortedLocal
                | Self::Grid
                | Self::GridThread
                | Self::GridAdaptive
                | Self::GridPacket
                | Self::StochasticHash
                | Self::Scatter
        )
    }

    /// True for the rungs whose grids follow the current radii (`adaptive_grid`), re-derived
    /// before every photon sort (scatter: its hitpoint grid's, when the radii have shrunk
    /// enough to list the hitpoints again, `hitpoint_grid::RELIST_SHRINK`).
    pub fn follows_r(self) -> bool {
        matches!(
            self,
            Self::GridAdaptive | Self::GridPacket | Self::StochasticHash | Self::Scatter
        )
    }

    /// True for the rungs launched over photons instead of hitpoint slots (scatter).
    pub fn photon_driven(self) -> bool {
        matches!(self, Self::Scatter)
    }

    /// True for the rungs launched over packets of slots (grid-packet: [`PACKET_LANES`] by default).
    pub fn packets(self) -> bool {
        matches!(self, Self::GridPacket)
    }

    /// Whether a request for the packet box (`--packet-box`, a spec's `packet_box`) applies to
    /// this rung: only to the packet rung. A sweep over several rungs with one request
    /// (bench-gather, experiments) drops it for the others; a single render refuses it (settings
    /// validation).
    pub fn takes_packet_box(self, requested: bool) -> bool {
        requested && self.packets()
    }

    /// False for the rungs the GPU model does not count: it counts launches of one work-item
    /// per hitpoint slot, which the photon-driven and packet rungs are not.
    pub fn gpu_modelled(self) -> bool {
        !self.photon_driven() && !self.packets()
    }

    /// What one work-item of the rung's gather launch takes: photons, packets of slots, or a
    /// hitpoint slot.
    pub fn launched_over(self) -> &'static str {
        if self.photon_driven() {
            "photons"
        } else if self.packets() {
            "packets of slots"
        } else {
            "hitpoint slots"
        }
    }

    /// False for the rungs that estimate a hitpoint's photons instead of counting them
    /// (stochastic-hash): the exactness tests hold the others to brute force per hitpoint.
    pub fn is_exact(self) -> bool {
        !matches!(self, Self::StochasticHash)
    }

    /// True for the rungs that stage photons through local memory.
    pub fn stages(self) -> bool {
        matches!(self, Self::Local | Self::HitpointSortedLocal | Self::Grid)
    }

    /// True when the inner loop's trip count is the same for every work-item of a workgroup by
    /// construction (naive: all photons; local and hitpoint-sorted-local: the tile), so a CPU
    /// OpenCL compiler (PoCL) can vectorise it across work-items.
    pub fn uniform_inner_loop(self) -> bool {
        matches!(self, Self::Naive | Self::Local | Self::HitpointSortedLocal)
    }
}

impl std::fmt::Display for GatherMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How the kernels compute the hitpoint–photon distance (paper §3, "manual distance").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DistanceMode {
    /// OpenCL's `distance()`, compared against R.
    Builtin,
    /// A hand-written squared distance compared against R².
    Manual,
}

impl DistanceMode {
    /// Parses "builtin" or "manual".
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "builtin" => Ok(Self::Builtin),
            "manual" => Ok(Self::Manual),
            _ => Err(format!(
                "unknown distance '{s}'; expected one of: builtin, manual"
            )),
        }
    }
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Builtin => "builtin",
            Self::Manual => "manual",
        }
    }
}

impl std::fmt::Display for DistanceMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
