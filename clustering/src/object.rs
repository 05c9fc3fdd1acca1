//! The paper's "hitpoint sorting" (ladder rung 3): hitpoints in object order, pixel order
//! inside an object, cut into workgroups and padded with fillers so that no workgroup mixes
//! objects.

use crate::layout::{check_sites, check_workgroup, sites_by_object, HitpointSite, WorkgroupLayout};
use crate::{PartitionError, Partitioner};

/// Builder for [`ObjectPartitioner`].
#[derive(Clone, Debug)]
pub struct ObjectParams {
    workgroup: usize,
}

impl ObjectParams {
    /// Validates the parameters.
    pub fn build(self) -> Result<ObjectPartitioner, PartitionError> {
        check_workgroup(self.workgroup)?;
        Ok(ObjectPartitioner {
            workgroup: self.workgroup,
        })
    }
}

/// Object order, then pixel order (the paper's hitpoint sorting).
#[derive(Clone, Debug)]
pub struct ObjectPartitioner {
    workgroup: usize,
}

impl ObjectPartitioner {
    /// Starts a builder for workgroup size `workgroup`.
    pub fn params(workgroup: usize) -> ObjectParams {
        ObjectParams { workgroup }
    }
}

impl Partitioner for ObjectPartitioner {
    fn name(&self) -> &str {
        "object"
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({ "workgroup": self.workgroup })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError> {
        check_sites(sites)?;
        Ok(WorkgroupLayout::from_groups(
            self.workgroup,
            sites_by_object(sites),
        ))
    }
}
