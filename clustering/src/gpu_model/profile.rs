// Kept whole (≈ 410 lines): 120 of them document the TOML schema that the checks below enforce,
// key by key.

//! GPU profiles: the hardware numbers the pricing needs, one TOML file per device. The shipped
//! ones live in `profiles/` at the repository root (each cites its sources); users add theirs
//! there or load any file by path. A profile is checked when loaded: a missing or unknown key,
//! a zero count or a non-positive rate is refused with the file and the key named.
//!
//! ```toml
//! name = "gt750m-ddr3"
//! description = "NVIDIA GeForce GT 750M (GK107), DDR3"
//! kind = "gpu"              # "gpu": Hong–Kim pricing; "cpu-simd": PoCL on a CPU
//! source = "spec sheet …; microbenchmark paper …"
//! fitted = ["costs.test_cycles_builtin"]   # keys whose values were fitted, not looked up
//! assumed = ["memory.dram_latency_cycles"] # keys taken as orders of magnitude
//!
//! [compute]                 # SMs / CUs, FP32 lanes each, warp width, clock
//! units = 2
//! lanes_per_unit = 192
//! simd_width = 32
//! clock_mhz = 967.0
//! alu_latency_cycles = 9.0
//!
//! [memory]                  # DRAM bandwidth and latencies (cycles of the core clock)
//! bandwidth_gbs = 32.0
//! dram_latency_cycles = 300.0
//! cache_latency_cycles = 200.0   # a last-level (L2) cache hit
//! cache_bytes = 262144
//! departure_delay_coalesced = 4.0    # cycles between two 128-byte transactions of a warp
//! departure_delay_uncoalesced = 10.0 # cycles between two 32-byte scattered transactions
//!
//! [limits]                  # per SM / CU
//! local_memory_bytes = 49152
//! registers = 65536
//! registers_per_thread = 32
//! max_warps = 64
//! max_blocks = 16
//! max_threads = 2048
//!
//! [costs]                   # lane-cycles of the distance test beyond the counted overhead
//! test_cycles_builtin = 20.0
//! test_cycles_manual = 8.0
//! ```
//!
//! A `cpu-simd` profile (PoCL) has `[compute]`, `[costs]` and `[cpu]` (the fitted cycles of
//! its linear model, [`super::cpu_price`]); `[memory]` and `[limits]` are not used.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How a profile is priced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProfileKind {
    /// A GPU: Hong–Kim MWP/CWP pricing ([`super::price`]).
    Gpu,
    /// A CPU OpenCL device vectorising across work-items (PoCL): a fitted linear model.
    CpuSimd,
}

/// Compute resources.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Compute {
    /// Streaming multiprocessors (NVIDIA), compute units (AMD) or CPU cores.
    pub units: u32,
    /// FP32 lanes per unit (CUDA cores per SM; vector lanes × cores' FMA ports on a CPU).
    pub lanes_per_unit: u32,
    /// Lanes of a warp / wavefront / CPU vector (S).
    pub simd_width: u32,
    /// Core clock, MHz.
    pub clock_mhz: f64,
    /// Cycles before a dependent arithmetic instruction can issue (pipeline latency): with few
    /// resident warps, a unit issues at most N·ILP / latency warp instructions per cycle.
    pub alu_latency_cycles: f64,
}

/// Memory system.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Memory {
    /// DRAM bandwidth, GB/s (10⁹ bytes per second).
    pub bandwidth_gbs: f64,
    /// Latency of a load served by DRAM, core cycles.
    pub dram_latency_cycles: f64,
    /// Latency of a load served by the last-level cache (L2), core cycles.
    pub cache_latency_cycles: f64,
    /// Last-level cache size, bytes.
    pub cache_bytes: u64,
    /// Cycles between two 128-byte transactions of one warp (Hong & Kim's Departure_del_coal).
    pub departure_delay_coalesced: f64,
    /// Cycles between two scattered 32-byte transactions (Hong & Kim's Departure_del_uncoal).
    pub departure_delay_uncoalesced: f64,
}

/// Per-unit residency limits (occupancy).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Local (shared) memory per unit, bytes.
    pub local_memory_bytes: u32,
    /// 32-bit registers per unit.
    pub registers: u32,
    /// Registers a gather kernel's work-item holds (an estimate: the compiler decides).
    pub registers_per_thread: u32,
    /// Resident warps per unit.
    pub max_warps: u32,
    /// Resident workgroups per unit.
    pub max_blocks: u32,
    /// Resident work-items per unit.
    pub max_threads: u32,
}

