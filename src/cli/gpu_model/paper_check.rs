//! `ppmlab gpu-model --paper-check`: the model against the paper's GT 750M (Tables 3–4 of
//! docs/paper.md, figures from `experiment::report::paper`). Our `cornell` at 320×280 and
//! 1920×1080 with 100k photons per iteration stands in for the paper's scene, with the settings
//! of experiments/paper-tables.toml (W = 64, n = 64, seed 1; Table 3's layout rungs on the
//! object layout, Table 4 on k-means). The GT 750M profiles' test cycles and cache latency are
//! fitted on the 320×280 rows (8 of 16) and every 1920×1080 row is predicted, for the DDR3 and
//! the GDDR5 variant. Table 2's 38 603 ms (the same figure as Table 3's 1920×1080 naive row,
//! but at 1280×1080) is predicted at 1280×1080 too.

use super::{Args, Inputs};
use crate::experiment::report::paper::{TABLE3, TABLE4};
use crate::gather_method::DistanceMode;
use crate::settings::{BackendKind, RenderSettings};
use ppmlab_clustering::gpu_model::fit::{agreement, fit_gpu, predict, Agreement, FitPoint};
use ppmlab_clustering::gpu_model::{GatherMethod, GpuProfile, KernelVariant, Model};
use ppmlab_clustering::Registry;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Keys fitted on the GT 750M profiles.
pub const FITTED_KEYS: [&str; 3] = [
    "costs.test_cycles_builtin",
    "costs.test_cycles_manual",
    "memory.latency_scale",
];

/// The size whose rows are fitted.
pub const FIT_SIZE: &str = "320x280";

/// One row of the comparison.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// The paper's table.
    pub table: u32,
    /// The paper's variant name.
    pub variant: String,
    /// Our rung.
    pub rung: String,
    /// Distance mode.
    pub distance: String,
    /// Layout partitioner (layout rungs).
    pub partitioner: String,
    /// Image size.
    pub size: String,
    /// The paper's ms.
    pub paper_ms: f64,
    /// Whether the row was fitted.
    pub fitted: bool,
    /// Predicted ms per profile (DDR3, GDDR5).
    pub predicted_ms: Vec<f64>,
    /// Tests per real hitpoint, SIMD efficiency, fillers: what the prediction rests on.
    pub tests_per_hitpoint: f64,
    /// SIMD efficiency.
    pub simd_efficiency: f64,
    /// Staged photons × W per real hitpoint (the staged rungs; what the paper's `grid` tests).
    pub staged_per_hitpoint: f64,
}

/// The whole check.
#[derive(Serialize)]
pub struct PaperCheck {
    /// Profiles compared (fitted).
    pub profiles: Vec<GpuProfile>,
    /// Rows.
    pub rows: Vec<Row>,
    /// Per profile: agreement on the predicted rows, and on the fitted ones.
    pub predicted: Vec<Agreement>,
    /// Per profile: agreement on the fitted rows.
    pub fitted: Vec<Agreement>,
    /// Per profile and size: whether the predicted order of Table 3's ladder (six rows) is the
    /// paper's, and of Table 4's two rows.
    pub ladder_order: Vec<Vec<(String, bool, bool)>>,
    /// Table 2's naive figure predicted at 1280×1080, per profile.
    pub table2_naive_1280: Vec<f64>,
}

struct Case {
    row: Row,
    point: FitPoint,
}

fn settings(w: u32, h: u32) -> RenderSettings {
    RenderSettings {
        scene: "cornell".into(),
        width: w,
        height: h,
        photons: 100_000,
        seed: 1,
        backend: BackendKind::Cpu,
        workgroup: 64,
        grid_divisions: 64,
        ..Default::default()
    }
}

