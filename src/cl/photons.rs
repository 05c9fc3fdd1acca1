//! The OpenCL photon pass (paper block 2) with compaction, chunk by chunk, and the photon sort by object or by
//! grid cell (paper §3–4) on the device: a stable LSD radix sort over the key bits in use, then
//! the range starts from the sorted keys (kernels/sort.cl). No atomics: within a key photons keep
//! their (path, bounce) order, and a render is reproducible bit for bit.

use super::photon_buffers::PhotonBuffers;
use super::util::ClResult;
use super::{OpenClBackend, F4};
use crate::pipeline::MAX_PHOTON_BOUNCES;
use crate::types::Photon;
use ocl::{Buffer, Event};

/// Scan kernels' thread count (kernels/sort.cl SCAN_THREADS).
pub(super) const SCAN_THREADS: usize = 256;

/// Photons per radix-sort block, walked in order by one work-item (kernels/sort.cl RADIX_BLOCK).
pub(super) const RADIX_BLOCK: usize = 256;

/// Widest radix digit (a block's digit counts: 2^8 table entries).
const MAX_DIGIT_BITS: u32 = 8;

/// The radix passes for keys in `0..keys_len`: (passes, digit bits), the key bits in use split
/// into the fewest digits of at most [`MAX_DIGIT_BITS`], as even as possible.
pub(super) fn radix_plan(keys_len: usize) -> (u32, u32) {
    let key_bits = (usize::BITS - keys_len.saturating_sub(1).leading_zeros()).max(1);
    let passes = key_bits.div_ceil(MAX_DIGIT_BITS);
    (passes, key_bits.div_ceil(passes))
}

impl OpenClBackend {
    /// Exclusive scan of `n` values of `input` into `out` (n + 1 entries, out[n] = total); `out`
    /// may be `input`.
    pub(super) fn scan(
        &self,
        input: &Buffer<u32>,
        n: usize,
        partial: &Buffer<u32>,
        out: &Buffer<u32>,
    ) -> anyhow::Result<Vec<Event>> {
        self.scan_op(input, n, partial, out, 0)
    }

    /// The scan with operator `op`: 0 sums, 1 takes the maximum.
    fn scan_op(
        &self,
        input: &Buffer<u32>,
        n: usize,
        partial: &Buffer<u32>,
        out: &Buffer<u32>,
        op: u32,
    ) -> anyhow::Result<Vec<Event>> {
        let k1 = self
            .kernel("scan_partial")
            .arg(input)
            .arg(n as u32)
            .arg(op)
            .arg(partial)
            .build()
            .cl()?;
        let e1 = self.launch(&k1, SCAN_THREADS, 64)?;
        let k2 = self
            .kernel("scan_final")
            .arg(input)
            .arg(n as u32)
            .arg(op)
            .arg(partial)
            .arg(out)
            .build()
            .cl()?;
        let e2 = self.launch(&k2, SCAN_THREADS, 64)?;
        Ok(vec![e1, e2])
    }

    /// The photon pass of `iteration` with compaction, chunk by chunk (photon_buffers.rs):
    /// returns (events, stored photons). Each chunk's stored photons follow the previous
    /// chunks', so the order is (path, bounce) whatever the chunk size. With `keep` the
    /// photons are also read back, in that order, for [`Self::read_photons`].
    pub(super) fn run_photon_pass(
        &mut self,
        iteration: u32,
    ) -> anyhow::Result<(Vec<Event>, usize)> {
        self.ensure_photon_buffers()?;
        let (paths, chunk) = {
            let pb = self.photons.as_ref().expect("photon buffers");
            (pb.paths, pb.chunk)
        };
        let w = self.s.workgroup;
        let mut kept = self.keep_photons.then(Vec::new);
        let mut evs = Vec::new();
        let mut base = 0usize;
        let mut rays = 0u64;
        for path0 in (0..paths).step_by(chunk) {
            let n = chunk.min(paths - path0);
            let pb = self.photons.as_ref().expect("photon buffers");
            let k = self
                .kernel("photon_pass")
                .arg(&self.tris)
                .arg(&self.tri_lanes)
                .arg(self.lane_stride)
                .arg(&self.nodes)
                .arg(self.n_nodes)
                .arg(&self.mats)
                .arg(&self.emitters)
                .arg(self.scene.emitters.len() as u32)
                .arg(&self.lights)
                .arg(self.s.seed)
                .arg(iteration)
                .arg(path0 as u32)
                .arg(n as u32)
                .arg(self.scene.epsilon())
                .arg(&pb.slots)
                .arg(&pb.masks)
                .arg(&pb.counts)
                .build()
                .cl()?;
            evs.push(self.launch(&k, n, w)?);
            evs.extend(self.scan(&pb.counts, n, &pb.partial, &pb.offsets)?);
            let stored = super::util::read_one(&pb.offsets, n)? as usize;
            let projected = ((base + stored) as f64 * paths as f64 / (path0 + n) as f64) as usize;
            self.ensure_stored(base + stored, base, projected)?;
            let pb = self.photons.as_ref().expect("photon buffers");
            let kc = self
                .kernel("photon_compact")
                .arg(&pb.slots)
                .arg(&pb.masks)
                .arg(&pb.offsets)
                .arg(n as u32)
                .arg(base as u32)
                .arg(&pb.pos)
                .arg(&pb.pow)
                .build()
                .cl()?;
            evs.push(self.launch(&kc, n, w)?);
            let mut masks = vec![0u32; n];
            pb.masks.read(&mut masks).len(n).enq().cl()?;
            rays += masks.iter().map(|&m| (m >> 16) as u64).sum::<u64>();
            if let Some(out) = kept.as_mut() {
                read_chunk(pb, &masks, path0, out)?;
            }
            base += stored;
        }
        self.last_photon_rays = rays;
        self.last_photons = base;
        self.kept_photons = kept;
        Ok((evs, base))
    }

