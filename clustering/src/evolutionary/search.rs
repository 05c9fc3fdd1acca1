//! The two searches over [`Genome`]s: the (1+1) climber and the (μ+λ) population search.
//! Both spend `proposals` variations per generation and keep a variation only when it does not
//! increase the fitness, so their budgets compare variation for variation.

use super::genome::Genome;
use super::objective::Objective;
use super::variation::{crossover, mutate, partition_crossover, MUTATIONS};
use super::EvolutionReport;
use crate::layout::HitpointSite;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::time::Instant;

/// What a search needs besides the objective.
pub(crate) struct Budget {
    /// W.
    pub w: usize,
    /// Generations.
    pub generations: usize,
    /// Variations per generation.
    pub proposals: usize,
    /// Candidate neighbours per group.
    pub neighbours: usize,
    /// Stop after this many seconds.
    pub time_budget_s: Option<f64>,
    /// The start of the search.
    pub t0: Instant,
}

impl Budget {
    fn out_of_time(&self) -> bool {
        self.time_budget_s
            .is_some_and(|b| self.t0.elapsed().as_secs_f64() >= b)
    }
}

/// Variations tried and kept by one individual's local search.
#[derive(Default, Clone, Copy)]
struct Tally {
    proposals: u64,
    accepted: u64,
    crossovers: u64,
    crossovers_accepted: u64,
}

/// `n` mutations of `x` around its neighbour lists `nb`, each kept when not worse.
#[allow(clippy::too_many_arguments)]
fn climb<O: Objective>(
    obj: &O,
    sites: &[HitpointSite],
    w: usize,
    x: &mut Genome<O>,
    nb: &[Vec<usize>],
    n: usize,
    rng: &mut ChaCha8Rng,
    t: &mut Tally,
) {
    for _ in 0..n {
        let g = rng.gen_range(0..x.groups.len());
        if nb[g].is_empty() || x.groups[g].is_empty() {
            continue;
        }
        let h = nb[g][rng.gen_range(0..nb[g].len())];
        if x.groups[h].is_empty() {
            continue;
        }
        let op = rng.gen_range(0..MUTATIONS);
        let (mut a, mut b) = (x.groups[g].clone(), x.groups[h].clone());
        mutate(sites, w, op, &mut a, &mut b, rng);
        t.proposals += 1;
        if x.try_replace(obj, &[g, h], vec![a, b]) {
            t.accepted += 1;
        }
    }
}

/// Recombines `x` with parent `y`: partition crossover when their groups correspond (each
/// differing component taken from `y` when not worse), else one region crossover around a
/// random group. Returns the variations it cost: one per two groups re-costed, as a pair
/// mutation re-costs two.
#[allow(clippy::too_many_arguments)]
fn recombine<O: Objective>(
    obj: &O,
    sites: &[HitpointSite],
    w: usize,
    x: &mut Genome<O>,
    y: &Genome<O>,
    nb: &[Vec<usize>],
    r: &mut ChaCha8Rng,
    t: &mut Tally,
) -> usize {
    let mut cost = 0;
    match partition_crossover(x, y) {
        Some(comps) => {
            for (idx, new) in comps {
                cost += idx.len().div_ceil(2);
                t.crossovers += 1;
                if x.try_replace(obj, &idx, new) {
                    t.crossovers_accepted += 1;
                }
            }
        }
        None => {
            let g = r.gen_range(0..x.groups.len());
            if x.groups[g].is_empty() {
                return 1;
            }
            let region = crossover(sites, w, x, y, g, &nb[g]);
            if let Some((idx, new)) = region {
                cost += idx.len().div_ceil(2);
                t.crossovers += 1;
                if x.try_replace(obj, &idx, new) {
                    t.crossovers_accepted += 1;
                }
            }
        }
    }
    cost.max(1)
}

fn record(rep: &mut EvolutionReport, b: &Budget, best: f64, t: Tally) {
    rep.generations += 1;
    rep.proposals += t.proposals;
    rep.accepted += t.accepted;
    rep.crossovers += t.crossovers;
    rep.crossovers_accepted += t.crossovers_accepted;
    rep.history.push(best);
    rep.history_s.push(b.t0.elapsed().as_secs_f64());
}

