//! The native CPU reference backend (rayon, kd-tree gather): the paper's CPU baseline and the
//! test oracle of the OpenCL backend.

pub mod eye;
pub mod gather;
pub mod photon;

use crate::backend::{Backend, Effective, IterationTimes};
use crate::pipeline::{EyePass, Gathered};
use crate::pipeline::{FreezeTimes, GatherState};
use crate::ppm;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::types::{Hitpoint, Photon};
use gather::PhotonMaps;
use ppmlab_clustering::{grid::MAX_DIVISIONS, WorkgroupLayout};
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// The CPU backend's state.
pub struct CpuBackend {
    scene: Arc<Scene>,
    s: RenderSettings,
    hitpoints: Vec<Hitpoint>,
    frozen: Option<Frozen>,
}

/// A frozen gather state on the CPU: its hitpoints, photons and kd-trees.
struct Frozen {
    hitpoints: Vec<Hitpoint>,
    photons: Vec<Photon>,
    maps: PhotonMaps,
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

impl CpuBackend {
    /// A CPU backend for `scene` with the given settings (size, photons, α, seed; the gather is
    /// always the kd-tree).
    pub fn new(scene: Arc<Scene>, settings: &RenderSettings) -> Self {
        CpuBackend {
            scene,
            s: settings.clone(),
            hitpoints: Vec::new(),
            frozen: None,
        }
    }

    /// The kd-tree gather with the progressive update over `hitpoints`.
    fn gather_update(&self, hitpoints: &mut [Hitpoint], photons: &[Photon], maps: &PhotonMaps) {
        let alpha = self.s.alpha;
        hitpoints.par_iter_mut().for_each(|h| {
            let g = maps.gather_one(h, photons);
            ppm::update_hitpoint(h, g.m, g.flux, alpha);
        });
    }
}

impl Backend for CpuBackend {
    fn name(&self) -> &str {
        "cpu"
    }
    fn device(&self) -> String {
        format!("CPU, {} rayon threads", rayon::current_num_threads())
    }
    fn effective(&self) -> Effective {
        Effective {
            gather: "kd-tree".into(),
            distance: "f32 squared".into(),
            count_tests: false,
            grid_divisions: self.s.grid_divisions.clamp(1, MAX_DIVISIONS),
            layout_used: false,
        }
    }
    fn eye_pass(&mut self) -> anyhow::Result<(EyePass, f64)> {
        let t = Instant::now();
        let v = eye::eye_pass(&self.scene, self.s.width, self.s.height, self.s.seed);
        Ok((v, ms(t)))
    }
    fn prepare(&mut self, hitpoints: &[Hitpoint], _layout: &WorkgroupLayout) -> anyhow::Result<()> {
        self.hitpoints = hitpoints.to_vec();
        Ok(())
    }
    fn iterate(&mut self, iteration: u32) -> anyhow::Result<IterationTimes> {
        let t = Instant::now();
        let photons = photon::photon_pass(&self.scene, self.s.seed, iteration, self.s.photons);
        let photon_ms = ms(t);
        let t = Instant::now();
        let maps = PhotonMaps::build(&photons, self.scene.objects.len());
        let sort_ms = ms(t);
        let t = Instant::now();
        let mut hp = std::mem::take(&mut self.hitpoints);
        self.gather_update(&mut hp, &photons, &maps);
        self.hitpoints = hp;
        Ok(IterationTimes {
            photon_ms,
            sort_ms,
            gather_ms: ms(t),
            photons_stored: photons.len() as u64,
            counts: None,
        })
    }
    fn hitpoints(&mut self) -> anyhow::Result<Vec<Hitpoint>> {
        Ok(self.hitpoints.clone())
    }
    fn synthesize(&mut self, emitted: u64) -> anyhow::Result<(Vec<[f32; 3]>, f64)> {
        let t = Instant::now();
        let v = self
            .hitpoints
            .par_iter()
            .map(|h| ppm::radiance(h, emitted))
            .collect();
        Ok((v, ms(t)))
    }
    fn freeze(
        &mut self,
        state: &GatherState,
        layout: &WorkgroupLayout,
    ) -> anyhow::Result<FreezeTimes> {
        self.prepare(&state.hitpoints, layout)?;
        let t = Instant::now();
        let (photons, photon_rays) = photon::photon_pass_with_rays(
            &self.scene,
            self.s.seed,
            state.iteration,
            self.s.photons,
        );
        let photon_ms = ms(t);
        let t = Instant::now();
        let maps = PhotonMaps::build(&photons, self.scene.objects.len());
        let sort_ms = ms(t);
        let photons_stored = photons.len() as u64;
        self.frozen = Some(Frozen {
            hitpoints: state.hitpoints.clone(),
            photons,
            maps,
        });
        Ok(FreezeTimes {
            photon_ms,
            sort_ms,
            photons_stored,
            photon_rays,
        })
    }
    fn gather_frozen(&mut self) -> anyhow::Result<f64> {
        let f = self
            .frozen
            .take()
            .ok_or_else(|| anyhow::anyhow!("CPU backend: freeze first"))?;
        // The copy is made before the clock starts: the timed work is the render's gather.
        let mut scratch = f.hitpoints.clone();
        let t = Instant::now();
        self.gather_update(&mut scratch, &f.photons, &f.maps);
        let elapsed = ms(t);
        self.frozen = Some(f);
        Ok(elapsed)
    }
    fn frozen_result(&mut self) -> anyhow::Result<Vec<Gathered>> {
        let f = self
            .frozen
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("CPU backend: freeze first"))?;
        Ok(f.hitpoints
            .par_iter()
            .map(|h| f.maps.gather_one(h, &f.photons))
            .collect())
    }
}
