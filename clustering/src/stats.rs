//! Layout statistics: fillers, occupancy and compactness (the cells a workgroup scans in the
//! paper's per-object uniform grid, and the distance tests that predicts).

use crate::grid::ObjectGrid;
use crate::layout::{HitpointSite, WorkgroupLayout};
use rayon::prelude::*;
use serde::Serialize;

/// A photon as the statistics need it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct PhotonSite {
    /// World-space position.
    pub position: [f32; 3],
    /// Object it landed on.
    pub object: u32,
    /// Direction of travel and oriented surface normal, packed ([`crate::lit_side::pack_side`]).
    pub side: u32,
}

/// Per-object grids from the hitpoints' bounding boxes, indexed by object id (objects
/// without hitpoints get a degenerate grid at the origin). Use when the objects' geometry
/// boxes are not available.
pub fn grids_from_sites(sites: &[HitpointSite], divisions: u32) -> Vec<ObjectGrid> {
    let n_obj = sites
        .iter()
        .map(|s| s.object as usize + 1)
        .max()
        .unwrap_or(0);
    let mut lo = vec![[f32::INFINITY; 3]; n_obj];
    let mut hi = vec![[f32::NEG_INFINITY; 3]; n_obj];
    for s in sites {
        let o = s.object as usize;
        for a in 0..3 {
            lo[o][a] = lo[o][a].min(s.position[a]);
            hi[o][a] = hi[o][a].max(s.position[a]);
        }
    }
    (0..n_obj)
        .map(|o| {
            if lo[o][0].is_finite() {
                ObjectGrid::new(lo[o], hi[o], divisions)
            } else {
                ObjectGrid::new([0.0; 3], [0.0; 3], divisions)
            }
        })
        .collect()
}

/// `grids` extended with [`grids_from_sites`] entries for objects it does not cover.
pub(crate) fn complete_grids(
    grids: &[ObjectGrid],
    sites: &[HitpointSite],
    divisions: u32,
) -> Vec<ObjectGrid> {
    let n_obj = sites
        .iter()
        .map(|s| s.object as usize + 1)
        .max()
        .unwrap_or(0);
    let mut out = grids.to_vec();
    if out.len() < n_obj {
        out.extend_from_slice(&grids_from_sites(sites, divisions)[out.len()..]);
    }
    out
}

