//! Fitting a profile's free constants to measured gather times, and the statistics that say how
//! well the model predicts the points it was not fitted on.
//!
//! * GPU profiles: the named keys (e.g. the test cycles) minimise Σ (ln predicted − ln
//!   measured)² over the fitted points, by Nelder–Mead in log space (Nelder & Mead, Computer
//!   Journal 1965) — relative errors, so a 2 s row and a 100 ms row weigh the same.
//! * `cpu-simd` profiles (PoCL): the model is linear in its coefficients, so they come from
//!   non-negative least squares on the relative error (Lawson & Hanson, "Solving Least Squares
//!   Problems", 1974, ch. 23), Σ ((predicted − measured) / measured)².

use super::costs::KernelVariant;
use super::counters::Counters;
use super::cpu_price::{cpu_price, CpuFeatures};
use super::price::{price_kernels, PriceError};
use super::profile::{CpuCoefficients, GpuProfile, ProfileKind};
use crate::gather_method::GatherMethod;

pub use super::agreement::{agreement, ranks, Agreement};

/// One measured launch: what was counted and how long the device took.
#[derive(Clone, Debug)]
pub struct FitPoint {
    /// A label for tables (e.g. "320x280 naive builtin").
    pub label: String,
    /// The counters (taken with the profile's SIMD width).
    pub counters: Counters,
    /// GatherMethod.
    pub rung: GatherMethod,
    /// Hand-written squared distance.
    pub manual: bool,
    /// Whose kernels ran (the paper's rows: [`KernelVariant::Paper`]).
    pub kernels: KernelVariant,
    /// Measured milliseconds.
    pub measured_ms: f64,
}

/// Predicted milliseconds of a point on a profile of either kind.
pub fn predict(p: &GpuProfile, pt: &FitPoint) -> Result<f64, PriceError> {
    match p.kind {
        ProfileKind::Gpu => Ok(price_kernels(&pt.counters, pt.rung, pt.manual, pt.kernels, p)?.ms),
        ProfileKind::CpuSimd => Ok(cpu_price(&pt.counters, pt.rung, pt.manual, p)),
    }
}

/// Sets a fittable key ("costs.*", "memory.*" latencies and delays) to `v`;
/// "memory.latency_scale" multiplies both latencies by `v` (its current value is always 1).
pub fn set_key(p: &mut GpuProfile, key: &str, v: f64) -> Result<(), String> {
    let unknown = || format!("key `{key}` cannot be fitted");
    match key {
        "costs.test_cycles_builtin" => p.costs.test_cycles_builtin = v,
        "costs.test_cycles_manual" => p.costs.test_cycles_manual = v,
        "compute.alu_latency_cycles" => p.compute.alu_latency_cycles = v,
        "memory.latency_scale" => {
            // Both latencies × v (keeps the cache faster than DRAM).
            let m = p.memory.as_mut().ok_or_else(unknown)?;
            m.dram_latency_cycles *= v;
            m.cache_latency_cycles *= v;
        }
        _ if key.starts_with("memory.") => {
            let m = p.memory.as_mut().ok_or_else(unknown)?;
            match key {
                "memory.dram_latency_cycles" => m.dram_latency_cycles = v,
                "memory.cache_latency_cycles" => m.cache_latency_cycles = v,
                "memory.departure_delay_coalesced" => m.departure_delay_coalesced = v,
                "memory.departure_delay_uncoalesced" => m.departure_delay_uncoalesced = v,
                _ => return Err(unknown()),
            }
        }
        _ => return Err(unknown()),
    }
    Ok(())
}

/// The current value of a fittable key.
pub fn get_key(p: &GpuProfile, key: &str) -> Result<f64, String> {
    let m = p.memory.as_ref();
    let mem = |f: fn(&super::profile::Memory) -> f64| {
        m.map(f)
            .ok_or_else(|| format!("key `{key}`: the profile has no [memory]"))
    };
    match key {
        "costs.test_cycles_builtin" => Ok(p.costs.test_cycles_builtin),
        "costs.test_cycles_manual" => Ok(p.costs.test_cycles_manual),
        "compute.alu_latency_cycles" => Ok(p.compute.alu_latency_cycles),
        "memory.latency_scale" => mem(|_| 1.0),
        "memory.dram_latency_cycles" => mem(|m| m.dram_latency_cycles),
        "memory.cache_latency_cycles" => mem(|m| m.cache_latency_cycles),
        "memory.departure_delay_coalesced" => mem(|m| m.departure_delay_coalesced),
        "memory.departure_delay_uncoalesced" => mem(|m| m.departure_delay_uncoalesced),
        _ => Err(format!("key `{key}` cannot be fitted")),
    }
}

