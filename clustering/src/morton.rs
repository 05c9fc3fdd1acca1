//! Z-order (Morton 1966) partitioner: per object, positions quantised to the object's hitpoint
//! bounding box (`bits` per axis, default 10), sorted by Morton code, cut into runs of W.
//! Fillers: at most one partial workgroup per object.

use crate::curve::{sort_along, Curve, MAX_BITS};
use crate::layout::{check_sites, check_workgroup, sites_by_object, HitpointSite, WorkgroupLayout};
use crate::{PartitionError, Partitioner};
use rayon::prelude::*;

/// Builder for [`MortonPartitioner`].
#[derive(Clone, Debug)]
pub struct MortonParams {
    workgroup: usize,
    bits: u32,
}

impl MortonParams {
    /// Bits per axis of the quantisation, `1..=21`.
    pub fn bits(mut self, bits: u32) -> Self {
        self.bits = bits;
        self
    }
    /// Validates the parameters.
    pub fn build(self) -> Result<MortonPartitioner, PartitionError> {
        check_workgroup(self.workgroup)?;
        if !(1..=MAX_BITS).contains(&self.bits) {
            return Err(PartitionError::InvalidParameter {
                name: "bits".into(),
                value: self.bits.to_string(),
                expected: format!("1..={MAX_BITS}"),
            });
        }
        Ok(MortonPartitioner {
            workgroup: self.workgroup,
            bits: self.bits,
        })
    }
}

/// Per-object morton order cut into runs of W.
#[derive(Clone, Debug)]
pub struct MortonPartitioner {
    workgroup: usize,
    bits: u32,
}

impl MortonPartitioner {
    /// Starts a builder for workgroup size `workgroup` (default 10 bits per axis).
    pub fn params(workgroup: usize) -> MortonParams {
        MortonParams {
            workgroup,
            bits: 10,
        }
    }
}

impl Partitioner for MortonPartitioner {
    fn name(&self) -> &str {
        "morton"
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({ "workgroup": self.workgroup, "bits": self.bits })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError> {
        check_sites(sites)?;
        let mut groups = sites_by_object(sites);
        groups
            .par_iter_mut()
            .for_each(|(_, m)| sort_along(sites, m, Curve::Morton, self.bits));
        Ok(WorkgroupLayout::from_groups(self.workgroup, groups))
    }
}
