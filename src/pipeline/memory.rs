//! Memory a render needs, estimated from the settings and the scene before anything is
//! allocated, and the budgets it is checked against — so that a request that cannot fit is
//! refused at once, naming the flag and the estimate, instead of growing until an allocation
//! aborts the process (on the CPU) or the OpenCL driver (PoCL aborts inside clCreateBuffer).
//!
//! One place for both backends: the host part (image-sized buffers; on the CPU backend also
//! one iteration's photons and their kd-trees) is computed here; the OpenCL backend hands in
//! its own buffer sizes (src/cl/budget.rs `photon_buffer_bytes`, a pure function of the sizes,
//! so the estimate follows its buffers when they change) and is checked here against the
//! device's CL_DEVICE_GLOBAL_MEM_SIZE and CL_DEVICE_MAX_MEM_ALLOC_SIZE.
//!
//! The host budget: `PPMLAB_MEMORY_LIMIT` (bytes, or with a K/M/G/T suffix) when set, else the
//! smaller of MemAvailable (/proc/meminfo) and the cgroup limit (memory.max), else
//! [`DEFAULT_HOST_BUDGET`].

use crate::pipeline::MAX_PHOTON_BOUNCES;
use crate::scene::Scene;
use crate::settings::{Namer, RenderSettings};

/// Host bytes per pixel the renderer needs at most (hitpoint 64, eye sample 112, image 12,
/// layout slot 8, partitioner site 24, and 64 for the per-pixel vectors of the eye pass).
pub const BYTES_PER_PIXEL: u64 =
    std::mem::size_of::<crate::types::Hitpoint>() as u64 + 112 + 12 + 8 + 24 + 64;
// The render limit keeps every pixel index within a hitpoint's coded word.
const _: () =
    assert!(MAX_RENDER_BYTES / BYTES_PER_PIXEL < crate::types::Hitpoint::MAX_CODED as u64);

/// The most host memory an image may plan for, whatever the machine (a documented cap).
pub const MAX_RENDER_BYTES: u64 = 16 << 30;

/// Host bytes per stored photon on the CPU backend: the photon (48 B) in its chunk's vector and
/// again in the iteration's concatenated vector, its kd-tree point and index (16 B), and the
/// tree's own storage. With [`stores_per_path`] (an upper bound) this over-estimates: on
/// `cornell` the peak resident size grew by 176 B per photon path from 1M to 2M paths (debug
/// build), against 3.92 × 160 = 627 B estimated (tests/memory_limits.rs
/// `cpu_photon_memory_stays_within_the_estimate` checks the estimate stays above it).
pub const CPU_BYTES_PER_PHOTON: u64 = 160;

/// The host budget when neither `PPMLAB_MEMORY_LIMIT` nor /proc/meminfo says: 16 GiB.
pub const DEFAULT_HOST_BUDGET: u64 = 16 << 30;

/// The environment variable that sets the host memory budget.
pub const MEMORY_LIMIT_VAR: &str = "PPMLAB_MEMORY_LIMIT";

/// Bytes in GiB, for messages.
pub fn gib(bytes: u64) -> f64 {
    bytes as f64 / (1u64 << 30) as f64
}

/// One part of an estimate: what, its bytes and the setting that sizes it.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// What the memory holds.
    pub what: String,
    /// Bytes.
    pub bytes: u64,
    /// The settings field that sizes it ("photons", "grid_divisions" or "width").
    pub field: &'static str,
}

/// An estimate: its parts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Estimate {
    /// The parts.
    pub parts: Vec<Part>,
}

impl Estimate {
    /// Adds a part.
    pub fn add(&mut self, what: impl Into<String>, bytes: u64, field: &'static str) {
        self.parts.push(Part {
            what: what.into(),
            bytes,
            field,
        });
    }
    /// Total bytes.
    pub fn total(&self) -> u64 {
        self.parts
            .iter()
            .map(|p| p.bytes)
            .fold(0, u64::saturating_add)
    }
    /// The largest part.
    pub fn largest(&self) -> Option<&Part> {
        self.parts.iter().max_by_key(|p| p.bytes)
    }
    /// "what X GiB, …" for messages.
    pub fn breakdown(&self) -> String {
        let v: Vec<String> = self
            .parts
            .iter()
            .filter(|p| p.bytes > 0)
            .map(|p| format!("{} {:.2} GiB", p.what, gib(p.bytes)))
            .collect();
        v.join(", ")
    }
}

