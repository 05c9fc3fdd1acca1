//! The OpenCL backend's device memory, estimated before anything is allocated from the sizes
//! its buffers will have ([`photon_buffer_bytes`] for the photon buffers and
//! the sort ranges over the grid cells), and checked by `crate::pipeline::memory`.

use super::photon_buffers::{sort_shape, PHOTON_CHUNK};
use super::photons::{RADIX_BLOCK, SCAN_THREADS};
use crate::pipeline::memory::{self, Estimate};
use crate::pipeline::MAX_PHOTON_BOUNCES;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::types::Hitpoint;

/// The device bytes of the scene's buffers: triangles, BVH, materials, emitters, point lights
/// `headers` grid headers and one normal per object (the setup allocates these, the budget
/// plans them).
pub(super) fn scene_bytes(scene: &Scene, headers: usize) -> u64 {
    use crate::types::{Bvh4Node, Emitter, Material, PointLight, Triangle};
    use std::mem::size_of;
    (scene.triangles.len() * size_of::<Triangle>()
        + super::triangle_lanes::TriangleLanes::bytes(scene.triangles.len())
        + scene.bvh.len() * size_of::<Bvh4Node>()
        + scene.materials.len() * size_of::<Material>()
        + scene.emitters.len() * size_of::<Emitter>()
        + scene.point_lights.len() * size_of::<PointLight>()
        + headers * size_of::<super::grid::GridHeader>()
        + scene.objects.len().max(1) * size_of::<super::util::F4>()) as u64
}

/// Bytes per hitpoint slot during the iterations: the hitpoint and its gathered (M, flux).
const SLOT_BYTES: u64 = std::mem::size_of::<Hitpoint>() as u64 + 20;