/// Fits `keys` of a GPU profile to `points` (Σ of squared log errors); returns the fitted
/// profile and the residual.
pub fn fit_gpu(
    p: &GpuProfile,
    keys: &[&str],
    points: &[FitPoint],
) -> Result<(GpuProfile, f64), String> {
    let start: Vec<f64> = keys
        .iter()
        // Log space: a value at its bound 0 starts just above it.
        .map(|k| get_key(p, k).map(|v| v.max(1e-3).ln()))
        .collect::<Result<_, _>>()?;
    let cost = |x: &[f64]| -> f64 {
        let mut q = p.clone();
        for (k, v) in keys.iter().zip(x) {
            if set_key(&mut q, k, v.exp()).is_err() {
                return f64::INFINITY;
            }
        }
        points
            .iter()
            .map(|pt| match predict(&q, pt) {
                Ok(ms) if ms > 0.0 => (ms.ln() - pt.measured_ms.ln()).powi(2),
                _ => f64::INFINITY,
            })
            .sum()
    };
    // A restart from the best vertex with a small simplex polishes a collapsed simplex.
    let (first, _) = nelder_mead(&cost, &start, 0.5, 4000);
    let (best, residual) = nelder_mead(&cost, &first, 0.05, 4000);
    let mut q = p.clone();
    for (k, v) in keys.iter().zip(&best) {
        set_key(&mut q, k, v.exp())?;
    }
    Ok((q, residual))
}

