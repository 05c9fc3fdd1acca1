//! Pricing a launch on a GPU: the analytical model of Hong & Kim, "An analytical model for a
//! GPU architecture with memory-level and thread-level parallelism awareness", ISCA 2009
//! (HK below), fed with the exact counts of [`super::count`]. docs/gpu-model.md derives it.
//!
//! HK's quantities, per SM (unit) and per warp (averages over the launch's warps):
//!
//! ```text
//! Mem_L_c          = L_c + (n_c − 1)·d_c             latency of one load of class c: L_c the
//!                                                    DRAM or cache latency, n_c its transactions,
//!                                                    d_c the departure delay per transaction
//!                                                    (HK: Mem_L_Uncoal, Mem_L_Coal)
//! Mem_L            = Σ_c I_c·Mem_L_c / Σ_c I_c       (HK: weighted by coalesced/uncoalesced)
//! Departure_delay  = Σ_c I_c·n_c·d_c / P             per memory period (all loads of a period)
//! Mem_cycles       = (P / warps)·Mem_L               P: dependent memory periods (costs.rs)
//! Comp_cycles      = Issue_cycles·(insts / warps),   Issue_cycles = max(S / lanes,
//!                                                    alu_latency / (N·ILP)), ILP = 2
//! MWP_Without_BW   = min(Mem_L / Departure_delay, N)
//! BW_per_warp      = Freq·Load_bytes_per_warp / Mem_L,  Load_bytes: DRAM-served bytes / P
//! MWP_peak_BW      = Mem_Bandwidth / (BW_per_warp·#SM)
//! MWP              = min(MWP_Without_BW, MWP_peak_BW, N)
//! CWP              = min((Mem_cycles + Comp_cycles) / Comp_cycles, N)
//! #Rep             = #Blocks / (#Active_blocks_per_SM·#SM)
//! Exec_cycles_app  = (Mem_cycles + Comp_cycles + Comp_cycles/#Mem_insts·(MWP − 1))·#Rep
//!                                                    if MWP = CWP = N (not enough warps)
//!                  = (Mem_cycles·N/MWP + Comp_cycles/#Mem_insts·(MWP − 1))·#Rep
//!                                                    if CWP ≥ MWP (memory bound)
//!                  = (Mem_L + Comp_cycles·N)·#Rep    if CWP < MWP (compute bound)
//! Synch_cost       = Departure_delay·(MWP − 1)·#synch_insts·#Active_blocks_per_SM·#Rep,
//!                    #synch_insts: barriers with a load pending (one per staged tile)
//! time             = (Exec_cycles_app + Synch_cost) / Freq
//! ```
//!
//! Departures from HK, each because HK's 2009 GPUs (no caches, no broadcast) did not need it:
//! (1) a warp-uniform load is one transaction served by the cache (a broadcast), and photon
//! loads hit the cache when the photon arrays fit in it (or every workgroup streams the same
//! photons: naive, local); only DRAM-served bytes count against the bandwidth. (2) Loads of one
//! loop step issued back to back (naive's position and power) share one latency: HK's
//! #Mem_insts becomes the count of dependent memory periods. (3) Issue_cycles includes the
//! arithmetic pipeline latency when too few warps are resident to hide it.
//! So a broadcast-bound rung (naive) comes out latency-bound — Mem_cycles·N/MWP with MWP = N
//! — and not bandwidth-bound, which is why staging through local memory pays.

use super::costs::{memory_periods, warp_instructions, KernelVariant};
use super::counters::{Counters, Loads};
use super::occupancy::{occupancy, Occupancy};
use super::profile::GpuProfile;
use crate::gather_method::GatherMethod;
use serde::Serialize;

/// Independent instructions a warp can keep in flight (the distance test's three axes, the
/// lit side's two halves): an assumption of the model, not a profile value.
pub const ILP: f64 = 2.0;

/// HK's regime of a launch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Regime {
    /// MWP = CWP = N: too few warps to hide either latency.
    NotEnoughWarps,
    /// CWP ≥ MWP: memory requests bound the time.
    MemoryBound,
    /// MWP > CWP: the issue of instructions bounds the time.
    ComputeBound,
}