/// Cost of the distance test and its compare, in lane-cycles beyond the instructions the model
/// counts around it (loop, loads, lit side: `costs.rs`), so 0 is allowed; for a `cpu-simd`
/// profile, the cycles a test adds to its vector step or scalar trip beyond the fitted
/// [`CpuCoefficients`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Costs {
    /// Lane-cycles of one test with OpenCL's distance() (against R).
    pub test_cycles_builtin: f64,
    /// Lane-cycles of one test with the hand-written squared distance (against R²).
    pub test_cycles_manual: f64,
}

/// Fitted cycles of the CPU (PoCL) linear model, per feature ([`super::cpu_price`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CpuCoefficients {
    /// Cycles per vectorised inner step (uniform-loop rungs: S work-items at once).
    pub vector_step: f64,
    /// Cycles per scalar inner trip (divergent rungs: one work-item at a time).
    pub scalar_trip: f64,
    /// Cycles per work-item iteration of a loop around the inner loop (row, tile).
    pub outer_step: f64,
    /// Cycles per barrier per work-item (PoCL's work-item loops end at every barrier).
    pub barrier_item: f64,
    /// Cycles per slot (prologue and finish).
    pub slot: f64,
}

/// A device profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpuProfile {
    /// Short name (the file stem for shipped profiles).
    pub name: String,
    /// What the device is.
    pub description: String,
    /// How it is priced.
    pub kind: ProfileKind,
    /// Where the numbers come from.
    pub source: String,
    /// Keys whose values were fitted rather than looked up (e.g. "costs.test_cycles_manual").
    #[serde(default)]
    pub fitted: Vec<String>,
    /// Keys whose values are assumptions (orders of magnitude from the literature, not this
    /// device's measurements).
    #[serde(default)]
    pub assumed: Vec<String>,
    /// Compute resources.
    pub compute: Compute,
    /// Memory system (required for `gpu`).
    #[serde(default)]
    pub memory: Option<Memory>,
    /// Residency limits (required for `gpu`).
    #[serde(default)]
    pub limits: Option<Limits>,
    /// Test costs.
    pub costs: Costs,
    /// Fitted linear model (required for `cpu-simd`).
    #[serde(default)]
    pub cpu: Option<CpuCoefficients>,
}

/// Why a profile was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read.
    #[error("{file}: cannot read the profile: {reason}")]
    Read {
        /// File.
        file: String,
        /// OS error.
        reason: String,
    },
    /// TOML syntax, a missing or unknown key, or a value of the wrong type.
    #[error("{file}: {reason}")]
    Parse {
        /// File.
        file: String,
        /// The parser's message (it names the key and the line).
        reason: String,
    },
    /// A section the profile's kind needs is absent.
    #[error("{file}: missing key `{key}` (a `{kind}` profile needs it)")]
    Missing {
        /// File.
        file: String,
        /// The missing section.
        key: String,
        /// The kind.
        kind: String,
    },
    /// A value out of range.
    #[error("{file}: key `{key}` = {value}: expected {expected}")]
    Value {
        /// File.
        file: String,
        /// Dotted key.
        key: String,
        /// The value, formatted.
        value: String,
        /// What would be accepted.
        expected: String,
    },
    /// No profile of that name in the search folders.
    #[error("no profile `{name}` in {}; available: {}", dirs.join(", "), available.join(", "))]
    NotFound {
        /// Name asked for.
        name: String,
        /// Folders searched.
        dirs: Vec<String>,
        /// Names found there.
        available: Vec<String>,
    },
}

