//! Space-filling-curve partitioners: per object, positions quantised to the object's hitpoint
//! bounding box (`bits` per axis), sorted along a curve, cut into runs of W. Fillers: at most one
//! partial workgroup per object. Registered twice: `morton` (Z-order, Morton 1966; 10 bits by
//! default) and `hilbert` (the 3-D Hilbert curve after Skilling 2004; 16 bits), whose consecutive
//! runs are more compact than Z-order's (Moon, Jagadish, Faloutsos & Saltz 2001).
//!
//! ```
//! use ppmlab_clustering::{CurvePartitioner, HitpointSite, Partitioner};
//! let sites: Vec<HitpointSite> = (0..100)
//!     .map(|i| HitpointSite {
//!         position: [(i % 10) as f32, (i / 10) as f32, 0.0],
//!         object: 0,
//!         radius: 0.5,
//!         normal: [0.0, 0.0, 1.0],
//!     })
//!     .collect();
//! let layout = CurvePartitioner::hilbert(32).bits(8).build()?.partition(&sites)?;
//! layout.validate(&sites)?;
//! assert_eq!(layout.groups.len(), 4); // 100 hitpoints of one object in runs of 32
//! assert_eq!(layout.fillers(), 28);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::curve::{sort_along, Curve, MAX_BITS};
use crate::layout::{check_sites, check_workgroup, sites_by_object, HitpointSite, WorkgroupLayout};
use crate::{PartitionError, Partitioner};
use rayon::prelude::*;

/// Builder for [`CurvePartitioner`].
#[derive(Clone, Debug)]
pub struct CurveParams {
    workgroup: usize,
    curve: Curve,
    bits: u32,
}

impl CurveParams {
    /// Bits per axis of the quantisation, `1..=21`.
    pub fn bits(mut self, bits: u32) -> Self {
        self.bits = bits;
        self
    }
    /// Validates the parameters.
    pub fn build(self) -> Result<CurvePartitioner, PartitionError> {
        check_workgroup(self.workgroup)?;
        if !(1..=MAX_BITS).contains(&self.bits) {
            return Err(PartitionError::InvalidParameter {
                name: "bits".into(),
                value: self.bits.to_string(),
                expected: format!("1..={MAX_BITS}"),
            });
        }
        Ok(CurvePartitioner {
            workgroup: self.workgroup,
            curve: self.curve,
            bits: self.bits,
        })
    }
}

/// Per-object order along a space-filling curve, cut into runs of W.
#[derive(Clone, Debug)]
pub struct CurvePartitioner {
    workgroup: usize,
    curve: Curve,
    bits: u32,
}

impl CurvePartitioner {
    /// A builder for workgroup size `workgroup` along `curve`, with the curve's default bits.
    pub fn params(workgroup: usize, curve: Curve) -> CurveParams {
        let bits = match curve {
            Curve::Morton => 10,
            Curve::Hilbert => 16,
        };
        CurveParams {
            workgroup,
            curve,
            bits,
        }
    }
    /// The Hilbert-order builder (16 bits per axis by default).
    pub fn hilbert(workgroup: usize) -> CurveParams {
        Self::params(workgroup, Curve::Hilbert)
    }
    /// The Z-order builder (10 bits per axis by default).
    pub fn morton(workgroup: usize) -> CurveParams {
        Self::params(workgroup, Curve::Morton)
    }
}

impl Partitioner for CurvePartitioner {
    fn name(&self) -> &str {
        match self.curve {
            Curve::Morton => "morton",
            Curve::Hilbert => "hilbert",
        }
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({ "workgroup": self.workgroup, "bits": self.bits })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError> {
        check_sites(sites)?;
        let mut groups = sites_by_object(sites);
        groups
            .par_iter_mut()
            .for_each(|(_, m)| sort_along(sites, m, self.curve, self.bits));
        Ok(WorkgroupLayout::from_groups(self.workgroup, groups))
    }
}