/// A predicted gather time and the model's intermediate quantities.
#[derive(Clone, Debug, Serialize)]
pub struct Prediction {
    /// Profile name.
    pub profile: String,
    /// GatherMethod.
    pub rung: String,
    /// Predicted milliseconds.
    pub ms: f64,
    /// Total core cycles (Exec_cycles_app + Synch_cost).
    pub cycles: f64,
    /// HK's regime.
    pub regime: Regime,
    /// Occupancy.
    pub occupancy: Occupancy,
    /// N: resident warps per unit.
    pub n: f64,
    /// MWP.
    pub mwp: f64,
    /// MWP_Without_BW.
    pub mwp_without_bw: f64,
    /// MWP_peak_BW (infinite when no load reaches DRAM).
    pub mwp_peak_bw: f64,
    /// CWP.
    pub cwp: f64,
    /// #Rep.
    pub reps: f64,
    /// Comp_cycles per warp.
    pub comp_cycles: f64,
    /// Mem_cycles per warp.
    pub mem_cycles: f64,
    /// Mem_L (cycles).
    pub mem_l: f64,
    /// Departure delay per memory period (cycles).
    pub departure_delay: f64,
    /// Synch_cost (cycles).
    pub synch_cycles: f64,
    /// Issue-bound time alone (every instruction at the unit's peak rate), ms.
    pub issue_bound_ms: f64,
    /// DRAM-bandwidth-bound time alone, ms.
    pub bandwidth_bound_ms: f64,
    /// DRAM bytes moved.
    pub dram_bytes: f64,
}

/// Why a launch cannot be priced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PriceError {
    /// One workgroup does not fit a unit.
    #[error("profile {profile}: a workgroup of {w} work-items of rung {rung} does not fit one unit (registers, local memory or work-item limits)")]
    DoesNotFit {
        /// Profile.
        profile: String,
        /// GatherMethod.
        rung: String,
        /// W.
        w: u64,
    },
    /// The profile is not a GPU profile.
    #[error("profile {0} is not a `gpu` profile")]
    NotGpu(String),
    /// Counted with another SIMD width than the profile's.
    #[error("the counters were taken with warps of {counted} lanes, profile {profile} has {profile_simd}; count again with its SIMD width")]
    SimdMismatch {
        /// Counted S.
        counted: u64,
        /// Profile.
        profile: String,
        /// Profile's S.
        profile_simd: u64,
    },
}

/// One class of loads: its loads, whether the cache serves it, and whether its transactions
/// are 128-byte lines (contiguous) or 32-byte sectors (scattered).
struct Class {
    loads: Loads,
    cached: bool,
    lines: bool,
}

/// Prices `c` (counted for `rung` with the profile's SIMD width, our kernels) on `p`;
/// `manual` selects the hand-written squared distance.
pub fn price(
    c: &Counters,
    rung: GatherMethod,
    manual: bool,
    p: &GpuProfile,
) -> Result<Prediction, PriceError> {
    price_kernels(c, rung, manual, KernelVariant::Ours, p)
}

