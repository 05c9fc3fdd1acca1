//! Pricing a launch on PoCL (a CPU OpenCL device): PoCL turns each workgroup into loops over
//! its work-items, vectorises a loop whose trip count is the same for every work-item across
//! S = the vector width of them, and runs a divergent loop one work-item at a time; the
//! workgroups spread over the cores. Its time is then linear in counted features with
//! per-feature cycle costs that only a fit can give ([`super::fit::fit_cpu`]):
//!
//! ```text
//! cycles = (vector_step + t)·vector_steps + (scalar_trip + t)·scalar_trips
//!        + outer_step·lane_outer_steps + barrier_item·W·barriers + slot·slots
//! time   = cycles / (cores · clock)
//! ```
//!
//! vector_steps = inner warp steps counted with S lanes (uniform-loop rungs: naive, local,
//! hitpoint-sorted-local), scalar_trips = per-lane trips (the others), t = the profile's extra
//! test cycles of the distance mode.

use super::counters::Counters;
use super::profile::{CpuCoefficients, GpuProfile};
use crate::gather_method::GatherMethod;
use serde::Serialize;

/// The features of the linear model, in the order of [`CpuCoefficients`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CpuFeatures {
    /// Vectorised inner steps.
    pub vector_steps: f64,
    /// Scalar inner trips.
    pub scalar_trips: f64,
    /// Per-work-item outer loop iterations.
    pub outer_steps: f64,
    /// Barriers × W.
    pub barrier_items: f64,
    /// Slots.
    pub slots: f64,
}

impl CpuFeatures {
    /// The features of `c` counted for `rung`.
    pub fn of(c: &Counters, rung: GatherMethod) -> Self {
        let uniform = rung.uniform_inner_loop();
        CpuFeatures {
            vector_steps: if uniform { c.inner_steps as f64 } else { 0.0 },
            scalar_trips: if uniform {
                0.0
            } else {
                (c.tests + c.filler_trips) as f64
            },
            outer_steps: c.lane_outer_steps as f64,
            barrier_items: (c.barriers * c.workgroup) as f64,
            slots: c.slots as f64,
        }
    }

    /// As an array in coefficient order.
    pub fn to_array(self) -> [f64; 5] {
        [
            self.vector_steps,
            self.scalar_trips,
            self.outer_steps,
            self.barrier_items,
            self.slots,
        ]
    }
}

/// Coefficients as an array in feature order.
pub fn coefficients(k: &CpuCoefficients) -> [f64; 5] {
    [
        k.vector_step,
        k.scalar_trip,
        k.outer_step,
        k.barrier_item,
        k.slot,
    ]
}

/// Predicted milliseconds of `c` (counted for `rung` with the profile's vector width) on the
/// `cpu-simd` profile `p`.
pub fn cpu_price(c: &Counters, rung: GatherMethod, manual: bool, p: &GpuProfile) -> f64 {
    let f = CpuFeatures::of(c, rung);
    let t = p.test_cycles(manual);
    let k = p.cpu();
    let cycles = (k.vector_step + t) * f.vector_steps
        + (k.scalar_trip + t) * f.scalar_trips
        + k.outer_step * f.outer_steps
        + k.barrier_item * f.barrier_items
        + k.slot * f.slots;
    cycles / (p.compute.units as f64 * p.compute.clock_mhz * 1e6) * 1e3
}