/// How a message names the setting `field` with its value (`name`: the flag or the scene
/// file's key).
pub fn named_value(field: &str, s: &RenderSettings, name: Namer) -> String {
    match field {
        "photons" => format!("{} {}", name("photons"), s.photons),
        "grid_divisions" => format!("{} {}", name("grid_divisions"), s.grid_divisions),
        _ => format!(
            "{} {} {} {}",
            name("width"),
            s.width,
            name("height"),
            s.height
        ),
    }
}

/// Host bytes of the image-sized buffers (either backend).
pub fn pixel_bytes(s: &RenderSettings) -> u128 {
    s.width as u128 * s.height as u128 * BYTES_PER_PIXEL as u128
}

/// An upper bound on the mean number of photons one path stores. A path stores one photon at
/// each diffuse hit and goes on past it with probability max(albedo) (Russian roulette), at
/// most [`MAX_PHOTON_BOUNCES`] bounces: with q the largest such probability among the scene's
/// diffuse materials, at most 1 + q + … + q^(B−1) (mirrors and glass store nothing). The total
/// of many paths lies close to paths × this mean.
pub fn stores_per_path(scene: &Scene) -> f64 {
    let q = scene
        .materials
        .iter()
        .filter(|m| m.is_diffuse())
        .map(|m| m.albedo[..3].iter().fold(0f32, |a, &b| a.max(b)) as f64)
        .fold(0.0, f64::max)
        .clamp(0.0, 1.0);
    (0..MAX_PHOTON_BOUNCES).map(|k| q.powi(k as i32)).sum()
}

/// The host memory of a render on the CPU backend (`cpu`) or with the device doing the photon
/// work (OpenCL: image-sized buffers only).
pub fn host_estimate(scene: &Scene, s: &RenderSettings, cpu: bool) -> Estimate {
    let mut e = Estimate::default();
    let px = pixel_bytes(s).min(u64::MAX as u128) as u64;
    e.add("hitpoints and images", px, "width");
    if cpu {
        let stored = s.photons as f64 * stores_per_path(scene);
        let bytes = (stored * CPU_BYTES_PER_PHOTON as f64).ceil() as u64;
        e.add(
            format!(
                "one iteration's photons (≈ {:.2} stored per path × {CPU_BYTES_PER_PHOTON} B)",
                stores_per_path(scene)
            ),
            bytes,
            "photons",
        );
    }
    e
}

/// A memory budget and where it comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct Budget {
    /// Bytes.
    pub bytes: u64,
    /// Where the figure comes from, for messages.
    pub source: String,
}

/// Parses "123", "64K", "1.5G", … (powers of 1024).
pub fn parse_bytes(text: &str) -> Option<u64> {
    let t = text.trim();
    let (num, mul) = match t.char_indices().last()? {
        (i, c) if c.is_ascii_alphabetic() => {
            let shift = match c.to_ascii_uppercase() {
                'K' => 10,
                'M' => 20,
                'G' => 30,
                'T' => 40,
                _ => return None,
            };
            (&t[..i], (1u64 << shift) as f64)
        }
        _ => (t, 1.0),
    };
    let x: f64 = num.trim().parse().ok()?;
    (x.is_finite() && x >= 0.0 && x * mul < u64::MAX as f64).then_some((x * mul) as u64)
}

fn meminfo_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn cgroup_limit() -> Option<u64> {
    let max = std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok()?;
    let limit: u64 = max.trim().parse().ok()?; // "max" (no limit) does not parse
    let used = std::fs::read_to_string("/sys/fs/cgroup/memory.current")
        .ok()
        .and_then(|u| u.trim().parse::<u64>().ok())
        .unwrap_or(0);
    Some(limit.saturating_sub(used))
}

