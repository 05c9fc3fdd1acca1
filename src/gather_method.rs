//! The gather rungs and distance modes live in the clustering crate (the GPU model counts them,
//! without OpenCL); re-exported here, where the backends and the command line use them.

pub use ppmlab_clustering::gather_method::{DistanceMode, GatherMethod};
