//! Size-constrained ("balanced") k-means: per object, groups of exactly W (one partial group
//! per object), minimising the within-group sum of squared distances.
//!
//! Exact balanced k-means is an assignment problem per iteration: Malinen & Fränti 2014
//! (Hungarian algorithm, O(n³)) or Bradley, Bennett & Demiriz 2000 (constrained k-means as
//! min-cost flow) — both too slow for 2M hitpoints. This is a scalable approximation:
//! start from Hilbert-ordered chunks of W, then `rounds` rounds of
//! 1. centroid update (Lloyd step), and
//! 2. pairwise size-preserving reassignment between neighbouring clusters (Hilbert
//!    neighbours at stride 1 and 2, pairs disjoint so they run in parallel): the union of two
//!    clusters is sorted by d²(p, c_a) − d²(p, c_b) and the first |A| points go to A, which
//!    is the exact optimum of the two-cluster capacitated assignment for fixed centroids, so
//!    the SSE never increases.

use crate::curve::{sort_along, Curve};
use crate::layout::{check_sites, check_workgroup, sites_by_object, HitpointSite, WorkgroupLayout};
use crate::{PartitionError, Partitioner};
use rayon::prelude::*;

/// Builder for [`BalancedKMeansPartitioner`].
#[derive(Clone, Debug)]
pub struct BalancedKMeansParams {
    workgroup: usize,
    rounds: usize,
}

impl BalancedKMeansParams {
    /// Rounds of centroid update + pairwise reassignment (default 12; 0 = plain Hilbert chunks).
    pub fn rounds(mut self, rounds: usize) -> Self {
        self.rounds = rounds;
        self
    }
    /// Validates the parameters.
    pub fn build(self) -> Result<BalancedKMeansPartitioner, PartitionError> {
        check_workgroup(self.workgroup)?;
        if self.rounds > 10_000 {
            return Err(PartitionError::InvalidParameter {
                name: "rounds".into(),
                value: self.rounds.to_string(),
                expected: "<= 10000".into(),
            });
        }
        Ok(BalancedKMeansPartitioner {
            workgroup: self.workgroup,
            rounds: self.rounds,
        })
    }
}

/// Balanced k-means with groups of exactly W.
#[derive(Clone, Debug)]
pub struct BalancedKMeansPartitioner {
    workgroup: usize,
    rounds: usize,
}

fn centroid(sites: &[HitpointSite], m: &[u32]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for &i in m {
        for (a, v) in c.iter_mut().enumerate() {
            *v += sites[i as usize].position[a] as f64;
        }
    }
    c.map(|v| v / m.len().max(1) as f64)
}

fn d2(p: [f32; 3], c: [f64; 3]) -> f64 {
    (0..3).map(|a| (p[a] as f64 - c[a]).powi(2)).sum()
}

/// Optimal size-preserving split of `a ∪ b` between their (fixed) centroids.
pub(crate) fn reassign_pair(sites: &[HitpointSite], a: &mut Vec<u32>, b: &mut Vec<u32>) {
    let (ca, cb) = (centroid(sites, a), centroid(sites, b));
    let na = a.len();
    let mut u: Vec<(f64, u32)> = a
        .iter()
        .chain(b.iter())
        .map(|&i| {
            let p = sites[i as usize].position;
            (d2(p, ca) - d2(p, cb), i)
        })
        .collect();
    u.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    a.clear();
    b.clear();
    a.extend(u[..na].iter().map(|x| x.1));
    b.extend(u[na..].iter().map(|x| x.1));
}

impl BalancedKMeansPartitioner {
    /// Starts a builder for workgroup size `workgroup`.
    pub fn params(workgroup: usize) -> BalancedKMeansParams {
        BalancedKMeansParams {
            workgroup,
            rounds: 12,
        }
    }

    fn object(&self, sites: &[HitpointSite], m: &mut [u32]) -> Vec<Vec<u32>> {
        sort_along(sites, m, Curve::Hilbert, 16);
        let mut cl: Vec<Vec<u32>> = m.chunks(self.workgroup).map(|c| c.to_vec()).collect();
        for r in 0..self.rounds {
            let s = 1 + (r / 2) % 2; // stride 1, 1, 2, 2, 1, 1, ...
            let off = (r % 2) * s;
            if cl.len() <= off + s {
                continue;
            }
            cl[off..].par_chunks_mut(2 * s).for_each(|blk| {
                for j in 0..s {
                    if j + s < blk.len() {
                        let (x, y) = blk.split_at_mut(j + s);
                        reassign_pair(sites, &mut x[j], &mut y[0]);
                    }
                }
            });
        }
        cl
    }
}

impl Partitioner for BalancedKMeansPartitioner {
    fn name(&self) -> &str {
        "balanced-kmeans"
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({ "workgroup": self.workgroup, "rounds": self.rounds })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError> {
        check_sites(sites)?;
        let groups = sites_by_object(sites)
            .into_par_iter()
            .flat_map_iter(|(o, mut m)| self.object(sites, &mut m).into_iter().map(move |c| (o, c)))
            .collect();
        Ok(WorkgroupLayout::from_groups(self.workgroup, groups))
    }
}