/// The (1+1) climber: one individual, `proposals` mutations per generation.
pub(crate) fn one_plus_one<O: Objective>(
    obj: &O,
    sites: &[HitpointSite],
    mut x: Genome<O>,
    b: &Budget,
    seed: u64,
    rep: &mut EvolutionReport,
) -> Genome<O> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..b.generations {
        if b.out_of_time() {
            break;
        }
        let nb = x.neighbour_lists(sites, b.neighbours);
        let mut t = Tally::default();
        climb(obj, sites, b.w, &mut x, &nb, b.proposals, &mut rng, &mut t);
        record(rep, b, x.score, t);
    }
    x
}

/// The (μ+λ) search from `parents`: λ offspring per generation, each from a random parent,
/// recombined (with
/// probability `crossover_rate`) with another parent by [`crossover`] and then improved by
/// `proposals / λ` mutations; the best offspring then absorbs the other offspring's
/// improvements (partition crossover, its cost taken from the next generation's budget); the
/// μ best of parents, offspring and the merged one survive (offspring first on equal fitness). Offspring are made in parallel, each with its own generator seeded from
/// the search's, so the result depends on the seed and the generation count only.
#[allow(clippy::too_many_arguments)]
pub(crate) fn mu_plus_lambda<O: Objective>(
    obj: &O,
    sites: &[HitpointSite],
    mut parents: Vec<Genome<O>>,
    b: &Budget,
    seed: u64,
    lambda: usize,
    crossover_rate: f64,
    rep: &mut EvolutionReport,
) -> Genome<O> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mu = parents.len();
    // Variations the last generation's merge cost, taken from this generation's offspring.
    let mut debt = 0usize;
    for _ in 0..b.generations {
        let per_child = b.proposals.saturating_sub(debt).div_ceil(lambda).max(1);
        if b.out_of_time() {
            break;
        }
        let nbs: Vec<Vec<Vec<usize>>> = parents
            .par_iter()
            .map(|p| p.neighbour_lists(sites, b.neighbours))
            .collect();
        let plan: Vec<(usize, usize, u64)> = (0..lambda)
            .map(|_| {
                let pa = rng.gen_range(0..mu);
                let pb = (pa + rng.gen_range(1..mu.max(2))) % mu;
                (pa, pb, rng.gen())
            })
            .collect();
        let children: Vec<(Genome<O>, Tally)> = plan
            .par_iter()
            .map(|&(pa, pb, s)| {
                let mut r = ChaCha8Rng::seed_from_u64(s);
                let mut x = parents[pa].clone();
                let nb = &nbs[pa];
                let mut t = Tally::default();
                let mut n = per_child;
                if mu > 1 && r.gen_bool(crossover_rate) {
                    n = n.saturating_sub(recombine(
                        obj,
                        sites,
                        b.w,
                        &mut x,
                        &parents[pb],
                        nb,
                        &mut r,
                        &mut t,
                    ));
                }
                climb(obj, sites, b.w, &mut x, nb, n, &mut r, &mut t);
                (x, t)
            })
            .collect();
        let mut t = Tally::default();
        let mut pool: Vec<Genome<O>> = Vec::with_capacity(mu + lambda);
        for (c, ct) in children {
            t.proposals += ct.proposals;
            t.accepted += ct.accepted;
            t.crossovers += ct.crossovers;
            t.crossovers_accepted += ct.crossovers_accepted;
            pool.push(c);
        }
        // The best offspring absorbs the others' improvements: partition crossover with each
        // (descendants of one parent share group indices), each component kept when not worse.
        debt = 0;
        if let Some(bi) = (0..pool.len()).min_by(|&x, &y| pool[x].score.total_cmp(&pool[y].score)) {
            let mut merged = pool[bi].clone();
            let mut r = ChaCha8Rng::seed_from_u64(rng.gen());
            for (j, c) in pool.iter().enumerate() {
                if j != bi && c.object == merged.object {
                    debt += recombine(obj, sites, b.w, &mut merged, c, &[], &mut r, &mut t);
                }
            }
            pool.push(merged);
        }
        pool.append(&mut parents);
        pool.sort_by(|x, y| x.score.total_cmp(&y.score)); // stable: offspring first on ties
        pool.truncate(mu);
        parents = pool;
        record(rep, b, parents[0].score, t);
    }
    parents.swap_remove(0)
}
