//! `ppmlab gpu-model`: builds a gather state the way a render does (eye pass on the CPU, the
//! automatic R0, the layout, the object grids, one iteration's photons from the CPU photon pass
//! — the same photons as the device's), counts a rung's SIMT work exactly
//! (`ppmlab_clustering::gpu_model`) and prices it for GPU profiles (profiles/*.toml).
//! `--paper-check` fits the GT 750M profiles on half of the paper's Tables 3–4 and predicts the
//! other half; `--evolution-check` compares the evolutionary searches with bisection on the
//! model's predicted time.

mod evolution_check;
mod paper_check;
#[cfg(feature = "opencl")]
mod pocl_check;
mod report;

use super::args::SceneArgs;
use crate::gather_method::{DistanceMode, GatherMethod};
use crate::pipeline::{build_layout, initial_radius, object_grids, sites};
use crate::scene::Scene;
use crate::settings::{BackendKind, RenderSettings};
use ppmlab_clustering::gpu_model::{Counters, GpuProfile, Model, StateView};
use ppmlab_clustering::{HitpointSite, ObjectGrid, PhotonSite, Registry, WorkgroupLayout};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// Flags of `ppmlab gpu-model`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene and size.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Photon paths of the iteration.
    #[arg(long, default_value_t = 100_000)]
    pub photons: u32,
    /// Radius R of every hitpoint (default: the automatic R0 of a render).
    #[arg(long)]
    pub radius: Option<f32>,
    /// Random seed (eye pass, photons, partitioner).
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// Rungs, comma-separated, or `all`.
    #[arg(long, default_value = "grid", value_delimiter = ',')]
    pub gather: Vec<String>,
    /// Distance computation priced: builtin (distance()) or manual (squared).
    #[arg(long, default_value = "manual", value_parser = DistanceMode::parse)]
    pub distance: DistanceMode,
    /// Hitpoint partitioner for the layout rungs.
    #[arg(long, default_value = "hilbert")]
    pub partitioner: String,
    /// Workgroup size W (a power of two).
    #[arg(long, default_value_t = 64)]
    pub workgroup: usize,
    /// Grid division factor n.
    #[arg(long, default_value_t = 40)]
    pub grid_divisions: u32,
    /// Profiles: names (NAME.toml in the profile folders) or paths, comma-separated, or `all`.
    #[arg(long, default_value = "gt750m-ddr3", value_delimiter = ',')]
    pub profile: Vec<String>,
    /// Folder of profiles (default: ./profiles, then the source tree's profiles/).
    #[arg(long)]
    pub profiles_dir: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Fit the GT 750M profiles on half of the paper's Tables 3–4 rows (cornell, 100k photons,
    /// W = 64, n = 64 as experiments/paper-tables.toml) and predict the others.
    #[arg(long)]
    pub paper_check: bool,
    /// Measure every rung × {object, kmeans, hilbert} on frozen states on the OpenCL device
    /// (PoCL), fit the `pocl` profile on the layout-free rungs and the object layout, predict
    /// the rest.
    #[arg(long)]
    pub pocl_check: bool,
    /// Compare the (1+1) and (μ+λ) evolutionary searches, each minimising the predicted time of
    /// the --gather rung for every --profile, with bisection and Hilbert, at every --sizes.
    #[arg(long)]
    pub evolution_check: bool,
    /// Sizes of --evolution-check, comma-separated WIDTHxHEIGHT.
    #[arg(long, default_value = "320x280,1920x1080", value_delimiter = ',')]
    pub sizes: Vec<String>,
    /// Population searches of --evolution-check beside the (1+1) climber, MUxLAMBDA each.
    #[arg(long, default_value = "4x8", value_delimiter = ',')]
    pub populations: Vec<String>,
    /// Generations of each search in --evolution-check (one variation per workgroup each).
    #[arg(long, default_value_t = 2)]
    pub generations: usize,
    /// Measure every rung × {object, kmeans, hilbert} on frozen states on the OpenCL device
    /// (--device N) and print measured against the first --profile's prediction (unfitted).
    #[arg(long)]
    pub device_check: bool,
    /// OpenCL device index of --pocl-check / --device-check.
    #[arg(long, default_value_t = 0)]
    pub device: usize,
    /// Frozen states of --pocl-check: after how many iterations of grid-thread (0 = R0).
    #[arg(long, default_value = "0,2", value_delimiter = ',')]
    pub pocl_states: Vec<u32>,
    /// Folder for the scatter chart of --pocl-check / --device-check (predicted vs measured).
    #[arg(long)]
    pub chart_dir: Option<PathBuf>,
    /// Rounds of --pocl-check / --device-check (a point's time is its fastest round).
    #[arg(long, default_value_t = 1)]
    pub repeats: usize,
}