impl GpuProfile {
    /// Parses and checks a profile; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, ProfileError> {
        let p: GpuProfile = toml::from_str(text).map_err(|e| {
            let at = e.span().map_or(String::new(), |s| {
                let line = text[..s.start.min(text.len())].matches('\n').count() + 1;
                format!("line {line}: ")
            });
            ProfileError::Parse {
                file: file.to_string(),
                reason: format!("{at}{}", e.message().trim_end()),
            }
        })?;
        p.check(file)?;
        Ok(p)
    }

    /// Reads, parses and checks a profile file.
    pub fn load(path: &Path) -> Result<Self, ProfileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ProfileError::Read {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        Self::from_toml(&text, &file)
    }

    /// A profile by path (anything ending in .toml or naming an existing file) or by name
    /// (NAME.toml in the first of `dirs` that holds it).
    pub fn find(name: &str, dirs: &[PathBuf]) -> Result<Self, ProfileError> {
        let p = Path::new(name);
        if name.ends_with(".toml") || p.is_file() {
            return Self::load(p);
        }
        for d in dirs {
            let f = d.join(format!("{name}.toml"));
            if f.is_file() {
                return Self::load(&f);
            }
        }
        Err(ProfileError::NotFound {
            name: name.to_string(),
            dirs: dirs.iter().map(|d| d.display().to_string()).collect(),
            available: Self::names(dirs),
        })
    }

    /// Names of the profiles (NAME.toml) in `dirs`, sorted, without duplicates.
    pub fn names(dirs: &[PathBuf]) -> Vec<String> {
        let mut v: Vec<String> = dirs
            .iter()
            .filter_map(|d| std::fs::read_dir(d).ok())
            .flatten()
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                let p = e.path();
                (p.extension().is_some_and(|x| x == "toml"))
                    .then(|| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
                    .flatten()
            })
            .collect();
        v.sort();
        v.dedup();
        v
    }

    /// The profile's memory section (present in every checked `gpu` profile).
    pub fn memory(&self) -> &Memory {
        self.memory
            .as_ref()
            .expect("checked gpu profile has [memory]")
    }

    /// The profile's limits (present in every checked `gpu` profile).
    pub fn limits(&self) -> &Limits {
        self.limits
            .as_ref()
            .expect("checked gpu profile has [limits]")
    }

    /// The profile's CPU coefficients (present in every checked `cpu-simd` profile).
    pub fn cpu(&self) -> &CpuCoefficients {
        self.cpu
            .as_ref()
            .expect("checked cpu-simd profile has [cpu]")
    }

    /// Lane-cycles of one test in the given distance mode (`manual`: squared distance).
    pub fn test_cycles(&self, manual: bool) -> f64 {
        if manual {
            self.costs.test_cycles_manual
        } else {
            self.costs.test_cycles_builtin
        }
    }

    fn check(&self, file: &str) -> Result<(), ProfileError> {
        let bad = |key: &str, value: String, expected: &str| ProfileError::Value {
            file: file.to_string(),
            key: key.to_string(),
            value,
            expected: expected.to_string(),
        };
        let count = |key: &str, v: u64| {
            if v == 0 {
                Err(bad(key, v.to_string(), "a positive integer"))
            } else {
                Ok(())
            }
        };
        let rate = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(key, v.to_string(), "a positive finite number"))
            }
        };
        let kind = match self.kind {
            ProfileKind::Gpu => "gpu",
            ProfileKind::CpuSimd => "cpu-simd",
        };
        let missing = |key: &str| ProfileError::Missing {
            file: file.to_string(),
            key: key.to_string(),
            kind: kind.to_string(),
        };
        if self.name.trim().is_empty() {
            return Err(bad("name", "\"\"".into(), "a name"));
        }
        let c = &self.compute;
        count("compute.units", c.units as u64)?;
        count("compute.lanes_per_unit", c.lanes_per_unit as u64)?;
        count("compute.simd_width", c.simd_width as u64)?;
        rate("compute.clock_mhz", c.clock_mhz)?;
        rate("compute.alu_latency_cycles", c.alu_latency_cycles)?;
        for (key, v) in [
            ("costs.test_cycles_builtin", self.costs.test_cycles_builtin),
            ("costs.test_cycles_manual", self.costs.test_cycles_manual),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(key, v.to_string(), "a finite number >= 0"));
            }
        }
        match self.kind {
            ProfileKind::Gpu => {
                let m = self.memory.as_ref().ok_or_else(|| missing("memory"))?;
                rate("memory.bandwidth_gbs", m.bandwidth_gbs)?;
                rate("memory.dram_latency_cycles", m.dram_latency_cycles)?;
                rate("memory.cache_latency_cycles", m.cache_latency_cycles)?;
                count("memory.cache_bytes", m.cache_bytes)?;
                rate(
                    "memory.departure_delay_coalesced",
                    m.departure_delay_coalesced,
                )?;
                rate(
                    "memory.departure_delay_uncoalesced",
                    m.departure_delay_uncoalesced,
                )?;
                let l = self.limits.as_ref().ok_or_else(|| missing("limits"))?;
                count("limits.local_memory_bytes", l.local_memory_bytes as u64)?;
                count("limits.registers", l.registers as u64)?;
                count("limits.registers_per_thread", l.registers_per_thread as u64)?;
                count("limits.max_warps", l.max_warps as u64)?;
                count("limits.max_blocks", l.max_blocks as u64)?;
                count("limits.max_threads", l.max_threads as u64)?;
            }
            ProfileKind::CpuSimd => {
                let k = self.cpu.as_ref().ok_or_else(|| missing("cpu"))?;
                for (key, v) in [
                    ("cpu.vector_step", k.vector_step),
                    ("cpu.scalar_trip", k.scalar_trip),
                    ("cpu.outer_step", k.outer_step),
                    ("cpu.barrier_item", k.barrier_item),
                    ("cpu.slot", k.slot),
                ] {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(bad(key, v.to_string(), "a finite number >= 0"));
                    }
                }
            }
        }
        Ok(())
    }
}
