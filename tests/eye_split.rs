//! The eye pass's split at glass is the expectation of the one-branch random choice: for pixels
//! that see the glass sphere, the Fresnel-weighted sum over the split branches (hitpoint
//! weights, directly seen emission) equals the mean over many seeds of the single random
//! branch (one slot: reflect with probability R, else refract), within the Monte Carlo error.

use ppmlab::cpu::eye::{eye_pass, eye_pixel};
use ppmlab::pipeline::{max_eye_branches, MAX_EYE_BRANCHES};
use ppmlab::scene::file::load_scene;
use ppmlab::types::Hitpoint;

/// Σ over a pixel's hitpoints of their weight and of weight × height (green channel; a stand-in
/// for any linear functional of the hitpoints), and the directly seen emission.
fn response(hitpoints: &[Hitpoint], direct: [f32; 3]) -> [f64; 3] {
    let mut r = [0.0, direct[1] as f64, 0.0];
    for h in hitpoints {
        let w = h.weight[1] as f64;
        r[0] += w;
        r[2] += w * h.pos_r2[1] as f64;
    }
    r
}

/// Mean, standard deviation and standard error over `seeds` seeds of `response` of pixel `p`
/// with at most `branches` branches.
fn stats(
    scene: &ppmlab::scene::Scene,
    p: u32,
    w: u32,
    h: u32,
    branches: u32,
    seeds: u32,
) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let (mut sum, mut sum2) = ([0.0; 3], [0.0; 3]);
    for seed in 0..seeds {
        let mut v = Vec::new();
        let (d, _rays) = eye_pixel(
            scene,
            p,
            w,
            h,
            seed.wrapping_mul(2654435761).wrapping_add(17),
            branches,
            |hp, _| v.push(hp),
        );
        let r = response(&v, d);
        for c in 0..3 {
            sum[c] += r[c];
            sum2[c] += r[c] * r[c];
        }
    }
    let n = seeds as f64;
    let mean = sum.map(|x| x / n);
    let sd = [0, 1, 2].map(|c| (sum2[c] / n - mean[c] * mean[c]).max(0.0).sqrt());
    (mean, sd, sd.map(|x| x / n.sqrt()))
}

#[test]
fn split_is_the_expectation_of_the_random_branch() {
    let scene = load_scene("cornell-caustics").unwrap();
    assert_eq!(max_eye_branches(&scene), MAX_EYE_BRANCHES);
    // `cornell` shares the MTL (glass included) but no triangle uses glass: no split.
    assert_eq!(max_eye_branches(&load_scene("cornell").unwrap()), 1);
    let (w, h) = (48, 42);
    let split = eye_pass(&scene, w, h, 1);
    let mut per_pixel = vec![0u32; (w * h) as usize];
    for hp in &split.hitpoints {
        per_pixel[hp.pixel() as usize] += 1;
    }
    assert!(
        per_pixel.iter().all(|&c| c <= MAX_EYE_BRANCHES),
        "at most MAX_EYE_BRANCHES hitpoints per pixel"
    );
    assert!(
        split
            .hitpoints
            .windows(2)
            .all(|p| p[0].pixel() <= p[1].pixel()),
        "pixel-major"
    );
    let glass: Vec<u32> = (0..w * h).filter(|&p| per_pixel[p as usize] > 1).collect();
    assert!(glass.len() >= 20, "only {} split pixels", glass.len());
    let seeds = 3000u32;
    let (mut checked, mut worst) = (0usize, 0.0f64);
    let (mut sd_split, mut sd_one) = (0.0, 0.0);
    for &p in glass.iter().step_by((glass.len() / 30).max(1)) {
        // Past MAX_EYE_BRANCHES branches the split pass chooses at random too, so both sides
        // are averaged over seeds.
        let (ms, ds, es) = stats(&scene, p, w, h, MAX_EYE_BRANCHES, seeds);
        let (m1, d1, e1) = stats(&scene, p, w, h, 1, seeds);
        for c in 0..3 {
            let tol = 5.0 * (es[c] * es[c] + e1[c] * e1[c]).sqrt() + 1e-6 * ms[c].abs().max(1e-3);
            worst = worst.max((ms[c] - m1[c]).abs() / tol);
            assert!(
                (ms[c] - m1[c]).abs() <= tol,
                "pixel {p} component {c}: split mean {} ± {} vs random-branch mean {} ± {}",
                ms[c],
                es[c],
                m1[c],
                e1[c]
            );
        }
        sd_split += ds[0];
        sd_one += d1[0];
        checked += 1;
    }
    println!(
        "{} split pixels of {}; {checked} checked over {seeds} seeds; worst |Δ| / tolerance {worst:.3}; spread of the weight over seeds: split {:.4}, one random branch {:.4}",
        glass.len(),
        w * h,
        sd_split / checked as f64,
        sd_one / checked as f64
    );
    // The point of the split: a pixel's hitpoints hardly depend on the seed any more.
    assert!(
        sd_split < 0.25 * sd_one,
        "split spread {sd_split} vs one branch {sd_one}"
    );
}