/// The folders searched for profiles by name.
pub fn profile_dirs(explicit: Option<&PathBuf>) -> Vec<PathBuf> {
    match explicit {
        Some(d) => vec![d.clone()],
        None => vec![
            PathBuf::from("profiles"),
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("profiles"),
        ],
    }
}

/// Loads the profiles the flag names (`all`: every profile in the folders).
pub fn load_profiles(names: &[String], dirs: &[PathBuf]) -> anyhow::Result<Vec<GpuProfile>> {
    let names: Vec<String> = if names.iter().any(|n| n == "all") {
        GpuProfile::names(dirs)
    } else {
        names.to_vec()
    };
    if names.is_empty() {
        anyhow::bail!(
            "--profile all: no profiles (*.toml) in {}",
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    names
        .iter()
        .map(|n| GpuProfile::find(n, dirs).map_err(|e| anyhow::anyhow!("--profile {n}: {e}")))
        .collect()
}

/// A frozen gather state at R0 as a render builds it, as plain data for the model.
pub struct Inputs {
    /// The settings it was built with.
    pub settings: RenderSettings,
    /// Initial radius.
    pub r0: f32,
    /// Hitpoint sites (radius = sqrt(R²)).
    pub sites: Vec<HitpointSite>,
    /// R² per hitpoint.
    pub radius2: Vec<f32>,
    /// The iteration's photons.
    pub photons: Vec<PhotonSite>,
    /// Per-object grids.
    pub grids: Vec<ObjectGrid>,
    /// The eye pass's hitpoints (for layouts).
    pub hitpoints: Vec<crate::types::Hitpoint>,
}

impl Inputs {
    /// Eye pass, R0, grids and iteration 0's photons for `s` on `scene`.
    pub fn build(scene: &Scene, s: &RenderSettings) -> Inputs {
        let eye = crate::cpu::eye::eye_pass(scene, s.width, s.height, s.seed);
        let r0 = initial_radius(scene, s, &eye);
        let mut hitpoints = eye.hitpoints;
        for h in &mut hitpoints {
            h.pos_r2[3] = r0 * r0;
        }
        let photons: Vec<PhotonSite> = crate::cpu::photon::photon_pass(scene, s.seed, 0, s.photons)
            .iter()
            .map(|p| p.site())
            .collect();
        Inputs {
            settings: s.clone(),
            r0,
            sites: sites(&hitpoints),
            radius2: hitpoints.iter().map(|h| h.pos_r2[3]).collect(),
            photons,
            grids: object_grids(scene, s.grid_divisions),
            hitpoints,
        }
    }

    /// The state as the model reads it.
    pub fn state(&self) -> StateView<'_> {
        StateView {
            sites: &self.sites,
            radius2: &self.radius2,
            photons: &self.photons,
            grids: &self.grids,
        }
    }

    /// The layout of `partitioner` with the settings' W.
    pub fn layout(
        &self,
        scene: &Scene,
        partitioner: &str,
        registry: &Registry,
    ) -> anyhow::Result<WorkgroupLayout> {
        let s = RenderSettings {
            partitioner: partitioner.to_string(),
            ..self.settings.clone()
        };
        Ok(build_layout(scene, &s, &self.hitpoints, registry)?.0)
    }
}

/// Parses the --gather list (`all` = every rung the model counts; the photon-driven and packet
/// ones, which it does not model, are named as skipped on stderr).
pub fn parse_rungs(v: &[String]) -> anyhow::Result<Vec<GatherMethod>> {
    if v.iter().any(|g| g == "all") {
        let (modelled, skipped): (Vec<_>, Vec<_>) = GatherMethod::ALL
            .into_iter()
            .partition(|g| g.gpu_modelled());
        for g in skipped {
            eprintln!("gpu-model: {g} skipped (launched over {}; the model counts launches of one work-item per hitpoint slot)", g.launched_over());
        }
        return Ok(modelled);
    }
    v.iter()
        .map(|g| {
            let m = GatherMethod::parse(g).map_err(|e| anyhow::anyhow!("--gather: {e}"))?;
            if !m.gpu_modelled() {
                anyhow::bail!("--gather {m}: the GPU model counts launches of one work-item per hitpoint slot; {m} is launched over {} and is not modelled", m.launched_over());
            }
            Ok(m)
        })
        .collect()
}

/// Counts of one rung with one SIMD width, and how long counting took.
pub struct Counted {
    /// The counters.
    pub counters: Counters,
    /// Counting time, seconds.
    pub seconds: f64,
}

/// Runs `ppmlab gpu-model`.
pub fn run(a: Args, registry: &Registry) -> anyhow::Result<()> {
    let dirs = profile_dirs(a.profiles_dir.as_ref());
    if a.paper_check {
        return paper_check::run(&a, &dirs, registry);
    }
    let scene = Arc::new(crate::scene::file::load_scene(&a.scene.scene)?);
    let d = &scene.defaults;
    let s = RenderSettings {
        scene: a.scene.scene.clone(),
        width: a.scene.width.or(d.width).unwrap_or(320),
        height: a.scene.height.or(d.height).unwrap_or(280),
        photons: a.photons,
        radius: a.radius,
        seed: a.seed,
        backend: BackendKind::Cpu,
        distance: a.distance,
        partitioner: a.partitioner.clone(),
        workgroup: a.workgroup,
        grid_divisions: a.grid_divisions,
        device: a.device,
        ..Default::default()
    };
    s.validate().map_err(anyhow::Error::msg)?;
    if a.pocl_check {
        #[cfg(not(feature = "opencl"))]
        return crate::opencl::require("ppmlab gpu-model --pocl-check");
        #[cfg(feature = "opencl")]
        return pocl_check::run(&a, &s, &dirs, registry);
    }
    if a.device_check {
        let p = load_profiles(&a.profile, &dirs)?;
        #[cfg(not(feature = "opencl"))]
        return {
            let _ = p;
            crate::opencl::require("ppmlab gpu-model --device-check")
        };
        #[cfg(feature = "opencl")]
        return pocl_check::run_device(&a, &s, &p[0], registry);
    }
    registry
        .build(
            &a.partitioner,
            &ppmlab_clustering::PartitionerConfig {
                workgroup: a.workgroup,
                ..Default::default()
            },
        )
        .map_err(|e| anyhow::anyhow!("--partitioner {}: {e}", a.partitioner))?;
    let profiles = load_profiles(&a.profile, &dirs)?;
    if a.evolution_check {
        return evolution_check::run(&a, &s, &profiles, registry);
    }
    let rungs = parse_rungs(&a.gather)?;
    let t = Instant::now();
    let inputs = Inputs::build(&scene, &s);
    let layout = inputs.layout(&scene, &a.partitioner, registry)?;
    let model = Model::new(inputs.state())?.with_cell_radii(s.cell_radii);
    let prep_s = t.elapsed().as_secs_f64();
    let mut widths: Vec<usize> = profiles
        .iter()
        .map(|p| p.compute.simd_width as usize)
        .collect();
    widths.sort_unstable();
    widths.dedup();
    let mut counted: Vec<(GatherMethod, usize, Counted)> = Vec::new();
    for &rung in &rungs {
        for &w in &widths {
            let t = Instant::now();
            let counters = model.count(rung, &layout, w)?;
            counted.push((
                rung,
                w,
                Counted {
                    counters,
                    seconds: t.elapsed().as_secs_f64(),
                },
            ));
        }
    }
    let manual = a.distance == DistanceMode::Manual;
    let out = report::Report::new(&inputs, &layout, prep_s, &counted, &profiles, manual)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", out.text());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_skips_the_unmodelled_rungs_and_naming_one_is_refused() {
        let all = parse_rungs(&["all".to_string()]).unwrap();
        assert_eq!(all.len(), GatherMethod::ALL.len() - 2);
        assert!(!all.contains(&GatherMethod::Scatter));
        assert!(!all.contains(&GatherMethod::GridPacket));
        let e = parse_rungs(&["grid-packet".to_string()]).unwrap_err();
        assert!(e.to_string().contains("packets of slots"), "{e}");
        let e = parse_rungs(&["grid".to_string(), "scatter".to_string()]).unwrap_err();
        assert!(e.to_string().contains("--gather scatter"), "{e}");
        assert!(e.to_string().contains("not modelled"), "{e}");
    }
}
