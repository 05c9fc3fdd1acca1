// Kept whole (≈ 450 lines): the parameters, their validation into typed errors and the driver
// that runs them are one linfa-style builder; the genome, variation, search and objectives live
// beside it in this folder.

//! Evolutionary search for compact workgroups — the paper's future work ("find a better
//! clustering than k-means, for instance by evolutionary search").
//!
//! The genome is the assignment of hitpoints to the groups of their object, started from the
//! Hilbert, bisection and Morton layouts ([`SEED_LAYOUTS`]). Two searches ([`SearchStrategy`]):
//! * **(μ+λ)** (the default; Beyer & Schwefel, "Evolution strategies", Natural Computing 1,
//!   2002): λ offspring per generation, each a random parent recombined with another parent
//!   — by partition crossover when both descend from one layout (the workgroups where they
//!   differ split into independent components of neighbouring groups, each taken from the
//!   other parent when not worse), else over a region of neighbouring workgroups (the child
//!   takes the other parent's groups that lie wholly in it) — and then improved by local
//!   mutations of neighbouring pairs; the best offspring then absorbs the other offspring's
//!   improvements by partition crossover —
//!   a memetic algorithm (Eiben & Smith, "Introduction to Evolutionary Computing", 2015,
//!   ch. 10); the μ best of parents and offspring survive;
//! * **(1+1)** climber: one individual (the best seed layout), mutations kept when not worse.
//!
//! Mutations (`variation.rs`) pick a random group g and one of its spatial neighbours h (same
//! object, nearest centroids): boundary swap, random swap, move (a group emptied this way
//! disappears, which removes W fillers), re-split at the median, two-centroid rebalance.
//!
//! Fitness (lower is better, `objective.rs`), a sum over groups so that a variation re-costs
//! only the groups it changes: by default, per real hitpoint,
//! `(Σ_g W·c_g + filler_weight · fillers) / real`, where c_g is the number of grid cells
//! overlapped by group g's box grown by its largest radius (or the photons in those cells
//! when a [`PhotonCellCounts`] map is given); or, with [`EvolutionaryParams::model`], the GPU
//! model's predicted gather time of a rung for a profile, counted exactly on one iteration's
//! photons. Variations are kept when they do not increase the fitness and selection is
//! elitist, so the result is never worse than the start. One generation = `proposals`
//! variations (default: one per group) in either search, so budgets compare. Run by
//! generations, the result depends on the seed only; a time budget stops it early.

mod genome;
pub mod objective;
mod search;
mod variation;

use crate::bisection::bisect;
use crate::curve::{sort_along, Curve};
use crate::grid::ObjectGrid;
use crate::layout::{check_sites, check_workgroup, sites_by_object, HitpointSite, WorkgroupLayout};
use crate::stats::{complete_grids, PhotonCellCounts};
use crate::{PartitionError, Partitioner};
use genome::Genome;
pub use objective::ModelTarget;
use objective::{ModelObjective, Objective, ProxyObjective};
use search::Budget;
use serde::Serialize;
use std::sync::Mutex;
use std::time::Instant;

/// The layouts the search starts from: the (1+1) climber from the best of them under the
/// objective, the population from all of them (cycled to μ parents, the best first).
pub const SEED_LAYOUTS: [&str; 3] = ["hilbert", "bisection", "morton"];

/// The groups of seed layout `name` (per-object Hilbert or Morton order cut into runs of W,
/// or recursive bisection into leaves of W).
fn seed_groups(sites: &[HitpointSite], w: usize, name: &str) -> Vec<(u32, Vec<u32>)> {
    let mut by_object = sites_by_object(sites);
    for (_, m) in by_object.iter_mut() {
        match name {
            "hilbert" => sort_along(sites, m, Curve::Hilbert, 16),
            "morton" => sort_along(sites, m, Curve::Morton, 10),
            _ => bisect(sites, m, w),
        }
    }
    by_object
        .iter()
        .flat_map(|(o, m)| m.chunks(w).map(move |c| (*o, c.to_vec())))
        .collect()
}

/// Which search runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum SearchStrategy {
    /// One individual, mutations kept when not worse.
    OnePlusOne,
    /// μ parents, λ offspring per generation, recombination with probability `crossover`.
    MuPlusLambda {
        /// Parents kept.
        mu: usize,
        /// Offspring per generation.
        lambda: usize,
        /// Probability that an offspring is recombined with a second parent.
        crossover: f64,
    },
}

