//! Evolutionary search for compact workgroups — the paper's future work ("find a better
//! clustering than k-means, for instance by evolutionary search").
//!
//! Algorithm: a (1+1)-evolutionary algorithm with local, memetic variation (cf. Eiben &
//! Smith, "Introduction to Evolutionary Computing", 2015, ch. 10 on memetic algorithms),
//! seeded from the Hilbert layout. The genome is the assignment of hitpoints to the groups
//! of their object. A mutation picks a random group g and one of its spatial neighbours h
//! (same object, nearest centroids) and applies one operator to the pair:
//! * boundary swap — exchange g's hitpoint furthest towards h with h's furthest towards g;
//! * random swap — exchange two random members (exploration);
//! * move — move g's hitpoint nearest to h into h when h has a free slot (a group emptied
//!   this way disappears, which removes W fillers);
//! * re-split — re-split g ∪ h by bisection at the median, sizes kept, trying all 3 axes;
//! * rebalance — size-preserving two-centroid reassignment (see `balanced_kmeans`).
//!
//! Fitness (lower is better), per real hitpoint:
//! `(Σ_g W·c_g + filler_weight · fillers) / real`, where c_g is the number of grid cells
//! overlapped by group g's box grown by its largest radius (predicted distance tests under a
//! uniform photon density), or the number of photons in those cells when a
//! [`PhotonCellCounts`] map is given. Fitness is a sum over groups, so a mutation is scored
//! by re-evaluating only g and h; it is kept when it does not increase the fitness
//! (elitism: the result is never worse than the start). One generation = `proposals`
//! mutations (default: one per group). Run by generations, the result depends on the seed
//! only; a time budget stops it early.

pub mod objective;

