//! The paper's method (§4, ladder rung 6): per object, k-means with k = ceil(n_obj / W),
//! clusters capped at W (an oversized cluster is split into runs of W in Hilbert order,
//! every group padded with fillers). Lloyd's iterations run in linfa-clustering.
//!
//! Scaling choices (documented deviations, needed for 1920×1080 in seconds):
//! * linfa's k-means++ init is O(n·k²); instead the centroids are seeded with the means of
//!   consecutive Hilbert-ordered chunks of W hitpoints (`KMeansInit::Precomputed`).
//! * Lloyd over all k clusters of an object is O(n·k) per iteration; k-means runs instead
//!   inside spatial blocks of `clusters_per_block` consecutive Hilbert chunks (default 64),
//!   i.e. a cluster only competes with the ~64 clusters seeded around it. Blocks run in
//!   parallel.
//!
//! Because k-means does not control cluster sizes, clusters over W are split and clusters
//! under W are padded: this reproduces the paper's filler problem (33 % at 1920×1080).

use crate::curve::{sort_along, Curve};
use crate::layout::{check_sites, check_workgroup, sites_by_object, HitpointSite, WorkgroupLayout};
use crate::{PartitionError, Partitioner};
use linfa::prelude::*;
use linfa_clustering::{KMeans, KMeansInit};
use ndarray::Array2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Builder for [`KMeansPartitioner`].
#[derive(Clone, Debug)]
pub struct KMeansParams {
    workgroup: usize,
    seed: u64,
    max_n_iterations: u64,
    clusters_per_block: usize,
    tolerance: f64,
}

impl KMeansParams {
    /// Seed of the generator handed to linfa (the seeding itself is deterministic).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Lloyd iterations per block (default 10), at least 1.
    pub fn max_n_iterations(mut self, n: u64) -> Self {
        self.max_n_iterations = n;
        self
    }
    /// Clusters per k-means block (default 64), at least 1.
    pub fn clusters_per_block(mut self, n: usize) -> Self {
        self.clusters_per_block = n;
        self
    }
    /// Convergence tolerance relative to the object's bounding-box size (default 1e-5), > 0.
    pub fn tolerance(mut self, t: f64) -> Self {
        self.tolerance = t;
        self
    }
    /// Validates the parameters.
    pub fn build(self) -> Result<KMeansPartitioner, PartitionError> {
        check_workgroup(self.workgroup)?;
        let bad = |name: &str, value: String, expected: &str| PartitionError::InvalidParameter {
            name: name.into(),
            value,
            expected: expected.into(),
        };
        if self.max_n_iterations == 0 {
            return Err(bad("max_n_iterations", "0".into(), ">= 1"));
        }
        if self.clusters_per_block == 0 {
            return Err(bad("clusters_per_block", "0".into(), ">= 1"));
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return Err(bad(
                "tolerance",
                self.tolerance.to_string(),
                "finite and > 0",
            ));
        }
        Ok(KMeansPartitioner { p: self })
    }
}

/// Per-object k-means capped at W (the paper's clustering).
///
/// ```
/// use ppmlab_clustering::{synthetic, KMeansPartitioner, Partitioner};
/// let sites = synthetic::cornell_hitpoints(64, 56, 2.0);
/// let p = KMeansPartitioner::params(64).seed(7).max_n_iterations(20).build()?;
/// let layout = p.partition(&sites)?;
/// layout.validate(&sites)?;
/// // k-means cannot make clusters of exactly W: it leaves fillers (the paper's 33 %).
/// assert!(layout.fillers() > 0);
/// assert!(KMeansPartitioner::params(64).tolerance(-1.0).build().is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct KMeansPartitioner {
    p: KMeansParams,
}

impl KMeansPartitioner {
    /// Starts a builder for workgroup size `workgroup`.
    pub fn params(workgroup: usize) -> KMeansParams {
        KMeansParams {
            workgroup,
            seed: 0,
            max_n_iterations: 10,
            clusters_per_block: 64,
            tolerance: 1e-5,
        }
    }

    /// k-means over one block (hitpoints in Hilbert order, seeded by chunks of W); returns
    /// the clusters, members in Hilbert order.
    fn block(
        &self,
        sites: &[HitpointSite],
        m: &[u32],
        scale: f64,
        salt: u64,
    ) -> Result<Vec<Vec<u32>>, PartitionError> {
        let w = self.p.workgroup;
        let k = m.len().div_ceil(w);
        let pos = |i: u32| sites[i as usize].position.map(f64::from);
        let records = Array2::from_shape_fn((m.len(), 3), |(r, a)| pos(m[r])[a]);
        if k == 1 {
            return Ok(vec![m.to_vec()]);
        }
        let centroids = Array2::from_shape_fn((k, 3), |(c, a)| {
            let chunk = &m[c * w..((c + 1) * w).min(m.len())];
            chunk.iter().map(|&i| pos(i)[a]).sum::<f64>() / chunk.len() as f64
        });
        let rng = ChaCha8Rng::seed_from_u64(self.p.seed ^ salt.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let data = DatasetBase::from(records);
        let model = KMeans::params_with_rng(k, rng)
            .n_runs(1)
            .max_n_iterations(self.p.max_n_iterations)
            .tolerance((self.p.tolerance * scale).max(1e-12))
            .init_method(KMeansInit::Precomputed(centroids))
            .fit(&data)
            .map_err(|e| PartitionError::Backend(e.to_string()))?;
        let labels = model.predict(data.records());
        let mut clusters = vec![Vec::new(); k];
        for (&i, &l) in m.iter().zip(labels.iter()) {
            clusters[l].push(i);
        }
        clusters.retain(|c| !c.is_empty());
        Ok(clusters)
    }
}

impl Partitioner for KMeansPartitioner {
    fn name(&self) -> &str {
        "kmeans"
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({
            "workgroup": self.p.workgroup, "seed": self.p.seed,
            "max_n_iterations": self.p.max_n_iterations,
            "clusters_per_block": self.p.clusters_per_block, "tolerance": self.p.tolerance,
        })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError> {
        check_sites(sites)?;
        let mut objects = sites_by_object(sites);
        objects
            .par_iter_mut()
            .for_each(|(_, m)| sort_along(sites, m, Curve::Hilbert, 16));
        let block_len = self.p.clusters_per_block * self.p.workgroup;
        // (object, block members, object scale, salt)
        let mut blocks = Vec::new();
        for (o, m) in &objects {
            let (lo, hi) = crate::layout::bounds_of(sites, m);
            let scale = (0..3)
                .map(|a| (hi[a] - lo[a]) as f64)
                .fold(0.0, f64::max)
                .max(1e-30);
            for (b, chunk) in m.chunks(block_len).enumerate() {
                blocks.push((*o, chunk, scale, ((*o as u64) << 32) ^ b as u64));
            }
        }
        let clustered: Vec<Vec<Vec<u32>>> = blocks
            .par_iter()
            .map(|&(_, m, scale, salt)| self.block(sites, m, scale, salt))
            .collect::<Result<_, _>>()?;
        let groups = blocks
            .iter()
            .zip(clustered)
            .flat_map(|(b, cs)| cs.into_iter().map(move |c| (b.0, c)))
            .collect();
        Ok(WorkgroupLayout::from_groups(self.p.workgroup, groups))
    }
}