/// Counts the rows of one size (`naive_only`: Table 3's naive row alone).
fn cases(w: u32, h: u32, registry: &Registry, naive_only: bool) -> anyhow::Result<Vec<Case>> {
    let scene = crate::scene::file::load_scene("cornell")?;
    let inputs = Inputs::build(&scene, &settings(w, h));
    let model = Model::new(inputs.state())?;
    let object = inputs.layout(&scene, "object", registry)?;
    let kmeans = if naive_only {
        object.clone()
    } else {
        inputs.layout(&scene, "kmeans", registry)?
    };
    let size = format!("{w}x{h}");
    let mut rows: Vec<(u32, &str, &str, &str, &str, f64)> = Vec::new();
    for (variant, gather, distance, a, b) in TABLE3 {
        rows.push((
            3,
            variant,
            gather,
            distance,
            "object",
            if w == 320 { a } else { b },
        ));
    }
    for (variant, gather, a, b) in TABLE4 {
        rows.push((
            4,
            variant,
            gather,
            "manual",
            "kmeans",
            if w == 320 { a } else { b },
        ));
    }
    if naive_only {
        rows.truncate(1);
    }
    let mut out = Vec::new();
    for (table, variant, gather, distance, part, paper_ms) in rows {
        let rung = GatherMethod::parse(gather).expect("paper rows name rungs");
        let layout = if part == "kmeans" { &kmeans } else { &object };
        let c = model.count(rung, layout, 32)?;
        let manual =
            DistanceMode::parse(distance).map_err(anyhow::Error::msg)? == DistanceMode::Manual;
        out.push(Case {
            row: Row {
                table,
                variant: variant.to_string(),
                rung: gather.to_string(),
                distance: distance.to_string(),
                partitioner: if rung.needs_layout() {
                    part.to_string()
                } else {
                    "-".into()
                },
                size: size.clone(),
                paper_ms,
                fitted: size == FIT_SIZE,
                predicted_ms: Vec::new(),
                tests_per_hitpoint: c.tests_per_hitpoint(),
                simd_efficiency: c.simd_efficiency(),
                staged_per_hitpoint: (c.staged * c.workgroup) as f64 / c.real.max(1) as f64,
            },
            point: FitPoint {
                label: format!("{size} {gather} {distance} {part}"),
                counters: c,
                rung,
                manual,
                kernels: KernelVariant::Paper,
                measured_ms: paper_ms,
            },
        });
    }
    Ok(out)
}

/// Runs the check.
pub fn run(a: &Args, dirs: &[PathBuf], registry: &Registry) -> anyhow::Result<()> {
    let bases: Vec<GpuProfile> = ["gt750m-ddr3", "gt750m-gddr5"]
        .iter()
        .map(|n| GpuProfile::find(n, dirs).map_err(|e| anyhow::anyhow!("--paper-check: {e}")))
        .collect::<anyhow::Result<_>>()?;
    let mut all = cases(320, 280, registry, false)?;
    all.extend(cases(1920, 1080, registry, false)?);
    let t2 = cases(1280, 1080, registry, true)?;
    let fit_pts: Vec<FitPoint> = all
        .iter()
        .filter(|c| c.row.fitted)
        .map(|c| c.point.clone())
        .collect();
    let mut profiles = Vec::new();
    for b in &bases {
        let (p, _) = fit_gpu(b, &FITTED_KEYS, &fit_pts).map_err(anyhow::Error::msg)?;
        profiles.push(p);
    }
    for c in &mut all {
        c.row.predicted_ms = profiles
            .iter()
            .map(|p| predict(p, &c.point))
            .collect::<Result<_, _>>()?;
    }
    let pairs = |k: usize, fitted: bool| -> Vec<(f64, f64)> {
        all.iter()
            .filter(|c| c.row.fitted == fitted)
            .map(|c| (c.row.predicted_ms[k], c.row.paper_ms))
            .collect()
    };
    let predicted = (0..profiles.len())
        .map(|k| agreement(&pairs(k, false)))
        .collect();
    let fitted = (0..profiles.len())
        .map(|k| agreement(&pairs(k, true)))
        .collect();
    let mut ladder_order = Vec::new();
    for k in 0..profiles.len() {
        let mut v = Vec::new();
        for size in ["320x280", "1920x1080"] {
            let rows: Vec<&Row> = all
                .iter()
                .map(|c| &c.row)
                .filter(|r| r.size == size)
                .collect();
            let t3: Vec<f64> = rows
                .iter()
                .filter(|r| r.table == 3)
                .map(|r| r.predicted_ms[k])
                .collect();
            let t4: Vec<f64> = rows
                .iter()
                .filter(|r| r.table == 4)
                .map(|r| r.predicted_ms[k])
                .collect();
            // The paper's rows are in decreasing time order within each table.
            let dec = |x: &[f64]| x.windows(2).all(|w| w[0] > w[1]);
            v.push((size.to_string(), dec(&t3), dec(&t4)));
        }
        ladder_order.push(v);
    }
    let table2_naive_1280 = profiles
        .iter()
        .map(|p| predict(p, &t2[0].point))
        .collect::<Result<_, _>>()?;
    let check = PaperCheck {
        profiles,
        rows: all.into_iter().map(|c| c.row).collect(),
        predicted,
        fitted,
        ladder_order,
        table2_naive_1280,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&check)?);
    } else {
        print!("{}", text(&check));
    }
    Ok(())
}