use crate::balanced_kmeans::reassign_pair;
use crate::bisection::split_at_median;
use crate::curve::{sort_along, Curve};
use crate::grid::ObjectGrid;
use crate::layout::{check_sites, check_workgroup, sites_by_object, HitpointSite, WorkgroupLayout};
use crate::stats::{complete_grids, group_cell_range, PhotonCellCounts};
use crate::{PartitionError, Partitioner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::sync::Mutex;
use std::time::Instant;

/// What one run of the evolutionary partitioner did.
#[derive(Clone, Debug, Default, Serialize)]
pub struct EvolutionReport {
    /// Fitness of the start (index 0) and after every generation.
    pub history: Vec<f64>,
    /// Seconds since the start of the search at each `history` entry.
    pub history_s: Vec<f64>,
    /// Fitness of the Hilbert start layout.
    pub start_fitness: f64,
    /// Fitness of the returned layout.
    pub best_fitness: f64,
    /// Generations run.
    pub generations: usize,
    /// Mutations tried.
    pub proposals: u64,
    /// Mutations kept.
    pub accepted: u64,
    /// Wall-clock seconds of the search.
    pub elapsed_s: f64,
}

/// Builder for [`EvolutionaryPartitioner`].
#[derive(Clone, Debug)]
pub struct EvolutionaryParams {
    workgroup: usize,
    seed: u64,
    generations: usize,
    time_budget_s: Option<f64>,
    grid_divisions: u32,
    filler_weight: f64,
    proposals: Option<usize>,
    neighbours: usize,
    grids: Option<Vec<ObjectGrid>>,
    photons: Option<PhotonCellCounts>,
}

impl EvolutionaryParams {
    /// Random seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Generation budget (default 100).
    pub fn generations(mut self, g: usize) -> Self {
        self.generations = g;
        self
    }
    /// Wall-clock budget in seconds (stops early; the result then depends on timing).
    pub fn time_budget_s(mut self, s: f64) -> Self {
        self.time_budget_s = Some(s);
        self
    }
    /// Grid division factor n of the fitness grids (default 32; ignored with explicit grids).
    pub fn grid_divisions(mut self, n: u32) -> Self {
        self.grid_divisions = n;
        self
    }
    /// Cost of one filler slot in the fitness, in cell (or photon) units (default 1).
    pub fn filler_weight(mut self, w: f64) -> Self {
        self.filler_weight = w;
        self
    }
    /// Mutations per generation (default: one per group).
    pub fn proposals_per_generation(mut self, p: usize) -> Self {
        self.proposals = Some(p);
        self
    }
    /// Candidate neighbours per group (default 6).
    pub fn neighbours(mut self, k: usize) -> Self {
        self.neighbours = k;
        self
    }
    /// Per-object grids (indexed by object id) instead of grids from the hitpoints' boxes.
    pub fn grids(mut self, grids: Vec<ObjectGrid>) -> Self {
        self.grids = Some(grids);
        self
    }
    /// Photon-weighted fitness: photons per cell (its grids are then used).
    pub fn photon_counts(mut self, counts: PhotonCellCounts) -> Self {
        self.photons = Some(counts);
        self
    }
    /// Validates the parameters.
    pub fn build(self) -> Result<EvolutionaryPartitioner, PartitionError> {
        check_workgroup(self.workgroup)?;
        let bad = |name: &str, value: String, expected: &str| {
            Err(PartitionError::InvalidParameter {
                name: name.into(),
                value,
                expected: expected.into(),
            })
        };
        if self.generations == 0 {
            return bad("generations", "0".into(), ">= 1");
        }
        if let Some(t) = self.time_budget_s {
            if !(t > 0.0 && t.is_finite()) {
                return bad("time_budget_s", t.to_string(), "finite and > 0");
            }
        }
        if !(1..=crate::grid::MAX_DIVISIONS).contains(&self.grid_divisions) {
            return bad(
                "grid_divisions",
                self.grid_divisions.to_string(),
                "1..=1024",
            );
        }
        if !(self.filler_weight >= 0.0 && self.filler_weight.is_finite()) {
            return bad(
                "filler_weight",
                self.filler_weight.to_string(),
                "finite and >= 0",
            );
        }
        if self.proposals == Some(0) {
            return bad("proposals_per_generation", "0".into(), ">= 1");
        }
        if self.neighbours == 0 {
            return bad("neighbours", "0".into(), ">= 1");
        }
        Ok(EvolutionaryPartitioner {
            p: self,
            last: Mutex::new(None),
        })
    }
}

/// Evolutionary partitioner (see the module documentation).
#[derive(Debug)]
pub struct EvolutionaryPartitioner {
    p: EvolutionaryParams,
    last: Mutex<Option<EvolutionReport>>,
}

/// Search state: groups per object with their costs.
struct State<'a> {
    sites: &'a [HitpointSite],
    grids: Vec<ObjectGrid>,
    photons: Option<&'a PhotonCellCounts>,
    w: usize,
    filler_weight: f64,
    object: Vec<u32>,
    groups: Vec<Vec<u32>>,
    cost: Vec<f64>,
}