impl SearchStrategy {
    /// The default population search: μ = 4, λ = 8, crossover 0.5.
    pub const DEFAULT_POPULATION: SearchStrategy = SearchStrategy::MuPlusLambda {
        mu: 4,
        lambda: 8,
        crossover: 0.5,
    };

    /// "(1+1)" or "(μ+λ)" with the numbers.
    pub fn label(&self) -> String {
        match self {
            SearchStrategy::OnePlusOne => "(1+1)".into(),
            SearchStrategy::MuPlusLambda { mu, lambda, .. } => format!("({mu}+{lambda})"),
        }
    }
}

/// What one run of the evolutionary partitioner did.
#[derive(Clone, Debug, Default, Serialize)]
pub struct EvolutionReport {
    /// Best fitness of the start (index 0) and after every generation.
    pub history: Vec<f64>,
    /// Seconds since the start of the search at each `history` entry.
    pub history_s: Vec<f64>,
    /// Fitness of the best seed layout (the start of the climber, the first parent of the
    /// population).
    pub start_fitness: f64,
    /// Which of [`SEED_LAYOUTS`] that was.
    pub start_layout: String,
    /// Fitness of the returned layout.
    pub best_fitness: f64,
    /// Generations run.
    pub generations: usize,
    /// Mutations tried.
    pub proposals: u64,
    /// Mutations kept.
    pub accepted: u64,
    /// Recombinations tried ((μ+λ) only).
    pub crossovers: u64,
    /// Recombinations kept.
    pub crossovers_accepted: u64,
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
    strategy: SearchStrategy,
    model: Option<ModelTarget>,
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
    /// Variations per generation (default: one per group).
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
    /// The search (default [`SearchStrategy::DEFAULT_POPULATION`]).
    pub fn strategy(mut self, s: SearchStrategy) -> Self {
        self.strategy = s;
        self
    }
    /// Minimise the GPU model's predicted time of `target` instead of the cell proxy.
    pub fn model(mut self, target: ModelTarget) -> Self {
        self.model = Some(target);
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
        if let SearchStrategy::MuPlusLambda {
            mu,
            lambda,
            crossover,
        } = self.strategy
        {
            if mu == 0 || lambda == 0 {
                return bad("mu, lambda", format!("{mu}, {lambda}"), ">= 1 each");
            }
            if !(0.0..=1.0).contains(&crossover) {
                return bad(
                    "crossover",
                    crossover.to_string(),
                    "a probability in [0, 1]",
                );
            }
        }
        if let Some(m) = &self.model {
            if !m.rung.needs_layout() {
                return bad(
                    "model rung",
                    m.rung.name().into(),
                    "a rung that reads the layout",
                );
            }
            if m.rung.follows_r() {
                // Its grids are re-derived from each layout's radius sums; the objective
                // re-counts changed groups on fixed grids.
                return bad(
                    "model rung",
                    m.rung.name().into(),
                    "a rung whose grids do not follow the layout (not grid-adaptive)",
                );
            }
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
            strategy: SearchStrategy::DEFAULT_POPULATION,
            model: None,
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

    fn proxy<'a>(&'a self, sites: &'a [HitpointSite]) -> ProxyObjective<'a> {
        let n = self.p.grid_divisions;
        let grids = match (&self.p.photons, &self.p.grids) {
            (Some(c), _) => complete_grids(c.grids(), sites, n),
            (None, Some(g)) => complete_grids(g, sites, n),
            (None, None) => crate::stats::grids_from_sites(sites, n),
        };
        ProxyObjective {
            sites,
            grids,
            photons: self.p.photons.as_ref(),
            w: self.p.workgroup,
            filler_weight: self.p.filler_weight,
        }
    }

    fn model_objective<'a>(
        &'a self,
        sites: &'a [HitpointSite],
        t: &'a ModelTarget,
    ) -> Result<ModelObjective<'a>, PartitionError> {
        ModelObjective::new(sites, t, self.p.workgroup).map_err(|e| {
            PartitionError::InvalidParameter {
                name: "model".into(),
                value: e,
                expected: "photons and grids for every object of the hitpoints".into(),
            }
        })
    }

