//! The native CPU reference backend (rayon, kd-tree gather): the paper's CPU baseline and the
//! test oracle of the OpenCL backend.

pub mod eye;
pub mod gather;
pub mod photon;

use crate::backend::{Backend, IterationTimes};
use crate::ppm;
use crate::scene::Scene;
use crate::types::Hitpoint;
use ppmlab_clustering::WorkgroupLayout;
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// The CPU backend's state.
pub struct CpuBackend {
    scene: Arc<Scene>,
    width: u32,
    height: u32,
    photons: u32,
    alpha: f32,
    seed: u32,
    hitpoints: Vec<Hitpoint>,
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

impl CpuBackend {
    /// A CPU backend for `scene` at the given size and settings.
    pub fn new(
        scene: Arc<Scene>,
        width: u32,
        height: u32,
        photons: u32,
        alpha: f32,
        seed: u32,
    ) -> Self {
        CpuBackend {
            scene,
            width,
            height,
            photons,
            alpha,
            seed,
            hitpoints: Vec::new(),
        }
    }
}

impl Backend for CpuBackend {
    fn name(&self) -> &str {
        "cpu"
    }
    fn device(&self) -> String {
        format!("CPU, {} rayon threads", rayon::current_num_threads())
    }
    fn eye_pass(&mut self) -> anyhow::Result<(eye::EyePass, f64)> {
        let t = Instant::now();
        let v = eye::eye_pass(&self.scene, self.width, self.height, self.seed);
        Ok((v, ms(t)))
    }
    fn prepare(&mut self, hitpoints: &[Hitpoint], _layout: &WorkgroupLayout) -> anyhow::Result<()> {
        self.hitpoints = hitpoints.to_vec();
        Ok(())
    }
    fn iterate(&mut self, iteration: u32) -> anyhow::Result<IterationTimes> {
        let t = Instant::now();
        let photons = photon::photon_pass(&self.scene, self.seed, iteration, self.photons);
        let photon_ms = ms(t);
        let t = Instant::now();
        let maps = gather::PhotonMaps::build(&photons, self.scene.objects.len());
        let sort_ms = ms(t);
        let t = Instant::now();
        let alpha = self.alpha;
        self.hitpoints.par_iter_mut().for_each(|h| {
            let g = maps.gather_one(h, &photons);
            ppm::update_hitpoint(h, g.m, g.flux, alpha);
        });
        Ok(IterationTimes {
            photon_ms,
            sort_ms,
            gather_ms: ms(t),
            photons_stored: photons.len() as u64,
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
}
