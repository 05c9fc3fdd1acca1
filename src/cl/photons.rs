//! The OpenCL photon pass (paper block 2) with compaction, and the photon sort by object or by
//! grid cell (paper §3–4) on the device: a stable LSD radix sort over the key bits in use, then
//! the range starts from the sorted keys (kernels/sort.cl). No atomics: within a key photons keep
//! their (path, bounce) order, and a render is reproducible bit for bit.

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

/// Per-iteration photon buffers.
pub(super) struct PhotonBuffers {
    pub(super) paths: usize,
    pub(super) slots: Buffer<Photon>,
    pub(super) masks: Buffer<u32>,
    counts: Buffer<u32>,
    offsets: Buffer<u32>,
    partial: Buffer<u32>,
    pub(super) pos: Buffer<F4>,
    pub(super) pow: Buffer<F4>,
    /// Sort keys, ping-pong between radix passes.
    keys: [Buffer<u32>; 2],
    /// Photon indices, ping-pong between radix passes (only for sorts of two passes or more).
    idx: [Buffer<u32>; 2],
    /// Per-block digit counts [digit][block], scanned in place into first slots.
    table: Buffer<u32>,
    pub(super) spos: Buffer<F4>,
    pub(super) spow: Buffer<F4>,
    /// Run ends of the sorted keys, scanned (maximum) in place into the range starts (keys + 1
    /// entries).
    pub(super) start: Buffer<u32>,
    pub(super) keys_len: usize,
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
        (self.slots.len() * std::mem::size_of::<Photon>()
            + u32s.iter().map(|b| b.len() * 4).sum::<usize>()
            + f4s.iter().map(|b| b.len() * 16).sum::<usize>()) as u64
    }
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

    pub(super) fn ensure_photon_buffers(&mut self) -> anyhow::Result<()> {
        let paths = self.s.photons as usize;
        let keys_len = self.total_cells.max(self.scene.objects.len()).max(1);
        if self
            .photons
            .as_ref()
            .is_some_and(|p| p.paths == paths && p.keys_len == keys_len)
        {
            return Ok(());
        }
        self.photons = None;
        let cap = paths * MAX_PHOTON_BOUNCES as usize;
        let plans = [
            radix_plan(self.sort_keys_len(0)),
            radix_plan(self.sort_keys_len(1)),
        ];
        let passes = plans.iter().map(|p| p.0).max().unwrap_or(1) as usize;
        let digits = plans.iter().map(|p| 1usize << p.1).max().unwrap_or(2);
        let blocks = cap.div_ceil(RADIX_BLOCK);
        let idx_len = if passes > 1 { cap } else { 0 };
        let pb = PhotonBuffers {
            paths,
            slots: self.buffer(cap, None, "photon slots")?,
            masks: self.buffer(paths, None, "photon masks")?,
            counts: self.buffer(paths, None, "photon counts")?,
            offsets: self.buffer(paths + 1, None, "photon offsets")?,
            partial: self.buffer(SCAN_THREADS, None, "scan partials")?,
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
            table: self.buffer(digits * blocks + 1, None, "radix block counts")?,
            spos: self.buffer(cap, None, "sorted photon positions")?,
            spow: self.buffer(cap, None, "sorted photon powers")?,
            start: self.buffer(keys_len + 1, None, "sort ranges")?,
            keys_len,
        };
        debug_assert_eq!(
            pb.bytes(),
            super::budget::photon_buffer_bytes(
                paths,
                keys_len,
                [self.sort_keys_len(0), self.sort_keys_len(1)]
            )
            .iter()
            .map(|b| b.1)
            .sum::<u64>(),
            "photon_buffer_bytes must describe what ensure_photon_buffers allocates"
        );
        self.photons = Some(pb);
        self.note_peak();
        Ok(())
    }

    /// The photon pass of `iteration` with compaction; returns (events, stored photons).
    pub(super) fn run_photon_pass(
        &mut self,
        iteration: u32,
    ) -> anyhow::Result<(Vec<Event>, usize)> {
        self.ensure_photon_buffers()?;
        let pb = self.photons.as_ref().expect("photon buffers");
        let paths = pb.paths;
        let w = self.s.workgroup;
        let k = self
            .kernel("photon_pass")
            .arg(&self.tris)
            .arg(&self.nodes)
            .arg(self.n_nodes)
            .arg(&self.mats)
            .arg(&self.emitters)
            .arg(self.scene.emitters.len() as u32)
            .arg(&self.lights)
            .arg(self.s.seed)
            .arg(iteration)
            .arg(paths as u32)
            .arg(self.scene.epsilon())
            .arg(&pb.slots)
            .arg(&pb.masks)
            .arg(&pb.counts)
            .build()
            .cl()?;
        let mut evs = vec![self.launch(&k, paths, w)?];
        evs.extend(self.scan(&pb.counts, paths, &pb.partial, &pb.offsets)?);
        let kc = self
            .kernel("photon_compact")
            .arg(&pb.slots)
            .arg(&pb.masks)
            .arg(&pb.offsets)
            .arg(paths as u32)
            .arg(&pb.pos)
            .arg(&pb.pow)
            .build()
            .cl()?;
        evs.push(self.launch(&kc, paths, w)?);
        let mut total = [0u32];
        pb.offsets
            .read(&mut total[..])
            .offset(paths)
            .len(1)
            .enq()
            .cl()?;
        self.last_photons = total[0] as usize;
        Ok((evs, total[0] as usize))
    }

    /// Number of sort keys: objects (mode 0) or grid cells of all objects (mode 1).
    fn sort_keys_len(&self, mode: u32) -> usize {
        if mode == 1 {
            self.total_cells.max(1)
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
    /// the reproducibility tests.
    #[allow(clippy::type_complexity)] // (positions, powers, range starts), as the tests read them
    pub fn sorted_photons(
        &mut self,
        iteration: u32,
        mode: u32,
    ) -> anyhow::Result<(Vec<[f32; 4]>, Vec<[f32; 4]>, Vec<u32>)> {
        if mode > 1 {
            anyhow::bail!("sort mode {mode}: expected 0 (by object) or 1 (by grid cell)");
        }
        let (_, n) = self.run_photon_pass(iteration)?;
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
        self.run_photon_pass(iteration)?;
        self.read_photons()
    }

    /// The photons of the last photon pass, in (path, bounce) order.
    pub fn read_photons(&self) -> anyhow::Result<Vec<Photon>> {
        let pb = self
            .photons
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no photon pass yet"))?;
        let mut slots = vec![Photon::default(); pb.slots.len()];
        pb.slots.read(&mut slots).enq().cl()?;
        let mut masks = vec![0u32; pb.masks.len()];
        pb.masks.read(&mut masks).enq().cl()?;
        let mut out = Vec::with_capacity(self.last_photons);
        for (p, &m) in masks.iter().enumerate().take(pb.paths) {
            for b in 0..MAX_PHOTON_BOUNCES as usize {
                if m & (1 << b) != 0 {
                    out.push(slots[p * MAX_PHOTON_BOUNCES as usize + b]);
                }
            }
        }
        Ok(out)
    }
}
