//! The variation operators, all local to neighbouring workgroups of one object:
//!
//! * [`mutate`] changes a pair (g, h): boundary swap (exchange g's hitpoint furthest towards h
//!   with h's furthest towards g), random swap, move (g's hitpoint nearest to h into h when h
//!   has a free slot; a group emptied this way disappears, removing W fillers), re-split of
//!   g ∪ h at the median (sizes kept), or size-preserving two-centroid reassignment;
//! * [`crossover`] recombines two parents over a region — a group g of parent A and its
//!   neighbours: the child keeps A outside the region and inside it takes the groups of parent
//!   B that lie wholly in the region; the region's other hitpoints are re-split by bisection.
//!   It passes a good local grouping found by one individual to another;
//! * [`partition_crossover`] recombines two descendants of one layout component by component.

use super::genome::{centroid, Genome};
use super::objective::Objective;
use crate::balanced_kmeans::reassign_pair;
use crate::bisection::{bisect, split_at_median};
use crate::layout::HitpointSite;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Groups to replace and their new member lists.
pub(crate) type Replacement = (Vec<usize>, Vec<Vec<u32>>);

/// Number of [`mutate`] operators.
pub(crate) const MUTATIONS: u32 = 5;

/// Applies mutation operator `op` to the pair (a, b) in place (groups of at most `w`).
pub(crate) fn mutate(
    sites: &[HitpointSite],
    w: usize,
    op: u32,
    a: &mut Vec<u32>,
    b: &mut Vec<u32>,
    rng: &mut ChaCha8Rng,
) {
    let pos = |i: u32| sites[i as usize].position;
    let toward = |m: &[u32], d: [f32; 3], sign: f32| -> usize {
        let proj = |i: u32| sign * (0..3).map(|x| pos(i)[x] * d[x]).sum::<f32>();
        (0..m.len())
            .max_by(|&x, &y| proj(m[x]).total_cmp(&proj(m[y])))
            .unwrap_or(0)
    };
    match op {
        0 => {
            let (ca, cb) = (centroid(sites, a), centroid(sites, b));
            let d = [0, 1, 2].map(|x| cb[x] - ca[x]);
            let (ia, ib) = (toward(a, d, 1.0), toward(b, d, -1.0));
            std::mem::swap(&mut a[ia], &mut b[ib]);
        }
        1 => {
            let (ia, ib) = (rng.gen_range(0..a.len()), rng.gen_range(0..b.len()));
            std::mem::swap(&mut a[ia], &mut b[ib]);
        }
        2 if b.len() < w => {
            let (ca, cb) = (centroid(sites, a), centroid(sites, b));
            let ia = toward(a, [0, 1, 2].map(|x| cb[x] - ca[x]), 1.0);
            b.push(a.swap_remove(ia));
        }
        3 => {
            let na = a.len();
            let mut u: Vec<u32> = a.iter().chain(b.iter()).copied().collect();
            split_at_median(sites, &mut u, na);
            a.clear();
            b.clear();
            a.extend_from_slice(&u[..na]);
            b.extend_from_slice(&u[na..]);
        }
        _ => reassign_pair(sites, a, b),
    }
}

/// The region crossover of parents `a` and `b` around `a`'s group `g` with its neighbours
/// `nb`: the groups it replaces in `a` and their new member lists (empty lists for groups the
/// child no longer needs), or None when B's grouping of the region needs more groups than A's
/// region has.
pub(crate) fn crossover<O: Objective>(
    sites: &[HitpointSite],
    w: usize,
    a: &Genome<O>,
    b: &Genome<O>,
    g: usize,
    nb: &[usize],
) -> Option<Replacement> {
    let mut region: Vec<usize> = std::iter::once(g).chain(nb.iter().copied()).collect();
    region.retain(|&r| !a.groups[r].is_empty());
    region.sort_unstable();
    region.dedup();
    let in_region = |i: u32| {
        region
            .binary_search(&(a.owner[i as usize] as usize))
            .is_ok()
    };
    let mut touched: Vec<usize> = region
        .iter()
        .flat_map(|&r| a.groups[r].iter().map(|&i| b.owner[i as usize] as usize))
        .collect();
    touched.sort_unstable();
    touched.dedup();
    let inside: Vec<usize> = touched
        .into_iter()
        .filter(|&t| b.groups[t].iter().all(|&i| in_region(i)))
        .collect();
    let mut rest: Vec<u32> = region
        .iter()
        .flat_map(|&r| a.groups[r].iter().copied())
        .filter(|&i| {
            inside
                .binary_search(&(b.owner[i as usize] as usize))
                .is_err()
        })
        .collect();
    rest.sort_unstable();
    bisect(sites, &mut rest, w);
    let mut new: Vec<Vec<u32>> = inside.iter().map(|&t| b.groups[t].clone()).collect();
    new.extend(rest.chunks(w).map(<[u32]>::to_vec));
    if new.len() > region.len() {
        return None;
    }
    new.resize(region.len(), Vec::new());
    Some((region, new))
}

/// Partition crossover (after Tinós, Whitley & Ochoa, "Generalized asymmetric partition
/// crossover", 2015) of parents `a` and `b` whose group indices correspond (descendants of one
/// layout: the same number of groups with the same objects): the groups where they differ fall
/// into independent components — groups linked by a hitpoint that `a` and `b` place in different
/// groups — and each component can be taken from either parent. Returns the components as
/// (group indices, `b`'s member lists for them), ordered by first group; None when the indices
/// do not correspond.
pub(crate) fn partition_crossover<O: Objective>(
    a: &Genome<O>,
    b: &Genome<O>,
) -> Option<Vec<Replacement>> {
    if a.object != b.object {
        return None;
    }
    let mut parent: Vec<u32> = (0..a.groups.len() as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let mut differs = vec![false; a.groups.len()];
    for (&ga, &gb) in a.owner.iter().zip(&b.owner) {
        if ga != gb {
            differs[ga as usize] = true;
            differs[gb as usize] = true;
            let (ra, rb) = (find(&mut parent, ga), find(&mut parent, gb));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
    }
    let mut comps: Vec<Vec<usize>> = Vec::new();
    let mut slot: Vec<u32> = vec![u32::MAX; a.groups.len()];
    for g in (0..a.groups.len()).filter(|&g| differs[g]) {
        let r = find(&mut parent, g as u32) as usize;
        if slot[r] == u32::MAX {
            slot[r] = comps.len() as u32;
            comps.push(Vec::new());
        }
        comps[slot[r] as usize].push(g);
    }
    Some(
        comps
            .into_iter()
            .map(|c| {
                let new = c.iter().map(|&g| b.groups[g].clone()).collect();
                (c, new)
            })
            .collect(),
    )
}
