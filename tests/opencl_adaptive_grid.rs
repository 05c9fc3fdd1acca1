//! grid-adaptive and grid-packet on the device: the grids they derive from the current radii
//! are the GPU model's bit for bit (so the model counts what the device runs), they follow R
//! (halving every radius halves every gathered object's cells), their rows turn and are cut
//! (`shape_rows_for`), the two rungs gather the same sums bit for bit, and the fixed grids come
//! back when the rung changes.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::gather_method::GatherMethod;
use ppmlab::pipeline::{build_layout, object_grids, sites, GatherState};
use ppmlab::settings::RenderSettings;
use ppmlab_clustering::gpu_model::{Model, StateView};
use ppmlab_clustering::{PhotonSite, Registry};

/// cornell's counter state frozen on one rung of the grids that follow R.
struct Frozen {
    rung: GatherMethod,
    b: OpenClBackend,
    state: GatherState,
    layout: ppmlab_clustering::WorkgroupLayout,
    fixed: Vec<ppmlab_clustering::ObjectGrid>,
}

impl Frozen {
    fn new(gather: GatherMethod) -> Frozen {
        let (scene, base, hitpoints) = common::counter_state();
        let s = RenderSettings { gather, ..base };
        let registry = Registry::with_builtins();
        let (layout, _, _) = build_layout(&scene, &s, &hitpoints, &registry).unwrap();
        let fixed = object_grids(&scene, s.grid_divisions);
        let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
        b.set_keep_photons(true);
        let mut state = GatherState::initial(&hitpoints, 1.0);
        state.hitpoints = hitpoints;
        Frozen {
            rung: gather,
            b,
            state,
            layout,
            fixed,
        }
    }

    /// Freezes the state: the device's grids, the GPU model's grids for the rung of the same
    /// state (radii, photons stored), and the photons stored.
    fn grids(
        &mut self,
    ) -> (
        Vec<ppmlab_clustering::ObjectGrid>,
        Vec<ppmlab_clustering::ObjectGrid>,
        usize,
    ) {
        self.b.freeze(&self.state, &self.layout).unwrap();
        let dev = self.b.grids_in_use().to_vec();
        let photons: Vec<PhotonSite> = self
            .b
            .read_photons()
            .unwrap()
            .iter()
            .map(|p| p.site())
            .collect();
        let site_list = sites(&self.state.hitpoints);
        let radius2: Vec<f32> = self.state.hitpoints.iter().map(|h| h.pos_r2[3]).collect();
        let model = Model::new(StateView {
            sites: &site_list,
            radius2: &radius2,
            photons: &photons,
            grids: &self.fixed,
        })
        .unwrap();
        (
            dev,
            model.grids_following_r(&self.layout, self.rung),
            photons.len(),
        )
    }
}

#[test]
fn device_grids_follow_r_and_equal_the_models() {
    if !common::opencl() {
        return;
    }
    let mut f = Frozen::new(GatherMethod::GridAdaptive);
    let fixed = f.fixed.clone();
    let mut widths = Vec::new();
    for halve in [false, true] {
        if halve {
            for h in &mut f.state.hitpoints {
                h.pos_r2[3] *= 0.25;
            }
        }
        let (dev, model, _) = f.grids();
        assert_eq!(model, dev, "halved {halve}: device vs model grids");
        assert_ne!(
            dev, fixed,
            "the grids should differ from the division factor's"
        );
        widths.push(dev.iter().map(|g| g.cell_width).collect::<Vec<f32>>());
    }
    let gathered: Vec<u32> = f.layout.groups.iter().map(|g| g.object).collect();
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
    f.b.set_gather(GatherMethod::GridThread);
    f.b.freeze(&f.state, &f.layout).unwrap();
    assert_eq!(f.b.grids_in_use(), &fixed[..]);
}

