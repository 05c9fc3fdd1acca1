//! Distance-test and staging counters of a gather compiled with COUNT_TESTS
//! (kernels/gather_common.h: three u32 per slot — tests, photons within R, photons staged).

use super::util::ClResult;
use super::OpenClBackend;
use crate::pipeline::TestCounts;
use ppmlab_clustering::FILLER;

impl OpenClBackend {
    /// Sums the counters of the last gather.
    pub(super) fn read_tests(&self) -> anyhow::Result<TestCounts> {
        let t = self.tests.as_ref().expect("tests buffer");
        let mut v = vec![0u32; t.len()];
        t.read(&mut v).enq().cl()?;
        let mut c = TestCounts::default();
        let w = self.s.workgroup;
        // A workgroup's staged photons are in each of its slots; grid-packet's photons read are
        // its packet's, in each real lane.
        let per_lane = self.s.gather.packets();
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                c.tests += v[3 * i] as u64;
                c.hits += v[3 * i + 1] as u64;
                c.hitpoints += 1;
                if per_lane {
                    c.staged += v[3 * i + 2] as u64;
                }
            }
            if i % w == 0 && !per_lane {
                c.staged += v[3 * i + 2] as u64 * w as u64;
            }
        }
        Ok(c)
    }
}
