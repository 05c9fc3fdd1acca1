//! ppmlab: progressive photon mapping on OpenCL, with a CPU reference, a reference path
//! tracer, pluggable hitpoint partitioners and experiments.
#![warn(missing_docs)]

pub mod backend;
#[cfg(feature = "opencl")]
pub mod bench;
pub mod checkpoint;
#[cfg(feature = "opencl")]
pub mod cl;
pub mod cli;
pub mod cpu;
pub mod experiment;
pub mod fingerprint;
pub mod gather_method;
pub mod geometry;
pub mod hash;
pub mod image;
pub mod opencl;
pub mod out_lock;
pub mod pipeline;
pub mod ppm;
pub mod reference;
pub mod render;
pub mod rng;
pub mod sampling;
pub mod scene;
pub mod settings;
pub mod stats;
pub mod surface;
pub mod types;

pub use ppmlab_clustering as clustering;