/// Inclusive cell range scanned by a workgroup: the bounding box of its hitpoints grown by
/// their largest radius (docs/paper.md, "what the paper leaves open").
#[inline]
pub fn group_cell_range(
    grid: &ObjectGrid,
    sites: &[HitpointSite],
    members: &[u32],
) -> ([u32; 3], [u32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    let mut r = 0.0f32;
    for &i in members {
        let s = &sites[i as usize];
        r = r.max(s.radius);
        for a in 0..3 {
            lo[a] = lo[a].min(s.position[a]);
            hi[a] = hi[a].max(s.position[a]);
        }
    }
    grid.cells_overlapping(lo.map(|v| v - r), hi.map(|v| v + r))
}

/// Photon counts per grid cell of every object, as summed-volume tables so that the count in
/// any cell box is O(1). Tables exist only for objects that received photons.
#[derive(Clone, Debug)]
pub struct PhotonCellCounts {
    grids: Vec<ObjectGrid>,
    tables: Vec<Option<Vec<u64>>>,
}

impl PhotonCellCounts {
    /// Bins `photons` into `grids` (indexed by object id; photons of other objects are ignored).
    pub fn new(photons: &[PhotonSite], grids: &[ObjectGrid]) -> Self {
        let mut tables: Vec<Option<Vec<u64>>> = vec![None; grids.len()];
        for p in photons {
            let Some(g) = grids.get(p.object as usize) else {
                continue;
            };
            let [dx, dy, _] = g.dims.map(|d| d as usize + 1);
            let t = tables[p.object as usize]
                .get_or_insert_with(|| vec![0; g.dims.map(|d| d as usize + 1).iter().product()]);
            let c = g.cell_of(p.position).map(|v| v as usize + 1);
            t[c[0] + dx * (c[1] + dy * c[2])] += 1;
        }
        for (g, t) in grids.iter().zip(tables.iter_mut()) {
            let Some(t) = t else { continue };
            let [dx, dy, dz] = g.dims.map(|d| d as usize + 1);
            let id = |x: usize, y: usize, z: usize| x + dx * (y + dy * z);
            for z in 1..dz {
                for y in 1..dy {
                    for x in 1..dx {
                        t[id(x, y, z)] = t[id(x, y, z)]
                            + t[id(x - 1, y, z)]
                            + t[id(x, y - 1, z)]
                            + t[id(x, y, z - 1)]
                            + t[id(x - 1, y - 1, z - 1)]
                            - t[id(x - 1, y - 1, z)]
                            - t[id(x - 1, y, z - 1)]
                            - t[id(x, y - 1, z - 1)];
                    }
                }
            }
        }
        PhotonCellCounts {
            grids: grids.to_vec(),
            tables,
        }
    }

    /// The grids the photons were binned into, indexed by object id.
    pub fn grids(&self) -> &[ObjectGrid] {
        &self.grids
    }

    /// The grid of `object`, if known.
    pub fn grid(&self, object: u32) -> Option<&ObjectGrid> {
        self.grids.get(object as usize)
    }

    /// Photons of `object` in the inclusive cell range `[lo, hi]`.
    pub fn count_in(&self, object: u32, lo: [u32; 3], hi: [u32; 3]) -> u64 {
        let (Some(Some(t)), Some(g)) = (
            self.tables.get(object as usize),
            self.grids.get(object as usize),
        ) else {
            return 0;
        };
        let [dx, dy, _] = g.dims.map(|d| d as usize + 1);
        let (l, h) = (lo.map(|v| v as usize), hi.map(|v| v as usize + 1));
        let s = |x: usize, y: usize, z: usize| t[x + dx * (y + dy * z)] as i64;
        let v =
            s(h[0], h[1], h[2]) - s(l[0], h[1], h[2]) - s(h[0], l[1], h[2]) - s(h[0], h[1], l[2])
                + s(l[0], l[1], h[2])
                + s(l[0], h[1], l[2])
                + s(h[0], l[1], l[2])
                - s(l[0], l[1], l[2]);
        v as u64
    }
}

/// Summary of one layout.
#[derive(Clone, Debug, Serialize)]
pub struct LayoutStats {
    /// Partitioner name.
    pub partitioner: String,
    /// Workgroup size W.
    pub workgroup: usize,
    /// Total slots (workgroups × W).
    pub slots: usize,
    /// Real hitpoints.
    pub real: usize,
    /// Filler slots.
    pub fillers: usize,
    /// fillers / slots.
    pub filler_ratio: f64,
    /// Number of workgroups.
    pub workgroups: usize,
    /// Smallest real count of a workgroup.
    pub real_per_group_min: usize,
    /// Mean real count per workgroup.
    pub real_per_group_mean: f64,
    /// Largest per-axis cell count among the grids (= n for non-degenerate grids).
    pub grid_divisions: u32,
    /// Σ_g W·cells_g / real: grid cells scanned per real hitpoint, where cells_g is the
    /// number of cells overlapped by group g's hitpoint box grown by its largest radius, and
    /// every lane of the workgroup (fillers included) scans them.
    pub mean_cells_per_hitpoint: f64,
    /// Σ_g W·photons(cells_g) / real: distance tests per real hitpoint (needs photons).
    pub predicted_tests_per_hitpoint: Option<f64>,
    /// grid-packet's distance tests per real hitpoint (needs photons, W a multiple of 16): each
    /// real lane tests its packet's box on the grids that follow R, cells of 1 × each object's
    /// mean R ([`crate::packet`]); what the layout costs that rung.
    pub predicted_packet_tests_per_hitpoint: Option<f64>,
    /// grid-packet's lane tests per real hitpoint: all 16 lanes of every packet that walks,
    /// fillers included ([`crate::packet::PacketWork::lane_tests`]), the vector work it issues.
    pub predicted_packet_lane_tests_per_hitpoint: Option<f64>,
    /// Mean photons within a real hitpoint's own radius on its object (needs photons).
    pub ideal_tests_per_hitpoint: Option<f64>,
    /// Time to build the layout, milliseconds.
    pub build_ms: f64,
}

impl LayoutStats {
    /// Computes the statistics. `grids` is indexed by object id; objects it does not cover get
    /// a grid from their hitpoints' bounding box (with n = 32).
    ///
    /// ```
    /// use ppmlab_clustering::{grids_from_sites, synthetic, CurvePartitioner, LayoutStats, Partitioner};
    /// let sites = synthetic::cornell_hitpoints(64, 56, 2.0);
    /// let photons = synthetic::cornell_photons(20_000, 1);
    /// let layout = CurvePartitioner::hilbert(64).build()?.partition(&sites)?;
    /// let grids = grids_from_sites(&sites, 32);
    /// let st = LayoutStats::compute(&layout, &sites, &grids, Some(&photons), 0.0, "hilbert");
    /// assert_eq!(st.real, sites.len());
    /// // Every lane of a group tests its group's cells: never fewer tests than the ideal.
    /// assert!(st.predicted_tests_per_hitpoint.unwrap() >= st.ideal_tests_per_hitpoint.unwrap());
    /// // A grid-packet lane tests its packet's box, which holds its own sphere: nor do packets.
    /// assert!(st.predicted_packet_tests_per_hitpoint.unwrap() >= st.ideal_tests_per_hitpoint.unwrap());
    /// // Every lane of a packet is issued, real or filler.
    /// let lanes = st.predicted_packet_lane_tests_per_hitpoint.unwrap();
    /// assert!(lanes >= st.predicted_packet_tests_per_hitpoint.unwrap());
    /// // No packets of 16 in workgroups of 8.
    /// let layout8 = CurvePartitioner::hilbert(8).build()?.partition(&sites)?;
    /// let st8 = LayoutStats::compute(&layout8, &sites, &grids, Some(&photons), 0.0, "hilbert");
    /// assert!(st8.predicted_packet_tests_per_hitpoint.is_none());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn compute(
        layout: &WorkgroupLayout,
        sites: &[HitpointSite],
        grids: &[ObjectGrid],
        photons: Option<&[PhotonSite]>,
        build_ms: f64,
        partitioner: &str,
    ) -> Self {
        let grids = complete_grids(grids, sites, 32);
        let w = layout.workgroup;
        let real: usize = layout.groups.iter().map(|g| g.real).sum();
        let slots = layout.slots.len();
        let counts = photons.map(|p| PhotonCellCounts::new(p, &grids));
        // Cells per group here; photons per group from the GPU model's one definition of the
        // grid rung's staging (crate::gpu_model::grid_staged).
        let cells_per_group: Vec<u64> = (0..layout.groups.len())
            .into_par_iter()
            .map(|g| {
                let obj = layout.groups[g].object;
                let (lo, hi) = group_cell_range(&grids[obj as usize], sites, layout.members(g));
                ObjectGrid::range_len(lo, hi)
            })
            .collect();
        let denom = real.max(1) as f64;
        let cells: f64 = cells_per_group.iter().map(|&c| c as f64).sum::<f64>() * w as f64 / denom;
        let predicted = counts.as_ref().map(|c| {
            crate::gpu_model::grid_staged(layout, sites, c)
                .iter()
                .sum::<u64>() as f64
                * w as f64
                / denom
        });
        let packets = photons
            .filter(|_| w.is_multiple_of(crate::gather_method::PACKET_LANES))
            .map(|p| {
                let r = crate::adaptive_grid::DEFAULT_CELL_RADII;
                let shape = crate::packet::PacketShape::default();
                crate::packet::work_following_r(layout, sites, &grids, p, r, shape)
            });
        let ideal = photons.map(|p| ideal_tests(layout, sites, &grids, p) / denom);
        let used: Vec<u32> = layout.groups.iter().map(|g| g.object).collect();
        LayoutStats {
            partitioner: partitioner.to_string(),
            workgroup: w,
            slots,
            real,
            fillers: slots - real,
            filler_ratio: if slots == 0 {
                0.0
            } else {
                (slots - real) as f64 / slots as f64
            },
            workgroups: layout.groups.len(),
            real_per_group_min: layout.groups.iter().map(|g| g.real).min().unwrap_or(0),
            real_per_group_mean: real as f64 / layout.groups.len().max(1) as f64,
            grid_divisions: used
                .iter()
                .map(|&o| *grids[o as usize].dims.iter().max().unwrap())
                .max()
                .unwrap_or(0),
            mean_cells_per_hitpoint: cells,
            predicted_tests_per_hitpoint: predicted,
            predicted_packet_tests_per_hitpoint: packets.map(|k| k.tests as f64 / denom),
            predicted_packet_lane_tests_per_hitpoint: packets.map(|k| k.lane_tests as f64 / denom),
            ideal_tests_per_hitpoint: ideal,
            build_ms,
        }
    }

    /// Compactness relative to `baseline` (e.g. hilbert): the ratio of predicted tests per
    /// hitpoint when both have them, else of mean cells per hitpoint (< 1 = more compact).
    pub fn relative_to(&self, baseline: &LayoutStats) -> f64 {
        match (
            self.predicted_tests_per_hitpoint,
            baseline.predicted_tests_per_hitpoint,
        ) {
            (Some(a), Some(b)) if b > 0.0 => a / b,
            _ => self.mean_cells_per_hitpoint / baseline.mean_cells_per_hitpoint,
        }
    }
}

