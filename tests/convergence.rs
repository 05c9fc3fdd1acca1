//! PPM converges to the path tracer on `cornell` at 128×128, and both pass a furnace test.

mod common;
use common::cpu_render;
use ppmlab::image::compare;
use ppmlab::scene::file::load_scene;

#[test]
fn ppm_error_against_path_tracer_falls_with_iterations() {
    let scene = load_scene("cornell").unwrap();
    let reference = ppmlab::reference::render(&scene, 128, 128, 256, 99);
    let mut previous = f64::INFINITY;
    let mut last = None;
    for iterations in [4, 16, 64] {
        let (_, out) = cpu_render("cornell", 128, 128, 100_000, iterations);
        let m = compare(&out.image, &reference).unwrap();
        println!("iterations {iterations:3}: rmse {:.5}, relative rmse {:.5}, mean relative luminance difference {:.5}", m.rmse, m.relative_rmse, m.mean_relative_luminance_difference);
        assert!(
            m.rmse < previous,
            "RMSE did not fall: {} after {}",
            m.rmse,
            previous
        );
        previous = m.rmse;
        last = Some(m);
    }
    let m = last.unwrap();
    assert!(
        m.mean_relative_luminance_difference < 0.05,
        "mean relative luminance difference {}",
        m.mean_relative_luminance_difference
    );
}

/// A closed box whose walls all emit Le = 1 with albedo a = 0.5 has radiance Le / (1 − a) = 2
/// everywhere. PPM's photon paths stop after 8 bounces, which loses a^9/(1−a) ≈ 0.4 % here.
const FURNACE_RADIANCE: f64 = 2.0;

#[test]
fn furnace_ppm() {
    let (_, out) = cpu_render("furnace", 32, 32, 20_000, 32);
    let mean: f64 =
        out.image.data.iter().map(|p| p[1] as f64).sum::<f64>() / out.image.data.len() as f64;
    let mut v: Vec<f32> = out.image.data.iter().map(|p| p[1]).collect();
    v.sort_by(|a, b| a.total_cmp(b));
    let median = v[v.len() / 2] as f64;
    println!("PPM furnace: mean {mean:.4}, median {median:.4}, expected {FURNACE_RADIANCE}");
    // Hitpoints within R of a wall's edge see part of their disc off the wall (paper's
    // same-object rule), a boundary bias that shrinks with R: the mean gets 3 %, the median 2 %.
    assert!(
        (mean - FURNACE_RADIANCE).abs() < 0.03 * FURNACE_RADIANCE,
        "mean {mean}"
    );
    assert!(
        (median - FURNACE_RADIANCE).abs() < 0.02 * FURNACE_RADIANCE,
        "median {median}"
    );
}

#[test]
fn furnace_path_tracer() {
    let scene = load_scene("furnace").unwrap();
    let img = ppmlab::reference::render(&scene, 16, 16, 2048, 5);
    let mean: f64 = img.data.iter().map(|p| p[1] as f64).sum::<f64>() / img.data.len() as f64;
    let mut dev: Vec<f64> = img
        .data
        .iter()
        .map(|p| (p[1] as f64 - FURNACE_RADIANCE).abs())
        .collect();
    dev.sort_by(|a, b| a.total_cmp(b));
    let p90 = dev[dev.len() * 9 / 10];
    println!("path-traced furnace: mean {mean:.4}, 90th-percentile pixel deviation {p90:.4}, worst {:.4}", dev[dev.len() - 1]);
    assert!(
        (mean - FURNACE_RADIANCE).abs() < 0.01 * FURNACE_RADIANCE,
        "mean {mean}"
    );
    // Next-event estimation towards the adjacent walls has the 1/d² singularity near edges:
    // rare bright samples are expected, so the spread is judged by the 90th percentile.
    assert!(
        p90 < 0.1 * FURNACE_RADIANCE,
        "90 % of pixels should lie within 10 %, got {p90}"
    );
}

/// The reference's variance image predicts its own noise: two references with independent
/// seeds differ by MSE ≈ mean variance of the first + of the second.
#[test]
fn reference_variance_predicts_its_noise() {
    let scene = load_scene("cornell").unwrap();
    let (a, va) = ppmlab::reference::render_with_variance(&scene, 32, 32, 64, 1);
    let (b, vb) = ppmlab::reference::render_with_variance(&scene, 32, 32, 64, 2);
    let m = compare(&a, &b).unwrap();
    let mean_var = |v: &ppmlab::image::Image| {
        v.data
            .iter()
            .flat_map(|p| p.iter().map(|&x| x as f64))
            .sum::<f64>()
            / (v.data.len() * 3) as f64
    };
    let predicted = mean_var(&va) + mean_var(&vb);
    let ratio = m.rmse * m.rmse / predicted;
    println!("MSE between two 64-spp references {:.3e}, predicted by their variances {predicted:.3e}, ratio {ratio:.3}", m.rmse * m.rmse);
    assert!((0.7..1.4).contains(&ratio), "ratio {ratio}");
    // And the corrected RMSE of one against the other removes the second's noise only.
    let c = ppmlab::image::compare_with_variance(&a, &b, &vb).unwrap();
    let left = c.corrected_rmse.unwrap().powi(2) / mean_var(&va);
    println!("corrected MSE / first reference's own variance: {left:.3}");
    assert!(
        (0.6..1.5).contains(&left),
        "corrected MSE should leave the first image's noise: {left}"
    );
}
