//! Criterion benchmark of the OpenCL gather rungs on a small `cornell` image, gather only, every
//! rung on the same frozen state (the full ladder with paper-shaped tables is
//! `ppmlab bench-gather`). Each measurement is the sum of the gather kernels' device times
//! (event profiling); the hitpoints are restored before each gather, so R never shrinks.

use criterion::{criterion_group, criterion_main, Criterion};
use ppmlab::backend::Backend;
use ppmlab::bench::states::build_states;
use ppmlab::cl::OpenClBackend;
use ppmlab::gather_method::GatherMethod;
use ppmlab::pipeline::GatherState;
use ppmlab::pipeline::{build_layout, initial_radius};
use ppmlab::settings::{BackendKind, RenderSettings};
use ppmlab_clustering::Registry;
use std::sync::Arc;
use std::time::Duration;

fn gather(c: &mut Criterion) {
    if !ppmlab::cl::device_available() {
        // The tests' policy (tests/common/mod.rs, `opencl`), inline: benches do not see it.
        let ci = std::env::var("CI").unwrap_or_default();
        let why = if !ci.is_empty() && ci != "false" && ci != "0" {
            Some(format!("CI={ci}"))
        } else if std::env::var("PPMLAB_REQUIRE_OPENCL").is_ok_and(|v| v == "1") {
            Some("PPMLAB_REQUIRE_OPENCL=1".to_string())
        } else {
            None
        };
        if let Some(why) = why {
            panic!(
                "no OpenCL device, and {why} makes a missing device a failure: install an \
                 OpenCL driver, for example PoCL on the CPU (`apt-get install \
                 ocl-icd-opencl-dev pocl-opencl-icd`; `clinfo -l` then lists it), or run \
                 without {why} to skip"
            );
        }
        println!("SKIPPED: no OpenCL device (set PPMLAB_REQUIRE_OPENCL=1 to make this a failure)");
        return;
    }
    let scene = Arc::new(ppmlab::scene::file::load_scene("cornell").unwrap());
    let s = RenderSettings {
        width: 128,
        height: 112,
        photons: 20_000,
        backend: BackendKind::OpenCl,
        ..Default::default()
    };
    let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
    let (eye, _) = b.eye_pass().unwrap();
    let r0 = initial_radius(&scene, &s, &eye);
    let initial = GatherState::initial(&eye.hitpoints, r0);
    let (layout, _, _) =
        build_layout(&scene, &s, &initial.hitpoints, &Registry::with_builtins()).unwrap();
    let states =
        build_states(&mut b, &initial, &layout, &[0, 8], GatherMethod::GridThread).unwrap();
    for state in &states {
        let mut group = c.benchmark_group(format!("gather/{}", state.label));
        group.sample_size(10);
        for g in [
            GatherMethod::PhotonSorted,
            GatherMethod::HitpointSortedLocal,
            GatherMethod::Grid,
            GatherMethod::GridThread,
        ] {
            b.set_gather(g);
            b.freeze(state, &layout).unwrap();
            group.bench_function(g.name(), |bench| {
                bench.iter_custom(|iters| {
                    let ms: f64 = (0..iters).map(|_| b.gather_frozen().unwrap()).sum();
                    Duration::from_secs_f64(ms * 1e-3)
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, gather);
criterion_main!(benches);
