//! No light passes through a closed surface or a thin wall: the path tracer is black where no
//! light can arrive, eye rays and photons never slip through a closed box (CPU and OpenCL), and
//! rays aimed exactly at a box's edges, face diagonals and vertices hit it on the side they come
//! from. Scenes: tests/scenes/ (box.obj: the cube [-1, 1]³, one object, 12 single-sided
//! triangles with outward normals).

mod common;

use glam::{Mat3, Vec3};
#[cfg(feature = "opencl")]
use ppmlab::backend::Backend;
use ppmlab::geometry::{trace, v3, Ray};
use ppmlab::rng::Sampler;
use ppmlab::scene::{file::load_scene, Camera, MeshObject, Scene, SceneDesc};
#[cfg(feature = "opencl")]
use ppmlab::settings::{BackendKind, RenderSettings};
use ppmlab::types::{material_kind, Hitpoint, Material, Photon, PointLight};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// One OpenCL test at a time (concurrent contexts on PoCL were seen to fail buffer creation).
static LOCK: Mutex<()> = Mutex::new(());

/// Paths per pixel of the path-tracer tests (the default of `ppmlab reference`).
const SPP: u32 = 256;
/// Image size of the eye-pass tests (65 536 eye rays).
const EYE_SIZE: u32 = 256;
/// Photon paths of the photon-pass tests.
const PATHS: u32 = 200_000;

