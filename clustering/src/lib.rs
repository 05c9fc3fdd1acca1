//! Hitpoint partitioners for ppmlab: turn the eye pass's hitpoints into GPU workgroup
//! layouts (single-object workgroups padded with fillers) and measure how compact they are.
//!
//! Background: the paper's last acceleration step (T. Lysek, "Progressive photon mapping na
//! GPU", digest in docs/paper.md) clusters hitpoints with k-means, capped at the workgroup
//! size W, and gives each object a uniform photon grid; k-means cannot make fixed-size
//! clusters, so it needed 33 % fillers at 1920×1080. This crate implements that method and
//! the alternatives (curves, bisection, balanced k-means, evolutionary search).
#![deny(missing_docs)]

pub mod adaptive_grid;
pub mod balanced_kmeans;
pub mod bisection;
pub mod curve;
pub mod curve_partitioner;
pub mod error;
pub mod evolutionary;
pub mod gather_method;
pub mod gpu_model;
pub mod grid;
pub mod hitpoint_grid;
pub mod kmeans;
pub mod layout;
pub mod lit_side;
pub mod object;
pub mod packet;
pub mod photon_rows;
pub mod registry;
pub mod stats;
pub mod synthetic;

pub use balanced_kmeans::{BalancedKMeansParams, BalancedKMeansPartitioner};
pub use bisection::{BisectionParams, BisectionPartitioner};
pub use curve::{hilbert_decode, hilbert_encode, morton_decode, morton_encode, Curve, Quantiser};
pub use error::{LayoutError, PartitionError};
pub use evolutionary::{
    EvolutionReport, EvolutionaryParams, EvolutionaryPartitioner, ModelTarget, SearchStrategy,
};

pub use curve_partitioner::{CurveParams, CurvePartitioner};
pub use grid::ObjectGrid;
pub use kmeans::{KMeansParams, KMeansPartitioner};
pub use layout::{Group, HitpointSite, WorkgroupLayout, FILLER};
pub use lit_side::{lit_side, pack_side, photon_counts};
pub use object::{ObjectParams, ObjectPartitioner};
pub use registry::{Constructor, Partitioner, PartitionerConfig, Registry};
pub use stats::{
    grids_from_sites, ideal_tests_per_hitpoint, LayoutStats, PhotonCellCounts, PhotonSite,
};
