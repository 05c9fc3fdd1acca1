//! The kernels' BVH trace (kernels/geometry.h: a leaf's triangles in one vector test) finds the
//! triangle and the t bits the CPU's `geometry::trace` finds, ray by ray — also where several
//! triangles are hit at the same t (rays aimed at shared vertices and edges), where the two
//! decide alike: the lower triangle of a leaf wins.
#![cfg(feature = "opencl")]

mod common;

use glam::Vec3;
use ppmlab::cl::probe::Probe;
use ppmlab::geometry::{intersect_triangle, trace, Ray};
use ppmlab::scene::file::load_scene;
use rand::{Rng, SeedableRng};

/// Rays from random points of the scene's box: in random directions, and aimed at every
/// triangle's vertices, edge midpoints and centroid.
fn rays(scene: &ppmlab::scene::Scene, rng: &mut rand::rngs::StdRng) -> Vec<Ray> {
    let (lo, hi) = scene.bounds;
    let point = |rng: &mut rand::rngs::StdRng| {
        let u = Vec3::new(rng.gen(), rng.gen(), rng.gen());
        lo + (hi - lo) * (0.02 + 0.96 * u)
    };
    let mut out = Vec::new();
    for _ in 0..20_000 {
        let o = point(rng);
        let d = Vec3::new(rng.gen(), rng.gen(), rng.gen()) * 2.0 - 1.0;
        if d.length() > 1e-3 {
            out.push(Ray {
                origin: o,
                dir: d.normalize(),
            });
        }
    }
    for t in &scene.triangles {
        let v = [t.v0, t.v1, t.v2].map(|p| Vec3::new(p[0], p[1], p[2]));
        let targets = [
            v[0],
            v[1],
            v[2],
            (v[0] + v[1]) * 0.5,
            (v[1] + v[2]) * 0.5,
            (v[2] + v[0]) * 0.5,
            (v[0] + v[1] + v[2]) / 3.0,
        ];
        for x in targets {
            for _ in 0..4 {
                let o = point(rng);
                let d = x - o;
                if d.length() > 1e-3 {
                    out.push(Ray {
                        origin: o,
                        dir: d.normalize(),
                    });
                }
            }
        }
    }
    out
}

#[test]
fn device_trace_equals_the_cpu_trace_ray_by_ray_ties_included() {
    if !common::opencl() {
        return;
    }
    let probe = Probe::new(0).expect("OpenCL probe");
    let mut rng = rand::rngs::StdRng::seed_from_u64(12);
    for name in ["cornell", "cornell-caustics"] {
        let scene = load_scene(name).unwrap();
        let rays = rays(&scene, &mut rng);
        let device = probe.trace(&scene, &rays).unwrap();
        let (mut ties, mut hits) = (0usize, 0usize);
        for (i, (r, &(tri, t_bits))) in rays.iter().zip(&device).enumerate() {
            let cpu = trace(&scene.bvh, &scene.triangles, r, 0.0);
            let want = cpu.map_or((u32::MAX, f32::INFINITY.to_bits()), |h| {
                (h.triangle, h.t.to_bits())
            });
            assert_eq!((tri, t_bits), want, "{name}: ray {i} {r:?}");
            // Triangles hit at the nearest t, by brute force: more than one is a tie.
            if let Some(h) = cpu {
                hits += 1;
                let at_t = scene
                    .triangles
                    .iter()
                    .filter(|t| intersect_triangle(r, t, 0.0, f32::INFINITY) == Some(h.t))
                    .count();
                ties += (at_t > 1) as usize;
            }
        }
        println!(
            "{name}: {} rays, {hits} hit, {ties} with a tie at the nearest t",
            rays.len()
        );
        // Rays aimed at shared corners and edges must exercise the tie rule, or this test
        // could not tell the two decisions apart.
        assert!(ties > 100, "{name}: only {ties} ties among {hits} hits");
    }
}