fn scene(name: &str) -> Arc<Scene> {
    let path = format!("{}/tests/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Arc::new(load_scene(&path).unwrap_or_else(|e| panic!("{path}: {e:#}")))
}

/// The OpenCL eye pass of `scene` at `width`² (None, after a visible SKIPPED line or a
/// required-device failure, without OpenCL: `common::opencl`).
fn opencl_eye(scene: &Arc<Scene>, width: u32) -> Option<ppmlab::pipeline::EyePass> {
    #[cfg(feature = "opencl")]
    if common::opencl() {
        return Some(opencl_backend(scene, width, 1000).eye_pass().unwrap().0);
    }
    #[cfg(not(feature = "opencl"))]
    let _ = (common::opencl(), scene, width);
    None
}

/// The OpenCL photon pass of `scene` (iteration 0, `paths` paths), or None as [`opencl_eye`].
fn opencl_photons(scene: &Arc<Scene>, paths: u32) -> Option<Vec<Photon>> {
    #[cfg(feature = "opencl")]
    if common::opencl() {
        return Some(opencl_backend(scene, 32, paths).photon_pass(0).unwrap());
    }
    #[cfg(not(feature = "opencl"))]
    let _ = (common::opencl(), scene, paths);
    None
}

#[cfg(feature = "opencl")]
fn opencl_backend(scene: &Arc<Scene>, width: u32, photons: u32) -> ppmlab::cl::OpenClBackend {
    let s = RenderSettings {
        scene: scene.name.clone(),
        width,
        height: width,
        photons,
        backend: BackendKind::OpenCl,
        ..Default::default()
    };
    ppmlab::cl::OpenClBackend::new(scene.clone(), &s).expect("OpenCL backend")
}

/// Pixels of the path tracer's image (the scene's own 32×32) above zero, and the largest value.
fn lit_pixels(scene: &Scene, spp: u32) -> (Vec<usize>, f32, ppmlab::image::Image) {
    let img = ppmlab::reference::render(scene, 32, 32, spp, 1);
    let max = img.data.iter().flatten().fold(0.0f32, |m, &v| m.max(v));
    let lit = (0..img.data.len())
        .filter(|&i| img.data[i].iter().any(|&v| v != 0.0))
        .collect();
    (lit, max, img)
}

/// Outward normals of the faces of the axis-aligned box `lo..hi` that `x` lies on (within 1e-5 of
/// the box's size, more than the error of a computed hit point: more than one at an edge).
fn box_faces(x: Vec3, lo: Vec3, hi: Vec3) -> Vec<Vec3> {
    let tol = 1e-5 * (hi - lo).max_element();
    let mut out = Vec::new();
    for k in 0..3 {
        for (plane, sign) in [(lo[k], -1.0), (hi[k], 1.0)] {
            if (x[k] - plane).abs() <= tol {
                let mut n = Vec3::ZERO;
                n[k] = sign;
                out.push(n);
            }
        }
    }
    out
}

/// Hitpoints whose eye-facing normal is on the wrong side of the box (outside wanted when
/// `outside`), and hitpoints not on the box at all.
fn wrong_side_hitpoints(hitpoints: &[Hitpoint], lo: Vec3, hi: Vec3, outside: bool) -> usize {
    hitpoints
        .iter()
        .filter(|h| {
            let n = Vec3::new(h.normal_n[0], h.normal_n[1], h.normal_n[2]);
            let faces = box_faces(Vec3::from(h.position()), lo, hi);
            // Right side: n equals one face's outward normal (outside) or its opposite (inside).
            !faces.iter().any(|f| {
                if outside {
                    n.dot(*f) > 0.5
                } else {
                    n.dot(*f) < -0.5
                }
            })
        })
        .count()
}

/// Each photon's direction of travel when it was stored: from the point light (the scenes have
/// one) for bounce 0, else from the photon its path stored one bounce before (every surface is
/// diffuse, so every interaction stores one).
fn arrivals(photons: &[Photon], all: &[Photon], light: Vec3) -> Vec<(Vec3, Vec3, u32)> {
    let by_key: HashMap<(u32, u32), &Photon> =
        all.iter().map(|p| ((p.path, p.bounce), p)).collect();
    photons
        .iter()
        .map(|p| {
            let x = Vec3::from(p.pos3());
            let from = if p.bounce == 0 {
                light
            } else {
                let prev = by_key
                    .get(&(p.path, p.bounce - 1))
                    .expect("every bounce of an all-diffuse path stores a photon");
                Vec3::from(prev.pos3())
            };
            (x, (x - from).normalize(), p.object)
        })
        .collect()
}

/// Photons of `on_box` (a subset of `all`, the whole pass) that arrived at the box from the
/// wrong side (from outside when the light is inside it, from inside when it is outside), or
/// that are not on the box.
fn wrong_side_photons(on_box: &[Photon], all: &[Photon], light: Vec3, lo: Vec3, hi: Vec3) -> usize {
    let inside = (lo.cmplt(light) & light.cmplt(hi)).all();
    arrivals(on_box, all, light)
        .iter()
        .filter(|(x, d, _)| {
            let faces = box_faces(*x, lo, hi);
            // Arrived from inside: travelling along the outward normal.
            !faces.iter().any(|f| {
                if inside {
                    d.dot(*f) > 0.0
                } else {
                    d.dot(*f) < 0.0
                }
            })
        })
        .count()
}

// The path-tracer bound is 0: every pixel measured exactly 0 with spawn_origin (with the old
// fixed-epsilon offsets box_camera_inside had 83 of 1024 pixels above 0, max 7.6e-4).
#[test]
fn path_tracer_is_black_outside_a_box_lit_from_inside() {
    let s = scene("box_light_inside");
    let (lit, max, _) = lit_pixels(&s, SPP);
    println!(
        "box_light_inside: {} of 1024 pixels above 0, max {max:e}",
        lit.len()
    );
    assert!(lit.is_empty(), "{} pixels leak (max {max:e})", lit.len());
}

#[test]
fn path_tracer_is_black_inside_a_box_lit_from_outside() {
    let s = scene("box_camera_inside");
    let (lit, max, _) = lit_pixels(&s, SPP);
    println!(
        "box_camera_inside: {} of 1024 pixels above 0, max {max:e}",
        lit.len()
    );
    assert!(lit.is_empty(), "{} pixels leak (max {max:e})", lit.len());
}

fn eye_side(name: &str, outside: bool) {
    let s = scene(name);
    let (lo, hi) = s.bounds;
    let cpu = ppmlab::cpu::eye::eye_pass(&s, EYE_SIZE, EYE_SIZE, 1);
    let wrong = wrong_side_hitpoints(&cpu.hitpoints, lo, hi, outside);
    println!(
        "{name}: CPU eye pass, {} hitpoints, {wrong} on the wrong side",
        cpu.hitpoints.len()
    );
    assert!(
        cpu.hitpoints.len() > 1000,
        "the box should fill much of the view"
    );
    assert_eq!(wrong, 0, "{name}: CPU eye rays slipped through");
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = opencl_eye(&s, EYE_SIZE) else {
        return;
    };
    let wrong = wrong_side_hitpoints(&gpu.hitpoints, lo, hi, outside);
    println!(
        "{name}: OpenCL eye pass, {} hitpoints, {wrong} on the wrong side",
        gpu.hitpoints.len()
    );
    assert_eq!(
        gpu.hitpoints.len(),
        cpu.hitpoints.len(),
        "{name}: hitpoint count"
    );
    assert_eq!(wrong, 0, "{name}: OpenCL eye rays slipped through");
}

#[test]
fn eye_rays_from_outside_hit_the_outside() {
    eye_side("box_light_inside", true);
}

#[test]
fn eye_rays_from_inside_hit_the_inside() {
    eye_side("box_camera_inside", false);
}

fn photon_side(name: &str) {
    let s = scene(name);
    let (lo, hi) = s.bounds;
    let light = v3(s.point_lights[0].position);
    let cpu = ppmlab::cpu::photon::photon_pass(&s, 1, 0, PATHS);
    let wrong = wrong_side_photons(&cpu, &cpu, light, lo, hi);
    println!(
        "{name}: CPU photon pass, {} photons, {wrong} arrived from the wrong side",
        cpu.len()
    );
    assert!(cpu.len() > 1000, "{name}: too few photons on the box");
    assert_eq!(wrong, 0, "{name}: CPU photons slipped through");
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let Some(gpu) = opencl_photons(&s, PATHS) else {
        return;
    };
    let wrong = wrong_side_photons(&gpu, &gpu, light, lo, hi);
    println!(
        "{name}: OpenCL photon pass, {} photons, {wrong} arrived from the wrong side",
        gpu.len()
    );
    assert_eq!(wrong, 0, "{name}: OpenCL photons slipped through");
}

#[test]
fn photons_from_a_light_inside_stay_inside() {
    photon_side("box_light_inside");
}

#[test]
fn photons_from_a_light_outside_stay_outside() {
    photon_side("box_camera_inside");
}

/// The cube `c + rot · (h ⊙ [-1, 1]³)` as one object (box.obj's vertex order and winding).
fn cube(name: &str, c: Vec3, h: Vec3, rot: Mat3) -> MeshObject {
    let corner = |i: u32| {
        let b = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1)];
        let (x, y, z) = b[(i % 4) as usize];
        let z = if i >= 4 { -z } else { z };
        c + rot * (Vec3::new(x as f32, y as f32, z as f32) * h)
    };
    let faces: Vec<[u32; 3]> = [
        [1, 4, 3],
        [1, 3, 2],
        [5, 6, 7],
        [5, 7, 8],
        [1, 2, 6],
        [1, 6, 5],
        [4, 8, 7],
        [4, 7, 3],
        [1, 5, 8],
        [1, 8, 4],
        [2, 3, 7],
        [2, 7, 6],
    ]
    .iter()
    .map(|f| f.map(|i| i - 1))
    .collect();
    MeshObject {
        name: name.into(),
        positions: (0..8).map(corner).collect(),
        face_materials: vec![0; faces.len()],
        faces,
    }
}

