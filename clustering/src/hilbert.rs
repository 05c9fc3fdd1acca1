//! Hilbert-order partitioner: per object, positions quantised to the object's hitpoint bounding
//! box (`bits` per axis, default 16), sorted along the 3-D Hilbert curve (Skilling 2004), cut
//! into runs of W. Fillers: at most one partial workgroup per object. Hilbert order keeps
//! consecutive runs more compact than Z-order (Moon, Jagadish, Faloutsos & Saltz 2001).

use crate::curve::{sort_along, Curve, MAX_BITS};
use crate::layout::{check_sites, check_workgroup, sites_by_object, HitpointSite, WorkgroupLayout};
use crate::{PartitionError, Partitioner};
use rayon::prelude::*;

/// Builder for [`HilbertPartitioner`].
#[derive(Clone, Debug)]
pub struct HilbertParams {
    workgroup: usize,
    bits: u32,
}

impl HilbertParams {
    /// Bits per axis of the quantisation, `1..=21`.
    pub fn bits(mut self, bits: u32) -> Self {
        self.bits = bits;
        self
    }
    /// Validates the parameters.
    pub fn build(self) -> Result<HilbertPartitioner, PartitionError> {
        check_workgroup(self.workgroup)?;
        if !(1..=MAX_BITS).contains(&self.bits) {
            return Err(PartitionError::InvalidParameter {
                name: "bits".into(),
                value: self.bits.to_string(),
                expected: format!("1..={MAX_BITS}"),
            });
        }
        Ok(HilbertPartitioner {
            workgroup: self.workgroup,
            bits: self.bits,
        })
    }
}

/// Per-object hilbert order cut into runs of W.
#[derive(Clone, Debug)]
pub struct HilbertPartitioner {
    workgroup: usize,
    bits: u32,
}

impl HilbertPartitioner {
    /// Starts a builder for workgroup size `workgroup` (default 16 bits per axis).
    pub fn params(workgroup: usize) -> HilbertParams {
        HilbertParams {
            workgroup,
            bits: 16,
        }
    }
}

impl Partitioner for HilbertPartitioner {
    fn name(&self) -> &str {
        "hilbert"
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({ "workgroup": self.workgroup, "bits": self.bits })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError> {
        check_sites(sites)?;
        let mut groups = sites_by_object(sites);
        groups
            .par_iter_mut()
            .for_each(|(_, m)| sort_along(sites, m, Curve::Hilbert, self.bits));
        Ok(WorkgroupLayout::from_groups(self.workgroup, groups))
    }
}
