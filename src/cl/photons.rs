//! The OpenCL photon pass (paper block 2) with compaction, and the photon sort by object or by
//! grid cell (paper §3–4): histogram, exclusive scan and scatter on the device.

use super::util::ClResult;
use super::{OpenClBackend, F4};
use crate::cpu::photon::MAX_PHOTON_BOUNCES;
use crate::types::Photon;
use ocl::{Buffer, Event};

/// Scan kernels' thread count (kernels/sort.cl SCAN_THREADS).
pub(super) const SCAN_THREADS: usize = 256;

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
    keys: Buffer<u32>,
    pub(super) spos: Buffer<F4>,
    pub(super) spow: Buffer<F4>,
    hist: Buffer<u32>,
    pub(super) start: Buffer<u32>,
    cursor: Buffer<u32>,
    pub(super) keys_len: usize,
}

impl PhotonBuffers {
    pub(super) fn bytes(&self) -> u64 {
        let cap = self.paths * MAX_PHOTON_BOUNCES as usize;
        (cap * 48
            + self.paths * 12
            + 4
            + SCAN_THREADS * 4
            + cap * (16 * 4 + 4)
            + self.keys_len * 12
            + 4) as u64
    }
}

impl OpenClBackend {
    /// Exclusive scan of `n` values of `input` into `out` (n + 1 entries, out[n] = total).
    pub(super) fn scan(
        &self,
        input: &Buffer<u32>,
        n: usize,
        partial: &Buffer<u32>,
        out: &Buffer<u32>,
    ) -> anyhow::Result<Vec<Event>> {
        let k1 = self
            .kernel("scan_partial")
            .arg(input)
            .arg(n as u32)
            .arg(partial)
            .build()
            .cl()?;
        let e1 = self.launch(&k1, SCAN_THREADS, 64)?;
        let k2 = self
            .kernel("scan_final")
            .arg(input)
            .arg(n as u32)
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
        let pb = PhotonBuffers {
            paths,
            slots: self.buffer(cap, None, "photon slots")?,
            masks: self.buffer(paths, None, "photon masks")?,
            counts: self.buffer(paths, None, "photon counts")?,
            offsets: self.buffer(paths + 1, None, "photon offsets")?,
            partial: self.buffer(SCAN_THREADS, None, "scan partials")?,
            pos: self.buffer(cap, None, "photon positions")?,
            pow: self.buffer(cap, None, "photon powers")?,
            keys: self.buffer(cap, None, "photon keys")?,
            spos: self.buffer(cap, None, "sorted photon positions")?,
            spow: self.buffer(cap, None, "sorted photon powers")?,
            hist: self.buffer(keys_len, None, "sort histogram")?,
            start: self.buffer(keys_len + 1, None, "sort ranges")?,
            cursor: self.buffer(keys_len, None, "sort cursors")?,
            keys_len,
        };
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

    /// Sorts the photons by object (mode 0) or by global grid cell (mode 1).
    pub(super) fn run_sort(&self, n: usize, mode: u32) -> anyhow::Result<Vec<Event>> {
        let pb = self.photons.as_ref().expect("photon buffers");
        let keys_len = self.sort_keys_len(mode);
        let w = self.s.workgroup;
        let mut evs = Vec::new();
        let mut ev = Event::empty();
        pb.hist
            .cmd()
            .fill(0u32, Some(keys_len))
            .enew(&mut ev)
            .enq()
            .cl()?;
        evs.push(ev);
        if n > 0 {
            let k = self
                .kernel("sort_keys")
                .arg(&pb.pos)
                .arg(n as u32)
                .arg(mode)
                .arg(&self.grids)
                .arg(&pb.keys)
                .arg(&pb.hist)
                .build()
                .cl()?;
            evs.push(self.launch(&k, n, w)?);
        }
        evs.extend(self.scan(&pb.hist, keys_len, &pb.partial, &pb.start)?);
        let mut ev = Event::empty();
        pb.start
            .cmd()
            .copy(&pb.cursor, Some(0), Some(keys_len))
            .enew(&mut ev)
            .enq()
            .cl()?;
        evs.push(ev);
        if n > 0 {
            let k = self
                .kernel("sort_scatter")
                .arg(&pb.pos)
                .arg(&pb.pow)
                .arg(n as u32)
                .arg(&pb.keys)
                .arg(&pb.cursor)
                .arg(&pb.spos)
                .arg(&pb.spow)
                .build()
                .cl()?;
            evs.push(self.launch(&k, n, w)?);
        }
        Ok(evs)
    }

    /// Runs the photon pass of `iteration` and the sort by object (mode 0) or by grid cell
    /// (mode 1); returns the sorted positions and powers (the stored photons only) and the
    /// range starts (keys + 1 entries: the photons of key k lie in `start[k]..start[k + 1]`).
    /// Positions carry the object id as bits in w; every component is the device's bits. For
    /// the reproducibility tests.
    #[allow(clippy::type_complexity)]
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