    /// This partitioner's fitness of any layout of `sites` (lower is better): the proxy's, or
    /// the predicted ms with a model target.
    pub fn fitness(&self, layout: &WorkgroupLayout, sites: &[HitpointSite]) -> f64 {
        let groups: Vec<(u32, Vec<u32>)> = (0..layout.groups.len())
            .map(|g| (layout.groups[g].object, layout.members(g).to_vec()))
            .collect();
        match &self.p.model {
            Some(t) => self.model_objective(sites, t).map_or(f64::INFINITY, |o| {
                Genome::new(&o, sites.len(), groups).score
            }),
            None => Genome::new(&self.proxy(sites), sites.len(), groups).score,
        }
    }

    /// Runs the search and also returns its report.
    pub fn partition_with_report(
        &self,
        sites: &[HitpointSite],
    ) -> Result<(WorkgroupLayout, EvolutionReport), PartitionError> {
        check_sites(sites)?;
        let r = match &self.p.model {
            Some(t) => self.search(&self.model_objective(sites, t)?, sites),
            None => self.search(&self.proxy(sites), sites),
        };
        if let Ok(mut l) = self.last.lock() {
            *l = Some(r.1.clone());
        }
        Ok(r)
    }

    fn search<O: Objective>(
        &self,
        obj: &O,
        sites: &[HitpointSite],
    ) -> (WorkgroupLayout, EvolutionReport) {
        let t0 = Instant::now();
        let w = self.p.workgroup;
        let mut seeds: Vec<Genome<O>> = SEED_LAYOUTS
            .iter()
            .map(|&name| Genome::new(obj, sites.len(), seed_groups(sites, w, name)))
            .collect();
        let best_seed = (0..seeds.len())
            .min_by(|&a, &b| seeds[a].score.total_cmp(&seeds[b].score))
            .unwrap_or(0);
        let x = seeds[best_seed].clone();
        let mut rep = EvolutionReport {
            history: vec![x.score],
            history_s: vec![t0.elapsed().as_secs_f64()],
            start_fitness: x.score,
            start_layout: SEED_LAYOUTS[best_seed].into(),
            ..Default::default()
        };
        let b = Budget {
            w,
            generations: self.p.generations,
            proposals: self.p.proposals.unwrap_or(x.groups.len().max(1)),
            neighbours: self.p.neighbours,
            time_budget_s: self.p.time_budget_s,
            t0,
        };
        let seed = self.p.seed;
        let best = match self.p.strategy {
            SearchStrategy::OnePlusOne => search::one_plus_one(obj, sites, x, &b, seed, &mut rep),
            SearchStrategy::MuPlusLambda {
                mu,
                lambda,
                crossover,
            } => {
                // The best seed first, then the others in turn, up to μ parents.
                seeds.swap(0, best_seed);
                let parents = (0..mu).map(|i| seeds[i % seeds.len()].clone()).collect();
                search::mu_plus_lambda(obj, sites, parents, &b, seed, lambda, crossover, &mut rep)
            }
        };
        rep.best_fitness = best.score;
        rep.elapsed_s = t0.elapsed().as_secs_f64();
        (best.layout(w), rep)
    }
}

impl Partitioner for EvolutionaryPartitioner {
    fn name(&self) -> &str {
        match self.p.strategy {
            SearchStrategy::OnePlusOne => "evolutionary-climber",
            SearchStrategy::MuPlusLambda { .. } => "evolutionary",
        }
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({
            "workgroup": self.p.workgroup, "seed": self.p.seed, "generations": self.p.generations,
            "time_budget_s": self.p.time_budget_s, "grid_divisions": self.p.grid_divisions,
            "filler_weight": self.p.filler_weight, "proposals_per_generation": self.p.proposals,
            "neighbours": self.p.neighbours, "explicit_grids": self.p.grids.is_some(),
            "photon_weighted": self.p.photons.is_some(), "strategy": self.p.strategy,
            "model": self.p.model.as_ref().map(|m| serde_json::json!({
                "profile": m.profile.name, "rung": m.rung.name(), "manual": m.manual,
                "photons": m.photons.len(),
            })),
        })
    }
    fn partition(&self, sites: &[HitpointSite]) -> Result<WorkgroupLayout, PartitionError> {
        self.partition_with_report(sites).map(|r| r.0)
    }
}
