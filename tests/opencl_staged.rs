//! The device's staged-photon counter against what the host predicts for the same layout,
//! radii and photons: `grid` stages the photons of the cells its group box overlaps
//! (`predicted_grid_tests`, the one model of LayoutStats and the GPU model), `hitpoint-sorted-local` the whole object's
//! photons, `local` every photon. Counted per workgroup, times W, per real hitpoint.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::clustering::PhotonSite;
use ppmlab::gather_method::GatherMethod;
use ppmlab::pipeline::{build_layout, object_grids, sites};
use ppmlab::settings::RenderSettings;
use ppmlab_clustering::gpu_model::predicted_grid_tests;
use ppmlab_clustering::Registry;

#[test]
fn staged_photons_match_the_prediction() {
    if !common::opencl() {
        return;
    }
    let (scene, base, hitpoints) = common::counter_state();
    let registry = Registry::with_builtins();
    let grids = object_grids(&scene, base.grid_divisions);
    let site_list = sites(&hitpoints);
    for partitioner in ["object", "kmeans", "hilbert"] {
        let s0 = RenderSettings {
            partitioner: partitioner.into(),
            ..base.clone()
        };
        let (layout, _, _) = build_layout(&scene, &s0, &hitpoints, &registry).unwrap();
        let real = hitpoints.len() as f64;
        for g in [
            GatherMethod::Grid,
            GatherMethod::HitpointSortedLocal,
            GatherMethod::Local,
            GatherMethod::GridThread,
        ] {
            let s = RenderSettings {
                gather: g,
                ..s0.clone()
            };
            let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
            b.prepare(&hitpoints, &layout).unwrap();
            let (photons, _) = b.gather_only(0).unwrap();
            let c = b.last_tests().expect("count_tests is on");
            let measured = c.staged as f64 / real;
            let ps: Vec<PhotonSite> = photons.iter().map(|p| p.site()).collect();
            let w = layout.workgroup as f64;
            let expected = match g {
                GatherMethod::Grid => predicted_grid_tests(&layout, &site_list, &grids, &ps),
                GatherMethod::HitpointSortedLocal => {
                    layout
                        .groups
                        .iter()
                        .map(|gr| ps.iter().filter(|p| p.object == gr.object).count() as f64 * w)
                        .sum::<f64>()
                        / real
                }
                // `local` ignores the layout: hitpoints in order, padded to whole workgroups.
                GatherMethod::Local => {
                    hitpoints.len().div_ceil(layout.workgroup) as f64 * w * ps.len() as f64 / real
                }
                _ => 0.0,
            };
            println!("{partitioner:>8} {g:>22}: staged × W per hitpoint {measured:.2}, predicted {expected:.2}, per-thread tests {:.2}", c.tests as f64 / real);
            if g == GatherMethod::Grid {
                // The host computes the group box in the same f32 arithmetic; a hitpoint exactly
                // on a cell boundary could still fall either way, so allow 0.5 %.
                assert!(
                    (measured - expected).abs() <= 5e-3 * expected,
                    "{partitioner} grid: staged {measured} vs predicted {expected}"
                );
                assert!(
                    measured >= c.tests as f64 / real,
                    "a thread tests only staged photons"
                );
            } else {
                assert_eq!(measured, expected, "{partitioner} {g}: staged photons");
            }
        }
    }
}
