//! PPM keeps light on the side it arrives from (the lit-side photon rule): a closed box lit from
//! inside is black from outside, a box seen from inside is black when lit from outside, and a
//! thin wall or slab (one object) lit from one side is black on its other face — on the CPU
//! backend and on every OpenCL rung. With the side test compiled out the same scenes are lit,
//! so these tests see the difference.

mod common;

use ppmlab::gather_method::GatherMethod;
use ppmlab::render::{render, RenderOptions};
use ppmlab::scene::{file::load_scene, Scene};
use ppmlab::settings::{BackendKind, RenderSettings};
use ppmlab_clustering::Registry;
use std::sync::Arc;

/// One OpenCL test at a time (concurrent contexts on PoCL were seen to fail).
static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn scene(name: &str) -> Arc<Scene> {
    let path = format!("{}/tests/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Arc::new(load_scene(&path).unwrap_or_else(|e| panic!("{path}: {e:#}")))
}

fn settings(scene: &Scene, backend: BackendKind, gather: GatherMethod) -> RenderSettings {
    RenderSettings {
        scene: scene.name.clone(),
        width: 32,
        height: 32,
        photons: 20_000,
        iterations: 4,
        backend,
        gather,
        grid_divisions: 16,
        ..Default::default()
    }
}

/// The rendered image (PPM estimate plus directly seen emission) and its per-pixel hitpoint
/// objects.
fn ppm(scene: &Arc<Scene>, s: &RenderSettings) -> (Vec<[f32; 3]>, Vec<Option<u32>>) {
    let registry = Registry::with_builtins();
    let out = render(scene.clone(), s, &RenderOptions::new(&registry)).unwrap();
    let mut seen = vec![None; (s.width * s.height) as usize];
    for h in &out.hitpoints {
        seen[h.pixel() as usize] = Some(h.object());
    }
    (out.image.data, seen)
}

fn lit(img: &[[f32; 3]]) -> usize {
    img.iter().filter(|p| p.iter().any(|&v| v != 0.0)).count()
}

/// Every backend and rung the test renders with.
fn cases(opencl: bool) -> Vec<(BackendKind, GatherMethod)> {
    let mut v = vec![(BackendKind::Cpu, GatherMethod::GridThread)];
    if opencl {
        v.extend(GatherMethod::ALL.iter().map(|&g| (BackendKind::OpenCl, g)));
    }
    v
}

fn black_box(name: &str) {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let sc = scene(name);
    for (b, g) in cases(common::opencl()) {
        let s = settings(&sc, b, g);
        let (img, seen) = ppm(&sc, &s);
        let hit = seen.iter().filter(|o| o.is_some()).count();
        assert!(
            hit > 100,
            "{name}: the camera should see the box ({hit} hitpoints)"
        );
        // Exactly black: no photon counts for any hitpoint, so τ stays 0.
        assert_eq!(
            lit(&img),
            0,
            "{name} {b:?} {g}: {} of 1024 pixels lit",
            lit(&img)
        );
        println!("{name} {b:?} {g}: {hit} hitpoints, every pixel black");
    }
}

#[test]
fn box_lit_from_inside_is_black_outside() {
    black_box("box_light_inside");
}

#[test]
fn box_lit_from_outside_is_black_inside() {
    black_box("box_camera_inside");
}

/// Without the side test (the gather built with LIT_SIDE_OFF) photons on the inside of the box
/// count for the hitpoints on its outside: the rule is what keeps the box black.
#[cfg(feature = "opencl")]
#[test]
fn without_the_side_test_the_box_leaks() {
    use ppmlab::backend::Backend;
    use ppmlab::cl::OpenClBackend;
    use ppmlab::pipeline::{build_layout, initial_radius, GatherState};
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !common::opencl() {
        return;
    }
    let sc = scene("box_light_inside");
    let s = settings(&sc, BackendKind::OpenCl, GatherMethod::GridThread);
    let eye = ppmlab::cpu::eye::eye_pass(&sc, s.width, s.height, s.seed);
    let r0 = initial_radius(&sc, &s, &eye);
    let state = GatherState::initial(&eye.hitpoints, r0);
    let registry = Registry::with_builtins();
    let (layout, _, _) = build_layout(&sc, &s, &state.hitpoints, &registry).unwrap();
    let mut with = OpenClBackend::new(sc.clone(), &s).unwrap();
    with.freeze(&state, &layout).unwrap();
    let m_with: u32 = with.frozen_result().unwrap().iter().map(|g| g.m).sum();
    let mut off = OpenClBackend::with_gather_defines(sc.clone(), &s, "-D LIT_SIDE_OFF=1").unwrap();
    off.freeze(&state, &layout).unwrap();
    let m_off: u32 = off.frozen_result().unwrap().iter().map(|g| g.m).sum();
    println!("box_light_inside: photons counted {m_with} with the rule, {m_off} without it");
    assert_eq!(m_with, 0);
    assert!(
        m_off > 1000,
        "without the side test the outside should gather ({m_off})"
    );
}

fn thin(kind: &str) {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let opencl = common::opencl();
    let dark = scene(&format!("thin_{kind}_dark"));
    let bright = scene(&format!("thin_{kind}_lit"));
    let wall = dark.objects.iter().position(|o| o.name == kind).unwrap() as u32;
    for (b, g) in cases(opencl) {
        let (img, seen) = ppm(&dark, &settings(&dark, b, g));
        let face: Vec<usize> = (0..seen.len()).filter(|&p| seen[p] == Some(wall)).collect();
        let lit_face = face
            .iter()
            .filter(|&&p| img[p].iter().any(|&v| v != 0.0))
            .count();
        // The floor is one object on both sides of the wall: within R of the wall's foot the
        // dark floor's hitpoints gather the lit floor's photons (they arrive from above, the
        // floor's lit side). That is density estimation's blur across a thin wall standing on
        // another object, not a leak through the wall; it is reported, not asserted.
        let floor_lit = (0..seen.len())
            .filter(|&p| seen[p].is_some_and(|o| o != wall) && img[p].iter().any(|&v| v != 0.0))
            .count();
        println!(
            "thin_{kind}_dark {b:?} {g}: {} pixels see the dark face, {lit_face} of them lit; \
             {floor_lit} dark-floor pixels lit (within R of the wall's foot)",
            face.len()
        );
        assert!(face.len() > 200, "the camera should see the dark face");
        assert_eq!(
            lit_face, 0,
            "thin_{kind}_dark {b:?} {g}: the dark face is lit"
        );
        let (img, seen) = ppm(&bright, &settings(&bright, b, g));
        let face: Vec<usize> = (0..seen.len()).filter(|&p| seen[p] == Some(wall)).collect();
        let black = face
            .iter()
            .filter(|&&p| img[p].iter().all(|&v| v == 0.0))
            .count();
        assert!(face.len() > 200, "the camera should see the lit face");
        assert!(
            black * 20 <= face.len(),
            "thin_{kind}_lit {b:?} {g}: {black} of {} lit-face pixels are black",
            face.len()
        );
    }
}

#[test]
fn thin_wall_lights_only_its_lit_face() {
    thin("wall");
}

#[test]
fn thin_slab_lights_only_its_lit_face() {
    thin("slab");
}
