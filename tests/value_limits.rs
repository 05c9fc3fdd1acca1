//! Values that f32 arithmetic cannot carry, or that change the result (issue 14): refused before
//! the work naming the flag, the scene file's key or the MTL line, or warned about when a clamp
//! or a radius changes the image. Each case runs the CLI on the CPU backend at a tiny size.

mod inputs;

use inputs::{fails, fixture, obj_text, quiet, render, run_env, warns, MTL};

/// The lit floor with `mtl` as its library; returns (dir, obj path).
fn scene_with(tag: &str, mtl: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let d = fixture(
        tag,
        &[
            ("s.obj", obj_text("s.mtl").as_bytes()),
            ("s.mtl", mtl.as_bytes()),
        ],
    );
    let p = d.join("s.obj");
    (d, p)
}

/// A scene file over the floor without an emitter material, with `extra` TOML appended.
fn toml_scene(tag: &str, extra: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let mtl = "newmtl white\nKd 0.7 0.7 0.7\nnewmtl light\nKd 0.5 0.5 0.5\n";
    let toml = format!("obj = \"s.obj\"\n{extra}");
    let d = fixture(
        tag,
        &[
            ("s.obj", obj_text("s.mtl").as_bytes()),
            ("s.mtl", mtl.as_bytes()),
            ("p.toml", toml.as_bytes()),
        ],
    );
    let p = d.join("p.toml");
    (d, p)
}

const LIGHT: &str = "[[point_light]]\nposition = [0, 0, 0.5]\npower = [10, 10, 10]\n";

#[test]
fn an_emission_whose_photon_sums_overflow_is_refused_naming_the_mtl_line() {
    let (d, p) = scene_with("ke1e38", &MTL.replace("Ke 10 10 10", "Ke 1e38 1e38 1e38"));
    fails(
        &render(&p, &d.join("out"), &[]),
        &[
            &format!(
                "{}:5: material 'light' Ke 1e38 1e38 1e38",
                d.join("s.mtl").display()
            ),
            "beyond f32",
            "expected emitted powers",
        ],
    );
    assert!(!d.join("out/render.exr").exists(), "nothing is written");
}

#[test]
fn an_emitted_power_that_overflows_f32_is_refused() {
    // π · A · Ke with the 4 m² floor as the emitter: 3.8e39 > f32::MAX.
    let mtl = MTL.replace("Kd 0.7 0.7 0.7", "Kd 0.7 0.7 0.7\nKe 3e38 3e38 3e38");
    let (d, p) = scene_with("power-overflow", &mtl);
    fails(
        &render(&p, &d.join("out"), &[]),
        &[
            &format!("{}:3: material 'white' Ke", d.join("s.mtl").display()),
            "overflows f32",
            "expected a smaller Ke or a smaller scene",
        ],
    );
}

#[test]
fn a_point_light_whose_photon_sums_overflow_is_refused_naming_the_scene_file() {
    let (d, p) = toml_scene(
        "light3e38",
        "[[point_light]]\nposition = [0, 0, 0.5]\npower = [3e38, 3e38, 3e38]\n",
    );
    fails(
        &render(&p, &d.join("out"), &[]),
        &[
            &format!(
                "{}: [[point_light]] 1 power [3e38, 3e38, 3e38]",
                p.display()
            ),
            "beyond f32",
        ],
    );
}

#[test]
fn the_flux_refusal_names_photons_from_the_render_table_by_key() {
    let (d, p) = toml_scene(
        "flux-table",
        "[[point_light]]\nposition = [0, 0, 0.5]\npower = [1e35, 1e35, 1e35]\n[render]\nphotons = 100000\n",
    );
    fails(
        &render_without(&p, &d.join("out"), "--photons"),
        &[
            &format!(
                "over {}: [render] photons 100000 × --iterations 2",
                p.display()
            ),
            "beyond f32",
        ],
    );
}

#[test]
fn a_large_emission_within_the_bound_renders_finite() {
    // Bound for 200 photons × 2 iterations: 5.1e37, 6.6 times below f32::MAX; the image is
    // finite and nothing is refused.
    let (d, p) = scene_with("ke1e35", &MTL.replace("Ke 10 10 10", "Ke 1e35 1e35 1e35"));
    quiet(&render(&p, &d.join("out"), &[]));
    let img = ppmlab::image::Image::read_exr(&d.join("out/render.exr")).unwrap();
    assert!(img.data.iter().flatten().all(|v| v.is_finite()));
}

#[test]
fn radii_whose_square_leaves_f32_are_refused_naming_the_flag() {
    let (d, p) = scene_with("radius", MTL);
    for r in ["1e30", "1e-30"] {
        fails(
            &render(&p, &d.join("out"), &["--radius", r]),
            &[
                "--radius ",
                "does not fit f32",
                "expected a radius in [1.1e-19, 1.8e19]",
            ],
        );
    }
}

