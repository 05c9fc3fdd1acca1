//! Host side of the gather rungs (kernels/gather_*.cl): which photon array and ranges each rung
//! reads, and its local-memory tiles. The counting rule is everywhere that of
//! src/cpu/gather.rs: same object and |x_p − x_h|² ≤ R².
//!
//! | rung | kernel | photons | paper |
//! |---|---|---|---|
//! | naive | gather_naive | all, global memory | §3 naive |
//! | local | gather_local | all, local-memory tiles | §3 local memory |
//! | photon-sorted | gather_sorted | the hitpoint's object's range | §3 photon sorting |
//! | hitpoint-sorted | gather_sorted (layout order) | the same | §3 hitpoint sorting |
//! | hitpoint-sorted-local | gather_sorted_local | the group's object, tiles | §3 hitpoint sorting + local |
//! | grid | gather_grid | the group box's grid rows, tiles | §4 uniform grid |
//! | grid-thread | gather_grid_thread | the sphere's grid rows | beyond the paper |
//! | grid-adaptive | gather_grid_thread | the same, on grids that follow R (adaptive.rs) | beyond |
//! | grid-packet | packet_side_bits, gather_grid_packet{4,8,16} | a packet's ±R boxes' rows, 16 (or 4, 8) slots per work-item (two packets with the box), R grids | beyond |
//! | stochastic-hash | gather_stochastic_hash | one seeded photon per cell of 2 R (inexact) | beyond |
//! | scatter | scatter_photons (scatter.rs) | photon-driven: one hitpoint-grid cell per photon | beyond |

use super::{ClResult, OpenClBackend, F4};
use crate::gather_method::GatherMethod;
use ocl::Event;

/// Work-items per workgroup of grid-packet's launch, whatever W: a packet never straddles a
/// layout group (W is a multiple of its 16 slots) and the kernel shares nothing within a
/// workgroup. W / 16 work-items per workgroup measured 3.6× / 5.3× slower at W = 512 / 1024
/// on PoCL (experiments/README.md, stability-packet).
const PACKETS_PER_WORKGROUP: usize = 4;

/// Per object, the normal of its first triangle in the scene's order (xyz, w = 0; zero for an
/// object without triangles): grid-packet's precomputed side test for packets on that plane.
pub(super) fn object_normals(scene: &crate::scene::Scene) -> Vec<F4> {
    let mut out = vec![F4([0.0; 4]); scene.objects.len().max(1)];
    let mut seen = vec![false; out.len()];
    for t in &scene.triangles {
        let o = t.object as usize;
        if o < out.len() && !seen[o] {
            seen[o] = true;
            out[o] = F4([t.normal[0], t.normal[1], t.normal[2], 0.0]);
        }
    }
    out
}