/// Minimises `f` from `x0` (initial simplex: steps of `step` along each axis).
pub fn nelder_mead(
    f: &dyn Fn(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    iters: usize,
) -> (Vec<f64>, f64) {
    let n = x0.len();
    let mut s: Vec<(Vec<f64>, f64)> = (0..=n)
        .map(|i| {
            let mut x = x0.to_vec();
            if i > 0 {
                x[i - 1] += step;
            }
            let v = f(&x);
            (x, v)
        })
        .collect();
    for _ in 0..iters {
        s.sort_by(|a, b| a.1.total_cmp(&b.1));
        if (s[n].1 - s[0].1).abs() <= 1e-12 * (1.0 + s[0].1.abs()) {
            break;
        }
        let centroid: Vec<f64> = (0..n)
            .map(|j| s[..n].iter().map(|p| p.0[j]).sum::<f64>() / n as f64)
            .collect();
        let along = |t: f64| -> Vec<f64> {
            (0..n)
                .map(|j| centroid[j] + t * (s[n].0[j] - centroid[j]))
                .collect()
        };
        let xr = along(-1.0);
        let fr = f(&xr);
        if fr < s[0].1 {
            let xe = along(-2.0);
            let fe = f(&xe);
            s[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < s[n - 1].1 {
            s[n] = (xr, fr);
        } else {
            let xc = along(0.5);
            let fc = f(&xc);
            if fc < s[n].1 {
                s[n] = (xc, fc);
            } else {
                let best = s[0].0.clone();
                for p in s.iter_mut().skip(1) {
                    p.0 = (0..n).map(|j| best[j] + 0.5 * (p.0[j] - best[j])).collect();
                    p.1 = f(&p.0);
                }
            }
        }
    }
    s.sort_by(|a, b| a.1.total_cmp(&b.1));
    (s[0].0.clone(), s[0].1)
}

/// Fits the `[cpu]` coefficients of a `cpu-simd` profile to `points` (non-negative least squares
/// on the relative error); the test cycles of the profile stay as they are.
pub fn fit_cpu(p: &GpuProfile, points: &[FitPoint]) -> GpuProfile {
    let scale = 1e3 / (p.compute.units as f64 * p.compute.clock_mhz * 1e6);
    // Row i: features · k · scale / measured ≈ 1 − (test part) / measured.
    let mut a: Vec<[f64; 5]> = Vec::new();
    let mut b: Vec<f64> = Vec::new();
    for pt in points {
        let f = CpuFeatures::of(&pt.counters, pt.rung);
        let t = p.test_cycles(pt.manual) * (f.vector_steps + f.scalar_trips) * scale;
        let row = f.to_array().map(|x| x * scale / pt.measured_ms);
        a.push(row);
        b.push(1.0 - t / pt.measured_ms);
    }
    let k = nnls(&a, &b);
    let mut q = p.clone();
    q.cpu = Some(CpuCoefficients {
        vector_step: k[0],
        scalar_trip: k[1],
        outer_step: k[2],
        barrier_item: k[3],
        slot: k[4],
    });
    q
}

/// Non-negative least squares min ‖A x − b‖, x ≥ 0 (Lawson–Hanson active set), for 5 unknowns.
pub fn nnls(a: &[[f64; 5]], b: &[f64]) -> [f64; 5] {
    const N: usize = 5;
    let mut x = [0.0f64; N];
    let mut passive = [false; N];
    let grad = |x: &[f64; N]| -> [f64; N] {
        let mut w = [0.0; N];
        for (row, &bi) in a.iter().zip(b) {
            let r = bi - (0..N).map(|j| row[j] * x[j]).sum::<f64>();
            for j in 0..N {
                w[j] += row[j] * r;
            }
        }
        w
    };
    for _ in 0..3 * N {
        let w = grad(&x);
        let Some(j) = (0..N)
            .filter(|&j| !passive[j] && w[j] > 1e-12)
            .max_by(|&p, &q| w[p].total_cmp(&w[q]))
        else {
            break;
        };
        passive[j] = true;
        loop {
            let z = solve_passive(a, b, &passive);
            if (0..N).all(|j| !passive[j] || z[j] > 0.0) {
                x = z;
                break;
            }
            // Step back toward x until a passive variable hits zero.
            let mut alpha = 1.0f64;
            for j in 0..N {
                if passive[j] && z[j] <= 0.0 {
                    alpha = alpha.min(x[j] / (x[j] - z[j]));
                }
            }
            for j in 0..N {
                x[j] += alpha * (z[j] - x[j]);
                if passive[j] && x[j] <= 1e-15 {
                    passive[j] = false;
                    x[j] = 0.0;
                }
            }
        }
    }
    x
}

/// Unconstrained least squares on the passive columns (normal equations, Gaussian elimination
/// with partial pivoting); other entries 0.
fn solve_passive(a: &[[f64; 5]], b: &[f64], passive: &[bool; 5]) -> [f64; 5] {
    let idx: Vec<usize> = (0..5).filter(|&j| passive[j]).collect();
    let m = idx.len();
    let mut g = vec![vec![0.0f64; m + 1]; m];
    for (row, &bi) in a.iter().zip(b) {
        for (p, &i) in idx.iter().enumerate() {
            for (q, &j) in idx.iter().enumerate() {
                g[p][q] += row[i] * row[j];
            }
            g[p][m] += row[i] * bi;
        }
    }
    for c in 0..m {
        let piv = (c..m)
            .max_by(|&p, &q| g[p][c].abs().total_cmp(&g[q][c].abs()))
            .unwrap();
        g.swap(c, piv);
        if g[c][c].abs() < 1e-300 {
            continue;
        }
        let pivot = g[c].clone();
        for (r, row) in g.iter_mut().enumerate() {
            if r != c {
                let f = row[c] / pivot[c];
                for (x, p) in row.iter_mut().zip(&pivot).skip(c) {
                    *x -= f * p;
                }
            }
        }
    }
    let mut out = [0.0; 5];
    for (p, &j) in idx.iter().enumerate() {
        out[j] = if g[p][p].abs() < 1e-300 {
            0.0
        } else {
            g[p][m] / g[p][p]
        };
    }
    out
}

/// A fit on some points and its predictions for all of them.
#[derive(Clone, Debug)]
pub struct Validation {
    /// The fitted profile.
    pub profile: GpuProfile,
    /// Predicted ms per point (same order as the points).
    pub predicted_ms: Vec<f64>,
    /// Agreement on the points not fitted.
    pub held_out: Agreement,
    /// Agreement on the fitted points.
    pub fitted: Agreement,
}

/// Fits `base` on the points whose `fit` flag is set — the `[cpu]` coefficients of a `cpu-simd`
/// profile, or `gpu_keys` of a GPU profile — and predicts every point. This is the PoCL
/// validation's entry point: (counters, measured ms) pairs in, predicted against measured out.
pub fn fit_and_predict(
    base: &GpuProfile,
    gpu_keys: &[&str],
    points: &[FitPoint],
    fit: &[bool],
) -> Result<Validation, String> {
    if points.len() != fit.len() {
        return Err(format!(
            "{} points but {} fit flags",
            points.len(),
            fit.len()
        ));
    }
    let train: Vec<FitPoint> = points
        .iter()
        .zip(fit)
        .filter(|(_, &f)| f)
        .map(|(p, _)| p.clone())
        .collect();
    if train.is_empty() {
        return Err("no point to fit on".into());
    }
    let profile = match base.kind {
        ProfileKind::CpuSimd => fit_cpu(base, &train),
        ProfileKind::Gpu => fit_gpu(base, gpu_keys, &train)?.0,
    };
    let predicted_ms: Vec<f64> = points
        .iter()
        .map(|p| predict(&profile, p).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let pairs = |want: bool| -> Vec<(f64, f64)> {
        points
            .iter()
            .zip(&predicted_ms)
            .zip(fit)
            .filter(|(_, &f)| f == want)
            .map(|((p, &m), _)| (m, p.measured_ms))
            .collect()
    };
    let (held_out, fitted) = (agreement(&pairs(false)), agreement(&pairs(true)));
    Ok(Validation {
        profile,
        predicted_ms,
        held_out,
        fitted,
    })
}
