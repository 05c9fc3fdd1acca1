//! bench-gather's interleaved rounds (src/bench/rounds.rs): every rung gets one timed gather per
//! round, a rung whose first gather exceeds the slow limit is timed once, the caller's step runs
//! after every round that timed a gather, and each rung's timings are of its own freeze (a rung timed between two
//! others gathers what it gathers alone).
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::bench::rounds::{time_rungs, RungInput};
use ppmlab::cl::OpenClBackend;
use ppmlab::gather_method::GatherMethod;

#[test]
fn every_rung_is_timed_once_per_round_and_a_slow_one_once() {
    if !common::opencl() {
        return;
    }
    let (scene, s, layout, state) = common::counter_frozen();
    let rungs: Vec<RungInput> = [
        GatherMethod::GridThread,
        GatherMethod::Naive,
        GatherMethod::Grid,
    ]
    .into_iter()
    .map(|g| RungInput {
        gather: g,
        state: &state,
        layout: &layout,
        subset: 1,
    })
    .collect();
    let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
    let mut steps = 0;
    let timed = time_rungs(&mut b, &rungs, 4, f64::INFINITY, &mut |_| {
        steps += 1;
        Ok(())
    })
    .unwrap();
    assert_eq!(steps, 4, "one step after each round");
    assert_eq!(timed.len(), 3);
    for (r, t) in rungs.iter().zip(&timed) {
        assert_eq!(t.series_ms.len(), 4, "{}: {:?}", r.gather, t.series_ms);
        assert!(t.series_ms.iter().all(|&x| x > 0.0), "{:?}", t.series_ms);
        assert!(t.freeze.photons_stored > 0);
    }
    // A slow limit every gather exceeds: one gather per rung.
    let mut steps = 0;
    let once = time_rungs(&mut b, &rungs, 4, 0.0, &mut |_| {
        steps += 1;
        Ok(())
    })
    .unwrap();
    assert!(once.iter().all(|t| t.series_ms.len() == 1));
    assert_eq!(
        steps, 1,
        "a step only after the one round that timed gathers"
    );
    // The backend is left on the last rung's freeze, gathering what that rung gathers alone.
    let after = b.frozen_result().unwrap();
    let mut alone = OpenClBackend::new(scene.clone(), &s).unwrap();
    alone.set_gather(GatherMethod::Grid);
    alone.freeze(&state, &layout).unwrap();
    let want = alone.frozen_result().unwrap();
    assert!(
        common::same_gather(&after, &want),
        "the last rung's gather differs from the rung alone"
    );
}
