//! The OpenCL eye pass (kernels/eye.cl). With glass it runs twice: count each pixel's hitpoints,
//! scan the counts into offsets on the device, then write the hitpoints compacted — so up to
//! `max_eye_branches` hitpoints per pixel cost only the hitpoints that exist. Without glass (one
//! branch) it runs once, densely, as before.

use super::photons::SCAN_THREADS;
use super::util::{event_ms, ClResult};
use super::{OpenClBackend, F4};
use crate::pipeline::EyePass;
use crate::types::Hitpoint;

impl OpenClBackend {
    /// Runs the eye pass on the device; the time is its kernels' (and scan's) device time.
    pub(super) fn run_eye_pass(&mut self) -> anyhow::Result<(EyePass, f64)> {
        let (wd, ht) = (self.s.width, self.s.height);
        let n = wd as usize * ht as usize;
        let slots = crate::pipeline::max_eye_branches(&self.scene);
        // Per-pixel counts, their scan and its partials: only the compacting passes need them.
        let scan_bufs = if slots > 1 {
            Some((
                self.buffer::<u32>(n, None, "eye-pass counts")?,
                self.buffer::<u32>(n + 1, None, "eye-pass offsets")?,
                self.buffer::<u32>(SCAN_THREADS, None, "eye-pass scan partials")?,
            ))
        } else {
            None
        };
        let direct = self.buffer::<F4>(n, None, "eye-pass emission")?;
        let cam = self.scene.camera.data(wd, ht);
        let mut ms;
        let run = |this: &Self,
                   mode: u32,
                   hp: &ocl::Buffer<Hitpoint>,
                   dist: &ocl::Buffer<f32>|
         -> anyhow::Result<f64> {
            let (counts, offsets) = scan_bufs
                .as_ref()
                .map_or((&this.dummy_u32, &this.dummy_u32), |b| (&b.0, &b.1));
            let k = this
                .kernel("eye_pass")
                .arg(&this.tris)
                .arg(&this.tri_lanes)
                .arg(this.lane_stride)
                .arg(&this.nodes)
                .arg(this.n_nodes)
                .arg(&this.mats)
                .arg(cam)
                .arg(wd)
                .arg(ht)
                .arg(this.s.seed)
                .arg(this.scene.epsilon())
                .arg(slots)
                .arg(mode)
                .arg(counts)
                .arg(offsets)
                .arg(hp)
                .arg(dist)
                .arg(&direct)
                .build()
                .cl()?;
            event_ms(&this.launch(&k, n, this.s.workgroup)?)
        };
        let mut out = if let Some((counts, offsets, partial)) = &scan_bufs {
            // Count, scan, write compacted: only the hitpoints that exist are allocated.
            let (hp0, dist0) = (
                self.buffer::<Hitpoint>(1, None, "eye-pass placeholder")?,
                self.buffer::<f32>(1, None, "eye-pass placeholder")?,
            );
            ms = run(self, 0, &hp0, &dist0)?;
            ms += self
                .scan(counts, n, partial, offsets)?
                .iter()
                .map(event_ms)
                .sum::<anyhow::Result<f64>>()?;
            let mut total = [0u32];
            offsets.read(&mut total[..]).offset(n).len(1).enq().cl()?;
            let total = total[0] as usize;
            let hp = self.buffer::<Hitpoint>(total, None, "eye-pass hitpoints")?;
            let dist = self.buffer::<f32>(total, None, "eye-pass distances")?;
            self.eye_bytes = (total * (std::mem::size_of::<Hitpoint>() + 4) + n * (16 + 8)) as u64;
            self.note_peak();
            ms += run(self, 1, &hp, &dist)?;
            let mut out = EyePass {
                hitpoints: vec![Hitpoint::default(); total],
                distances: vec![0f32; total],
                direct: Vec::with_capacity(n),
                rays: 0,
            };
            if total > 0 {
                hp.read(&mut out.hitpoints).enq().cl()?;
                dist.read(&mut out.distances).enq().cl()?;
            }
            out
        } else {
            // One branch per pixel: a single dense pass, invalid slots dropped on the host.
            let hp = self.buffer::<Hitpoint>(n, None, "eye-pass hitpoints")?;
            let dist = self.buffer::<f32>(n, None, "eye-pass distances")?;
            self.eye_bytes = (n * (std::mem::size_of::<Hitpoint>() + 4 + 16)) as u64;
            self.note_peak();
            ms = run(self, 2, &hp, &dist)?;
            let mut hv = vec![Hitpoint::default(); n];
            hp.read(&mut hv).enq().cl()?;
            let mut dv = vec![0f32; n];
            dist.read(&mut dv).enq().cl()?;
            let (hitpoints, distances) =
                hv.into_iter().zip(dv).filter(|(h, _)| h.is_valid()).unzip();
            EyePass {
                hitpoints,
                distances,
                direct: Vec::with_capacity(n),
                rays: 0,
            }
        };
        let mut dv = vec![F4::default(); n];
        direct.read(&mut dv).enq().cl()?;
        out.rays = dv.iter().map(|d| d.0[3] as u64).sum();
        out.direct = dv.into_iter().map(|d| [d.0[0], d.0[1], d.0[2]]).collect();
        self.eye_bytes = 0;
        Ok((out, ms))
    }
}