/// The host memory budget (see the module documentation).
pub fn host_budget() -> Result<Budget, String> {
    if let Ok(v) = std::env::var(MEMORY_LIMIT_VAR) {
        let bytes = parse_bytes(&v).ok_or_else(|| {
            format!(
                "{MEMORY_LIMIT_VAR}={v}: not a size; expected bytes, or a number with K, M, G or T"
            )
        })?;
        return Ok(Budget {
            bytes,
            source: format!("{MEMORY_LIMIT_VAR}={v}"),
        });
    }
    let budget = match (meminfo_available(), cgroup_limit()) {
        (Some(a), Some(c)) if c < a => Budget {
            bytes: c,
            source: "the cgroup's memory.max less its use".into(),
        },
        (Some(a), _) => Budget {
            bytes: a,
            source: "MemAvailable in /proc/meminfo".into(),
        },
        (None, Some(c)) => Budget {
            bytes: c,
            source: "the cgroup's memory.max less its use".into(),
        },
        (None, None) => Budget {
            bytes: DEFAULT_HOST_BUDGET,
            source: "the default budget, as this system does not report its free memory".into(),
        },
    };
    Ok(budget)
}

/// The most photon paths per iteration that fit `budget` next to the estimate's other parts,
/// given the bytes one path costs.
fn photons_that_fit(e: &Estimate, budget: u64, per_path: f64) -> u64 {
    let other: u64 = e
        .parts
        .iter()
        .filter(|p| p.field != "photons")
        .map(|p| p.bytes)
        .sum();
    ((budget.saturating_sub(other)) as f64 / per_path.max(1.0)) as u64
}

/// Refuses estimate `e` of `what` (e.g. "the CPU backend's host memory") when it exceeds
/// `budget`, naming (with `name`) the setting of its largest part, the estimate and what would
/// fit.
pub fn check(
    e: &Estimate,
    budget: &Budget,
    what: &str,
    s: &RenderSettings,
    name: Namer,
) -> Result<(), String> {
    let total = e.total();
    if total <= budget.bytes {
        return Ok(());
    }
    let Some(big) = e.largest() else {
        return Ok(());
    };
    let hint = match big.field {
        "photons" => {
            let per_path = big.bytes as f64 / s.photons.max(1) as f64;
            format!(
                "expected {} {} or fewer",
                name("photons"),
                photons_that_fit(e, budget.bytes, per_path)
            )
        }
        "grid_divisions" => format!("expected a smaller {}", name("grid_divisions")),
        _ => "expected a smaller image".to_string(),
    };
    Err(format!(
        "{}: {what} would need about {:.2} GiB ({}), above the {:.2} GiB available ({}); {hint}",
        named_value(big.field, s, name),
        gib(total),
        e.breakdown(),
        gib(budget.bytes),
        budget.source
    ))
}

