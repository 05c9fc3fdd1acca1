//! What `ppmlab gpu-model` prints: the state, every rung's counters, and the predicted time per
//! profile (tables, or JSON with `--json`).

use super::{Counted, Inputs};
use ppmlab_clustering::gpu_model::{
    cpu_price, price, Counters, GatherMethod, GpuProfile, Prediction, ProfileKind,
};
use ppmlab_clustering::WorkgroupLayout;
use serde::Serialize;
use std::fmt::Write as _;

/// One profile's price of one rung.
#[derive(Serialize)]
pub struct Priced {
    /// Profile name.
    pub profile: String,
    /// Predicted ms.
    pub ms: f64,
    /// The GPU model's details (None for cpu-simd profiles).
    pub detail: Option<Prediction>,
}

/// One rung counted with one SIMD width.
#[derive(Serialize)]
pub struct RungReport {
    /// GatherMethod.
    pub rung: String,
    /// The counters.
    pub counters: Counters,
    /// Seconds the counting took.
    pub count_seconds: f64,
    /// Prices for the profiles with this SIMD width.
    pub prices: Vec<Priced>,
}

/// The whole output.
#[derive(Serialize)]
pub struct Report {
    /// Scene.
    pub scene: String,
    /// Width × height.
    pub size: String,
    /// Real hitpoints.
    pub hitpoints: usize,
    /// Photons of the iteration.
    pub photons: usize,
    /// R0.
    pub radius: f32,
    /// Partitioner of the layout rungs.
    pub partitioner: String,
    /// W.
    pub workgroup: usize,
    /// Grid division factor.
    pub grid_divisions: u32,
    /// Distance mode priced.
    pub distance: String,
    /// Layout fillers / slots.
    pub filler_ratio: f64,
    /// Seconds to build the state and the model's tables and ideal.
    pub prepare_seconds: f64,
    /// Per rung and SIMD width.
    pub rungs: Vec<RungReport>,
}

impl Report {
    /// Prices every counted rung for the profiles with its SIMD width.
    pub fn new(
        inputs: &Inputs,
        layout: &WorkgroupLayout,
        prepare_seconds: f64,
        counted: &[(GatherMethod, usize, Counted)],
        profiles: &[GpuProfile],
        manual: bool,
    ) -> anyhow::Result<Self> {
        let s = &inputs.settings;
        let mut rungs = Vec::new();
        for (rung, w, c) in counted {
            let mut prices = Vec::new();
            for p in profiles
                .iter()
                .filter(|p| p.compute.simd_width as usize == *w)
            {
                let priced = match p.kind {
                    ProfileKind::Gpu => {
                        let d = price(&c.counters, *rung, manual, p)?;
                        Priced {
                            profile: p.name.clone(),
                            ms: d.ms,
                            detail: Some(d),
                        }
                    }
                    ProfileKind::CpuSimd => Priced {
                        profile: p.name.clone(),
                        ms: cpu_price(&c.counters, *rung, manual, p),
                        detail: None,
                    },
                };
                prices.push(priced);
            }
            rungs.push(RungReport {
                rung: rung.name().to_string(),
                counters: c.counters.clone(),
                count_seconds: c.seconds,
                prices,
            });
        }
        Ok(Report {
            scene: s.scene.clone(),
            size: format!("{}x{}", s.width, s.height),
            hitpoints: inputs.sites.len(),
            photons: inputs.photons.len(),
            radius: inputs.r0,
            partitioner: s.partitioner.clone(),
            workgroup: s.workgroup,
            grid_divisions: s.grid_divisions,
            distance: s.distance.name().to_string(),
            filler_ratio: layout.fillers() as f64 / layout.slots.len().max(1) as f64,
            prepare_seconds,
            rungs,
        })
    }

    /// The tables.
    pub fn text(&self) -> String {
        let mut o = String::new();
        let _ = writeln!(
            o,
            "{} {}: {} hitpoints, {} photons, R0 = {:.5}, layout {} W = {} ({:.2} % fillers), n = {}, {} distance; state built in {:.2} s",
            self.scene,
            self.size,
            self.hitpoints,
            self.photons,
            self.radius,
            self.partitioner,
            self.workgroup,
            100.0 * self.filler_ratio,
            self.grid_divisions,
            self.distance,
            self.prepare_seconds
        );
        for r in &self.rungs {
            let c = &r.counters;
            let hp = c.real.max(1) as f64;
            let _ = writeln!(
                o,
                "\n{} (S = {}, counted in {:.3} s): tests/hp {:.1}, ideal (lit-side in-radius)/hp {:.2}, SIMD efficiency {:.3}, inner steps/warp {:.0} (packed bound {:.0})",
                r.rung,
                c.simd,
                r.count_seconds,
                c.tests as f64 / hp,
                c.hits as f64 / hp,
                c.simd_efficiency(),
                c.inner_steps as f64 / c.warps.max(1) as f64,
                c.packed_steps as f64 / c.warps.max(1) as f64,
            );
            if c.staged > 0 {
                let g = c.workgroups.max(1) as f64;
                let _ = writeln!(
                    o,
                    "  staged photons/workgroup {:.0} (staged × W / hp {:.1}), tiles/workgroup {:.1}, barriers/workgroup {:.1}",
                    c.staged as f64 / g,
                    (c.staged * c.workgroup) as f64 / hp,
                    c.tiles as f64 / g,
                    c.barriers as f64 / g
                );
            }
            let _ = writeln!(o, "  loads (warp instructions, 32-B / 128-B segments):");
            let m = &c.memory;
            for (name, l) in [
                ("hitpoint", m.hitpoint),
                ("photon broadcast", m.photon_uniform),
                ("photon scattered", m.photon_scattered),
                ("staging", m.staging),
                ("range tables", m.table),
                ("power on hit (bound)", m.power_on_hit),
            ] {
                if l.insts > 0 {
                    let _ = writeln!(
                        o,
                        "    {name:<22} {:>14} {:>14} {:>14}",
                        l.insts, l.seg32, l.seg128
                    );
                }
            }
            if !r.prices.is_empty() {
                let _ = writeln!(
                    o,
                    "  {:<14} {:>11} {:>15} {:>5} {:>6} {:>6} {:>11} {:>11}",
                    "profile", "ms", "regime", "N", "MWP", "CWP", "issue ms", "DRAM ms"
                );
            }
            for p in &r.prices {
                match &p.detail {
                    Some(d) => {
                        let _ = writeln!(
                            o,
                            "  {:<14} {:>11.2} {:>15} {:>5.0} {:>6.1} {:>6.1} {:>11.2} {:>11.2}",
                            p.profile,
                            p.ms,
                            format!("{:?}", d.regime),
                            d.n,
                            d.mwp,
                            d.cwp,
                            d.issue_bound_ms,
                            d.bandwidth_bound_ms
                        );
                    }
                    None => {
                        let _ =
                            writeln!(o, "  {:<14} {:>11.2} {:>15}", p.profile, p.ms, "cpu-simd");
                    }
                }
            }
        }
        o
    }
}