/// Refuses settings whose device buffers cannot fit the device (`global`, `max_alloc`; `cpu`:
/// a CPU device, whose memory is the host's), naming the flag. `cells`: grid cells of all
/// objects; `headers`: grid headers. Hitpoint slots are counted as hitpoints (at most pixels ×
/// eye branches); a layout's filler slots come on top and are refused, if they do not fit, by
/// the allocation itself. Returns the device budget, for the checks of later growth.
pub(super) fn check(
    scene: &Scene,
    s: &RenderSettings,
    cells: usize,
    headers: usize,
    (global, max_alloc, cpu): (u64, u64, bool),
) -> anyhow::Result<memory::Budget> {
    let pixels = s.width as u64 * s.height as u64;
    let hitpoints = pixels * crate::pipeline::max_eye_branches(scene) as u64;
    let scene_bytes = scene_bytes(scene, headers);
    let (keys_len, sort_keys) = planned_sort(scene.objects.len(), cells, s);
    let photon_buffers = photon_buffer_bytes(
        s.photons as usize,
        planned_capacity(s.photons as usize),
        keys_len,
        sort_keys,
    );
    let hp = std::mem::size_of::<Hitpoint>() as u64;
    // The eye pass's buffers are freed before the photon buffers exist: the larger phase counts.
    let eye = hitpoints * (hp + 4) + pixels * (16 + 8);
    let tests = if s.count_tests { 12 } else { 0 };
    let slots = hitpoints * (SLOT_BYTES + tests);
    let mut e = Estimate::default();
    e.add("scene", scene_bytes, "width");
    let (mut ranges, mut photons) = (0u64, 0u64);
    for (what, bytes) in &photon_buffers {
        if *what == "sort ranges" {
            ranges += bytes;
        } else {
            photons += bytes;
        }
    }
    if eye > slots + photons + ranges {
        e.add("eye pass", eye, "width");
    } else {
        e.add("hitpoints", slots, "width");
        e.add("photon buffers", photons, "photons");
        e.add(
            format!("sort ranges of {cells} grid cells"),
            ranges,
            "grid_divisions",
        );
    }
    let flag = |what: &str| match what {
        "sort ranges" => "grid_divisions",
        _ => "photons",
    };
    let mut buffers: Vec<(String, u64, &'static str)> = photon_buffers
        .iter()
        .map(|(w, b)| (w.to_string(), *b, flag(w)))
        .collect();
    buffers.push(("hitpoints".into(), hitpoints * hp, "width"));
    let host = if cpu {
        Some(memory::host_budget().map_err(anyhow::Error::msg)?)
    } else {
        None
    };
    memory::check_device(&e, &buffers, global, max_alloc, host.as_ref(), s)
        .map_err(anyhow::Error::msg)?;
    Ok(memory::device_budget(global, host.as_ref()))
}

/// The device buffers of the photon pass and sort (src/cl/photon_buffers.rs), one (what,
/// bytes) per buffer, for `paths` photon paths per pass, room for `cap` stored photons,
/// `keys_len` sort-range keys and the key counts of the two sorts (`sort_keys`: objects, grid
/// cells). A pure function of the sizes, so that the memory estimate is made before anything
/// is allocated (crate::pipeline::memory, with `cap` from [`planned_capacity`]); the backend
/// asserts (debug builds) that what it holds agrees.
pub(crate) fn photon_buffer_bytes(
    paths: usize,
    cap: usize,
    keys_len: usize,
    sort_keys: [usize; 2],
) -> Vec<(&'static str, u64)> {
    let chunk = paths.clamp(1, PHOTON_CHUNK);
    let (passes, digits) = sort_shape(sort_keys);
    let blocks = cap.div_ceil(RADIX_BLOCK);
    let idx_len = if passes > 1 { cap } else { 0 };
    // make_buffer allocates at least one element.
    let b = |n: usize, size: usize| (n.max(1) * size) as u64;
    let (u, f4) = (4, 16);
    let slots = chunk * MAX_PHOTON_BOUNCES as usize;
    vec![
        ("photon slots", b(2 * slots, f4)),
        ("photon masks", b(chunk, u)),
        ("photon counts", b(chunk, u)),
        ("photon offsets", b(chunk + 1, u)),
        ("scan partials", b(SCAN_THREADS, u)),
        ("photon positions", b(cap, f4)),
        ("photon powers", b(cap, f4)),
        ("photon keys", b(cap, u)),
        ("photon keys", b(cap, u)),
        ("photon indices", b(idx_len, u)),
        ("photon indices", b(idx_len, u)),
        ("radix block counts", b(digits * blocks + 1, u)),
        ("sorted photon positions", b(cap, f4)),
        ("sorted photon powers", b(cap, f4)),
        ("sort ranges", b(keys_len + 1, u)),
    ]
}

/// The stored-photon capacity the up-front estimate plans for: one photon per path (closed
/// scenes store 1–2). The backend allocates the stored arrays when a pass's first chunk shows
/// what the pass stores, and checks that allocation (and any later growth) against the same
/// device budget first (`OpenClBackend::ensure_stored`), so what does not fit is refused
/// naming --photons, never aborted.
pub(crate) fn planned_capacity(paths: usize) -> usize {
    paths.max(1)
}

/// The sort ranges' length and the two sorts' key counts to shape the sort buffers for, with
/// `objects` objects and `cells` cells of the fixed grids. grid-adaptive plans the ranges for
/// the cell cap of the planned photons (grown when a pass needs more) and the sort buffers for
/// any cell count (its grids change every iteration).
pub(crate) fn planned_sort(
    objects: usize,
    cells: usize,
    s: &RenderSettings,
) -> (usize, [usize; 2]) {
    let objects = objects.max(1);
    if s.gather.follows_r() {
        let cap = ppmlab_clustering::adaptive_grid::cell_cap(planned_capacity(s.photons as usize));
        (cap as usize, [objects, u32::MAX as usize / 2])
    } else {
        (cells.max(objects), [objects, cells.max(1)])
    }
}