    /// Number of sort keys: objects (mode 0) or grid cells of all objects (mode 1).
    pub(super) fn sort_keys_len(&self, mode: u32) -> usize {
        if mode == 1 {
            match &self.adaptive {
                Some(a) => a.cells.max(1),
                None => self.total_cells.max(1),
            }
        } else {
            self.scene.objects.len().max(1)
        }
    }

    /// Sorts the `n` photons by object (mode 0) or by global grid cell (mode 1) into
    /// spos/spow, stably (photon-index order within a key), with the range starts in `start`.
    pub(super) fn run_sort(&self, n: usize, mode: u32) -> anyhow::Result<Vec<Event>> {
        let pb = self.photons.as_ref().expect("photon buffers");
        let keys_len = self.sort_keys_len(mode);
        let w = self.s.workgroup;
        let mut ev = Event::empty();
        pb.start
            .cmd()
            .fill(0u32, Some(keys_len + 1))
            .enew(&mut ev)
            .enq()
            .cl()?;
        let mut evs = vec![ev];
        if n == 0 {
            return Ok(evs);
        }
        let k = self
            .kernel("sort_keys")
            .arg(&pb.pos)
            .arg(&pb.pow)
            .arg(n as u32)
            .arg(mode)
            .arg(&self.grids)
            .arg(&pb.keys[0])
            .build()
            .cl()?;
        evs.push(self.launch(&k, n, w)?);
        let (passes, bits) = radix_plan(keys_len);
        let passes = passes as usize;
        let mask = (1u32 << bits) - 1;
        let blocks = n.div_ceil(RADIX_BLOCK);
        let table_len = (mask as usize + 1) * blocks;
        for p in 0..passes {
            // Pass p reads keys[p % 2] and idx[(p + 1) % 2] (the identity when first) and writes
            // keys[(p + 1) % 2] and idx[p % 2] (the last pass: each photon's final slot); a
            // one-pass sort moves the photons instead.
            let (kin, kout) = (&pb.keys[p % 2], &pb.keys[(p + 1) % 2]);
            let (iin, iout) = (&pb.idx[(p + 1) % 2], &pb.idx[p % 2]);
            let shift = p as u32 * bits;
            let kc = self
                .kernel("radix_count")
                .arg(kin)
                .arg(n as u32)
                .arg(shift)
                .arg(mask)
                .arg(&pb.table)
                .build()
                .cl()?;
            evs.push(self.launch(&kc, blocks, w)?);
            evs.extend(self.scan(&pb.table, table_len, &pb.partial, &pb.table)?);
            let ks = if passes == 1 {
                self.kernel("radix_scatter_photons")
                    .arg(kin)
                    .arg(n as u32)
                    .arg(mask)
                    .arg(&pb.table)
                    .arg(&pb.pos)
                    .arg(&pb.pow)
                    .arg(kout)
                    .arg(&pb.spos)
                    .arg(&pb.spow)
                    .build()
                    .cl()?
            } else {
                self.kernel("radix_scatter")
                    .arg(kin)
                    .arg(iin)
                    .arg((p == 0) as u32)
                    .arg((p + 1 == passes) as u32)
                    .arg(n as u32)
                    .arg(shift)
                    .arg(mask)
                    .arg(&pb.table)
                    .arg(kout)
                    .arg(iout)
                    .build()
                    .cl()?
            };
            evs.push(self.launch(&ks, blocks, w)?);
        }
        if passes > 1 {
            let kg = self
                .kernel("sort_move")
                .arg(&pb.idx[(passes - 1) % 2])
                .arg(n as u32)
                .arg(&pb.pos)
                .arg(&pb.pow)
                .arg(&pb.spos)
                .arg(&pb.spow)
                .build()
                .cl()?;
            evs.push(self.launch(&kg, n, w)?);
        }
        let kr = self
            .kernel("sort_run_ends")
            .arg(&pb.keys[passes % 2])
            .arg(n as u32)
            .arg(&pb.start)
            .build()
            .cl()?;
        evs.push(self.launch(&kr, n, w)?);
        evs.extend(self.scan_op(&pb.start, keys_len, &pb.partial, &pb.start, 1)?);
        Ok(evs)
    }

