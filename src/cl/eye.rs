//! The OpenCL eye pass (kernels/eye.cl): `eye_slots` hitpoint slots per pixel, the directly
//! seen emission per pixel, read back as the CPU eye pass's samples.

use super::util::{event_ms, ClResult};
use super::{OpenClBackend, F4};
use crate::cpu::eye::EyeSample;
use crate::types::Hitpoint;

impl OpenClBackend {
    /// Runs the eye pass on the device.
    pub(super) fn run_eye_pass(&mut self) -> anyhow::Result<(Vec<EyeSample>, f64)> {
        let (wd, ht) = (self.s.width, self.s.height);
        let n = wd as usize * ht as usize;
        let slots = crate::cpu::eye::eye_slots(&self.scene);
        let ns = n * slots as usize;
        let hp = self.buffer::<Hitpoint>(ns, None, "eye-pass hitpoints")?;
        let dist = self.buffer::<f32>(ns, None, "eye-pass distances")?;
        let direct = self.buffer::<F4>(n, None, "eye-pass emission")?;
        self.eye_bytes = ns as u64 * (std::mem::size_of::<Hitpoint>() as u64 + 4) + n as u64 * 16;
        self.note_peak();
        let cam = self.scene.camera.data(wd, ht);
        let k = self
            .kernel("eye_pass")
            .arg(&self.tris)
            .arg(&self.nodes)
            .arg(self.n_nodes)
            .arg(&self.mats)
            .arg(cam)
            .arg(wd)
            .arg(ht)
            .arg(self.s.seed)
            .arg(self.scene.epsilon())
            .arg(slots)
            .arg(&hp)
            .arg(&dist)
            .arg(&direct)
            .build()
            .cl()?;
        let ev = self.launch(&k, n, self.s.workgroup)?;
        let ms = event_ms(&ev)?;
        let mut hv = vec![Hitpoint::default(); ns];
        hp.read(&mut hv).enq().cl()?;
        let mut distv = vec![0f32; ns];
        dist.read(&mut distv).enq().cl()?;
        let mut dv = vec![F4::default(); n];
        direct.read(&mut dv).enq().cl()?;
        drop(hp);
        drop(dist);
        drop(direct);
        self.eye_bytes = 0;
        let out = hv
            .into_iter()
            .zip(distv)
            .enumerate()
            .map(|(i, (h, d))| {
                let e = if i % slots as usize == 0 { dv[i / slots as usize].0 } else { [0.0; 4] };
                EyeSample { hitpoint: h, direct: [e[0], e[1], e[2]], distance: d }
            })
            .collect();
        Ok((out, ms))
    }
}
