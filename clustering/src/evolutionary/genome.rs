//! One individual of the search: the assignment of hitpoints to the workgroups of their object,
//! with each group's objective part, their total and its score. A variation replaces a few
//! groups and is scored by re-costing only those.

use super::objective::Objective;
use crate::layout::{HitpointSite, WorkgroupLayout};

/// Groups per object with their objective parts (a group emptied by a move stays as an empty
/// entry, contributing nothing, and disappears from the layout).
pub(crate) struct Genome<O: Objective> {
    /// Object of each group.
    pub object: Vec<u32>,
    /// Members of each group (at most W).
    pub groups: Vec<Vec<u32>>,
    /// Group of each hitpoint.
    pub owner: Vec<u32>,
    /// Objective part of each group.
    pub parts: Vec<O::Part>,
    /// Sum of the parts.
    pub total: O::Total,
    /// Fitness of `total` (lower is better).
    pub score: f64,
}

impl<O: Objective> Clone for Genome<O> {
    fn clone(&self) -> Self {
        Genome {
            object: self.object.clone(),
            groups: self.groups.clone(),
            owner: self.owner.clone(),
            parts: self.parts.clone(),
            total: self.total.clone(),
            score: self.score,
        }
    }
}

impl<O: Objective> Genome<O> {
    /// Scores `groups` (object, members) of `n_sites` hitpoints.
    pub fn new(obj: &O, n_sites: usize, groups: Vec<(u32, Vec<u32>)>) -> Self {
        let mut owner = vec![0u32; n_sites];
        for (g, (_, m)) in groups.iter().enumerate() {
            for &i in m {
                owner[i as usize] = g as u32;
            }
        }
        let views: Vec<(u32, &[u32])> = groups.iter().map(|(o, m)| (*o, m.as_slice())).collect();
        let parts = obj.parts(&views);
        let mut total = obj.zero();
        for p in &parts {
            obj.add(&mut total, p);
        }
        let score = obj.score(&total);
        Genome {
            object: groups.iter().map(|g| g.0).collect(),
            groups: groups.into_iter().map(|g| g.1).collect(),
            owner,
            parts,
            total,
            score,
        }
    }

    /// Replaces groups `idx` (distinct, one object) by the member lists `new` when that does
    /// not increase the score; says whether it did.
    pub fn try_replace(&mut self, obj: &O, idx: &[usize], new: Vec<Vec<u32>>) -> bool {
        let views: Vec<(u32, &[u32])> = idx
            .iter()
            .zip(&new)
            .map(|(&g, m)| (self.object[g], m.as_slice()))
            .collect();
        let parts = obj.parts(&views);
        let mut total = self.total.clone();
        for &g in idx {
            obj.sub(&mut total, &self.parts[g]);
        }
        for p in &parts {
            obj.add(&mut total, p);
        }
        let score = obj.score(&total);
        if score > self.score {
            return false;
        }
        for ((&g, m), p) in idx.iter().zip(new).zip(parts) {
            for &i in &m {
                self.owner[i as usize] = g as u32;
            }
            self.groups[g] = m;
            self.parts[g] = p;
        }
        self.total = total;
        self.score = score;
        true
    }

    /// Up to `k` nearest groups (by centroid) of the same object within ±32 in group order.
    pub fn neighbour_lists(&self, sites: &[HitpointSite], k: usize) -> Vec<Vec<usize>> {
        let cent: Vec<[f32; 3]> = self.groups.iter().map(|m| centroid(sites, m)).collect();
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

    /// The layout (empty groups dropped).
    pub fn layout(&self, w: usize) -> WorkgroupLayout {
        let groups = self
            .object
            .iter()
            .copied()
            .zip(self.groups.iter().cloned())
            .filter(|g| !g.1.is_empty())
            .collect();
        WorkgroupLayout::from_groups(w, groups)
    }
}

/// Mean position of `m`.
pub(crate) fn centroid(sites: &[HitpointSite], m: &[u32]) -> [f32; 3] {
    let mut c = [0.0f32; 3];
    for &i in m {
        for (a, v) in c.iter_mut().enumerate() {
            *v += sites[i as usize].position[a];
        }
    }
    c.map(|v| v / m.len().max(1) as f32)
}