/// Launches the configured gather over the `n` photons of the last photon pass (sorted as the
/// rung needs); `mode` 0 applies the progressive update, 1 writes (M, flux) per slot. Returns
/// its events (one kernel, or scatter's steps).
pub fn launch(b: &OpenClBackend, n: usize, mode: u32) -> anyhow::Result<Vec<Event>> {
    let name = match b.s.gather {
        GatherMethod::Naive => "gather_naive",
        GatherMethod::Local => "gather_local",
        GatherMethod::PhotonSorted | GatherMethod::HitpointSorted => "gather_sorted",
        GatherMethod::HitpointSortedLocal => "gather_sorted_local",
        GatherMethod::Grid => "gather_grid",
        // grid-adaptive: the same walk on the grids that follow R (adaptive.rs).
        GatherMethod::GridThread | GatherMethod::GridAdaptive => "gather_grid_thread",
        GatherMethod::GridPacket => {
            &super::program::packet_kernel_name(b.s.packet_lanes, b.s.packet_box)
        }
        GatherMethod::StochasticHash => "gather_stochastic_hash",
        GatherMethod::Scatter => return b.launch_scatter(n, mode),
    };
    let hp = b.hp.as_ref().expect("hitpoints");
    let pb = b.photons.as_ref().expect("photon buffers");
    let w = b.s.workgroup;
    let n_slots = b.n_slots();
    let (out_m, out_flux) = match &b.gathered {
        Some((m, f)) => (m, f),
        None => (&b.dummy_u32, &b.dummy_f4),
    };
    let tests = b.tests.as_ref().unwrap_or(&b.dummy_u32);
    let alpha = b.s.alpha;
    let mut kb = b.gather_kernel(name);
    kb.arg(hp).arg(n_slots as u32);
    match b.s.gather {
        GatherMethod::Naive | GatherMethod::Local => {
            kb.arg(&pb.pos).arg(&pb.pow).arg(n as u32);
        }
        GatherMethod::PhotonSorted
        | GatherMethod::HitpointSorted
        | GatherMethod::HitpointSortedLocal => {
            kb.arg(&pb.spos).arg(&pb.spow).arg(&pb.start);
        }
        GatherMethod::Grid
        | GatherMethod::GridThread
        | GatherMethod::GridAdaptive
        | GatherMethod::GridPacket
        | GatherMethod::StochasticHash
        | GatherMethod::Scatter => {
            kb.arg(&pb.spos).arg(&pb.spow).arg(&b.grids).arg(&pb.start);
            if b.s.gather == GatherMethod::GridPacket {
                kb.arg(&b.object_normals).arg(&pb.keys[0]);
            }
            if b.s.gather == GatherMethod::StochasticHash {
                kb.arg(b.s.seed).arg(b.photon_iteration);
            }
        }
    }
    kb.arg(alpha).arg(mode).arg(out_m).arg(out_flux).arg(tests);
    match b.s.gather {
        GatherMethod::Local | GatherMethod::HitpointSortedLocal => {
            kb.arg_local::<F4>(w).arg_local::<F4>(w);
        }
        GatherMethod::Grid => {
            kb.arg_local::<F4>(w)
                .arg_local::<F4>(w)
                .arg_local::<f32>(8 * w);
        }
        _ => {}
    }
    let k = kb.build().cl()?;
    if b.s.gather.packets() {
        // One work-item per packet of `packet_lanes` slots (per PACKETS_PER_BOX_WALK with the box).
        let lanes = b.s.packet_lanes;
        crate::settings::packet_workgroup_rule(b.s.gather, w, lanes)
            .map_err(|e| anyhow::anyhow!("workgroup {w}: {e}"))?;
        let mut evs = Vec::new();
        if n > 0 {
            // The photons' side bits against their objects' ±N (kernels/gather_grid_packet.cl),
            // into the sort's key buffer, which nothing reads once the ranges are built
            // (photons.rs), before every gather and timed with it (also in --rule-cost's build,
            // whose gather ignores them).
            let kb = b
                .gather_kernel("packet_side_bits")
                .arg(&pb.spos)
                .arg(&pb.spow)
                .arg(n as u32)
                .arg(&b.object_normals)
                .arg(&pb.keys[0])
                .build()
                .cl()?;
            evs.push(b.launch(&kb, n, w)?);
        }
        // With the packet box, a work-item walks PACKETS_PER_BOX_WALK packets at once.
        let per_item = if b.s.packet_box {
            ppmlab_clustering::packet::PACKETS_PER_BOX_WALK
        } else {
            1
        };
        let items = n_slots.div_ceil(lanes * per_item);
        evs.push(b.launch(&k, items, PACKETS_PER_WORKGROUP)?);
        return Ok(evs);
    }
    Ok(vec![b.launch(&k, n_slots, w)?])
}

#[cfg(test)]
mod tests {
    use super::object_normals;
    use crate::scene::file::load_scene;

    #[test]
    fn each_object_takes_the_normal_of_its_first_triangle() {
        let scene = load_scene("cornell-caustics").unwrap();
        let normals = object_normals(&scene);
        assert_eq!(normals.len(), scene.objects.len());
        for (o, n) in normals.iter().enumerate() {
            let first = scene
                .triangles
                .iter()
                .find(|t| t.object as usize == o)
                .expect("every built-in object has triangles");
            let want = [first.normal[0], first.normal[1], first.normal[2], 0.0];
            assert_eq!(n.0, want, "object {o} ({})", scene.objects[o].name);
        }
    }
}
