//! `ppmlab partition`: a scene's hitpoints into workgroups; layout.json and clusters.png (every
//! workgroup in its own colour, as the paper's Figure 3).

use super::args::{prepare_out_dir, print_warnings, LayoutArgs, RenderFlags, SceneArgs};
use crate::image::Image;
use crate::pipeline::{initial_radius, object_grids, sites};
use crate::settings::{BackendKind, RenderSettings};
use ppmlab_clustering::{LayoutStats, PartitionerConfig, PhotonSite, Registry, FILLER};
use std::path::PathBuf;
use std::time::Instant;

/// The render flags `partition` uses: the eye pass (scene, size, seed), the radius (photons,
/// radius), the partitioner and its workgroup and grid. Render-only flags (--backend, --gather,
/// --iterations, --snapshots, …) are not accepted: the partition would ignore them.
#[derive(clap::Args, Debug, Clone)]
pub struct PartitionFlags {
    /// Scene and size.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Photon paths per iteration (sets the automatic radius and the predicted tests).
    #[arg(long)]
    pub photons: Option<u32>,
    /// Initial radius R0 (default: automatic from the pixel footprint and scene area).
    #[arg(long, allow_negative_numbers = true)]
    pub radius: Option<f32>,
    /// Layout and seed.
    #[command(flatten)]
    pub layout: LayoutArgs,
}

impl PartitionFlags {
    /// The render flags these stand for (every other flag at its default), so that settings
    /// resolve as `render` resolves them.
    pub fn render_flags(&self) -> RenderFlags {
        let d = RenderSettings::default();
        RenderFlags {
            scene: self.scene.clone(),
            photons: self.photons,
            iterations: None,
            alpha: None,
            radius: self.radius,
            backend: BackendKind::Cpu,
            device: d.device,
            gather: d.gather,
            distance: d.distance,
            layout: self.layout.clone(),
            snapshots: Vec::new(),
            checkpoint_every: None,
            count_tests: false,
        }
    }
}

/// Flags of `ppmlab partition`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene, size, photons, radius, partitioner, workgroup, grid and seed flags.
    #[command(flatten)]
    pub flags: PartitionFlags,
    /// Output directory (layout.json, clusters.png).
    #[arg(long, default_value = "out/partition")]
    pub out: PathBuf,
    /// Wall-clock budget in seconds for searching partitioners (evolutionary).
    #[arg(long)]
    pub budget_s: Option<f64>,
    /// Generation budget for searching partitioners (evolutionary).
    #[arg(long)]
    pub generations: Option<usize>,
}

/// A well-spread colour for group `g` (golden-ratio hue steps).
pub fn group_colour(g: usize) -> [f32; 3] {
    let h = (g as f32 * 0.618_034).fract() * 6.0;
    let s = 0.55 + 0.45 * ((g * 7919) % 5) as f32 / 4.0;
    let v = 0.6 + 0.4 * ((g * 104_729) % 3) as f32 / 2.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, gg, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    let m = v * (1.0 - s);
    [m + (v - m) * r, m + (v - m) * gg, m + (v - m) * b]
}

/// Runs the subcommand.
pub fn run(a: Args, registry: &Registry) -> anyhow::Result<()> {
    let (scene, s) = a.flags.render_flags().resolve()?;
    let out = prepare_out_dir(&a.out)?;
    print_warnings(&scene.warnings);
    let samples = crate::cpu::eye::eye_pass(&scene, s.width, s.height, s.seed);
    let r0 = initial_radius(&scene, &s, &samples);
    let mut hp = samples.hitpoints;
    for h in &mut hp {
        h.pos_r2[3] = r0 * r0;
    }
    if let Some(b) = a.budget_s {
        if !(b > 0.0 && b.is_finite()) {
            anyhow::bail!("--budget-s must be a positive number of seconds, got {b}");
        }
    }
    let cfg = PartitionerConfig {
        workgroup: s.workgroup,
        seed: s.seed as u64,
        grid_divisions: s.grid_divisions,
        time_budget_s: a.budget_s,
        generations: a.generations,
    };
    let site_list = sites(&hp);
    if site_list.is_empty() {
        anyhow::bail!("the camera sees no diffuse surface: there are no hitpoints to partition");
    }
    // One iteration's photons (CPU reference) give the predicted distance tests.
    let photons: Vec<PhotonSite> = crate::cpu::photon::photon_pass(&scene, s.seed, 0, s.photons)
        .iter()
        .map(|p| p.site())
        .collect();
    let grids = object_grids(&scene, s.grid_divisions);
    let layout_of = |name: &str| -> anyhow::Result<_> {
        let p = registry
            .build(name, &cfg)
            .map_err(|e| anyhow::anyhow!("--partitioner {name}: {e}"))?;
        let t = Instant::now();
        let layout = p
            .partition(&site_list)
            .map_err(|e| anyhow::anyhow!("partitioner {name}: {e}"))?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let stats = LayoutStats::compute(&layout, &site_list, &grids, Some(&photons), ms, p.name());
        Ok((layout, stats, p.params()))
    };
    let (layout, stats, params) = layout_of(&s.partitioner)?;
    let baseline = if s.partitioner == "hilbert" {
        stats.clone()
    } else {
        layout_of("hilbert")?.1
    };
    let relative = stats.relative_to(&baseline);
    let json = serde_json::json!({
        "scene": scene.name, "width": s.width, "height": s.height, "photons": s.photons, "initial_radius": r0,
        "partitioner_params": params, "stats": stats, "compactness_relative_to_hilbert": relative,
    });
    std::fs::write(
        out.join("layout.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    let mut img = Image::black(s.width, s.height);
    for (g, slots) in layout.slots.chunks(layout.workgroup).enumerate() {
        let c = group_colour(g);
        for &i in slots.iter().filter(|&&i| i != FILLER) {
            img.data[hp[i as usize].pixel() as usize] = c;
        }
    }
    img.write_png(&out.join("clusters.png"))?;
    println!(
        "{}: {} hitpoints into {} workgroups of {}: {:.2} % fillers, {:.1} grid cells per hitpoint, {:.1} predicted distance tests per hitpoint (ideal {:.1}; grid-packet's packets {}), {:.3}× hilbert's, built in {:.1} ms",
        stats.partitioner,
        stats.real,
        stats.workgroups,
        stats.workgroup,
        100.0 * stats.filler_ratio,
        stats.mean_cells_per_hitpoint,
        stats.predicted_tests_per_hitpoint.unwrap_or(f64::NAN),
        stats.ideal_tests_per_hitpoint.unwrap_or(f64::NAN),
        match (
            stats.predicted_packet_tests_per_hitpoint,
            stats.predicted_packet_lane_tests_per_hitpoint
        ) {
            (Some(t), Some(l)) => format!("{t:.1}, {l:.1} lane tests"),
            _ => "–, W not a multiple of 16".into(),
        },
        relative,
        stats.build_ms
    );
    println!("wrote {}", out.join("layout.json").display());
    println!("wrote {}", out.join("clusters.png").display());
    Ok(())
}
