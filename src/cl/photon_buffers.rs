//! The photon pass's device buffers, sized by the photons stored rather than by paths × the
//! bounce limit (issue 12): a pass traces [`PHOTON_CHUNK`] paths at a time into per-chunk slots
//! (paths × `MAX_PHOTON_BOUNCES`), and the compaction empties each chunk into arrays of a
//! capacity in stored photons (positions, powers, sort keys and indices, the sorted copies),
//! allocated when the first chunk of a pass shows how many the pass will store, with [`GROWTH`]
//! headroom, and grown the same way when a later pass stores more: 81–84 B per stored
//! photon (with the sort's digit table) times the headroom, plus the fixed chunk buffers (17 MB);
//! measured 87.3 B per stored photon at 4M paths on `cornell` (tests/opencl_photon_memory.rs),
//! ≈ 560 B before. `crate::cl::budget` computes the same sizes up front.

use super::photons::{radix_plan, RADIX_BLOCK, SCAN_THREADS};
use super::util::ClResult;
use super::{OpenClBackend, F4};
use crate::pipeline::MAX_PHOTON_BOUNCES;
use ocl::Buffer;

/// Photon paths traced per launch of the photon kernel: enough work-items to fill a large GPU
/// (an H100 holds ≈ 270 k resident threads, but the pass is latency-bound long before), few
/// enough that the chunk's slots (32 B × 8 bounces per path: 16 MiB) stay small next to the
/// stored photons of a large pass.
pub(crate) const PHOTON_CHUNK: usize = 65_536;

/// A grown capacity's headroom over the photons that needed it (successive passes store
/// nearly the same number, so one growth usually serves the whole render).
pub(crate) const GROWTH: f64 = 1.05;

/// Per-pass photon buffers.
pub(super) struct PhotonBuffers {
    /// Photon paths per pass.
    pub(super) paths: usize,
    /// Paths per chunk (slots, masks, counts, offsets hold one chunk).
    pub(super) chunk: usize,
    /// Two float4 per (path, bounce) slot, in the layout the gathers read: position with the
    /// side word in w, power with the object id in w.
    pub(super) slots: Buffer<F4>,
    pub(super) masks: Buffer<u32>,
    pub(super) counts: Buffer<u32>,
    pub(super) offsets: Buffer<u32>,
    pub(super) partial: Buffer<u32>,
    /// Stored photons the arrays below hold.
    pub(super) cap: usize,
    pub(super) pos: Buffer<F4>,
    pub(super) pow: Buffer<F4>,
    /// Sort keys, ping-pong between radix passes.
    pub(super) keys: [Buffer<u32>; 2],
    /// Photon indices, ping-pong between radix passes (only for sorts of two passes or more).
    pub(super) idx: [Buffer<u32>; 2],
    /// Per-block digit counts [digit][block], scanned in place into first slots.
    pub(super) table: Buffer<u32>,
    pub(super) spos: Buffer<F4>,
    pub(super) spow: Buffer<F4>,
    /// Run ends of the sorted keys, scanned (maximum) in place into the range starts (keys + 1
    /// entries).
    pub(super) start: Buffer<u32>,
    pub(super) keys_len: usize,
    /// The key counts the sort buffers are shaped for (`budget::planned_sort`).
    pub(super) sort_keys: [usize; 2],
}

/// The capacity-sized arrays of [`PhotonBuffers`].
struct Stored {
    pos: Buffer<F4>,
    pow: Buffer<F4>,
    keys: [Buffer<u32>; 2],
    idx: [Buffer<u32>; 2],
    table: Buffer<u32>,
    spos: Buffer<F4>,
    spow: Buffer<F4>,
}

/// Radix passes and digit count of the widest of the two sorts (objects, grid cells).
pub(crate) fn sort_shape(sort_keys: [usize; 2]) -> (usize, usize) {
    let plans = sort_keys.map(radix_plan);
    let passes = plans.iter().map(|p| p.0).max().unwrap_or(1) as usize;
    let digits = plans.iter().map(|p| 1usize << p.1).max().unwrap_or(2);
    (passes, digits)
}

impl PhotonBuffers {
    /// Device bytes held.
    pub(super) fn bytes(&self) -> u64 {
        let u32s = [
            &self.masks,
            &self.counts,
            &self.offsets,
            &self.partial,
            &self.keys[0],
            &self.keys[1],
            &self.idx[0],
            &self.idx[1],
            &self.table,
            &self.start,
        ];
        let f4s = [&self.pos, &self.pow, &self.spos, &self.spow];
        (self.slots.len() * 16
            + u32s.iter().map(|b| b.len() * 4).sum::<usize>()
            + f4s.iter().map(|b| b.len() * 16).sum::<usize>()) as u64
    }
}