/// Checks the OpenCL backend's device estimate against the device: the total against
/// `global` (CL_DEVICE_GLOBAL_MEM_SIZE; for a CPU device also against the host budget, whose
/// memory it is) and every single buffer (`buffers`: what, bytes, flag) against `max_alloc`
/// (CL_DEVICE_MAX_MEM_ALLOC_SIZE). 0 means the device did not say. Settings are named as
/// command-line flags. Against host memory the share of [`device_budget`] is planned for.
pub fn check_device(
    e: &Estimate,
    buffers: &[(String, u64, &'static str)],
    global: u64,
    max_alloc: u64,
    host: Option<&Budget>,
    s: &RenderSettings,
) -> Result<(), String> {
    let name: Namer = &crate::settings::flag_name;
    if max_alloc > 0 {
        if let Some((what, bytes, field)) = buffers.iter().max_by_key(|b| b.1) {
            if *bytes > max_alloc {
                return Err(format!(
                    "{}: the OpenCL backend's {what} buffer would be {:.2} GiB, above the device's largest allocation of {:.2} GiB (CL_DEVICE_MAX_MEM_ALLOC_SIZE); expected a smaller {}",
                    named_value(field, s, name),
                    gib(*bytes),
                    gib(max_alloc),
                    name(field)
                ));
            }
        }
    }
    check(
        e,
        &device_budget(global, host),
        "the OpenCL backend's device memory",
        s,
        name,
    )
}

/// Resident bytes a CPU OpenCL device's runtime holds per byte of its buffers: on PoCL 3.1 the
/// process's peak RSS grew by 1.40 bytes per device byte from 1M to 4M photon paths on
/// `cornell` (621 MiB of RSS for 445 MiB of buffers).
const CPU_DEVICE_RESIDENT_PER_BYTE: f64 = 1.4;

/// The buffer bytes an OpenCL device may hold: its CL_DEVICE_GLOBAL_MEM_SIZE (`global`, 0 =
/// not said), and for a CPU device (`host`: the host budget) 90 % of the host's divided by
/// what its runtime holds per buffer byte (64 %).
pub fn device_budget(global: u64, host: Option<&Budget>) -> Budget {
    let budget = Budget {
        bytes: if global > 0 { global } else { u64::MAX },
        source: "the device's CL_DEVICE_GLOBAL_MEM_SIZE".into(),
    };
    let share = 0.9 / CPU_DEVICE_RESIDENT_PER_BYTE;
    match host.filter(|h| (h.bytes as f64 * share) < budget.bytes as f64) {
        Some(h) => Budget {
            bytes: (h.bytes as f64 * share) as u64,
            source: format!(
                "{:.0} % of {}, as this OpenCL device is the CPU: it uses host memory and its \
                 runtime holds ≈ {CPU_DEVICE_RESIDENT_PER_BYTE} bytes per buffer byte",
                share * 100.0,
                h.source
            ),
        },
        None => budget,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_bytes("4096"), Some(4096));
        assert_eq!(parse_bytes("2K"), Some(2048));
        assert_eq!(parse_bytes("1.5G"), Some(3 << 29));
        assert_eq!(parse_bytes("lots"), None);
        assert_eq!(parse_bytes("-1G"), None);
    }

    #[test]
    fn stores_per_path_is_the_geometric_bound() {
        let scene = crate::scene::file::load_scene("cornell").unwrap();
        // Largest diffuse albedo 0.78 (the light's Kd): (1 − 0.78^8) / (1 − 0.78).
        let q: f64 = 0.78f32 as f64;
        let want = (1.0 - q.powi(8)) / (1.0 - q);
        assert!((stores_per_path(&scene) - want).abs() < 1e-9);
    }

    #[test]
    fn a_refusal_names_the_flag_and_what_fits() {
        let s = RenderSettings {
            photons: 1_000_000,
            ..Default::default()
        };
        let mut e = Estimate::default();
        e.add("hitpoints and images", 1 << 20, "width");
        e.add("photons", 1 << 30, "photons");
        let b = Budget {
            bytes: 1 << 29,
            source: "test".into(),
        };
        let err = check(
            &e,
            &b,
            "the CPU backend's host memory",
            &s,
            &crate::settings::flag_name,
        )
        .unwrap_err();
        assert!(err.starts_with("--photons 1000000: "), "{err}");
        // (512 MiB − 1 MiB) / 1073.74 B per path.
        assert!(err.contains("expected --photons 499023 or fewer"), "{err}");
    }

    #[test]
    fn a_buffer_above_the_devices_largest_allocation_is_named() {
        let s = RenderSettings {
            photons: 5_000_000,
            ..Default::default()
        };
        let mut e = Estimate::default();
        e.add("photon buffers", 3 << 30, "photons");
        let buffers = [("photon slots".to_string(), 2u64 << 30, "photons")];
        let err = check_device(&e, &buffers, 8 << 30, 1 << 30, None, &s).unwrap_err();
        assert!(
            err.starts_with(
                "--photons 5000000: the OpenCL backend's photon slots buffer would be 2.00 GiB"
            ),
            "{err}"
        );
        assert!(err.contains("CL_DEVICE_MAX_MEM_ALLOC_SIZE"), "{err}");
        // Within both limits it passes; over the global memory it is refused.
        assert!(check_device(&e, &buffers, 8 << 30, 4 << 30, None, &s).is_ok());
        let err = check_device(&e, &buffers, 2 << 30, 4 << 30, None, &s).unwrap_err();
        assert!(err.contains("CL_DEVICE_GLOBAL_MEM_SIZE"), "{err}");
    }
}
