//! The scatter rung on the device (kernels/scatter.cl; the hitpoint grid of
//! clustering/src/hitpoint_grid.rs). Before a photon sort, when no listing exists or the radii
//! have shrunk below `RELIST_SHRINK` of the listing's, the hitpoints are read back and listed
//! on the host in per-object grids of `--cell-radii` × each object's current mean radius
//! (`adaptive_grid::follow_radius`, the cell cap that of the hitpoints); the photons are then
//! sorted by those cells, and the gather is: the largest photon power (sets the fixed-point
//! scale), zeroed sums, one work-item per photon adding to the hitpoints of its cell, and the
//! per-slot finish. The listing's host time is reported with the sort (binning).

use super::adaptive::AdaptiveGrids;
use super::util::ClResult;
use super::{grid, OpenClBackend};
use crate::types::Hitpoint;
use ocl::{Buffer, Event};
use ppmlab_clustering::adaptive_grid::{cell_cap, follow_radius};
use ppmlab_clustering::hitpoint_grid::{HitpointGrid, ListedHitpoint, RELIST_SHRINK};
use std::time::Instant;

/// Scan threads of kernels/sort.cl, which `photon_power_max` reduces with.
const SCAN_THREADS: usize = super::photons::SCAN_THREADS;

/// The scatter rung's listing and sums on the device (its grids are the backend's grids in
/// force, `adaptive`).
pub(super) struct ScatterState {
    /// The workgroups' radius sums at the listing, summed (the relisting criterion).
    listed_sum: f64,
    cell_start: Buffer<u32>,
    entries: Buffer<u32>,
    acc_m: Buffer<u32>,
    acc_flux: Buffer<u64>,
    /// Listings since `prepare`.
    pub(super) listings: u32,
}

impl ScatterState {
    /// Device bytes held.
    pub(super) fn bytes(&self) -> u64 {
        4 * (self.cell_start.len() + self.entries.len()) as u64 + sum_bytes(self.acc_m.len())
    }
}

/// Device bytes of the sums for `slots` slots: M (u32) and three u64 flux components.
fn sum_bytes(slots: usize) -> u64 {
    (4 + 3 * 8) * slots as u64
}

/// A hitpoint's listing radius: its R with a margin for the rounding of the box h ± R and of
/// the device's sqrt, so that every photon the kernel's rule accepts lies in a listed cell.
fn listing_radius(h: &Hitpoint) -> f32 {
    let r = h.pos_r2[3].max(0.0).sqrt();
    let big = h.pos_r2[..3].iter().fold(0.0f32, |m, c| m.max(c.abs()));
    r * (1.0 + 8.0 * f32::EPSILON) + 4.0 * f32::EPSILON * big
}

/// The fixed-point scale 2^s for `stored` photons whose largest power component is `max_pow`:
/// the largest power of two with stored × max_pow × 2^s ≤ 2^62 (within f32's exponents).
pub fn fixed_point_scale(stored: usize, max_pow: f32) -> f32 {
    if !max_pow.is_finite() || max_pow <= 0.0 {
        return 1.0;
    }
    let bound = (stored.max(1) as f64) * max_pow as f64;
    let s = (62.0 - bound.log2()).floor().clamp(-120.0, 120.0);
    (2.0f64).powi(s as i32) as f32
}

impl OpenClBackend {
    /// Lists the hitpoints for scatter when needed (`sums`: each workgroup's radius sum and
    /// count, `mean`: each object's mean radius) and puts the listing's grids in force for the
    /// sort. Returns the listing's host milliseconds (0 when the listing stands).
    pub(super) fn list_for_scatter(
        &mut self,
        sums: &[(f32, u32)],
        mean: &[Option<f32>],
    ) -> anyhow::Result<f64> {
        let now: f64 = sums.iter().map(|&(s, _)| s as f64).sum();
        if let Some(sc) = &self.scatter {
            if now >= RELIST_SHRINK * sc.listed_sum {
                return Ok(0.0);
            }
        }
        // Only the listing's own host time: the device work before it is timed by its events.
        self.queue.finish().cl()?;
        let t0 = Instant::now();
        let hp = self.hp.as_ref().expect("prepared hitpoints");
        let mut v = vec![Hitpoint::default(); hp.len()];
        hp.read(&mut v).enq().cl()?;
        let listed: Vec<ListedHitpoint> = v
            .iter()
            .enumerate()
            .filter(|(_, h)| h.is_valid())
            .map(|(i, h)| ListedHitpoint {
                slot: i as u32,
                object: h.object(),
                position: h.position(),
                radius: listing_radius(h),
            })
            .collect();
        let grids = follow_radius(
            &self.object_grids,
            mean,
            self.s.cell_radii,
            cell_cap(listed.len()),
        );
        let hg = HitpointGrid::list(grids, &listed).map_err(|e| anyhow::anyhow!("scatter: {e}"))?;
        let listings = self.scatter.as_ref().map_or(0, |s| s.listings);
        // The old listing goes first, so the peak is what the budget check counts.
        self.scatter = None;
        let slots = self.slots.len();
        if let Some(over) =
            self.over_budget(self.live_bytes() + hg.device_bytes() + sum_bytes(slots))
        {
            anyhow::bail!(
                "--cell-radii {}: scatter's hitpoint grid ({} entries) needs {over}; expected a \
                 larger --cell-radii or fewer pixels",
                self.s.cell_radii,
                hg.entries.len()
            );
        }
        let (headers, cells) = grid::headers(&hg.grids)?;
        self.grids.write(&headers).enq().cl()?;
        self.ensure_range_starts(cells as usize)?;
        let state = ScatterState {
            cell_start: self.buffer(hg.cell_start.len(), Some(&hg.cell_start), "scatter cells")?,
            entries: self.buffer(hg.entries.len(), Some(&hg.entries), "scatter entries")?,
            acc_m: self.buffer(slots, None, "scatter M sums")?,
            acc_flux: self.buffer(3 * slots, None, "scatter flux sums")?,
            listed_sum: now,
            listings: listings + 1,
        };
        self.adaptive = Some(AdaptiveGrids {
            grids: hg.grids,
            cells: cells as usize,
        });
        self.scatter = Some(state);
        self.note_peak();
        self.queue.finish().cl()?;
        Ok(t0.elapsed().as_secs_f64() * 1e3)
    }