fn white() -> Material {
    Material {
        albedo: [0.8, 0.8, 0.8, 0.0],
        emission: [0.0; 4],
        kind: material_kind::DIFFUSE,
        ior: 1.0,
        _pad: [0; 2],
    }
}

/// A scene of the given objects lit by one point light.
fn build(objects: Vec<MeshObject>, light: Vec3, eye: Vec3, look_at: Vec3) -> Arc<Scene> {
    let desc = SceneDesc {
        name: "generated".into(),
        objects,
        materials: vec![white()],
        point_lights: vec![PointLight {
            position: light.extend(0.0).into(),
            power: [1.0, 1.0, 1.0, 0.0],
        }],
        camera: Some(Camera {
            eye: eye.into(),
            look_at: look_at.into(),
            up: [0.0, 1.0, 0.0],
            fov: 40.0,
        }),
        ..Default::default()
    };
    Arc::new(Scene::build(desc, "generated").unwrap())
}

#[test]
fn photons_cross_no_box_inside_a_room() {
    // The cube (object 0) inside a room (a larger closed box, object 1). Light in the cube: a
    // photon that slips out is stored on the room, or on the cube's outside. Light in the room:
    // one that slips in is stored on the cube's inside.
    let (lo, hi) = (Vec3::splat(-1.0), Vec3::ONE);
    for light in [Vec3::new(0.21, 0.33, -0.17), Vec3::new(1.9, 2.3, -1.4)] {
        let room = cube("room", Vec3::ZERO, Vec3::splat(3.0), Mat3::IDENTITY);
        let inner = cube("box", Vec3::ZERO, Vec3::ONE, Mat3::IDENTITY);
        let s = build(
            vec![inner, room],
            light,
            Vec3::new(2.5, 2.0, 2.8),
            Vec3::ZERO,
        );
        let inside = light.abs().max_element() < 1.0;
        let check = |photons: &[Photon], backend: &str| {
            let on_room = photons.iter().filter(|p| p.object == 1).count();
            let on_box: Vec<Photon> = photons.iter().filter(|p| p.object == 0).copied().collect();
            let wrong = wrong_side_photons(&on_box, photons, light, lo, hi);
            let where_ = if inside {
                "light in the box"
            } else {
                "light in the room"
            };
            println!("{where_}, {backend}: {} photons, {on_room} on the room, {} on the box, {wrong} of them from the wrong side", photons.len(), on_box.len());
            assert!(
                on_box.len() > 10_000,
                "{backend}: too few photons on the box"
            );
            assert_eq!(wrong, 0, "{backend}: photons crossed the box");
            if inside {
                assert_eq!(on_room, 0, "{backend}: photons slipped out of the box");
            }
        };
        check(&ppmlab::cpu::photon::photon_pass(&s, 1, 0, PATHS), "CPU");
        let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(gpu) = opencl_photons(&s, PATHS) {
            check(&gpu, "OpenCL");
        }
    }
}

