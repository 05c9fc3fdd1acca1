//! The BVH finds the same nearest hit as testing every triangle.

use glam::Vec3;
use ppmlab::geometry::{intersect_triangle, trace, Ray};
use ppmlab::rng::Sampler;
use ppmlab::sampling::uniform_sphere;
use ppmlab::scene::file::load_scene;

#[test]
fn bvh_matches_brute_force_on_random_rays() {
    for name in ["cornell", "cornell-caustics"] {
        let scene = load_scene(name).unwrap();
        let (lo, hi) = scene.bounds;
        let mut s = Sampler::new(3, 0, 0);
        let eps = scene.epsilon();
        let mut hits = 0;
        for _ in 0..2000 {
            let o = lo + (hi - lo) * Vec3::new(s.next(), s.next(), s.next());
            let ray = Ray {
                origin: o,
                dir: uniform_sphere(s.next(), s.next()),
            };
            let brute = scene
                .triangles
                .iter()
                .filter_map(|t| intersect_triangle(&ray, t, eps, f32::INFINITY))
                .fold(f32::INFINITY, f32::min);
            match trace(&scene.bvh, &scene.triangles, &ray, eps) {
                Some(h) => {
                    hits += 1;
                    assert!(
                        (h.t - brute).abs() <= 1e-4 * brute.max(1.0),
                        "{name}: bvh t {} brute {}",
                        h.t,
                        brute
                    );
                }
                None => assert!(brute.is_infinite(), "{name}: bvh missed a hit at {brute}"),
            }
        }
        assert!(
            hits > 1500,
            "{name}: rays inside the room should mostly hit ({hits})"
        );
        assert!(ppmlab::scene::bvh4::stack_bound(&scene.bvh) <= ppmlab::geometry::BVH_STACK);
    }
}