/// grid-adaptive's and grid-packet's grids on the device are the model's (the grids that
/// follow R with rows along each object's longest side, cut finer along it: `shape_rows_for`):
/// rows turn on cornell's side walls (flat in x) and the cells are cut, within the cell cap.
/// The two rungs walk the same rows in the same order, so every hitpoint's M and flux are the
/// same bits on both (grid-packet tests 16 lanes at a time, grid-adaptive one).
#[test]
fn device_grids_turn_rows_equal_the_models_and_both_rungs_gather_alike() {
    if !common::opencl() {
        return;
    }
    use ppmlab_clustering::adaptive_grid::cell_cap;
    let mut got = Vec::new();
    for rung in [GatherMethod::GridAdaptive, GatherMethod::GridPacket] {
        let mut f = Frozen::new(rung);
        let (dev, model, photons) = f.grids();
        let cap = cell_cap(photons);
        assert_eq!(model, dev, "{rung}: device vs model grids");
        let turned = dev.iter().filter(|g| g.row_axis != 0).count();
        let cut = dev.iter().filter(|g| g.row_width < g.cell_width).count();
        let cells: u64 = dev.iter().map(|g| g.cell_count() as u64).sum();
        println!(
            "{rung}: {turned} grids with rows not along x, {cut} cut along the row, {cells} cells"
        );
        assert!(
            turned >= 2,
            "{rung}: {turned}: the side walls' rows should turn"
        );
        assert!(cut >= 5, "{rung}: {cut}: the rows should be cut");
        assert!(cells <= cap, "{rung}: {cells} cells against a cap of {cap}");
        got.push((dev, f.b.frozen_result().unwrap()));
    }
    assert_eq!(got[0].0, got[1].0, "the two rungs' grids");
    let (a, b) = (&got[0].1, &got[1].1);
    assert_eq!(a.len(), b.len());
    let bits = |x: &ppmlab::pipeline::Gathered| (x.m, x.flux.map(f32::to_bits));
    let differ = a.iter().zip(b).filter(|(x, y)| bits(x) != bits(y)).count();
    let total: u64 = a.iter().map(|x| x.m as u64).sum();
    println!(
        "{} hitpoints, {total} photons gathered, {differ} differ in M or flux bits",
        a.len()
    );
    assert!(total > 0);
    assert_eq!(differ, 0, "grid-adaptive vs grid-packet, bit for bit");
}

#[test]
fn sort_ranges_grow_when_the_cells_need_them() {
    if !common::opencl() {
        return;
    }
    // 300 000 paths plan max(2^20, 4 × 300 000) = 1.2M cells of sort ranges; radii of 0.5 on
    // cornell's 556-unit walls want more, and the pass's ≈ 540 000 photons allow up to 2.2M.
    let scene = std::sync::Arc::new(ppmlab::scene::file::load_scene("cornell").unwrap());
    let base = RenderSettings {
        scene: "cornell".into(),
        width: 32,
        height: 28,
        photons: 300_000,
        backend: ppmlab::settings::BackendKind::OpenCl,
        ..Default::default()
    };
    let eye = ppmlab::cpu::eye::eye_pass(&scene, base.width, base.height, base.seed);
    let state = GatherState::initial(&eye.hitpoints, 0.5);
    let registry = Registry::with_builtins();
    let (layout, _, _) = build_layout(&scene, &base, &state.hitpoints, &registry).unwrap();
    let mut got = Vec::new();
    for g in [GatherMethod::GridAdaptive, GatherMethod::GridThread] {
        let s = RenderSettings {
            gather: g,
            ..base.clone()
        };
        let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
        b.freeze(&state, &layout).unwrap();
        if g == GatherMethod::GridAdaptive {
            let cells: u64 = b.grids_in_use().iter().map(|g| g.cell_count() as u64).sum();
            let planned = ppmlab_clustering::adaptive_grid::cell_cap(300_000);
            println!("{cells} cells in use, {planned} planned");
            assert!(
                cells > planned,
                "{cells} cells: the ranges did not need to grow"
            );
        }
        got.push(b.frozen_result().unwrap());
    }
    // Both exact: the grown ranges gather what the fixed grid gathers, hitpoint for hitpoint.
    let differ = got[0]
        .iter()
        .zip(&got[1])
        .filter(|(a, b)| a.m != b.m)
        .count();
    let total: u64 = got[1].iter().map(|x| x.m as u64).sum();
    println!(
        "{} hitpoints, {total} photons gathered, {differ} differ",
        got[0].len()
    );
    assert!(total > 0);
    assert_eq!(differ, 0);
}
