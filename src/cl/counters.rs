//! Distance-test and staging counters of a gather compiled with COUNT_TESTS
//! (kernels/gather_common.h: three u32 per slot — tests, photons within R, photons staged).

use super::util::ClResult;
use super::OpenClBackend;
use ppmlab_clustering::FILLER;

/// Distance tests counted by the last gather (with `count_tests`).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct TestCounts {
    /// Distance tests performed for real hitpoints.
    pub tests: u64,
    /// Photons found within R (the ideal number of tests).
    pub hits: u64,
    /// Real hitpoints.
    pub hitpoints: u64,
    /// Σ over workgroups of photons staged through local memory × W: the distance tests the
    /// layout implies when every lane tests every staged photon (0 for rungs that stage nothing).
    pub staged: u64,
}

impl OpenClBackend {
    /// Sums the counters of the last gather.
    pub(super) fn read_tests(&self) -> anyhow::Result<TestCounts> {
        let t = self.tests.as_ref().expect("tests buffer");
        let mut v = vec![0u32; t.len()];
        t.read(&mut v).enq().cl()?;
        let mut c = TestCounts::default();
        let w = self.s.workgroup;
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                c.tests += v[3 * i] as u64;
                c.hits += v[3 * i + 1] as u64;
                c.hitpoints += 1;
            }
            if i % w == 0 {
                c.staged += v[3 * i + 2] as u64 * w as u64;
            }
        }
        Ok(c)
    }
}
