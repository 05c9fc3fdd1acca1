//! What `grid-packet` reads (the one definition; kernels/gather_grid_packet_lanes.cl): a packet
//! is `lanes` consecutive slots of a layout ([`PACKET_LANES`] by default, `--packet-lanes`). It
//! walks the rows of the union of its real lanes' ±R cell ranges on its object's grid (that of
//! its first real lane; the grids that follow R, [`crate::adaptive_grid`]), and each of its real
//! lanes tests every photon of those rows — or, with the packet box (`--packet-box`), only the
//! photons inside the box of the lanes' spheres widened by [`box_margin`], two consecutive packets
//! of one object reading the rows of their union once ([`PACKETS_PER_BOX_WALK`]). The layout
//! therefore matters to this rung through its packets' boxes, not its workgroups' boxes
//! ([`crate::stats::group_cell_range`]).
//!
//! ```
//! use ppmlab_clustering::packet::{packet_work, PacketShape};
//! use ppmlab_clustering::photon_rows::PhotonRows;
//! use ppmlab_clustering::{HitpointSite, ObjectGrid, PhotonSite};
//! // One 16 × 16 wall in cells of 1; two hitpoints of radius 0.5 at opposite corners of one
//! // packet: its rows span the wall, so each lane tests all 4 photons; with the packet box, the
//! // 3 inside the box, not the one at (0.2, -0.2).
//! let grid = ObjectGrid::with_cell_width([0.0; 3], [16.0, 16.0, 0.0], 1.0);
//! let site = |x: f32, y: f32| HitpointSite {
//!     position: [x, y, 0.0],
//!     object: 0,
//!     radius: 0.5,
//!     normal: [0.0, 0.0, 1.0],
//! };
//! let sites = [site(0.5, 0.5), site(15.5, 15.5)];
//! let photon = |x: f32, y: f32| PhotonSite { position: [x, y, 0.0], object: 0, side: 0 };
//! let photons = [photon(0.2, -0.2), photon(8.0, 8.0), photon(15.9, 15.9), photon(3.0, 12.0)];
//! let rows = PhotonRows::new(&photons, &[grid]);
//! let plain = packet_work(&[0, 1], PacketShape::new(16, false), &sites, &rows);
//! assert_eq!((plain.tests, plain.lane_tests, plain.read), (2 * 4, 16 * 4, 0));
//! let boxed = packet_work(&[0, 1], PacketShape::new(4, true), &sites, &rows);
//! // The 2 filler lanes of 4 are issued too; both real lanes read all 4.
//! assert_eq!((boxed.tests, boxed.lane_tests, boxed.read), (2 * 3, 4 * 3, 2 * 4));
//! ```

use crate::gather_method::{PACKET_LANES, PACKET_LANE_WIDTHS};
use crate::layout::FILLER;
use crate::photon_rows::PhotonRows;
use crate::stats::PhotonSite;
use crate::{HitpointSite, ObjectGrid, WorkgroupLayout};

/// A packet's object (that of its first real lane), the box of its real lanes' spheres (per
/// axis the least `position - radius` and the greatest `position + radius`: the kernel's `plo`
/// and `phi`) and its number of real lanes; None for a packet of fillers.
fn sphere_box(packet: &[u32], sites: &[HitpointSite]) -> Option<(u32, [f32; 3], [f32; 3], u64)> {
    let mut real = packet
        .iter()
        .filter(|&&s| s != FILLER)
        .map(|&s| &sites[s as usize])
        .peekable();
    let object = real.peek()?.object;
    let (mut lo, mut hi, mut n) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3], 0u64);
    for h in real {
        for a in 0..3 {
            lo[a] = lo[a].min(h.position[a] - h.radius);
            hi[a] = hi[a].max(h.position[a] + h.radius);
        }
        n += 1;
    }
    Some((object, lo, hi, n))
}

/// The box margin of a box coordinate pair: 2^-17 of the power of two at or below |lo| + |hi|
/// (a product by a power of two, exact, so the kernel's and this value agree whatever the
/// compiler contracts).
pub fn box_margin(lo: f32, hi: f32) -> f32 {
    let s = lo.abs() + hi.abs();
    f32::from_bits(s.to_bits() & 0x7F80_0000) * (1.0 / 131072.0)
}

