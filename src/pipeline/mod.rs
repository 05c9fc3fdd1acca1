//! The data every backend produces and consumes, shared by the CPU reference and the OpenCL
//! backend (neither imports the other): the eye pass's output, the layout built from it, the
//! frozen gather state every timed gather reads, what a gather yields, and its device counters.
//! Data flows one way: scene → eye pass → layout → iterations → synthesis → outputs.

pub mod counts;
pub mod eye_pass;
pub mod gather_state;
pub mod gathered;
pub mod layout;
pub mod limits;
pub mod memory;

pub use counts::{CountSummary, TestCounts};
pub use eye_pass::{max_eye_branches, EyePass, MAX_EYE_BRANCHES};
pub use gather_state::{FreezeTimes, GatherState};
pub use gathered::Gathered;
pub use layout::{build_layout, initial_radius, median_footprint, object_grids, sites};

/// Maximum surface interactions of one photon path (so at most this many stored photons), on
/// both backends (kernels/photon.cl's MAX_PHOTON_BOUNCES).
pub const MAX_PHOTON_BOUNCES: u32 = 8;