/// [`price`] for the kernels of `variant` (the paper's, for the paper check).
pub fn price_kernels(
    c: &Counters,
    rung: GatherMethod,
    manual: bool,
    variant: KernelVariant,
    p: &GpuProfile,
) -> Result<Prediction, PriceError> {
    if p.kind != super::profile::ProfileKind::Gpu {
        return Err(PriceError::NotGpu(p.name.clone()));
    }
    if c.simd != p.compute.simd_width as u64 {
        return Err(PriceError::SimdMismatch {
            counted: c.simd,
            profile: p.name.clone(),
            profile_simd: p.compute.simd_width as u64,
        });
    }
    let m = p.memory();
    let units = p.compute.units as f64;
    let freq = p.compute.clock_mhz * 1e6;
    let occ = occupancy(p, rung, c.workgroup, c.workgroups).ok_or(PriceError::DoesNotFit {
        profile: p.name.clone(),
        rung: rung.name().to_string(),
        w: c.workgroup,
    })?;
    let n = occ.active_warps;
    let warps = (c.warps as f64).max(1.0);
    // Loads and where they are served from (departure 1).
    let photon_bytes = 2.0 * 16.0 * c.photons as f64;
    let photons_cached = photon_bytes <= m.cache_bytes as f64;
    let streamed = matches!(rung, GatherMethod::Naive | GatherMethod::Local);
    let mc = &c.memory;
    let classes = [
        Class {
            loads: mc.hitpoint,
            cached: false,
            lines: true,
        },
        Class {
            loads: mc.photon_uniform,
            cached: true,
            lines: true,
        },
        Class {
            loads: mc.photon_scattered,
            cached: photons_cached,
            lines: false,
        },
        Class {
            loads: mc.staging,
            cached: photons_cached || streamed,
            lines: true,
        },
        Class {
            loads: mc.table,
            cached: true,
            lines: false,
        },
        Class {
            loads: mc.power_on_hit,
            cached: photons_cached,
            lines: false,
        },
    ];
    let (mut insts, mut lat_sum, mut dep_sum, mut dram_bytes) = (0.0, 0.0, 0.0, 0.0);
    for k in &classes {
        let i = k.loads.insts as f64;
        if i == 0.0 {
            continue;
        }
        let (trans, d) = if k.lines {
            (k.loads.seg128 as f64, m.departure_delay_coalesced)
        } else {
            (k.loads.seg32 as f64, m.departure_delay_uncoalesced)
        };
        let per = (trans / i).max(1.0);
        let lat = if k.cached {
            m.cache_latency_cycles
        } else {
            m.dram_latency_cycles
        };
        insts += i;
        lat_sum += i * (lat + (per - 1.0) * d);
        dep_sum += i * per * d;
        if !k.cached {
            dram_bytes += 32.0 * k.loads.seg32 as f64;
        }
    }
    let periods = memory_periods(c, rung).max(1.0);
    let mem_l = if insts > 0.0 {
        lat_sum / insts
    } else {
        m.cache_latency_cycles
    };
    let departure = (dep_sum / periods).max(f64::MIN_POSITIVE);
    let mem_insts = periods / warps;
    let mem_cycles = mem_insts * mem_l;
    let issue = (p.compute.simd_width as f64 / p.compute.lanes_per_unit as f64)
        .max(p.compute.alu_latency_cycles / (n * ILP));
    let total_insts = warp_instructions(c, rung, p.test_cycles(manual), variant);
    let comp_cycles = issue * total_insts / warps;
    let mwp_without_bw = (mem_l / departure).min(n);
    let load_bytes = dram_bytes / periods;
    let mwp_peak_bw = if load_bytes > 0.0 {
        let bw_per_warp = freq * load_bytes / mem_l;
        m.bandwidth_gbs * 1e9 / (bw_per_warp * units)
    } else {
        f64::INFINITY
    };
    let mwp = mwp_without_bw.min(mwp_peak_bw).min(n).max(1.0);
    let cwp = ((mem_cycles + comp_cycles) / comp_cycles.max(f64::MIN_POSITIVE)).min(n);
    let reps = c.workgroups as f64 / (occ.blocks_per_unit as f64 * units);
    let eps = 1e-9;
    let (regime, per_rep) = if mwp >= n - eps && cwp >= n - eps {
        (
            Regime::NotEnoughWarps,
            mem_cycles + comp_cycles + comp_cycles / mem_insts * (mwp - 1.0),
        )
    } else if cwp >= mwp {
        (
            Regime::MemoryBound,
            mem_cycles * n / mwp + comp_cycles / mem_insts * (mwp - 1.0),
        )
    } else {
        (Regime::ComputeBound, mem_l + comp_cycles * n)
    };
    // Barriers with a load pending (the one after each tile's staging); the others wait for
    // no memory request and cost their issue only (departure 5).
    let synch_per_block = c.tiles as f64 / (c.workgroups as f64).max(1.0);
    let synch = departure * (mwp - 1.0) * synch_per_block * occ.blocks_per_unit as f64 * reps;
    let cycles = per_rep * reps + synch;
    let peak_issue = p.compute.simd_width as f64 / p.compute.lanes_per_unit as f64;
    Ok(Prediction {
        profile: p.name.clone(),
        rung: rung.name().to_string(),
        ms: cycles / freq * 1e3,
        cycles,
        regime,
        occupancy: occ,
        n,
        mwp,
        mwp_without_bw,
        mwp_peak_bw,
        cwp,
        reps,
        comp_cycles,
        mem_cycles,
        mem_l,
        departure_delay: departure,
        synch_cycles: synch,
        issue_bound_ms: peak_issue * total_insts / units / freq * 1e3,
        bandwidth_bound_ms: dram_bytes / (m.bandwidth_gbs * 1e9) * 1e3,
        dram_bytes,
    })
}