/// Mean over the layout's real hitpoints of the photons that count for each by the photon rule
/// (same object, within R, lit side): the in-radius limit, per hitpoint. `grids` is indexed by
/// object id.
pub fn ideal_tests_per_hitpoint(
    layout: &WorkgroupLayout,
    sites: &[HitpointSite],
    grids: &[ObjectGrid],
    photons: &[PhotonSite],
) -> f64 {
    let real: usize = layout.groups.iter().map(|g| g.real).sum();
    ideal_tests(layout, sites, &complete_grids(grids, sites, 32), photons) / real.max(1) as f64
}

/// Σ over real hitpoints of the photons that count for it by the photon rule
/// ([`crate::lit_side::photon_counts`]: same object, within R (R² = radius²), lit side): the
/// in-radius limit of every gather ([`crate::gpu_model::ideal`]).
fn ideal_tests(
    layout: &WorkgroupLayout,
    sites: &[HitpointSite],
    grids: &[ObjectGrid],
    photons: &[PhotonSite],
) -> f64 {
    let b = crate::gpu_model::ideal::CellBuckets::new(photons, grids);
    layout
        .slots
        .par_iter()
        .filter(|&&s| s != crate::FILLER)
        .map(|&s| {
            let h = &sites[s as usize];
            b.lit_pairs(h, h.radius * h.radius) as f64
        })
        .sum()
}
