//! The data every backend produces and consumes, shared by the CPU reference and the OpenCL
//! backend: the frozen gather state that every timed gather reads, and the device counters of
//! a gather.

pub mod counts;
pub mod gather_state;

pub use counts::{CountSummary, TestCounts};
pub use gather_state::{FreezeTimes, GatherState};