/// The box a packet's photons must lie in: its sphere box `[lo, hi]` widened by [`box_margin`]
/// per axis (bounds included; the margin keeps every photon a lane's distance test can count).
fn widened(lo: [f32; 3], hi: [f32; 3]) -> ([f32; 3], [f32; 3]) {
    let m = [0, 1, 2].map(|a| box_margin(lo[a], hi[a]));
    (
        [0, 1, 2].map(|a| lo[a] - m[a]),
        [0, 1, 2].map(|a| hi[a] + m[a]),
    )
}

/// A packet's width and whether it tests only the photons inside its box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PacketShape {
    /// Slots per packet (at least 1).
    pub lanes: usize,
    /// The packet box (`--packet-box`).
    pub packet_box: bool,
}

impl PacketShape {
    /// Packets of `lanes` slots, with the packet box or not.
    pub fn new(lanes: usize, packet_box: bool) -> Self {
        PacketShape {
            lanes: lanes.max(1),
            packet_box,
        }
    }
}

impl Default for PacketShape {
    /// grid-packet's default: [`PACKET_LANES`] slots, no packet box.
    fn default() -> Self {
        PacketShape::new(PACKET_LANES, false)
    }
}

/// What grid-packet does over a layout's slots.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PacketWork {
    /// Distance tests summed over real lanes: what the device's COUNT_TESTS counter sums.
    pub tests: u64,
    /// Lane tests issued: every photon a packet tests × all its lanes, fillers included (a
    /// packet of fillers only walks nothing) — the vector work fillers cost.
    pub lane_tests: u64,
    /// With the packet box: the photons the packets read from their rows and compared with their
    /// boxes, summed over real lanes (each charged its walk's: two packets walked together both
    /// read their union's rows, [`PACKETS_PER_BOX_WALK`]), what the device's third counter
    /// sums for this rung (kernels/gather_common.h `COUNT_STAGED`); a lane's share of the box
    /// tests is this over the width. 0 without it.
    pub read: u64,
}

/// Packets one work-item of the packet box walks at once (kernels/gather_grid_packet_lanes.cl,
/// written for two): consecutive packets of one object read their rows once, from the cells of
/// the box of both packets' spheres, and each lane tests the photons inside its own packet's box.
/// Two walks cost more than one over their union: the box's walk spends most of its time
/// reading rows and comparing their photons with the box, not in the lanes' tests.
pub const PACKETS_PER_BOX_WALK: usize = 2;

/// A packet's sphere box ([`sphere_box`]) and its object and real lanes.
type SphereBox = (u32, [f32; 3], [f32; 3], u64);