    /// The listing in force, read back from the device (scatter only; for the tests' counts).
    pub fn scatter_grid(&self) -> anyhow::Result<Option<HitpointGrid>> {
        let (Some(sc), Some(a)) = (&self.scatter, &self.adaptive) else {
            return Ok(None);
        };
        let mut cell_start = vec![0u32; sc.cell_start.len()];
        sc.cell_start.read(&mut cell_start).enq().cl()?;
        let mut entries = vec![0u32; sc.entries.len()];
        sc.entries.read(&mut entries).enq().cl()?;
        // An empty listing still holds one (unused) entry: buffers are at least 1 long.
        entries.truncate(*cell_start.last().unwrap_or(&0) as usize);
        let g = HitpointGrid::from_lists(a.grids.clone(), cell_start, entries)?;
        Ok(Some(g))
    }

    /// Listings since the last `prepare` (scatter only).
    pub fn scatter_listings(&self) -> u32 {
        self.scatter.as_ref().map_or(0, |s| s.listings)
    }

    /// The scatter gather over the `n` sorted photons (mode as in `gather::launch`): its events.
    pub(super) fn launch_scatter(&self, n: usize, mode: u32) -> anyhow::Result<Vec<Event>> {
        let sc = self
            .scatter
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("scatter: no hitpoint listing (iterate first)"))?;
        let hp = self.hp.as_ref().expect("hitpoints");
        let pb = self.photons.as_ref().expect("photon buffers");
        let w = self.s.workgroup;
        let mut evs = Vec::new();
        let kmax = self
            .kernel("photon_power_max")
            .arg(&pb.spow)
            .arg(n as u32)
            .arg(&pb.partial)
            .build()
            .map_err(|e| {
                anyhow::anyhow!(
                    "scatter needs 64-bit atomics (cl_khr_int64_base_atomics), which {} may \
                     lack: its kernels were not built ({e})",
                    self.device_desc
                )
            })?;
        evs.push(self.launch(&kmax, SCAN_THREADS, 64)?);
        let mut part = vec![0u32; SCAN_THREADS];
        pb.partial.read(&mut part).enq().cl()?;
        let max_pow = f32::from_bits(part.iter().copied().max().unwrap_or(0));
        let scale = fixed_point_scale(n, max_pow);
        let tests = self.tests.as_ref().unwrap_or(&self.dummy_u32);
        for fill in [
            sc.acc_m.cmd().fill(0u32, None),
            tests.cmd().fill(0u32, None),
        ] {
            let mut ev = Event::empty();
            fill.enew(&mut ev).enq().cl()?;
            evs.push(ev);
        }
        let mut ev = Event::empty();
        sc.acc_flux
            .cmd()
            .fill(0u64, None)
            .enew(&mut ev)
            .enq()
            .cl()?;
        evs.push(ev);
        let ks = self
            .kernel("scatter_photons")
            .arg(hp)
            .arg(&pb.spos)
            .arg(&pb.spow)
            .arg(n as u32)
            .arg(&self.grids)
            .arg(&sc.cell_start)
            .arg(&sc.entries)
            .arg(scale)
            .arg(&sc.acc_m)
            .arg(&sc.acc_flux)
            .arg(tests)
            .build()
            .cl()?;
        evs.push(self.launch(&ks, n, w)?);
        let (out_m, out_flux) = match &self.gathered {
            Some((m, f)) => (m, f),
            None => (&self.dummy_u32, &self.dummy_f4),
        };
        let n_slots = self.n_slots();
        let kf = self
            .kernel("scatter_finish")
            .arg(hp)
            .arg(n_slots as u32)
            .arg(&sc.acc_m)
            .arg(&sc.acc_flux)
            .arg(1.0 / scale)
            .arg(self.s.alpha)
            .arg(mode)
            .arg(out_m)
            .arg(out_flux)
            .arg(tests)
            .build()
            .cl()?;
        evs.push(self.launch(&kf, n_slots, w)?);
        Ok(evs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_fits_every_sum_in_62_bits_and_is_the_largest_that_does() {
        for (n, p) in [
            (1usize, 1.0f32),
            (218_000, 3.1e-4),
            (4_000_000, 12.5),
            (10, 1e-30),
        ] {
            let s = fixed_point_scale(n, p) as f64;
            let bound = n as f64 * p as f64 * s;
            assert!(bound <= 2f64.powi(62), "{n} {p}: {bound}");
            assert!(
                2.0 * bound > 2f64.powi(62) || s >= 2f64.powi(120),
                "{n} {p}: not the largest"
            );
        }
        assert_eq!(fixed_point_scale(5, 0.0), 1.0);
        assert_eq!(fixed_point_scale(5, f32::NAN), 1.0);
    }
}