/// Rays aimed exactly at points of the box's edges, face diagonals (the triangles' shared
/// edges) and vertices, from outside and entering, or from inside and leaving (the direction
/// crosses every face through the target at more than 1° from grazing): (origin, direction,
/// distance to the target).
fn aimed_rays(c: Vec3, h: Vec3, rot: Mat3, from_inside: bool, n: usize) -> Vec<(Vec3, Vec3, f32)> {
    let mut rng = Sampler::new(7, from_inside as u32, 0);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let corner = |u: f32| {
            let i = (u * 8.0) as u32 % 8;
            Vec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { -1.0 } else { 1.0 },
            )
        };
        let (a, b) = (corner(rng.next()), corner(rng.next()));
        let f = rng.next();
        // A vertex one time in ten, else a point of the segment a–b.
        let local = a + (b - a) * if rng.next() < 0.1 { f.round() } else { f };
        let on = (0..3).filter(|&k| local[k].abs() == 1.0);
        let normals: Vec<Vec3> = on
            .map(|k| Vec3::from(std::array::from_fn(|j| if j == k { local[k] } else { 0.0 })))
            .collect();
        // World direction; the faces' world normals are rot · (local normal).
        let dir = ppmlab::sampling::uniform_sphere(rng.next(), rng.next());
        let crossing = |m: &Vec3| (rot * *m).dot(dir) * if from_inside { 1.0 } else { -1.0 };
        if normals.is_empty() || normals.iter().any(|m| crossing(m) < 0.0175) {
            continue;
        }
        let target = c + rot * (local * h);
        let dist = if from_inside {
            (0.05 + 0.9 * rng.next()) * h.min_element()
        } else {
            (2.0 + 3.0 * rng.next()) * h.max_element()
        };
        let origin = target - dir * dist;
        if from_inside && ((rot.transpose() * (origin - c)) / h).abs().max_element() >= 0.99 {
            continue;
        }
        out.push((
            origin,
            (target - origin).normalize(),
            (target - origin).length(),
        ));
    }
    out
}

