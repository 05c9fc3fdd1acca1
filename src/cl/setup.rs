//! Building the OpenCL backend: the device's limits and memory checked against the settings
//! before anything is allocated, the context, queue and the two programs, and the scene upload.

use super::util::{make_buffer, ClResult, F4};
use super::{budget, device, grid, program, OpenClBackend};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use ocl::flags::CommandQueueProperties;
use ocl::{Context, Queue};
use std::sync::Arc;

impl OpenClBackend {
    /// As [`OpenClBackend::new`], with extra compiler options for the gather program only. For
    /// measurements: `-D LIT_SIDE_OFF=1` drops the lit-side test (wrong results; bench-gather's
    /// `--rule-cost` times each rung with and without it to report what the rule costs).
    pub fn with_gather_defines(
        scene: Arc<Scene>,
        settings: &RenderSettings,
        gather_defines: &str,
    ) -> anyhow::Result<Self> {
        let (platform, device) = device::pick(settings.device)?;
        let (max_wg, local_mem, max_alloc) = device::limits(&device);
        let w = settings.workgroup;
        if w > max_wg {
            anyhow::bail!("--workgroup {w} exceeds the device's maximum workgroup size {max_wg} (CL_DEVICE_MAX_WORK_GROUP_SIZE); expected --workgroup {max_wg} or less");
        }
        let local_need = (w * 32 + w * 8 * 4 + 64) as u64;
        if local_need > local_mem {
            anyhow::bail!(
                "--workgroup {w}: the local-memory gathers need {local_need} bytes of local memory, above the device's {local_mem} bytes (CL_DEVICE_LOCAL_MEM_SIZE); expected a smaller workgroup"
            );
        }
        // Sizes first: refuse what cannot fit before a context or buffer exists.
        let grids_host = crate::pipeline::object_grids(&scene, settings.grid_divisions);
        let (headers, total_cells) = grid::headers(&grids_host)?;
        let (global, cpu) = device::global_memory(&device);
        let device_budget = budget::check(
            &scene,
            settings,
            total_cells as usize,
            headers.len(),
            (global, max_alloc, cpu),
        )?;
        let context = Context::builder()
            .platform(platform)
            .devices(device)
            .build()
            .cl()?;
        let queue = Queue::new(
            &context,
            device,
            Some(CommandQueueProperties::PROFILING_ENABLE),
        )
        .cl()?;
        let opts = program::options(
            settings.distance,
            settings.count_tests,
            device::correctly_rounded(&device),
        );
        let program = program::build_src(&context, device, &opts, program::source_of(false))?;
        let gather_program = program::build_src(
            &context,
            device,
            &format!("{opts}{}{gather_defines} ", program::GATHER_OPTIONS),
            program::source_of(true),
        )?;
        let device_desc = format!(
            "{} ({})",
            device.name().unwrap_or_default(),
            platform.name().unwrap_or_default()
        );
        let q = &queue;
        let tris = make_buffer(
            q,
            max_alloc,
            scene.triangles.len(),
            Some(&scene.triangles),
            "triangles",
        )?;
        let nodes = make_buffer(q, max_alloc, scene.bvh.len(), Some(&scene.bvh), "BVH")?;
        let lanes = super::triangle_lanes::TriangleLanes::new(&scene.triangles);
        let tri_lanes = make_buffer(
            q,
            max_alloc,
            lanes.rows.len(),
            Some(&lanes.rows),
            "triangle lanes",
        )?;
        let mats = make_buffer(
            q,
            max_alloc,
            scene.materials.len(),
            Some(&scene.materials),
            "materials",
        )?;
        let emitters = make_buffer(
            q,
            max_alloc,
            scene.emitters.len(),
            Some(&scene.emitters),
            "emitters",
        )?;
        let lights = make_buffer(
            q,
            max_alloc,
            scene.point_lights.len(),
            Some(&scene.point_lights),
            "point lights",
        )?;
        let grids = make_buffer(q, max_alloc, headers.len(), Some(&headers), "grid headers")?;
        let normals = super::gather::object_normals(&scene);
        let object_normals = make_buffer(
            q,
            max_alloc,
            normals.len(),
            Some(&normals),
            "object normals",
        )?;
        let scene_bytes = super::budget::scene_bytes(&scene, headers.len());
        let dummy_u32 = make_buffer::<u32>(q, max_alloc, 1, None, "dummy")?;
        let dummy_f4 = make_buffer::<F4>(q, max_alloc, 1, None, "dummy")?;
        Ok(OpenClBackend {
            n_nodes: scene.bvh.len() as u32,
            scene,
            s: settings.clone(),
            device,
            device_desc,
            max_wg,
            max_alloc,
            local_mem,
            queue,
            program,
            gather_program,
            tris,
            tri_lanes,
            lane_stride: lanes.stride as u32,
            nodes,
            mats,
            emitters,
            lights,
            grids,
            object_normals,
            object_grids: grids_host,
            adaptive: None,
            scatter: None,
            host_bin_ms: 0.0,
            group_objects: Vec::new(),
            total_cells: total_cells as usize,
            scene_bytes,
            slots: Vec::new(),
            host_len: 0,
            hp: None,
            photons: None,
            gathered: None,
            tests: None,
            dummy_u32,
            dummy_f4,
            eye_bytes: 0,
            peak: scene_bytes,
            last_tests: None,
            last_photons: 0,
            last_photon_rays: 0,
            photon_iteration: 0,
            keep_photons: false,
            device_budget,
            kept_photons: None,
            frozen: None,
        })
    }
}
