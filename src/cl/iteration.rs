//! One PPM iteration on the device (photon pass, the sort its rung needs, gather) and what
//! frames it: the hitpoint slots of `prepare`, read-backs and synthesis.

use super::util::{event_ms, events_ms, round_up, ClResult, F4};
use super::{gather, OpenClBackend};
use crate::gather_method::GatherMethod;
use crate::pipeline::Gathered;
use crate::types::{Hitpoint, Photon};
use ocl::Event;
use ppmlab_clustering::{WorkgroupLayout, FILLER};

impl OpenClBackend {
    /// The photon pass of `iteration` and the sort its rung needs: (photon events, sort events,
    /// stored photons).
    pub(crate) fn photons_for(
        &mut self,
        iteration: u32,
    ) -> anyhow::Result<(Vec<Event>, Vec<Event>, usize)> {
        if self.hp.is_none() {
            anyhow::bail!("OpenCL backend: iterate called before prepare");
        }
        let (pev, n) = self.run_photon_pass(iteration)?;
        self.photon_iteration = iteration;
        self.host_bin_ms = 0.0;
        let sort_mode = match self.s.gather {
            GatherMethod::Naive | GatherMethod::Local => None,
            GatherMethod::PhotonSorted
            | GatherMethod::HitpointSorted
            | GatherMethod::HitpointSortedLocal => Some(0),
            GatherMethod::Grid
            | GatherMethod::GridThread
            | GatherMethod::GridAdaptive
            | GatherMethod::GridPacket
            | GatherMethod::StochasticHash
            | GatherMethod::Scatter => Some(1),
        };
        // The grids that follow R are derived before the sort (their reduction timed with it).
        let mut sev = self.set_grids_for_rung(n)?;
        if let Some(m) = sort_mode {
            sev.extend(self.run_sort(n, m)?);
        }
        Ok((pev, sev, n))
    }

    /// One gather over the `n` photons of the last photon pass; mode 0 updates the hitpoints,
    /// mode 1 writes (M, flux) per slot. Returns the gather's device milliseconds; with
    /// `count_tests` the counters are read into `last_tests`.
    pub(crate) fn gather_launch(&mut self, n: usize, mode: u32) -> anyhow::Result<f64> {
        if mode == 1 && self.gathered.is_none() {
            let len = self.slots.len();
            self.gathered = Some((
                self.buffer(len, None, "gathered M")?,
                self.buffer(len, None, "gathered flux")?,
            ));
            self.note_peak();
        }
        if self.s.count_tests
            && self
                .tests
                .as_ref()
                .is_none_or(|t| t.len() != 3 * self.slots.len())
        {
            self.tests = Some(self.buffer(3 * self.slots.len(), None, "test counters")?);
            self.note_peak();
        }
        let gather_ms = events_ms(&gather::launch(self, n, mode)?)?;
        if self.s.count_tests {
            self.last_tests = Some(self.read_tests()?);
        }
        Ok(gather_ms)
    }

    /// Photon pass, sort as the rung needs it and gather (mode as in `gather_launch`). Returns
    /// (photon, sort, gather) milliseconds and stored photons.
    pub(super) fn run_iteration(
        &mut self,
        iteration: u32,
        mode: u32,
    ) -> anyhow::Result<(f64, f64, f64, usize)> {
        let (pev, sev, n) = self.photons_for(iteration)?;
        let gather_ms = self.gather_launch(n, mode)?;
        let sort_ms = events_ms(&sev)? + self.host_bin_ms;
        Ok((events_ms(&pev)?, sort_ms, gather_ms, n))
    }