    /// Runs the photon pass of `iteration` and the sort by object (mode 0) or by grid cell
    /// (mode 1); returns the sorted positions and powers (the stored photons only) and the
    /// range starts (keys + 1 entries: the photons of key k lie in `start[k]..start[k + 1]`).
    /// Positions carry the object id as bits in w; every component is the device's bits. For
    /// the reproducibility tests (the pass keeps its photons for [`Self::read_photons`]).
    #[allow(clippy::type_complexity)] // (positions, powers, range starts), as the tests read them
    pub fn sorted_photons(
        &mut self,
        iteration: u32,
        mode: u32,
    ) -> anyhow::Result<(Vec<[f32; 4]>, Vec<[f32; 4]>, Vec<u32>)> {
        if mode > 1 {
            anyhow::bail!("sort mode {mode}: expected 0 (by object) or 1 (by grid cell)");
        }
        let (_, n) = self.keeping_photons(|b| b.run_photon_pass(iteration))?;
        self.run_sort(n, mode)?;
        let pb = self.photons.as_ref().expect("photon buffers");
        let keys = self.sort_keys_len(mode);
        let mut pos = vec![F4::default(); n];
        let mut pow = vec![F4::default(); n];
        if n > 0 {
            pb.spos.read(&mut pos).len(n).enq().cl()?;
            pb.spow.read(&mut pow).len(n).enq().cl()?;
        }
        let mut start = vec![0u32; keys + 1];
        pb.start.read(&mut start).len(keys + 1).enq().cl()?;
        Ok((
            pos.iter().map(|v| v.0).collect(),
            pow.iter().map(|v| v.0).collect(),
            start,
        ))
    }

    /// The photons of iteration `iteration` as the device traced them, in (path, bounce) order.
    pub fn photon_pass(&mut self, iteration: u32) -> anyhow::Result<Vec<Photon>> {
        self.keeping_photons(|b| b.run_photon_pass(iteration))?;
        self.read_photons()
    }

    /// Whether every later photon pass (also those of `freeze`) reads its photons back for
    /// [`Self::read_photons`]; off by default (a host copy of every pass), for checks.
    pub fn set_keep_photons(&mut self, keep: bool) {
        self.keep_photons = keep;
    }

    /// Runs `f` with every photon pass in it keeping its photons, then restores the setting.
    pub(super) fn keeping_photons<T>(
        &mut self,
        f: impl FnOnce(&mut Self) -> anyhow::Result<T>,
    ) -> anyhow::Result<T> {
        let was = std::mem::replace(&mut self.keep_photons, true);
        let r = f(self);
        self.keep_photons = was;
        r
    }

    /// The photons of the last photon pass that kept them, in (path, bounce) order.
    pub fn read_photons(&self) -> anyhow::Result<Vec<Photon>> {
        self.kept_photons
            .clone()
            .ok_or_else(|| anyhow::anyhow!("no photon pass kept its photons yet"))
    }
}

/// Appends the stored photons of the chunk in the slots (the paths of `masks`, read back from
/// the chunk's masks), in (path, bounce) order.
fn read_chunk(
    pb: &PhotonBuffers,
    masks: &[u32],
    path0: usize,
    out: &mut Vec<Photon>,
) -> anyhow::Result<()> {
    let b = MAX_PHOTON_BOUNCES as usize;
    let n = masks.len();
    let mut slots = vec![F4::default(); 2 * n * b];
    pb.slots.read(&mut slots).len(2 * n * b).enq().cl()?;
    // Bits 0–7: the stored bounces (bits 16+ count the path's rays).
    for (p, &m) in masks.iter().enumerate() {
        for k in 0..b {
            if m & (1 << k) != 0 {
                let (pos, pow) = (slots[2 * (p * b + k)].0, slots[2 * (p * b + k) + 1].0);
                out.push(Photon {
                    position: [pos[0], pos[1], pos[2], 0.0],
                    power: [pow[0], pow[1], pow[2], 0.0],
                    object: pow[3].to_bits(),
                    path: (path0 + p) as u32,
                    bounce: k as u32,
                    side: pos[3].to_bits(),
                });
            }
        }
    }
    Ok(())
}
