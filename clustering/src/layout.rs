//! Hitpoint sites and the workgroup layout every partitioner produces.

use crate::error::{LayoutError, PartitionError};
use serde::{Deserialize, Serialize};

/// Slot value of an inactive filler hitpoint (paper, "hitpoint sorting").
pub const FILLER: u32 = u32::MAX;

/// What a partitioner needs to know about one hitpoint.
///
/// Sites are given in pixel order: a site's index in the slice is its hitpoint index.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HitpointSite {
    /// World-space position.
    pub position: [f32; 3],
    /// Object (mesh) id; photons are only gathered from the same object.
    pub object: u32,
    /// Current gather radius R.
    pub radius: f32,
    /// Surface normal oriented toward the eye (only the lit-side photon rule reads it:
    /// [`crate::lit_side`]).
    pub normal: [f32; 3],
}

/// One workgroup: `real` hitpoints of one object followed by fillers.
#[derive(Clone, Debug, Serialize)]
pub struct Group {
    /// Object all the group's hitpoints lie on.
    pub object: u32,
    /// Index of the group's first slot in [`WorkgroupLayout::slots`].
    pub first_slot: usize,
    /// Number of real hitpoints (the rest of the workgroup is [`FILLER`]).
    pub real: usize,
}

/// Hitpoint order for the GPU: `slots` is cut into workgroups of `workgroup` slots.
///
/// `groups[g]` covers `slots[g*W .. (g+1)*W]`; its first `real` slots are hitpoint indices,
/// the rest [`FILLER`].
#[derive(Clone, Debug, Serialize)]
pub struct WorkgroupLayout {
    /// Workgroup size W.
    pub workgroup: usize,
    /// Hitpoint index per slot, or [`FILLER`].
    pub slots: Vec<u32>,
    /// One entry per workgroup.
    pub groups: Vec<Group>,
}

impl WorkgroupLayout {
    /// Builds a layout from per-object member lists; lists longer than `workgroup` are cut
    /// into consecutive runs of `workgroup` (in the given order), every run is padded with
    /// fillers and empty lists are skipped.
    ///
    /// # Panics
    /// If `workgroup` is zero.
    pub fn from_groups(workgroup: usize, groups: Vec<(u32, Vec<u32>)>) -> Self {
        assert!(workgroup > 0, "workgroup size must be positive");
        let n_groups: usize = groups
            .iter()
            .map(|(_, m)| m.len().div_ceil(workgroup))
            .sum();
        let mut slots = Vec::with_capacity(n_groups * workgroup);
        let mut out = Vec::with_capacity(n_groups);
        for (object, members) in groups {
            for run in members.chunks(workgroup) {
                out.push(Group {
                    object,
                    first_slot: slots.len(),
                    real: run.len(),
                });
                slots.extend_from_slice(run);
                slots.resize(slots.len() + workgroup - run.len(), FILLER);
            }
        }
        WorkgroupLayout {
            workgroup,
            slots,
            groups: out,
        }
    }

    /// Number of filler slots.
    pub fn fillers(&self) -> usize {
        self.slots.iter().filter(|&&s| s == FILLER).count()
    }

    /// Real hitpoint indices of group `g`.
    pub fn members(&self, g: usize) -> &[u32] {
        let gr = &self.groups[g];
        &self.slots[gr.first_slot..gr.first_slot + gr.real]
    }

    /// Checks the layout against `sites`: every hitpoint exactly once, single-object groups,
    /// `slots.len()` a multiple of W, fillers only as trailing padding of a group, and no
    /// group without a real hitpoint.
    pub fn validate(&self, sites: &[HitpointSite]) -> Result<(), LayoutError> {
        let w = self.workgroup;
        if w == 0 {
            return Err(LayoutError::ZeroWorkgroup);
        }
        if !self.slots.len().is_multiple_of(w) {
            return Err(LayoutError::SlotCount {
                len: self.slots.len(),
                workgroup: w,
            });
        }
        if self.groups.len() != self.slots.len() / w {
            return Err(LayoutError::GroupCount {
                groups: self.groups.len(),
                expected: self.slots.len() / w,
            });
        }
        let mut seen = vec![false; sites.len()];
        for (g, gr) in self.groups.iter().enumerate() {
            if gr.first_slot != g * w || gr.real == 0 || gr.real > w {
                return Err(LayoutError::GroupHeader {
                    group: g,
                    first_slot: gr.first_slot,
                    real: gr.real,
                });
            }
            for (k, &s) in self.slots[g * w..(g + 1) * w].iter().enumerate() {
                let slot = g * w + k;
                if (k < gr.real) == (s == FILLER) {
                    return Err(LayoutError::FillerOrder { group: g, slot });
                }
                if s == FILLER {
                    continue;
                }
                let site = sites
                    .get(s as usize)
                    .ok_or(LayoutError::IndexOutOfRange { slot, index: s })?;
                if std::mem::replace(&mut seen[s as usize], true) {
                    return Err(LayoutError::Duplicate { index: s });
                }
                if site.object != gr.object {
                    return Err(LayoutError::MixedObjects {
                        group: g,
                        index: s,
                        expected: gr.object,
                        found: site.object,
                    });
                }
            }
        }
        match seen.iter().position(|&b| !b) {
            Some(i) => Err(LayoutError::Missing { index: i as u32 }),
            None => Ok(()),
        }
    }
}

/// Rejects empty inputs, inputs too large for `u32` slots and non-finite sites.
pub fn check_sites(sites: &[HitpointSite]) -> Result<(), PartitionError> {
    if sites.is_empty() {
        return Err(PartitionError::EmptyInput);
    }
    let max = (FILLER - 1) as usize;
    if sites.len() > max {
        return Err(PartitionError::TooManySites {
            count: sites.len(),
            max,
        });
    }
    for (index, s) in sites.iter().enumerate() {
        if !s.position.iter().all(|c| c.is_finite()) {
            return Err(PartitionError::InvalidSite {
                index,
                reason: "non-finite position".into(),
            });
        }
        if !(s.radius.is_finite() && s.radius >= 0.0) {
            return Err(PartitionError::InvalidSite {
                index,
                reason: format!("radius {} is not finite and >= 0", s.radius),
            });
        }
    }
    Ok(())
}

/// Hitpoint indices per object, objects ascending, members in pixel order.
pub fn sites_by_object(sites: &[HitpointSite]) -> Vec<(u32, Vec<u32>)> {
    let mut idx: Vec<u32> = (0..sites.len() as u32).collect();
    idx.sort_by_key(|&i| sites[i as usize].object); // stable: pixel order kept
    let mut out: Vec<(u32, Vec<u32>)> = Vec::new();
    for i in idx {
        let o = sites[i as usize].object;
        match out.last_mut() {
            Some((lo, m)) if *lo == o => m.push(i),
            _ => out.push((o, vec![i])),
        }
    }
    out
}

/// Checks a workgroup size: a power of two (which excludes zero).
pub fn check_workgroup(w: usize) -> Result<(), PartitionError> {
    if w.is_power_of_two() {
        Ok(())
    } else {
        Err(PartitionError::InvalidWorkgroup { value: w })
    }
}

/// Axis-aligned bounding box of the given sites' positions.
pub fn bounds_of(sites: &[HitpointSite], members: &[u32]) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for &i in members {
        let p = sites[i as usize].position;
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    (lo, hi)
}