impl OpenClBackend {
    /// The two sorts' key counts the sort buffers are shaped for (objects, grid cells;
    /// `budget::planned_sort`).
    fn sort_keys(&self) -> [usize; 2] {
        super::budget::planned_sort(self.scene.objects.len(), self.total_cells, &self.s).1
    }

    /// Device bytes of the photon buffers (`budget::photon_buffer_bytes`) at a capacity of
    /// `cap` stored photons.
    fn photon_bytes_at(&self, cap: usize) -> u64 {
        let pb = self.photons.as_ref().expect("photon buffers");
        super::budget::photon_buffer_bytes(pb.paths, cap, pb.keys_len, self.sort_keys())
            .iter()
            .map(|b| b.1)
            .sum()
    }

    fn stored_arrays(&self, cap: usize) -> anyhow::Result<Stored> {
        let (passes, digits) = sort_shape(self.sort_keys());
        let idx_len = if passes > 1 { cap } else { 0 };
        Ok(Stored {
            pos: self.buffer(cap, None, "photon positions")?,
            pow: self.buffer(cap, None, "photon powers")?,
            keys: [
                self.buffer(cap, None, "photon keys")?,
                self.buffer(cap, None, "photon keys")?,
            ],
            idx: [
                self.buffer(idx_len, None, "photon indices")?,
                self.buffer(idx_len, None, "photon indices")?,
            ],
            table: self.buffer(
                digits * cap.div_ceil(RADIX_BLOCK) + 1,
                None,
                "radix block counts",
            )?,
            spos: self.buffer(cap, None, "sorted photon positions")?,
            spow: self.buffer(cap, None, "sorted photon powers")?,
        })
    }

    /// Allocates the photon buffers for the settings' paths and the grid's keys (once, or
    /// again when those change): the chunk's buffers, and the stored arrays empty.
    pub(super) fn ensure_photon_buffers(&mut self) -> anyhow::Result<()> {
        let paths = self.s.photons as usize;
        let (keys_len, sort_keys) =
            super::budget::planned_sort(self.scene.objects.len(), self.total_cells, &self.s);
        if self
            .photons
            .as_ref()
            .is_some_and(|p| p.paths == paths && p.sort_keys == sort_keys && p.keys_len >= keys_len)
        {
            return Ok(());
        }
        self.photons = None;
        let chunk = paths.clamp(1, PHOTON_CHUNK);
        // Nothing stored yet: the first chunk of the first pass projects what the pass will
        // store and the arrays are allocated once, at that (`ensure_stored`).
        let cap = 0;
        let st = self.stored_arrays(cap)?;
        let pb = PhotonBuffers {
            paths,
            chunk,
            slots: self.buffer(
                2 * chunk * MAX_PHOTON_BOUNCES as usize,
                None,
                "photon slots",
            )?,
            masks: self.buffer(chunk, None, "photon masks")?,
            counts: self.buffer(chunk, None, "photon counts")?,
            offsets: self.buffer(chunk + 1, None, "photon offsets")?,
            partial: self.buffer(SCAN_THREADS, None, "scan partials")?,
            cap,
            pos: st.pos,
            pow: st.pow,
            keys: st.keys,
            idx: st.idx,
            table: st.table,
            spos: st.spos,
            spow: st.spow,
            start: self.buffer(keys_len + 1, None, "sort ranges")?,
            keys_len,
            sort_keys,
        };
        self.photons = Some(pb);
        self.check_photon_bytes();
        self.note_peak();
        Ok(())
    }

