//! A spec expanded into runs: the Cartesian product of each group's axes, deduplicated by a
//! stable key of the parameters, in a fixed order (so shards and resumes agree).

use super::spec::{parse_resolution, Spec};
use crate::gather_method::{DistanceMode, GatherMethod};
use crate::settings::{BackendKind, RenderSettings};
use serde::{Deserialize, Serialize};

/// Everything that identifies one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunParams {
    /// Scene as written in the spec.
    pub scene: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Photon paths per iteration.
    pub photons: u32,
    /// Iterations.
    pub iterations: u32,
    /// Requested backend (cpu, opencl, auto).
    pub backend: String,
    /// Gather variant.
    pub gather: String,
    /// Distance mode.
    pub distance: String,
    /// Partitioner.
    pub partitioner: String,
    /// Workgroup size W.
    pub workgroup: usize,
    /// Grid division factor n.
    pub grid_divisions: u32,
    /// α.
    pub alpha: f32,
    /// Seed.
    pub seed: u32,
    /// Repetition index.
    pub repetition: u32,
    /// Fixed initial radius, or None for automatic.
    pub radius: Option<f32>,
    /// Count distance tests on the device.
    pub count_tests: bool,
    /// Reference samples per pixel (0 = none).
    pub reference_spp: u32,
    /// Error checkpoints (iterations).
    pub snapshots: Vec<u32>,
}

impl RunParams {
    /// The stable key: every parameter, in a fixed order.
    pub fn key(&self) -> String {
        let snaps: Vec<String> = self.snapshots.iter().map(|s| s.to_string()).collect();
        format!(
            "{}|{}x{}|p{}|i{}|{}|{}|{}|{}|w{}|n{}|a{}|s{}|r{}|R{}|t{}|ref{}|snap{}",
            self.scene,
            self.width,
            self.height,
            self.photons,
            self.iterations,
            self.backend,
            self.gather,
            self.distance,
            self.partitioner,
            self.workgroup,
            self.grid_divisions,
            self.alpha,
            self.seed,
            self.repetition,
            self.radius.map_or("auto".to_string(), |r| r.to_string()),
            self.count_tests as u8,
            self.reference_spp,
            snaps.join(",")
        )
    }

    /// Render settings for this run (the scene path resolved by the caller).
    pub fn settings(&self, scene_path: &str) -> anyhow::Result<RenderSettings> {
        Ok(RenderSettings {
            scene: scene_path.to_string(),
            width: self.width,
            height: self.height,
            photons: self.photons,
            iterations: self.iterations,
            alpha: self.alpha,
            radius: self.radius,
            seed: self.seed,
            backend: BackendKind::parse(&self.backend).map_err(anyhow::Error::msg)?,
            device: 0,
            gather: GatherMethod::parse(&self.gather).map_err(anyhow::Error::msg)?,
            distance: DistanceMode::parse(&self.distance).map_err(anyhow::Error::msg)?,
            partitioner: self.partitioner.clone(),
            workgroup: self.workgroup,
            grid_divisions: self.grid_divisions,
            snapshots: self
                .snapshots
                .iter()
                .copied()
                .filter(|&s| s >= 1 && s < self.iterations)
                .collect(),
            checkpoint_every: None,
            count_tests: self.count_tests,
        })
    }
}

/// One planned run and the groups it belongs to.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// Parameters.
    pub params: RunParams,
    /// Labels of the groups that contain it.
    pub groups: Vec<String>,
}