fn text(c: &PaperCheck) -> String {
    let mut o = String::new();
    let names: Vec<&str> = c.profiles.iter().map(|p| p.name.as_str()).collect();
    let _ = writeln!(
        o,
        "The model against the paper's GT 750M (Tables 3-4). Fitted on the {FIT_SIZE} rows (8 of 16): {}.",
        FITTED_KEYS.join(", ")
    );
    for p in &c.profiles {
        let _ = writeln!(
            o,
            "  {}: test_cycles_builtin = {:.2}, test_cycles_manual = {:.2}, cache_latency_cycles = {:.1}, dram_latency_cycles = {:.1}",
            p.name,
            p.costs.test_cycles_builtin,
            p.costs.test_cycles_manual,
            p.memory().cache_latency_cycles,
            p.memory().dram_latency_cycles
        );
    }
    let _ = writeln!(o);
    let _ = write!(
        o,
        "| table | variant | distance | layout | size | tests/hp | staged×W/hp | SIMD eff | paper ms | fitted |"
    );
    for n in &names {
        let _ = write!(o, " {n} ms | ratio |");
    }
    let _ = writeln!(o);
    let _ = writeln!(o, "|{}", "---|".repeat(10 + 2 * names.len()));
    for r in &c.rows {
        let _ = write!(
            o,
            "| {} | {} | {} | {} | {} | {:.0} | {:.0} | {:.3} | {} | {} |",
            r.table,
            r.variant,
            r.distance,
            r.partitioner,
            r.size,
            r.tests_per_hitpoint,
            r.staged_per_hitpoint,
            r.simd_efficiency,
            r.paper_ms,
            if r.fitted { "yes" } else { "no" }
        );
        for p in &r.predicted_ms {
            let _ = write!(o, " {:.1} | {:.2}× |", p, p / r.paper_ms);
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(o);
    for (k, n) in names.iter().enumerate() {
        let (p, f) = (&c.predicted[k], &c.fitted[k]);
        let _ = writeln!(
            o,
            "{n}: predicted rows (n = {}): median |error| {:.0} %, worst factor {:.2}×, Spearman {:.3}; fitted rows: median |error| {:.0} %, worst {:.2}×",
            p.n,
            100.0 * p.median_relative_error,
            p.worst_factor,
            p.spearman,
            100.0 * f.median_relative_error,
            f.worst_factor
        );
        for (size, t3, t4) in &c.ladder_order[k] {
            let _ = writeln!(
                o,
                "  {size}: Table 3 ladder order {}, Table 4 order {}",
                if *t3 { "right" } else { "wrong" },
                if *t4 { "right" } else { "wrong" }
            );
        }
        let _ = writeln!(
            o,
            "  Table 2's 38603 ms (naive) predicted at 1280x1080: {:.0} ms ({:.2}×)",
            c.table2_naive_1280[k],
            c.table2_naive_1280[k] / 38603.0
        );
    }
    o
}