#[test]
fn a_radius_that_leaves_the_image_black_is_warned() {
    let (d, p) = scene_with("radius-black", MTL);
    warns(
        &render(&p, &d.join("out"), &["--radius", "1e-6"]),
        &[
            "warning: the initial radius",
            "--radius",
            "the image will be black",
            "pixel footprint",
        ],
    );
}

#[test]
fn a_radius_below_the_pixel_footprint_is_warned() {
    // 8×8 pixels over the 2 m floor: footprint ≈ 0.3; 0.1 still expects photons.
    let (d, p) = scene_with("radius-small", MTL);
    warns(
        &render(
            &p,
            &d.join("out"),
            &["--radius", "0.1", "--photons", "5000"],
        ),
        &["is below the pixel footprint", "noisier"],
    );
}

#[test]
fn a_radius_above_the_scene_is_warned() {
    let (d, p) = scene_with("radius-large", MTL);
    warns(
        &render(&p, &d.join("out"), &["--radius", "100"]),
        &["exceeds the scene's diagonal", "blur"],
    );
}

#[test]
fn clamped_material_values_are_warned_with_their_line() {
    let mtl = "newmtl white\nKd 1.2 -0.1 0.5\nnewmtl light\nKd 0 0 0\nKe 10 -1 10\n\
               newmtl glass\nillum 4\nNi 0.5\nnewmtl mirror\nillum 3\nKs 1.5 1 1\n";
    let (d, p) = scene_with("clamps", mtl);
    let m = d.join("s.mtl").display().to_string();
    warns(
        &render(&p, &d.join("out"), &[]),
        &[
            &format!("{m}:2: material 'white': Kd 1.2 -0.1 0.5 clamped to 0.999 0.0 0.5"),
            &format!("{m}:5: material 'light': Ke 10.0 -1.0 10.0 clamped to 10.0 0.0 10.0"),
            &format!("{m}:8: material 'glass': Ni 0.5 raised to"),
            &format!("{m}:11: material 'mirror': Ks 1.5 1.0 1.0 clamped to 1.0 1.0 1.0"),
        ],
    );
}

/// `ppmlab render --backend cpu` at the tiny size, leaving out the flag `omit` (so that its
/// value comes from the scene file's [render] table).
fn render_without(
    scene: &std::path::Path,
    out: &std::path::Path,
    omit: &str,
) -> std::process::Output {
    let (scene, out) = (scene.to_str().unwrap(), out.to_str().unwrap());
    let mut args = vec!["render", "--backend", "cpu", "--scene", scene, "--out", out];
    for (flag, value) in [
        ("--width", "8"),
        ("--height", "8"),
        ("--photons", "200"),
        ("--iterations", "2"),
    ] {
        if flag != omit {
            args.extend([flag, value]);
        }
    }
    run_env(&args, &[])
}

#[test]
fn render_table_values_name_the_scene_file_and_key() {
    for (omit, render_table, needle) in [
        (
            "--photons",
            "photons = 0",
            "[render] photons must be at least 1",
        ),
        (
            "--iterations",
            "iterations = 0",
            "[render] iterations must be at least 1",
        ),
        (
            "",
            "alpha = 2.0",
            "[render] alpha must lie in (0, 1], got 2",
        ),
        (
            "",
            "radius = -1.0",
            "[render] radius must be a positive finite number",
        ),
        ("", "radius = 1e30", "[render] radius 1e30: R²"),
        (
            "--width",
            "width = 0",
            "[render] width and --height must be at least 1",
        ),
    ] {
        let (d, p) = toml_scene(
            "render-table",
            &format!("{LIGHT}[render]\n{render_table}\n"),
        );
        fails(
            &render_without(&p, &d.join("out"), omit),
            &[&format!("{}: {needle}", p.display())],
        );
    }
}

#[test]
fn a_flag_given_over_the_render_table_is_named_as_the_flag() {
    let (d, p) = toml_scene("flag-over", &format!("{LIGHT}[render]\nalpha = 0.5\n"));
    fails(
        &render(&p, &d.join("out"), &["--alpha", "3"]),
        &["--alpha must lie in (0, 1], got 3"],
    );
    // And a good file value passes.
    quiet(&render(&p, &d.join("out"), &[]));
}

#[test]
fn reference_names_the_render_table_too() {
    let (d, p) = toml_scene("ref-width", &format!("{LIGHT}[render]\nwidth = 0\n"));
    let o = run_env(
        &[
            "reference",
            "--scene",
            p.to_str().unwrap(),
            "--spp",
            "1",
            "--out",
            d.join("r").to_str().unwrap(),
        ],
        &[],
    );
    fails(
        &o,
        &[&format!(
            "{}: [render] width and --height must be at least 1",
            p.display()
        )],
    );
}

#[test]
fn grid_divisions_above_the_maximum_are_refused() {
    let (d, p) = scene_with("grid-max", MTL);
    fails(
        &render(&p, &d.join("out"), &["--grid-divisions", "2000000"]),
        &[
            "--grid-divisions 2000000",
            "at most 1024",
            "expected 1..=1024",
        ],
    );
}
