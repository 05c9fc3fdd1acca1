//! The pair floor of bench-gather (kernels/gather_pairs.cl): on a frozen state, the photons that
//! count are listed once per hitpoint (grid-thread's walk, untimed), and a gather that visits
//! only those pairs — the rule, the index and the photon's loads, the progressive update — is
//! timed like a rung. No exact hitpoint-driven gather does less; the in-radius limit, which
//! prices a counted pair at the naive rung's mostly failing tests, does not pay the rule.

use super::util::{event_ms, ClResult};
use super::OpenClBackend;
use crate::gather_method::GatherMethod;
use crate::stats::median;

/// The refusal when the floor's lists do not fit the device budget (bench-gather then reports
/// the floor as skipped; any other error stops it).
#[derive(Debug)]
pub struct ListsDoNotFit(pub String);

impl std::fmt::Display for ListsDoNotFit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ListsDoNotFit {}

/// The floor on one frozen state.
#[derive(Clone, Debug)]
pub struct PairFloor {
    /// Median gather ms over the samples.
    pub ms: f64,
    /// Every timed gather (ms).
    pub series_ms: Vec<f64>,
    /// The pairs listed (photons that count, summed over the hitpoints).
    pub pairs: u64,
    /// Device bytes of the lists (indices and offsets).
    pub bytes: u64,
}

impl OpenClBackend {
    /// Lists the counting pairs of the frozen state on the grids in force (the gather must be
    /// grid-thread or grid-adaptive, whose walk lists them) and times `samples` gathers over
    /// exactly those pairs, each from the frozen hitpoints. Refused with [`ListsDoNotFit`],
    /// naming the budget, when the lists do not fit the device.
    pub fn pair_floor(&mut self, samples: u32) -> anyhow::Result<PairFloor> {
        if !matches!(
            self.s.gather,
            GatherMethod::GridThread | GatherMethod::GridAdaptive
        ) {
            anyhow::bail!(
                "pair floor: needs the grid-thread or grid-adaptive rung's grids, not {}",
                self.s.gather
            );
        }
        if self.s.count_tests {
            anyhow::bail!("pair floor: a timing; build the backend without --count-tests");
        }
        self.restore()?;
        let slots = self.n_slots();
        let counts = self.buffer::<u32>(slots, None, "pair counts")?;
        let offsets = self.buffer::<u32>(slots + 1, None, "pair offsets")?;
        self.list_pairs(0, &counts, &offsets, &self.dummy_u32)?;
        let partial = &self.photons.as_ref().expect("photon buffers").partial;
        self.scan(&counts, slots, partial, &offsets)?;
        let pairs = super::util::read_one(&offsets, slots)? as usize;
        let bytes = 4 * (pairs + 2 * slots + 1) as u64;
        if let Some(over) = self.over_budget(self.live_bytes() + bytes) {
            let why = format!("pair floor: {pairs} listed pairs need {over}");
            return Err(ListsDoNotFit(why).into());
        }
        let list = self.buffer::<u32>(pairs.max(1), None, "pair lists")?;
        // The lists are the bench's, not the pipeline's, but the device held them.
        self.peak = self.peak.max(self.live_bytes() + bytes);
        self.list_pairs(1, &counts, &offsets, &list)?;
        drop(counts);
        self.queue.finish().cl()?;
        let mut series_ms = Vec::new();
        for _ in 0..samples.max(1) {
            self.restore()?;
            series_ms.push(self.gather_pairs(&offsets, &list)?);
        }
        Ok(PairFloor {
            ms: median(&series_ms),
            series_ms,
            pairs: pairs as u64,
            bytes,
        })
    }

    /// One pass of gather_pairs_list: `write` 0 counts into `counts`, 1 writes the indices.
    fn list_pairs(
        &self,
        write: u32,
        counts: &ocl::Buffer<u32>,
        offsets: &ocl::Buffer<u32>,
        list: &ocl::Buffer<u32>,
    ) -> anyhow::Result<()> {
        let pb = self.photons.as_ref().expect("photon buffers");
        let k = self
            .gather_kernel("gather_pairs_list")
            .arg(self.hp.as_ref().expect("hitpoints"))
            .arg(self.n_slots() as u32)
            .arg(&pb.spos)
            .arg(&self.grids)
            .arg(&pb.start)
            .arg(write)
            .arg(counts)
            .arg(offsets)
            .arg(list)
            .build()
            .cl()?;
        let _listed = self.launch(&k, self.n_slots(), self.s.workgroup)?;
        Ok(())
    }

    /// The timed gather over the listed pairs (progressive update, mode 0; no test counters,
    /// refused above), device ms.
    fn gather_pairs(
        &self,
        offsets: &ocl::Buffer<u32>,
        list: &ocl::Buffer<u32>,
    ) -> anyhow::Result<f64> {
        let pb = self.photons.as_ref().expect("photon buffers");
        let k = self
            .gather_kernel("gather_pairs")
            .arg(self.hp.as_ref().expect("hitpoints"))
            .arg(self.n_slots() as u32)
            .arg(&pb.spos)
            .arg(&pb.spow)
            .arg(offsets)
            .arg(list)
            .arg(self.s.alpha)
            .arg(0u32)
            .arg(&self.dummy_u32)
            .arg(&self.dummy_f4)
            .arg(&self.dummy_u32)
            .build()
            .cl()?;
        let ev = self.launch(&k, self.n_slots(), self.s.workgroup)?;
        event_ms(&ev)
    }
}