    /// Makes room for `need` stored photons, keeping the first `kept` positions and powers
    /// (those of the chunks already compacted in this pass); `projected`: the photons the whole
    /// pass is expected to store (from its chunks so far), so a pass grows its arrays once.
    /// The sort arrays are freed before the new arrays exist; only the kept positions and
    /// powers are held twice while they are copied.
    pub(super) fn ensure_stored(
        &mut self,
        need: usize,
        kept: usize,
        projected: usize,
    ) -> anyhow::Result<()> {
        let cap = self.photons.as_ref().expect("photon buffers").cap;
        if need <= cap {
            return Ok(());
        }
        let cap = (need.max(projected) as f64 * GROWTH).ceil() as usize;
        self.check_growth(cap)?;
        let tiny = self.stored_arrays(0)?;
        {
            let pb = self.photons.as_mut().expect("photon buffers");
            (pb.keys, pb.idx, pb.table, pb.spos, pb.spow) =
                (tiny.keys, tiny.idx, tiny.table, tiny.spos, tiny.spow);
        }
        let pos: Buffer<F4> = self.buffer(cap, None, "photon positions")?;
        let pow: Buffer<F4> = self.buffer(cap, None, "photon powers")?;
        self.peak = self.peak.max(self.live_bytes() + 32 * cap as u64);
        {
            let pb = self.photons.as_mut().expect("photon buffers");
            if kept > 0 {
                pb.pos.copy(&pos, Some(0), Some(kept)).enq().cl()?;
                pb.pow.copy(&pow, Some(0), Some(kept)).enq().cl()?;
            }
            (pb.pos, pb.pow) = (pos, pow);
        }
        let st = self.stored_arrays(cap)?;
        let pb = self.photons.as_mut().expect("photon buffers");
        pb.cap = cap;
        (pb.keys, pb.idx, pb.table, pb.spos, pb.spow) =
            (st.keys, st.idx, st.table, st.spos, st.spow);
        self.check_photon_bytes();
        self.note_peak();
        Ok(())
    }

    /// Makes the sort ranges hold `keys` keys (grid-adaptive's cells of this iteration), growing
    /// them with headroom when the device budget allows, else refusing naming --photons.
    pub(super) fn ensure_range_starts(&mut self, keys: usize) -> anyhow::Result<()> {
        let pb = self.photons.as_ref().expect("photon buffers");
        if keys <= pb.keys_len {
            return Ok(());
        }
        let len = (keys as f64 * GROWTH).ceil() as usize;
        if let Some(over) = self.over_budget(self.live_bytes() + 4 * (len - pb.keys_len) as u64) {
            anyhow::bail!(
                "--photons {}: grid-adaptive's {keys} cells need {over}; expected fewer --photons \
                 or a larger --cell-radii",
                pb.paths
            );
        }
        // The old ranges go first (the next sort refills them), so the peak is what was checked.
        let tiny = self.buffer(1, None, "sort ranges")?;
        self.photons.as_mut().expect("photon buffers").start = tiny;
        let start = self.buffer(len + 1, None, "sort ranges")?;
        let pb = self.photons.as_mut().expect("photon buffers");
        pb.start = start;
        pb.keys_len = len;
        self.check_photon_bytes();
        self.note_peak();
        Ok(())
    }

    /// Refuses, naming --photons, a growth to `cap` stored photons that the device budget
    /// cannot hold, at either moment of [`Self::ensure_stored`]: old and new positions and
    /// powers side by side (the sort arrays freed), then every array at `cap`.
    fn check_growth(&self, cap: usize) -> anyhow::Result<()> {
        let pb = self.photons.as_ref().expect("photon buffers");
        // The capacity-sized arrays alone: the buffers at a capacity less those at none.
        let none = self.photon_bytes_at(0);
        let (old, new) = (
            self.photon_bytes_at(pb.cap) - none,
            self.photon_bytes_at(cap) - none,
        );
        let others = self.live_bytes() - old;
        let copying = others + 32 * (pb.cap + cap) as u64;
        let after = others + new;
        let budget = &self.device_budget;
        if copying.max(after) <= budget.bytes {
            return Ok(());
        }
        let gib = crate::pipeline::memory::gib;
        // Paths that fit at this pass's photons per path, 2 % below the edge (passes differ).
        let room = budget.bytes.saturating_sub(others) as f64;
        let fit = (0.98 * pb.paths as f64 * room / new as f64).floor() as u64;
        anyhow::bail!(
            "--photons {}: the OpenCL backend's device memory would need about {:.2} GiB for the \
             photon buffers of the {cap} photons a pass stores with headroom (the up-front \
             estimate planned one per path), above the {:.2} GiB available ({}); expected \
             --photons {fit} or fewer",
            pb.paths,
            gib(copying.max(after)),
            gib(budget.bytes),
            budget.source
        )
    }

    /// Debug builds: `budget::photon_buffer_bytes` describes what is allocated.
    fn check_photon_bytes(&self) {
        let pb = self.photons.as_ref().expect("photon buffers");
        debug_assert_eq!(
            pb.bytes(),
            self.photon_bytes_at(pb.cap),
            "photon_buffer_bytes must describe what the photon buffers hold"
        );
    }
}
