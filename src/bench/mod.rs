//! The gather benchmark behind `ppmlab bench-gather` and `benches/gather.rs`: every rung of the
//! ladder timed on the same frozen states (same hitpoints, radii and photons), gather only, side
//! by side in one run, with work-efficiency counts and the CPU reference on the same states.

pub mod counting;
pub mod ladder;
pub mod limit;
pub mod markdown;
pub mod rounds;
pub mod states;

pub use ladder::{run_size, BenchConfig, RungResult, SizeResult, StateResult};