impl State<'_> {
    fn group_cost(&self, object: u32, m: &[u32]) -> f64 {
        if m.is_empty() {
            return 0.0;
        }
        let grid = &self.grids[object as usize];
        let (lo, hi) = group_cell_range(grid, self.sites, m);
        let c = match self.photons {
            Some(p) => p.count_in(object, lo, hi) as f64,
            None => ObjectGrid::range_len(lo, hi) as f64,
        };
        self.w as f64 * c + self.filler_weight * (self.w - m.len()) as f64
    }
    fn total(&self) -> f64 {
        let real: usize = self.groups.iter().map(Vec::len).sum();
        self.cost.iter().sum::<f64>() / real.max(1) as f64
    }
    fn centroid(&self, m: &[u32]) -> [f32; 3] {
        let mut c = [0.0f32; 3];
        for &i in m {
            for (a, v) in c.iter_mut().enumerate() {
                *v += self.sites[i as usize].position[a];
            }
        }
        c.map(|v| v / m.len().max(1) as f32)
    }
    /// Up to `k` nearest groups (by centroid) of the same object within ±32 in group order.
    fn neighbour_lists(&self, k: usize) -> Vec<Vec<usize>> {
        let cent: Vec<[f32; 3]> = self.groups.iter().map(|m| self.centroid(m)).collect();
        let n = self.groups.len();
        (0..n)
            .map(|g| {
                let mut cand: Vec<(f32, usize)> = (g.saturating_sub(32)..(g + 33).min(n))
                    .filter(|&h| {
                        h != g && self.object[h] == self.object[g] && !self.groups[h].is_empty()
                    })
                    .map(|h| ((0..3).map(|a| (cent[g][a] - cent[h][a]).powi(2)).sum(), h))
                    .collect();
                cand.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                cand.into_iter().take(k).map(|c| c.1).collect()
            })
            .collect()
    }
    /// Applies operator `op` to the pair (g, h) in place.
    fn mutate(&self, op: u32, a: &mut Vec<u32>, b: &mut Vec<u32>, rng: &mut ChaCha8Rng) {
        let pos = |i: u32| self.sites[i as usize].position;
        let toward = |m: &[u32], d: [f32; 3], sign: f32| -> usize {
            let proj = |i: u32| sign * (0..3).map(|x| pos(i)[x] * d[x]).sum::<f32>();
            (0..m.len())
                .max_by(|&x, &y| proj(m[x]).total_cmp(&proj(m[y])))
                .unwrap_or(0)
        };
        match op {
            0 => {
                let (ca, cb) = (self.centroid(a), self.centroid(b));
                let d = [0, 1, 2].map(|x| cb[x] - ca[x]);
                let (ia, ib) = (toward(a, d, 1.0), toward(b, d, -1.0));
                std::mem::swap(&mut a[ia], &mut b[ib]);
            }
            1 => {
                let (ia, ib) = (rng.gen_range(0..a.len()), rng.gen_range(0..b.len()));
                std::mem::swap(&mut a[ia], &mut b[ib]);
            }
            2 if b.len() < self.w => {
                let (ca, cb) = (self.centroid(a), self.centroid(b));
                let ia = toward(a, [0, 1, 2].map(|x| cb[x] - ca[x]), 1.0);
                b.push(a.swap_remove(ia));
            }
            3 => {
                let na = a.len();
                let mut u: Vec<u32> = a.iter().chain(b.iter()).copied().collect();
                split_at_median(self.sites, &mut u, na);
                a.clear();
                b.clear();
                a.extend_from_slice(&u[..na]);
                b.extend_from_slice(&u[na..]);
            }
            _ => reassign_pair(self.sites, a, b),
        }
    }
}

impl EvolutionaryPartitioner {
    /// Starts a builder for workgroup size `workgroup`.
    pub fn params(workgroup: usize) -> EvolutionaryParams {
        EvolutionaryParams {
            workgroup,
            seed: 0,
            generations: 100,
            time_budget_s: None,
            grid_divisions: 32,
            filler_weight: 1.0,
            proposals: None,
            neighbours: 6,
            grids: None,
            photons: None,
        }
    }

    /// Fitness history of the last run (empty before the first run).
    pub fn fitness_history(&self) -> Vec<f64> {
        self.last_report().map(|r| r.history).unwrap_or_default()
    }

    /// Report of the last run.
    pub fn last_report(&self) -> Option<EvolutionReport> {
        self.last.lock().ok().and_then(|r| r.clone())
    }

    fn state<'a>(&'a self, sites: &'a [HitpointSite], groups: Vec<(u32, Vec<u32>)>) -> State<'a> {
        let n = self.p.grid_divisions;
        let grids = match (&self.p.photons, &self.p.grids) {
            (Some(c), _) => complete_grids(c.grids(), sites, n),
            (None, Some(g)) => complete_grids(g, sites, n),
            (None, None) => crate::stats::grids_from_sites(sites, n),
        };
        let mut s = State {
            sites,
            grids,
            photons: self.p.photons.as_ref(),
            w: self.p.workgroup,
            filler_weight: self.p.filler_weight,
            object: groups.iter().map(|g| g.0).collect(),
            groups: groups.into_iter().map(|g| g.1).collect(),
            cost: Vec::new(),
        };
        s.cost = (0..s.groups.len())
            .map(|g| s.group_cost(s.object[g], &s.groups[g]))
            .collect();
        s
    }

