//! A spec expanded into runs: the Cartesian product of each group's axes, deduplicated by a
//! stable key of the parameters, in a fixed order (so shards and resumes agree).

use super::spec::{parse_resolution, Spec};
use crate::gather_method::{DistanceMode, GatherMethod};
use crate::settings::{BackendKind, RenderSettings};
use serde::{Deserialize, Serialize};

/// Everything that identifies one run: the render's settings (the one settings type; the scene
/// as written in the spec, the backend as asked, `snapshots` the error checkpoints) and what
/// the experiment adds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunParams {
    /// The render.
    pub settings: RenderSettings,
    /// Repetition index.
    pub repetition: u32,
    /// Reference samples per pixel (0 = none).
    pub reference_spp: u32,
}

impl RunParams {
    /// The stable key: every parameter, in a fixed order (unchanged since results.csv v1, so
    /// resumed sweeps find their rows).
    pub fn key(&self) -> String {
        let s = &self.settings;
        let snaps: Vec<String> = s.snapshots.iter().map(|s| s.to_string()).collect();
        format!(
            "{}|{}x{}|p{}|i{}|{}|{}|{}|{}|w{}|n{}|a{}|s{}|r{}|R{}|t{}|ref{}|snap{}{}",
            s.scene,
            s.width,
            s.height,
            s.photons,
            s.iterations,
            s.backend.name(),
            s.gather.name(),
            s.distance.name(),
            s.partitioner,
            s.workgroup,
            s.grid_divisions,
            s.alpha,
            s.seed,
            self.repetition,
            s.radius.map_or("auto".to_string(), |r| r.to_string()),
            s.count_tests as u8,
            self.reference_spp,
            snaps.join(","),
            // Absent from the keys of runs without it, so that earlier results still match.
            if s.packet_box { "|box" } else { "" }
        )
    }

    /// The settings the render runs with: the scene path resolved by the caller, and only the
    /// error checkpoints before the last iteration as snapshots (the last is the final image).
    pub fn render_settings(&self, scene_path: &str) -> RenderSettings {
        let mut s = self.settings.clone();
        s.scene = scene_path.to_string();
        s.snapshots.retain(|&k| k >= 1 && k < s.iterations);
        s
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
        // Experiments default to the CPU backend (the reference); a spec names OpenCL.
        let backends = a.backends.clone().unwrap_or_else(|| vec!["cpu".into()]);
        let backends: Vec<BackendKind> = backends
            .iter()
            .map(|b| BackendKind::parse(b))
            .collect::<Result<_, _>>()
            .map_err(|e| anyhow::anyhow!("group '{}': backends: {e}", g.label))?;
        let gathers: Vec<GatherMethod> = match &a.gathers {
            Some(v) => v
                .iter()
                .map(|x| GatherMethod::parse(x))
                .collect::<Result<_, _>>(),
            None => Ok(vec![d.gather]),
        }
        .map_err(|e| anyhow::anyhow!("group '{}': gathers: {e}", g.label))?;
        let distances: Vec<DistanceMode> = match &a.distances {
            Some(v) => v
                .iter()
                .map(|x| DistanceMode::parse(x))
                .collect::<Result<_, _>>(),
            None => Ok(vec![d.distance]),
        }
        .map_err(|e| anyhow::anyhow!("group '{}': distances: {e}", g.label))?;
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
                                                                settings: RenderSettings {
                                                                    scene: scene.clone(),
                                                                    width,
                                                                    height,
                                                                    photons: ph,
                                                                    iterations: it,
                                                                    backend: *backend,
                                                                    gather: *gather,
                                                                    distance: *distance,
                                                                    partitioner: part.clone(),
                                                                    workgroup: wg,
                                                                    grid_divisions: n,
                                                                    alpha,
                                                                    seed,
                                                                    radius: a.radius,
                                                                    count_tests: a
                                                                        .count_tests
                                                                        .unwrap_or(false),
                                                                    packet_box: gather
                                                                        .takes_packet_box(
                                                                            a.packet_box
                                                                                .unwrap_or(false),
                                                                        ),
                                                                    snapshots: snapshots.clone(),
                                                                    ..RenderSettings::default()
                                                                },
                                                                repetition: rep,
                                                                reference_spp: spp,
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
