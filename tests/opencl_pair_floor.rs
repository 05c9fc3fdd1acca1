//! bench-gather's pair floor (src/cl/pair_floor.rs): on a frozen state it lists exactly the
//! pairs that count — as many as the exact rungs count, on grid-thread's and grid-adaptive's
//! grids — times a gather over them, leaves the frozen state as it was, refuses a rung whose
//! grids it cannot walk, and is skipped, saying why, when its lists do not fit.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::gather_method::GatherMethod;
use ppmlab::pipeline::{build_layout, GatherState};
use ppmlab::settings::RenderSettings;
use ppmlab_clustering::Registry;

#[test]
fn lists_exactly_the_pairs_that_count() {
    if !common::opencl() {
        return;
    }
    let (scene, base, hitpoints) = common::counter_state();
    let registry = Registry::with_builtins();
    let (layout, _, _) = build_layout(&scene, &base, &hitpoints, &registry).unwrap();
    let mut state = GatherState::initial(&hitpoints, 1.0);
    state.hitpoints = hitpoints.clone();
    for g in [GatherMethod::GridThread, GatherMethod::GridAdaptive] {
        let s = RenderSettings {
            gather: g,
            count_tests: false,
            ..base.clone()
        };
        let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
        b.freeze(&state, &layout).unwrap();
        let before = b.frozen_result().unwrap();
        let counted: u64 = before.iter().map(|x| x.m as u64).sum();
        let f = b.pair_floor(3).unwrap();
        println!(
            "{g}: {} pairs listed, {counted} counted, floor {:.3} ms",
            f.pairs, f.ms
        );
        assert!(counted > 1000, "{g}: too few pairs for a check ({counted})");
        assert_eq!(f.pairs, counted, "{g}: listed pairs");
        assert_eq!(f.series_ms.len(), 3);
        assert!(
            f.series_ms.iter().all(|&t| t > 0.0),
            "{g}: {:?}",
            f.series_ms
        );
        // The floor's updates are undone: the frozen gather reads the same radii after it.
        let after = b.frozen_result().unwrap();
        assert!(
            common::same_gather(&before, &after),
            "{g}: the frozen state changed"
        );
    }
    let s = RenderSettings {
        gather: GatherMethod::Naive,
        count_tests: false,
        ..base.clone()
    };
    let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
    b.freeze(&state, &layout).unwrap();
    let e = b.pair_floor(1).unwrap_err().to_string();
    assert!(e.contains("grid-thread") && e.contains("naive"), "{e}");
}

/// A floor whose lists do not fit the device is skipped, saying why, and the bench's rungs and
/// files stand. Under PPMLAB_MEMORY_LIMIT=72M on PoCL the 320×280 rungs fit and the floor's
/// 4.2 MiB of lists do not (window measured on PoCL with the code of 0ed4143: skipped from 65M to 80M; below,
/// the photon buffers refuse the bench; from 82M the floor fits).
#[test]
fn a_floor_that_does_not_fit_is_skipped_and_said() {
    if !common::opencl() || !common::cpu_device() {
        return;
    }
    let d = common::temp_dir("pair-floor-skip");
    let out = d.join("bench");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ppmlab"))
        .args([
            "bench-gather",
            "--sizes",
            "320x280",
            "--variants",
            "grid-adaptive",
        ])
        .args(["--no-cpu", "--samples", "1", "--states", "0"])
        .args(["--out", out.to_str().unwrap()])
        .env("PPMLAB_MEMORY_LIMIT", "72M")
        .output()
        .expect("ppmlab runs");
    let e = common::stderr(&o);
    assert!(o.status.success(), "the bench should finish:\n{e}");
    assert!(
        e.contains("pair floor skipped: pair floor:") && e.contains("PPMLAB_MEMORY_LIMIT"),
        "{e}"
    );
    let md = std::fs::read_to_string(out.join("bench.md")).unwrap();
    assert!(
        md.contains("| grid-adaptive |"),
        "the rung's row is missing:\n{md}"
    );
    assert!(md.contains("skipped (its lists did not fit"), "{md}");
    let json = std::fs::read_to_string(out.join("bench.json")).unwrap();
    assert!(
        json.contains("\"pair_floor_skipped\": \"pair floor:"),
        "{json}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