/// What `packets` (1 or 2 sphere boxes of one object) do with the packet box when walked
/// together, in packets of `lanes` slots: the rows of the cells of their union, each packet's
/// lanes testing the photons inside its own widened box.
fn box_walk(packets: &[SphereBox], lanes: usize, rows: &PhotonRows) -> Option<PacketWork> {
    let object = packets.first()?.0;
    let (mut slo, mut shi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in packets {
        for a in 0..3 {
            slo[a] = slo[a].min(p.1[a]);
            shi[a] = shi[a].max(p.2[a]);
        }
    }
    let (lo, hi) = rows.grid(object)?.cells_overlapping(slo, shi);
    let all = rows.count_in(object, lo, hi);
    let mut w = PacketWork::default();
    for p in packets {
        let (blo, bhi) = widened(p.1, p.2);
        let tested = rows.count_in_box(object, lo, hi, blo, bhi);
        w.tests += tested * p.3;
        w.lane_tests += tested * lanes as u64;
        w.read += all * p.3;
    }
    Some(w)
}

/// grid-packet's work over `slots` in consecutive packets of `shape`: with the packet box, the
/// packets go [`PACKETS_PER_BOX_WALK`] at a time and walk together when all of them have real
/// lanes of one object, else each alone.
pub fn packet_work(
    slots: &[u32],
    shape: PacketShape,
    sites: &[HitpointSite],
    rows: &PhotonRows,
) -> PacketWork {
    use rayon::prelude::*;
    let lanes = shape.lanes.max(1);
    let per_walk = if shape.packet_box {
        PACKETS_PER_BOX_WALK
    } else {
        1
    };
    slots
        .par_chunks(lanes * per_walk)
        .map(|walk| {
            let boxes: Vec<Option<SphereBox>> =
                walk.chunks(lanes).map(|p| sphere_box(p, sites)).collect();
            if !shape.packet_box {
                // The cells of the sphere box's corners: the union of the lanes' ±R cell ranges,
                // the same since a point's cell is monotonic per axis (as the kernel takes them).
                let Some(Some((object, slo, shi, real))) = boxes.first().copied() else {
                    return PacketWork::default();
                };
                let Some(grid) = rows.grid(object) else {
                    return PacketWork::default();
                };
                let (lo, hi) = grid.cells_overlapping(slo, shi);
                let all = rows.count_in(object, lo, hi);
                return PacketWork {
                    tests: all * real,
                    lane_tests: all * lanes as u64,
                    read: 0,
                };
            }
            let real: Vec<SphereBox> = boxes.iter().flatten().copied().collect();
            let together = real.len() == boxes.len() && real.iter().all(|p| p.0 == real[0].0);
            if together {
                box_walk(&real, lanes, rows).unwrap_or_default()
            } else {
                real.iter()
                    .filter_map(|p| box_walk(std::slice::from_ref(p), lanes, rows))
                    .fold(PacketWork::default(), add_work)
            }
        })
        .reduce(PacketWork::default, add_work)
}

fn add_work(a: PacketWork, b: PacketWork) -> PacketWork {
    PacketWork {
        tests: a.tests + b.tests,
        lane_tests: a.lane_tests + b.lane_tests,
        read: a.read + b.read,
    }
}

/// grid-packet's distance tests over `slots` in its default packets ([`PacketShape::default`]),
/// summed over real lanes ([`PacketWork::tests`]).
pub fn packet_tests(slots: &[u32], sites: &[HitpointSite], rows: &PhotonRows) -> u64 {
    packet_work(slots, PacketShape::default(), sites, rows).tests
}

/// grid-packet's work over `layout` in packets of `shape` on the grids that follow its sites'
/// radii, derived from the fixed `grids` (the objects' boxes) as the backend derives them
/// ([`crate::adaptive_grid::layout_grids_for`]: cells of `cell_radii` × each object's mean R,
/// capped by the photons stored, with grid-packet's rows).
pub fn work_following_r(
    layout: &WorkgroupLayout,
    sites: &[HitpointSite],
    grids: &[ObjectGrid],
    photons: &[PhotonSite],
    cell_radii: f32,
    shape: PacketShape,
) -> PacketWork {
    let follow = crate::adaptive_grid::layout_grids_for(
        crate::gather_method::GatherMethod::GridPacket,
        grids,
        layout,
        sites,
        cell_radii,
        photons.len(),
    );
    packet_work(
        &layout.slots,
        shape,
        sites,
        &PhotonRows::new(photons, &follow),
    )
}

/// Suffix of a registry name that applies [`PacketOrder`] to the partitioner named before it
/// (`kmeans+packets`).
pub const PACKETS_SUFFIX: &str = "+packets";

/// Any partitioner, with each workgroup's real hitpoints reordered by recursive coordinate
/// bisection into leaves of [`PACKET_LANES`], and each leaf into leaves of every narrower width
/// of [`PACKET_LANE_WIDTHS`] (`bisection::bisect_nested`), so that grid-packet's packets (runs
/// of 4, 8 or 16 slots from the workgroup's first) are compact boxes at every `--packet-lanes`:
/// the workgroups' members, their order and the fillers are the inner partitioner's. Registry names `NAME+packets` (and `bisection-packets`).
pub struct PacketOrder {
    inner: Box<dyn crate::Partitioner>,
    name: String,
}

impl PacketOrder {
    /// Wraps `inner`, named `name` (e.g. `kmeans+packets`).
    pub fn new(inner: Box<dyn crate::Partitioner>, name: &str) -> Self {
        PacketOrder {
            inner,
            name: name.to_string(),
        }
    }
}

impl crate::Partitioner for PacketOrder {
    fn name(&self) -> &str {
        &self.name
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({ "inner": self.inner.name(), "inner_params": self.inner.params(), "packets": PACKET_LANE_WIDTHS })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, crate::PartitionError> {
        use rayon::prelude::*;
        let mut layout = self.inner.partition(sites)?;
        let w = layout.workgroup;
        let groups = layout.groups.clone();
        layout
            .slots
            .par_chunks_mut(w)
            .zip(groups.par_iter())
            .for_each(|(slots, g)| {
                crate::bisection::bisect_nested(sites, &mut slots[..g.real], &PACKET_LANE_WIDTHS)
            });
        Ok(layout)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{grids_from_sites, synthetic, PartitionError, PartitionerConfig, Registry};

    /// With the packet box, two packets of one object read the rows of their union once, each
    /// charged all of them, and each lane tests only its own box; a packet of fillers or of
    /// another object walks alone. Without the box, every packet walks alone.
    #[test]
    fn box_walks_go_two_packets_at_a_time_when_of_one_object() {
        // A 16 × 16 wall in cells of 1 (and an empty one): photons at (0.5, 0.5) and
        // (15.5, 15.5) and two between; hitpoints of radius 0.4 at the two corners.
        let grids = [
            ObjectGrid::with_cell_width([0.0; 3], [16.0, 16.0, 0.0], 1.0),
            ObjectGrid::with_cell_width([0.0; 3], [16.0, 16.0, 0.0], 1.0),
        ];
        let site = |x: f32, y: f32, object: u32| HitpointSite {
            position: [x, y, 0.0],
            object,
            radius: 0.4,
            normal: [0.0, 0.0, 1.0],
        };
        let photon = |x: f32, y: f32| PhotonSite {
            position: [x, y, 0.0],
            object: 0,
            side: 0,
        };
        let photons = [
            photon(0.5, 0.5),
            photon(8.0, 0.5),
            photon(15.5, 15.5),
            photon(8.0, 15.5),
        ];
        let rows = PhotonRows::new(&photons, &grids);
        let sites = [site(0.5, 0.5, 0), site(15.5, 15.5, 0), site(15.5, 15.5, 1)];
        let work = |slots: &[u32], packet_box| {
            let w = packet_work(slots, PacketShape::new(1, packet_box), &sites, &rows);
            (w.tests, w.lane_tests, w.read)
        };
        // Together: the cells of the union's box, all 4 photons, read by each; one photon in
        // each box.
        assert_eq!(work(&[0, 1], true), (2, 2, 8));
        // Alone (a filler beside the first; the second last): each its own cell, 1 photon.
        assert_eq!(work(&[0, FILLER, 1], true), (2, 2, 2));
        // Another object's packet (on the empty wall) walks alone too.
        assert_eq!(work(&[0, 2], true), (1, 1, 1));
        // Without the box: each lane tests its own cells' photons.
        assert_eq!(work(&[0, 1], false), (2, 2, 0));
    }

    /// `PacketOrder`'s runs: each aligned run of 16 real slots holds the members of one leaf of
    /// the plain bisection into 16 (so 16-lane packets are those of before the nesting), and
    /// each aligned run of 8 (of 4) in a full run of 16 (of 8) is split from its neighbour along
    /// the longest axis of their box: one lies on or below the other's least coordinate.
    #[test]
    fn nested_bisection_runs_are_leaves_at_every_width() {
        let sites = crate::synthetic::cornell_hitpoints(48, 42, 2.0);
        let all: Vec<u32> = (0..sites.len() as u32).collect();
        for n in [64usize, 61, 37, 16, 9] {
            let mut plain = all[..n].to_vec();
            crate::bisection::bisect(&sites, &mut plain, PACKET_LANES);
            let mut nested = all[..n].to_vec();
            crate::bisection::bisect_nested(&sites, &mut nested, &PACKET_LANE_WIDTHS);
            for (a, b) in plain.chunks(16).zip(nested.chunks(16)) {
                let (mut a, mut b) = (a.to_vec(), b.to_vec());
                a.sort_unstable();
                b.sort_unstable();
                assert_eq!(a, b, "{n} sites: a run of 16 changed");
            }
            for w in [8usize, 4] {
                for pair in nested.chunks_exact(2 * w) {
                    let (lo, hi) = crate::layout::bounds_of(&sites, pair);
                    let axis = (0..3)
                        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
                        .unwrap();
                    let at = |i: &u32| sites[*i as usize].position[axis];
                    let (l, r) = pair.split_at(w);
                    let l_max = l.iter().map(at).fold(f32::MIN, f32::max);
                    let r_min = r.iter().map(at).fold(f32::MAX, f32::min);
                    assert!(l_max <= r_min, "{n} sites, runs of {w}: {l_max} > {r_min}");
                }
            }
        }
    }

    /// `NAME+packets` keeps NAME's workgroups (members, order, fillers) and its packets test no
    /// more than NAME's on the synthetic room; an unknown NAME is refused by its own name.
    #[test]
    fn any_partitioner_plus_packets_keeps_its_workgroups() {
        let sites = synthetic::cornell_hitpoints(96, 84, 2.0);
        let photons = synthetic::cornell_photons(20_000, 5);
        let counts = PhotonRows::new(&photons, &grids_from_sites(&sites, 48));
        let reg = Registry::with_builtins();
        let cfg = PartitionerConfig {
            workgroup: 64,
            ..Default::default()
        };
        let layout_of = |name: &str| reg.build(name, &cfg).unwrap().partition(&sites).unwrap();
        for name in [
            "kmeans",
            "object",
            "hilbert",
            "balanced-kmeans",
            "bisection",
        ] {
            let plain = layout_of(name);
            let p = reg.build(&format!("{name}+packets"), &cfg).unwrap();
            assert_eq!(p.name(), format!("{name}+packets"));
            let packed = p.partition(&sites).unwrap();
            packed.validate(&sites).unwrap();
            assert_eq!(packed.groups.len(), plain.groups.len(), "{name}");
            for (a, b) in plain.slots.chunks(64).zip(packed.slots.chunks(64)) {
                let (mut a, mut b) = (a.to_vec(), b.to_vec());
                a.sort_unstable();
                b.sort_unstable();
                assert_eq!(a, b, "{name}: a workgroup's members changed");
            }
            let (t0, t1) = (
                packet_tests(&plain.slots, &sites, &counts),
                packet_tests(&packed.slots, &sites, &counts),
            );
            println!("{name}: packet tests {t0} -> {t1}");
            assert!(t1 <= t0, "{name}: {t1} against {t0}");
        }
        assert!(reg.knows("kmeans+packets") && reg.knows("kmeans") && !reg.knows("kmean+packets"));
        // hilbert+packets at 8 and 4 lanes: its narrower packets are leaves too.
        let (plain, packed) = (layout_of("hilbert"), layout_of("hilbert+packets"));
        for lanes in [8, 4] {
            let shape = PacketShape::new(lanes, false);
            let t0 = packet_work(&plain.slots, shape, &sites, &counts).tests;
            let t1 = packet_work(&packed.slots, shape, &sites, &counts).tests;
            println!("hilbert at {lanes} lanes: packet tests {t0} -> {t1}");
            assert!(t1 <= t0, "{lanes} lanes: {t1} against {t0}");
        }
        // bisection-packets is bisection+packets.
        let (a, b) = (
            layout_of("bisection-packets"),
            layout_of("bisection+packets"),
        );
        assert_eq!(a.slots, b.slots);
        let e = reg.build("kmean+packets", &cfg).err().unwrap();
        assert!(
            matches!(e, PartitionError::UnknownPartitioner { ref name, .. } if name == "kmean"),
            "{e}"
        );
    }
}
