//! grid-adaptive on the device: the grids it derives from the current radii are the GPU model's
//! bit for bit (so the model counts what the device runs), they follow R (halving every radius
//! halves every gathered object's cells), and the fixed grids come back when the rung changes.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::gather_method::GatherMethod;
use ppmlab::pipeline::{build_layout, object_grids, sites, GatherState};
use ppmlab::settings::RenderSettings;
use ppmlab_clustering::gpu_model::{Model, StateView};
use ppmlab_clustering::{PhotonSite, Registry};

#[test]
fn device_grids_follow_r_and_equal_the_models() {
    if !common::opencl() {
        return;
    }
    let (scene, base, hitpoints) = common::counter_state();
    let s = RenderSettings {
        gather: GatherMethod::GridAdaptive,
        ..base
    };
    let registry = Registry::with_builtins();
    let (layout, _, _) = build_layout(&scene, &s, &hitpoints, &registry).unwrap();
    let fixed = object_grids(&scene, s.grid_divisions);
    let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
    b.set_keep_photons(true);
    let mut state = GatherState::initial(&hitpoints, 1.0);
    state.hitpoints = hitpoints.clone();
    let mut widths = Vec::new();
    for halve in [false, true] {
        if halve {
            for h in &mut state.hitpoints {
                h.pos_r2[3] *= 0.25;
            }
        }
        b.freeze(&state, &layout).unwrap();
        let dev = b.grids_in_use().to_vec();
        let photons: Vec<PhotonSite> = b.read_photons().unwrap().iter().map(|p| p.site()).collect();
        let site_list = sites(&state.hitpoints);
        let radius2: Vec<f32> = state.hitpoints.iter().map(|h| h.pos_r2[3]).collect();
        let model = Model::new(StateView {
            sites: &site_list,
            radius2: &radius2,
            photons: &photons,
            grids: &fixed,
        })
        .unwrap();
        assert_eq!(
            model.adaptive_grids(&layout),
            dev,
            "halved {halve}: device vs model grids"
        );
        assert_ne!(
            dev, fixed,
            "the grids should differ from the division factor's"
        );
        widths.push(dev.iter().map(|g| g.cell_width).collect::<Vec<f32>>());
    }
    let gathered: Vec<u32> = layout.groups.iter().map(|g| g.object).collect();
    let mut checked = 0;
    for (o, (w0, w1)) in widths[0].iter().zip(&widths[1]).enumerate() {
        if gathered.contains(&(o as u32)) {
            // Mean of R/2 is exactly half the mean of R (a power-of-two scale).
            assert_eq!(*w1, w0 / 2.0, "object {o}: cells {w0} then {w1}");
            checked += 1;
        }
    }
    println!(
        "{checked} gathered objects, cell widths {:?} then {:?}",
        widths[0], widths[1]
    );
    assert!(checked >= 5, "{checked} gathered objects");
    // Back to grid-thread: the fixed grids again.
    b.set_gather(GatherMethod::GridThread);
    b.freeze(&state, &layout).unwrap();
    assert_eq!(b.grids_in_use(), &fixed[..]);
}