/// Of rays aimed at a closed box: those whose first hit is on the wrong side of the surface,
/// that miss, or that hit far from the target.
fn slipped(s: &Scene, rays: &[(Vec3, Vec3, f32)], from_inside: bool) -> [usize; 3] {
    let mut bad = [0; 3];
    for &(origin, dir, t_target) in rays {
        match trace(&s.bvh, &s.triangles, &Ray { origin, dir }, 0.0) {
            None => bad[1] += 1,
            Some(hit) => {
                let back = dir.dot(v3(s.triangles[hit.triangle as usize].normal)) > 0.0;
                if back != from_inside {
                    bad[0] += 1;
                } else if (hit.t - t_target).abs() > 1e-4 * t_target {
                    bad[2] += 1;
                }
            }
        }
    }
    bad
}

/// The boxes of the aimed-ray tests: box.obj's cube, a rotated, offset box (no coordinate exact
/// in a few bits), and the same box about the origin, where 17 of its triangles' 24 corners
/// v1, v2 differ from v0 + (v1 − v0) in f32 (the corners must be stored, not rebuilt from edges).
fn stress_boxes() -> [(&'static str, Vec3, Vec3, Mat3); 3] {
    let (h, rot) = (
        Vec3::new(0.7, 1.3, 0.45),
        Mat3::from_euler(glam::EulerRot::XYZ, 0.4, 1.1, -0.7),
    );
    [
        ("box.obj's cube", Vec3::ZERO, Vec3::ONE, Mat3::IDENTITY),
        ("a rotated, offset box", Vec3::new(3.7, -12.1, 5.3), h, rot),
        (
            "a rotated box about the origin",
            Vec3::new(0.13, -0.07, 0.05),
            h,
            rot,
        ),
    ]
}

#[test]
fn rays_aimed_at_edges_and_vertices_never_slip_through() {
    for (label, c, h, rot) in stress_boxes() {
        let s = build(vec![cube("box", c, h, rot)], c, c + Vec3::splat(5.0), c);
        for from_inside in [false, true] {
            let rays = aimed_rays(c, h, rot, from_inside, 100_000);
            let [wrong, miss, far] = slipped(&s, &rays, from_inside);
            let from = if from_inside { "inside" } else { "outside" };
            println!("{label}, 100000 rays from {from}: {wrong} first hits on the wrong side, {miss} misses, {far} far from the target");
            assert_eq!(
                [wrong, miss, far],
                [0, 0, 0],
                "{label}: rays from {from} slipped through"
            );
        }
    }
}

#[test]
fn rays_leaving_near_edges_and_vertices_stay_on_their_side() {
    // Where a ray aimed at an edge or vertex hits, the next rays start at spawn_origin on the
    // side it came from: 8 diffuse directions (from inside each must hit the box's inside, from
    // outside none may hit the convex box) and, from inside, a shadow segment to a light outside.
    for (label, c, h, rot) in stress_boxes() {
        let light = c + rot * (h * Vec3::new(2.3, 2.9, -1.7));
        let s = build(vec![cube("box", c, h, rot)], light, c + Vec3::splat(5.0), c);
        for from_inside in [false, true] {
            let mut rng = Sampler::new(11, from_inside as u32, 0);
            let (mut rays, mut bad, mut shadows, mut lit) = (0, 0, 0, 0);
            for (origin, dir, _) in aimed_rays(c, h, rot, from_inside, 20_000) {
                let Some(hit) = trace(&s.bvh, &s.triangles, &Ray { origin, dir }, 0.0) else {
                    continue;
                };
                let tri = &s.triangles[hit.triangle as usize];
                let ng = v3(tri.normal);
                let n = if dir.dot(ng) < 0.0 { ng } else { -ng };
                let o = ppmlab::geometry::spawn_origin(tri, origin + dir * hit.t, n);
                for _ in 0..8 {
                    let d = ppmlab::sampling::cosine_hemisphere(n, rng.next(), rng.next());
                    let next = trace(&s.bvh, &s.triangles, &Ray { origin: o, dir: d }, 0.0);
                    let on_inside = |h: &ppmlab::geometry::Hit| {
                        d.dot(v3(s.triangles[h.triangle as usize].normal)) > 0.0
                    };
                    rays += 1;
                    bad += if from_inside {
                        !next.is_some_and(|h| on_inside(&h))
                    } else {
                        next.is_some()
                    } as usize;
                }
                if from_inside && n.dot(light - o) > 0.0 {
                    shadows += 1;
                    lit += ppmlab::geometry::unoccluded(&s.bvh, &s.triangles, o, light) as usize;
                }
            }
            let from = if from_inside { "inside" } else { "outside" };
            println!("{label}, from {from}: {bad} of {rays} spawned rays crossed the surface, {lit} of {shadows} shadow segments to the light outside unblocked");
            assert_eq!(
                bad + lit,
                0,
                "{label}: spawned rays from {from} crossed the surface"
            );
        }
    }
}

/// The eye pass's hitpoint of every pixel, by pixel (the thin-wall scenes have no glass).
fn objects_seen(scene: &Scene) -> Vec<Option<u32>> {
    let mut out = vec![None; 32 * 32];
    for h in ppmlab::cpu::eye::eye_pass(scene, 32, 32, 1).hitpoints {
        out[h.pixel() as usize] = Some(h.object());
    }
    out
}

fn thin(kind: &str) {
    let dark = scene(&format!("thin_{kind}_dark"));
    let seen = objects_seen(&dark);
    let wall = dark.objects.iter().position(|o| o.name == kind).unwrap() as u32;
    let dark_face = seen.iter().filter(|&&o| o == Some(wall)).count();
    let (lit, max, _) = lit_pixels(&dark, SPP);
    println!("thin_{kind}_dark: {dark_face} pixels see the {kind}'s dark face; {} of 1024 pixels above 0, max {max:e}", lit.len());
    assert!(dark_face > 200, "the camera should see the dark face");
    assert!(
        lit.is_empty(),
        "thin_{kind}_dark: {} pixels lit (max {max:e})",
        lit.len()
    );

    let lit_scene = scene(&format!("thin_{kind}_lit"));
    let seen = objects_seen(&lit_scene);
    let (_, _, img) = lit_pixels(&lit_scene, SPP);
    let face: Vec<usize> = (0..seen.len()).filter(|&p| seen[p] == Some(wall)).collect();
    let black = face
        .iter()
        .filter(|&&p| img.data[p].iter().all(|&v| v == 0.0))
        .count();
    let min = face
        .iter()
        .map(|&p| img.data[p][0])
        .fold(f32::INFINITY, f32::min);
    println!(
        "thin_{kind}_lit: {} pixels see the lit face, {black} of them black, min {min:e}",
        face.len()
    );
    assert!(face.len() > 200, "the camera should see the lit face");
    assert_eq!(black, 0, "thin_{kind}_lit: the lit face has black pixels");
}

#[test]
fn path_traced_thin_wall_lights_only_its_lit_face() {
    thin("wall");
}

#[test]
fn path_traced_thin_slab_lights_only_its_lit_face() {
    thin("slab");
}

/// Dark-side floor points at 10⁻³ … 10⁻⁶ from the wall's or slab's dark face (seen from the dark
/// camera) and points of the dark face as far above the floor: of the rays spawned there (8
/// diffuse directions each) and the shadow segments to the light, those that reach the lit side
/// or the light, and how many. (Not closer: the wall stands on the floor's interior, a
/// T-junction of two objects, not a shared edge, and at 10⁻⁷, below an ulp of the camera's
/// coordinates (2.4e-7), the eye ray itself may pass under the wall: 4434 of 170523 leaked.)
fn junction_leaks(s: &Scene) -> (usize, usize) {
    let light = v3(s.point_lights[0].position);
    let dark_x = s.objects[1].min[0];
    let lit_x = s.objects[1].max[0];
    let eye = Vec3::from(s.camera.eye);
    let mut rng = Sampler::new(13, 0, 0);
    let (mut leaks, mut total) = (0, 0);
    for i in 0..20_000 {
        let gap = 10f32.powi(-3 - i % 4);
        let z = 1.8 * rng.next() - 0.9;
        let target = if i % 2 == 0 {
            Vec3::new(dark_x - gap, 0.0, z)
        } else {
            Vec3::new(dark_x, gap, z)
        };
        let dir = (target - eye).normalize();
        let Some(hit) = trace(&s.bvh, &s.triangles, &Ray { origin: eye, dir }, 0.0) else {
            continue;
        };
        let tri = &s.triangles[hit.triangle as usize];
        let ng = v3(tri.normal);
        let n = if dir.dot(ng) < 0.0 { ng } else { -ng };
        let o = ppmlab::geometry::spawn_origin(tri, eye + dir * hit.t, n);
        for _ in 0..8 {
            let d = ppmlab::sampling::cosine_hemisphere(n, rng.next(), rng.next());
            let next = trace(&s.bvh, &s.triangles, &Ray { origin: o, dir: d }, 0.0);
            total += 1;
            // On the lit side: beyond the lit face, or on the wall arriving from +x.
            leaks += next.is_some_and(|h| {
                let on_wall = s.triangles[h.triangle as usize].object == 1;
                (o + d * h.t).x > lit_x + 1e-6 || (on_wall && d.x < 0.0)
            }) as usize;
        }
        if n.dot(light - o) > 0.0 {
            total += 1;
            leaks += ppmlab::geometry::unoccluded(&s.bvh, &s.triangles, o, light) as usize;
        }
    }
    (leaks, total)
}

// Measured 0 leaks (with the old fixed-epsilon offsets: 5000 of 170000).
#[test]
fn nothing_crosses_where_the_thin_wall_meets_the_floor() {
    for name in ["thin_wall_dark", "thin_slab_dark"] {
        let s = scene(name);
        let (leaks, total) = junction_leaks(&s);
        println!("{name}: {leaks} of {total} rays and shadow segments from the dark side reach the lit side");
        assert!(total > 100_000);
        assert_eq!(leaks, 0, "{name}: light crosses at the foot of the wall");
    }
}

/// Photons on the dark side of the thin wall or slab: behind its lit face, or on the wall or slab
/// arriving from x < 0.
fn dark_photons(s: &Scene) -> usize {
    let light = v3(s.point_lights[0].position);
    // The lit face's x (0 for the wall, 0.001 for the slab), less 1e-6 for the hit point's error.
    let lit_x = s.objects[1].max[0] - 1e-6;
    let photons = ppmlab::cpu::photon::photon_pass(s, 1, 0, PATHS);
    arrivals(&photons, &photons, light)
        .iter()
        .filter(|(x, d, object)| x.x < lit_x || (*object == 1 && d.x > 0.0))
        .count()
}

#[test]
fn photons_stay_on_the_lit_side_of_thin_walls() {
    for name in ["thin_wall_lit", "thin_slab_lit"] {
        let s = scene(name);
        let n = dark_photons(&s);
        println!("{name}: {n} photons on the dark side");
        assert_eq!(n, 0, "{name}: photons reached the dark side");
    }
}

#[test]
fn the_cubes_flat_edges_are_its_faces_diagonals() {
    // spawn_origin moves origins away from the cube's 12 edges (creases) but not across the
    // diagonal each face's two triangles share.
    let s = scene("box_light_inside");
    for t in &s.triangles {
        // A flat edge's inset is 0 (spawn_constants); every other edge's is positive.
        let flags = [t.v0[3], t.v1[3], t.v2[3]].map(|inset| inset == 0.0);
        let (a, b, c) = (v3(t.v0), v3(t.v1), v3(t.v2));
        let opposite = [(b - c).length(), (a - c).length(), (a - b).length()];
        let diagonal = opposite.map(|l| (l - 8f32.sqrt()).abs() < 1e-6);
        assert_eq!(flags, diagonal, "triangle {t:?}");
    }
}