    /// (M, flux) per slot of the last mode-1 gather, in the order given to `prepare`.
    pub(crate) fn read_gathered(&self) -> anyhow::Result<Vec<Gathered>> {
        let (bm, bf) = self
            .gathered
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no gather-only result yet"))?;
        let mut m = vec![0u32; bm.len()];
        bm.read(&mut m).enq().cl()?;
        let mut f = vec![F4::default(); bf.len()];
        bf.read(&mut f).enq().cl()?;
        let mut out = vec![Gathered::default(); self.host_len];
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                out[s as usize] = Gathered {
                    m: m[i],
                    flux: [f[i].0[0], f[i].0[1], f[i].0[2]],
                };
            }
        }
        Ok(out)
    }

    /// Gather only (no update): the photons of `iteration` and (M, flux) per hitpoint, in the
    /// order given to `prepare`. For the exactness tests.
    pub fn gather_only(&mut self, iteration: u32) -> anyhow::Result<(Vec<Photon>, Vec<Gathered>)> {
        self.keeping_photons(|b| b.run_iteration(iteration, 1))?;
        Ok((self.read_photons()?, self.read_gathered()?))
    }

    /// Device time of a kernel that only streams the hitpoint buffer once (the memory floor).
    pub fn stream_floor_ms(&self) -> anyhow::Result<f64> {
        let hp = self
            .hp
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("prepare first"))?;
        let k = self
            .kernel("stream_hitpoints")
            .arg(hp)
            .arg(self.slots.len() as u32)
            .arg(&self.dummy_f4)
            .build()
            .cl()?;
        let ev = self.launch(&k, self.slots.len(), self.s.workgroup)?;
        event_ms(&ev)
    }

    /// Lays the hitpoints into device slots (by the layout when the rung uses one, else in order
    /// with fillers up to a whole workgroup) and uploads them; allocates the photon buffers.
    pub(super) fn prepare_slots(
        &mut self,
        hitpoints: &[Hitpoint],
        layout: &WorkgroupLayout,
    ) -> anyhow::Result<()> {
        let w = self.s.workgroup;
        self.hp = None;
        self.frozen = None;
        self.gathered = None;
        self.tests = None;
        self.scatter = None;
        self.host_len = hitpoints.len();
        let use_layout = self.s.gather.needs_layout();
        if use_layout {
            if layout.workgroup != w {
                anyhow::bail!(
                    "the layout's workgroup size {} differs from --workgroup {w}",
                    layout.workgroup
                );
            }
            if let Some(&bad) = layout
                .slots
                .iter()
                .find(|&&s| s != FILLER && s as usize >= hitpoints.len())
            {
                anyhow::bail!(
                    "layout slot {bad} is out of range for {} hitpoints",
                    hitpoints.len()
                );
            }
            if layout.slots.iter().filter(|&&s| s != FILLER).count() != hitpoints.len() {
                anyhow::bail!(
                    "the layout does not hold every hitpoint exactly once (gather {} needs one)",
                    self.s.gather
                );
            }
            self.slots = layout.slots.clone();
            self.group_objects = layout.groups.iter().map(|g| g.object).collect();
        } else {
            let mut v: Vec<u32> = (0..hitpoints.len() as u32).collect();
            v.resize(round_up(hitpoints.len(), w), FILLER);
            self.slots = v;
            self.group_objects = Vec::new();
        }
        let mut dev = Vec::with_capacity(self.slots.len());
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                dev.push(hitpoints[s as usize]);
            } else {
                let g = i / w;
                let first = self.slots[g * w];
                let mut f = Hitpoint::default(); // pixel_code 0: not valid
                if first != FILLER {
                    f.pos_r2 = hitpoints[first as usize].pos_r2;
                    f.pos_r2[3] = 0.0;
                }
                f.set_object(
                    self.group_objects
                        .get(g)
                        .copied()
                        .unwrap_or(if first != FILLER {
                            hitpoints[first as usize].object()
                        } else {
                            0
                        }),
                );
                dev.push(f);
            }
        }
        self.hp = Some(self.buffer(dev.len(), Some(&dev), "hitpoints")?);
        self.ensure_photon_buffers()?;
        self.note_peak();
        Ok(())
    }
    /// The hitpoints read back, in the order given to `prepare`.
    pub(super) fn read_hitpoints(&mut self) -> anyhow::Result<Vec<Hitpoint>> {
        let hp = self
            .hp
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("prepare first"))?;
        let mut v = vec![Hitpoint::default(); hp.len()];
        hp.read(&mut v).enq().cl()?;
        let mut out = vec![Hitpoint::default(); self.host_len];
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                out[s as usize] = v[i];
            }
        }
        Ok(out)
    }
    /// Synthesis on the device: radiance per hitpoint in the order given to `prepare`, and its
    /// device milliseconds.
    pub(super) fn run_synthesis(&mut self, emitted: u64) -> anyhow::Result<(Vec<[f32; 3]>, f64)> {
        let hp = self
            .hp
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("prepare first"))?;
        let n = self.slots.len();
        let out = self.buffer::<F4>(n, None, "radiance")?;
        let k = self
            .kernel("synthesis")
            .arg(hp)
            .arg(n as u32)
            .arg(emitted as f32)
            .arg(&out)
            .build()
            .cl()?;
        let ev = self.launch(&k, n, self.s.workgroup)?;
        let ms = event_ms(&ev)?;
        let mut v = vec![F4::default(); out.len()];
        out.read(&mut v).enq().cl()?;
        let mut res = vec![[0.0f32; 3]; self.host_len];
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                res[s as usize] = [v[i].0[0], v[i].0[1], v[i].0[2]];
            }
        }
        Ok((res, ms))
    }
}