/// Expands the spec into runs (deduplicated, in spec order). Axis values are checked here so
/// that a typo fails before anything runs.
pub fn expand(spec: &Spec, quick: bool) -> anyhow::Result<Vec<PlannedRun>> {
    let d = RenderSettings::default();
    let mut out: Vec<PlannedRun> = Vec::new();
    let mut index = std::collections::HashMap::new();
    for g in spec.effective_groups(quick) {
        let a = &g.axes;
        let scenes = a.scenes.clone().unwrap_or_else(|| vec![d.scene.clone()]);
        let res: Vec<(u32, u32)> = match &a.resolutions {
            Some(r) => r
                .iter()
                .map(|s| parse_resolution(s))
                .collect::<anyhow::Result<_>>()?,
            None => vec![(d.width, d.height)],
        };
        let photons = a.photons.clone().unwrap_or_else(|| vec![d.photons]);
        let iterations = a.iterations.clone().unwrap_or_else(|| vec![d.iterations]);
        let backends = a.backends.clone().unwrap_or_else(|| vec!["cpu".into()]);
        for b in &backends {
            BackendKind::parse(b)
                .map_err(|e| anyhow::anyhow!("group '{}': backends: {e}", g.label))?;
        }
        let gathers = a
            .gathers
            .clone()
            .unwrap_or_else(|| vec![d.gather.name().into()]);
        for x in &gathers {
            GatherMethod::parse(x)
                .map_err(|e| anyhow::anyhow!("group '{}': gathers: {e}", g.label))?;
        }
        let distances = a
            .distances
            .clone()
            .unwrap_or_else(|| vec![d.distance.name().into()]);
        for x in &distances {
            DistanceMode::parse(x)
                .map_err(|e| anyhow::anyhow!("group '{}': distances: {e}", g.label))?;
        }
        let parts = a
            .partitioners
            .clone()
            .unwrap_or_else(|| vec![d.partitioner.clone()]);
        let wgs = a.workgroups.clone().unwrap_or_else(|| vec![d.workgroup]);
        let ns = a
            .grid_divisions
            .clone()
            .unwrap_or_else(|| vec![d.grid_divisions]);
        let alphas = a.alphas.clone().unwrap_or_else(|| vec![d.alpha]);
        let seeds = a.seeds.clone().unwrap_or_else(|| vec![d.seed]);
        let reps = a.repetitions.unwrap_or(1).max(1);
        let spp = a.reference_spp.unwrap_or(0);
        let mut snapshots = a.snapshots.clone().unwrap_or_default();
        snapshots.sort_unstable();
        snapshots.dedup();
        if !snapshots.is_empty() && spp == 0 {
            anyhow::bail!(
                "group '{}': snapshots need a reference (set reference_spp)",
                g.label
            );
        }
        for scene in &scenes {
            for &(width, height) in &res {
                for &ph in &photons {
                    for &it in &iterations {
                        for backend in &backends {
                            for gather in &gathers {
                                for distance in &distances {
                                    for part in &parts {
                                        for &wg in &wgs {
                                            for &n in &ns {
                                                for &alpha in &alphas {
                                                    for &seed in &seeds {
                                                        for rep in 0..reps {
                                                            let p = RunParams {
                                                                scene: scene.clone(),
                                                                width,
                                                                height,
                                                                photons: ph,
                                                                iterations: it,
                                                                backend: backend.clone(),
                                                                gather: gather.clone(),
                                                                distance: distance.clone(),
                                                                partitioner: part.clone(),
                                                                workgroup: wg,
                                                                grid_divisions: n,
                                                                alpha,
                                                                seed,
                                                                repetition: rep,
                                                                radius: a.radius,
                                                                count_tests: a
                                                                    .count_tests
                                                                    .unwrap_or(false),
                                                                reference_spp: spp,
                                                                snapshots: snapshots.clone(),
                                                            };
                                                            let k = p.key();
                                                            match index.get(&k) {
                                                                Some(&i) => {
                                                                    let r: &mut PlannedRun =
                                                                        &mut out[i];
                                                                    if !r.groups.contains(&g.label)
                                                                    {
                                                                        r.groups
                                                                            .push(g.label.clone());
                                                                    }
                                                                }
                                                                None => {
                                                                    index.insert(k, out.len());
                                                                    out.push(PlannedRun {
                                                                        params: p,
                                                                        groups: vec![g
                                                                            .label
                                                                            .clone()],
                                                                    });
                                                                }
                                                            }
                                                        }
                                                    }
                                                }
                                            }
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    Ok(out)
}

/// Parses "I/N" (0 ≤ I < N).
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("--shard '{s}': expected I/N, e.g. 0/4"))?;
    let i: usize = i
        .parse()
        .map_err(|_| format!("--shard '{s}': I is not a number"))?;
    let n: usize = n
        .parse()
        .map_err(|_| format!("--shard '{s}': N is not a number"))?;
    if n == 0 || i >= n {
        return Err(format!("--shard '{s}': expected 0 ≤ I < N"));
    }
    Ok((i, n))
}
