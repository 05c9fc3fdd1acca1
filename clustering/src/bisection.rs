//! Recursive coordinate bisection (Berger & Bokhari 1987; Simon 1991): per object, split the
//! hitpoints at the median of the longest axis of their bounding box, recursively, into
//! leaves of at most W. The split point is rounded to a multiple of W so that the left part
//! always fills whole workgroups: at most one partial workgroup per object.

use crate::layout::{
    bounds_of, check_sites, check_workgroup, sites_by_object, HitpointSite, WorkgroupLayout,
};
use crate::{PartitionError, Partitioner};
use rayon::prelude::*;

/// Builder for [`BisectionPartitioner`].
#[derive(Clone, Debug)]
pub struct BisectionParams {
    workgroup: usize,
}

impl BisectionParams {
    /// Validates the parameters.
    pub fn build(self) -> Result<BisectionPartitioner, PartitionError> {
        check_workgroup(self.workgroup)?;
        Ok(BisectionPartitioner {
            workgroup: self.workgroup,
        })
    }
}

/// Recursive coordinate bisection into leaves of W.
///
/// ```
/// use ppmlab_clustering::{synthetic, BisectionPartitioner, Partitioner};
/// let sites = synthetic::cornell_hitpoints(64, 56, 2.0);
/// let layout = BisectionPartitioner::params(32).build()?.partition(&sites)?;
/// layout.validate(&sites)?;
/// // At most one partial workgroup per object (the synthetic room has 7 objects).
/// assert!(layout.fillers() < 7 * 32);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct BisectionPartitioner {
    workgroup: usize,
}

impl BisectionPartitioner {
    /// Starts a builder for workgroup size `workgroup`.
    pub fn params(workgroup: usize) -> BisectionParams {
        BisectionParams { workgroup }
    }
}

/// Splits `m` into a prefix of `k` and the rest along the longest axis of its box
/// (ties broken by hitpoint index, so the result is deterministic).
pub(crate) fn split_at_median(sites: &[HitpointSite], m: &mut [u32], k: usize) {
    let (lo, hi) = bounds_of(sites, m);
    let axis = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(0);
    m.select_nth_unstable_by(k, |&i, &j| {
        let (a, b) = (
            sites[i as usize].position[axis],
            sites[j as usize].position[axis],
        );
        a.total_cmp(&b).then(i.cmp(&j))
    });
}

/// Orders `m` so that consecutive runs of `w` are the bisection leaves.
pub(crate) fn bisect(sites: &[HitpointSite], m: &mut [u32], w: usize) {
    bisect_nested(sites, m, &[w]);
}

/// Orders `m` so that consecutive runs of each width of `widths` (ascending, each dividing the
/// next), counted from `m`'s first, are bisection subtrees: it splits at multiples of the
/// widest width below `m.len()`, so a run of 16 holds leaves of 8, which hold leaves of 4; `m`
/// of at most the narrowest width stays as it is.
pub(crate) fn bisect_nested(sites: &[HitpointSite], m: &mut [u32], widths: &[usize]) {
    let Some(&w) = widths.iter().rev().find(|&&w| w < m.len()) else {
        return;
    };
    let k = (m.len().div_ceil(2 * w) * w).clamp(w, m.len() - 1);
    split_at_median(sites, m, k);
    let (left, right) = m.split_at_mut(k);
    if m_len_big(left.len()) {
        rayon::join(
            || bisect_nested(sites, left, widths),
            || bisect_nested(sites, right, widths),
        );
    } else {
        bisect_nested(sites, left, widths);
        bisect_nested(sites, right, widths);
    }
}

fn m_len_big(n: usize) -> bool {
    n > 1 << 14
}

impl Partitioner for BisectionPartitioner {
    fn name(&self) -> &str {
        "bisection"
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({ "workgroup": self.workgroup })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError> {
        check_sites(sites)?;
        let mut groups = sites_by_object(sites);
        groups
            .par_iter_mut()
            .for_each(|(_, m)| bisect(sites, m, self.workgroup));
        Ok(WorkgroupLayout::from_groups(self.workgroup, groups))
    }
}