    /// This partitioner's fitness of any layout of `sites` (lower is better).
    pub fn fitness(&self, layout: &WorkgroupLayout, sites: &[HitpointSite]) -> f64 {
        let groups = (0..layout.groups.len())
            .map(|g| (layout.groups[g].object, layout.members(g).to_vec()))
            .collect();
        self.state(sites, groups).total()
    }

    /// Runs the search and also returns its report.
    pub fn partition_with_report(
        &self,
        sites: &[HitpointSite],
    ) -> Result<(WorkgroupLayout, EvolutionReport), PartitionError> {
        check_sites(sites)?;
        let t0 = Instant::now();
        let w = self.p.workgroup;
        let mut start = sites_by_object(sites);
        for (_, m) in start.iter_mut() {
            sort_along(sites, m, Curve::Hilbert, 16);
        }
        let split: Vec<(u32, Vec<u32>)> = start
            .iter()
            .flat_map(|(o, m)| m.chunks(w).map(move |c| (*o, c.to_vec())))
            .collect();
        let mut s = self.state(sites, split);
        let start_fitness = s.total();
        let mut rep = EvolutionReport {
            history: vec![start_fitness],
            history_s: vec![t0.elapsed().as_secs_f64()],
            start_fitness,
            ..Default::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(self.p.seed);
        let proposals = self.p.proposals.unwrap_or(s.groups.len().max(1));
        let real = sites.len() as f64;
        let mut sum: f64 = s.cost.iter().sum();
        for _gen in 0..self.p.generations {
            if self
                .p
                .time_budget_s
                .is_some_and(|b| t0.elapsed().as_secs_f64() >= b)
            {
                break;
            }
            let nb = s.neighbour_lists(self.p.neighbours);
            for _ in 0..proposals {
                let g = rng.gen_range(0..s.groups.len());
                if nb[g].is_empty() || s.groups[g].is_empty() {
                    continue;
                }
                let h = nb[g][rng.gen_range(0..nb[g].len())];
                if s.groups[h].is_empty() {
                    continue;
                }
                let op = rng.gen_range(0..5u32);
                let (mut a, mut b) = (s.groups[g].clone(), s.groups[h].clone());
                s.mutate(op, &mut a, &mut b, &mut rng);
                let (ca, cb) = (s.group_cost(s.object[g], &a), s.group_cost(s.object[h], &b));
                let delta = ca + cb - s.cost[g] - s.cost[h];
                rep.proposals += 1;
                if delta <= 0.0 {
                    rep.accepted += 1;
                    sum += delta;
                    (s.groups[g], s.groups[h], s.cost[g], s.cost[h]) = (a, b, ca, cb);
                }
            }
            rep.generations += 1;
            rep.history.push(sum / real);
            rep.history_s.push(t0.elapsed().as_secs_f64());
        }
        let best = s.total();
        rep.best_fitness = best;
        rep.elapsed_s = t0.elapsed().as_secs_f64();
        let layout = if best <= start_fitness {
            WorkgroupLayout::from_groups(w, s.object.iter().copied().zip(s.groups).collect())
        } else {
            rep.best_fitness = start_fitness; // elitism (cannot happen: moves never increase it)
            WorkgroupLayout::from_groups(w, start)
        };
        if let Ok(mut l) = self.last.lock() {
            *l = Some(rep.clone());
        }
        Ok((layout, rep))
    }
}

impl Partitioner for EvolutionaryPartitioner {
    fn name(&self) -> &str {
        "evolutionary"
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({
            "workgroup": self.p.workgroup, "seed": self.p.seed, "generations": self.p.generations,
            "time_budget_s": self.p.time_budget_s, "grid_divisions": self.p.grid_divisions,
            "filler_weight": self.p.filler_weight, "proposals_per_generation": self.p.proposals,
            "neighbours": self.p.neighbours, "explicit_grids": self.p.grids.is_some(),
            "photon_weighted": self.p.photons.is_some(),
        })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError> {
        self.partition_with_report(sites).map(|r| r.0)
    }
}
