//! Bad input gives a clear error naming the file, line or flag and what was expected — never a
//! panic and never silently wrong output. Each case runs the built binary on the CPU backend at
//! a tiny size.

mod common;

use common::{run, temp_dir};

use std::path::{Path, PathBuf};
use std::process::Output;

const MTL: &str = "newmtl white\nKd 0.7 0.7 0.7\nnewmtl light\nKd 0 0 0\nKe 10 10 10\n";

/// A floor quad in z = 0 facing +z and a small emitter above it facing it.
fn obj_text(mtllib: &str) -> String {
    format!(
        "mtllib {mtllib}\no floor\nusemtl white\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n\
         o light\nusemtl light\nv -0.2 -0.2 1\nv -0.2 0.2 1\nv 0.2 0.2 1\nv 0.2 -0.2 1\nf 5 6 7\nf 5 7 8\n"
    )
}

/// Writes files into a fresh dir and returns it.
fn fixture(tag: &str, files: &[(&str, &str)]) -> PathBuf {
    let d = temp_dir(tag);
    for (name, text) in files {
        std::fs::write(d.join(name), text).unwrap();
    }
    d
}

/// A good scene (s.obj + s.mtl) in a fresh dir.
fn good_scene(tag: &str) -> PathBuf {
    fixture(tag, &[("s.obj", &obj_text("s.mtl")), ("s.mtl", MTL)])
}

/// `ppmlab render --backend cpu` at 8×8 with few photons and iterations, plus `extra`.
fn render(scene: &str, out: &Path, extra: &[&str]) -> Output {
    let out = out.to_str().unwrap();
    let mut args = vec!["render", "--backend", "cpu", "--scene", scene, "--out", out];
    for (flag, value) in [
        ("--width", "8"),
        ("--height", "8"),
        ("--photons", "200"),
        ("--iterations", "2"),
    ] {
        if !extra.contains(&flag) {
            args.extend([flag, value]);
        }
    }
    args.extend(extra);
    run(&args)
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Asserts a clean failure (exit 1 or a usage error 2, no panic) whose stderr holds every needle.
#[track_caller]
fn fails(o: &Output, needles: &[&str]) -> String {
    let (out, err) = text(o);
    assert!(
        !o.status.success(),
        "expected a failure, got success\nstdout: {out}\nstderr: {err}"
    );
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "expected exit 1 or 2, got {:?}\nstderr: {err}",
        o.status.code()
    );
    assert!(!err.contains("panicked"), "panicked:\n{err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}:\n{err}");
    }
    err
}

/// Asserts success with a warning holding every needle.
#[track_caller]
fn warns(o: &Output, needles: &[&str]) -> String {
    let (out, err) = text(o);
    assert!(
        o.status.success(),
        "expected success, got {:?}\nstdout: {out}\nstderr: {err}",
        o.status.code()
    );
    assert!(err.contains("warning:"), "no warning printed:\n{err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}:\n{err}");
    }
    err
}

#[test]
fn a_good_scene_renders() {
    let d = good_scene("good");
    let o = render(d.join("s.obj").to_str().unwrap(), &d.join("out"), &[]);
    assert!(o.status.success(), "{}", text(&o).1);
    for f in ["render.png", "render.exr", "stats.json"] {
        assert!(d.join("out").join(f).is_file(), "{f} missing");
    }
}

#[test]
fn missing_scene_file() {
    let d = temp_dir("missing");
    let p = d.join("nope.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[p.to_str().unwrap(), "cannot read"],
    );
    let p = d.join("nope.toml");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[p.to_str().unwrap(), "cannot read"],
    );
}

#[test]
fn unreadable_scene_file() {
    // A directory in place of the file cannot be read, even as root.
    let d = temp_dir("unreadable");
    let p = d.join("dir.obj");
    std::fs::create_dir_all(&p).unwrap();
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[p.to_str().unwrap(), "cannot read"],
    );
}

#[test]
fn malformed_obj_bad_face_index() {
    let d = fixture(
        "badface",
        &[("f.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")],
    );
    let p = d.join("f.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[
            &format!("{}:4", p.display()),
            "face index 9",
            "expected 1..=3",
        ],
    );
    let d = fixture(
        "badface2",
        &[("f.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n")],
    );
    let p = d.join("f.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[&format!("{}:4", p.display()), "not an integer"],
    );
    let d = fixture(
        "badface3",
        &[("f.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n")],
    );
    let p = d.join("f.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[&format!("{}:4", p.display()), "expected at least 3"],
    );
}

#[test]
fn malformed_obj_non_numeric_vertex() {
    let d = fixture(
        "badvertex",
        &[(
            "v.obj",
            "# comment\nv 0 0 zero\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        )],
    );
    let p = d.join("v.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[&format!("{}:2", p.display()), "'zero' is not a number"],
    );
    let d = fixture("shortvertex", &[("v.obj", "v 0 0\n")]);
    let p = d.join("v.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[&format!("{}:1", p.display()), "expected 'v x y z'"],
    );
}

#[test]
fn obj_without_faces() {
    let d = fixture("nofaces", &[("n.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")]);
    let p = d.join("n.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[
            p.to_str().unwrap(),
            "no faces",
            "expected at least one 'f' line",
        ],
    );
}

#[test]
fn nan_and_infinite_coordinates() {
    for (tag, c) in [
        ("nan", "nan"),
        ("inf", "inf"),
        ("neginf", "-inf"),
        ("overflow", "1e39"),
    ] {
        let d = fixture(
            tag,
            &[("c.obj", &format!("v 0 0 0\nv 1 {c} 0\nv 0 1 0\nf 1 2 3\n"))],
        );
        let p = d.join("c.obj");
        fails(
            &render(p.to_str().unwrap(), &d.join("out"), &[]),
            &[
                &format!("{}:2", p.display()),
                "NaN or infinite",
                "expected a finite number",
            ],
        );
    }
}

#[test]
fn zero_area_triangles_are_skipped_with_a_count() {
    let obj = obj_text("s.mtl").replace("f 1 3 4\n", "f 1 3 4\nf 1 1 2\nf 2 2 2\nf 1 2 1\n");
    let d = fixture("zeroarea", &[("z.obj", &obj), ("s.mtl", MTL)]);
    let p = d.join("z.obj");
    warns(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[p.to_str().unwrap(), "skipped 3 zero-area triangle(s)"],
    );
    assert!(d.join("out/render.exr").is_file());
}

#[test]
fn no_emitter() {
    let mtl = "newmtl white\nKd 0.7 0.7 0.7\nnewmtl light\nKd 0.5 0.5 0.5\n";
    let d = fixture(
        "noemitter",
        &[("s.obj", &obj_text("s.mtl")), ("s.mtl", mtl)],
    );
    let p = d.join("s.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[p.to_str().unwrap(), "no emitter", "Ke > 0"],
    );
}

#[test]
fn emitter_of_zero_power() {
    let d = fixture(
        "zeroke",
        &[
            ("s.obj", &obj_text("s.mtl")),
            ("s.mtl", &MTL.replace("Ke 10 10 10", "Ke 0 0 0")),
        ],
    );
    let p = d.join("s.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[p.to_str().unwrap(), "no emitter"],
    );
    let toml = "obj = \"s.obj\"\n[[point_light]]\nposition = [0, 0, 1]\npower = [0, 0, 0]\n";
    let mtl = "newmtl white\nKd 0.7 0.7 0.7\nnewmtl light\nKd 0.5 0.5 0.5\n";
    let d = fixture(
        "zeropoint",
        &[
            ("s.obj", &obj_text("s.mtl")),
            ("s.mtl", mtl),
            ("p.toml", toml),
        ],
    );
    let p = d.join("p.toml");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[
            p.to_str().unwrap(),
            "point light 1 has zero power",
            "expected a power above 0",
        ],
    );
}

#[test]
fn missing_mtl_warns_and_uses_grey() {
    let toml = "obj = \"s.obj\"\n[[point_light]]\nposition = [0, 0, 1]\npower = [10, 10, 10]\n";
    let d = fixture(
        "nomtl",
        &[("s.obj", &obj_text("missing.mtl")), ("p.toml", toml)],
    );
    let p = d.join("p.toml");
    warns(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &["s.obj", "missing.mtl", "not loaded", "grey"],
    );
    assert!(d.join("out/render.exr").is_file());
}

#[test]
fn malformed_mtl() {
    let d = fixture(
        "badmtl",
        &[
            ("s.obj", &obj_text("s.mtl")),
            ("s.mtl", &MTL.replace("Kd 0.7 0.7 0.7", "Kd 0.7")),
        ],
    );
    let p = d.join("s.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[
            p.to_str().unwrap(),
            &format!("{}:2", d.join("s.mtl").display()),
            "'Kd' has 1 value(s)",
            "expected 'Kd r g b'",
        ],
    );
    let d = fixture(
        "nanmtl",
        &[
            ("s.obj", &obj_text("s.mtl")),
            ("s.mtl", &MTL.replace("Ke 10 10 10", "Ke 10 nan 10")),
        ],
    );
    let p = d.join("s.obj");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[
            &format!("{}:5", d.join("s.mtl").display()),
            "NaN or infinite",
        ],
    );
}

#[test]
fn unknown_builtin_scene() {
    let d = temp_dir("unknownscene");
    fails(
        &render("cornel", &d.join("out"), &[]),
        &[
            "unknown scene 'cornel'",
            "cornell, cornell-caustics, furnace",
            ".obj or .toml",
        ],
    );
}

#[test]
fn invalid_toml() {
    let d = fixture(
        "badtoml",
        &[("b.toml", "obj = \"s.obj\"\n[camera\neye = [0, 0, 1]\n")],
    );
    let p = d.join("b.toml");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[p.to_str().unwrap(), "invalid scene file", "line 2"],
    );
    let d = fixture("badtoml2", &[("b.toml", "obj = 5\n")]);
    let p = d.join("b.toml");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[p.to_str().unwrap(), "invalid scene file", "line 1"],
    );
}

#[test]
fn unknown_toml_keys_list_the_valid_ones() {
    let d = good_scene("unknownkey");
    std::fs::write(d.join("k.toml"), "obj = \"s.obj\"\nlights = 3\n").unwrap();
    let p = d.join("k.toml");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[
            p.to_str().unwrap(),
            "unknown field `lights`",
            "`name`, `obj`, `camera`, `point_light`, `render`",
        ],
    );
    std::fs::write(d.join("r.toml"), "obj = \"s.obj\"\n[render]\nwidht = 3\n").unwrap();
    let p = d.join("r.toml");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[
            p.to_str().unwrap(),
            "unknown field `widht`",
            "`width`, `height`",
        ],
    );
    std::fs::write(
        d.join("c.toml"),
        "obj = \"s.obj\"\n[camera]\neye = [0, 0, 3]\nlook_at = [0, 0, 0]\nzoom = 2\n",
    )
    .unwrap();
    let p = d.join("c.toml");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[
            p.to_str().unwrap(),
            "unknown field `zoom`",
            "`eye`, `look_at`, `up`, `fov`",
        ],
    );
}

#[test]
fn zero_image_size() {
    let d = temp_dir("zerosize");
    fails(
        &render("cornell", &d.join("out"), &["--width", "0"]),
        &["--width and --height must be at least 1", "0×8"],
    );
    fails(
        &render("cornell", &d.join("out"), &["--height", "0"]),
        &["--width and --height must be at least 1", "8×0"],
    );
}

#[test]
fn image_too_large_is_refused_before_allocating() {
    let d = temp_dir("toolarge");
    let t = std::time::Instant::now();
    let err = fails(
        &render(
            "cornell",
            &d.join("out"),
            &["--width", "100000", "--height", "100000"],
        ),
        &[
            "--width 100000 --height 100000",
            "GiB",
            "expected a smaller image",
        ],
    );
    assert!(err.contains("would need about"), "{err}");
    fails(
        &render(
            "cornell",
            &d.join("out"),
            &["--width", "4294967295", "--height", "4294967295"],
        ),
        &["GiB"],
    );
    assert!(t.elapsed().as_secs() < 20, "refusal took {:?}", t.elapsed());
    assert!(
        !d.join("out").exists(),
        "the output directory was created before the refusal"
    );
}

#[test]
fn zero_photons_and_iterations() {
    let d = temp_dir("zerophotons");
    fails(
        &render("cornell", &d.join("out"), &["--photons", "0"]),
        &["--photons must be at least 1"],
    );
    fails(
        &render("cornell", &d.join("out"), &["--iterations", "0"]),
        &["--iterations must be at least 1"],
    );
}

#[test]
fn alpha_outside_zero_one() {
    let d = temp_dir("alpha");
    for a in ["0", "1.5", "-0.5", "NaN"] {
        fails(
            &render("cornell", &d.join("out"), &["--alpha", a]),
            &["--alpha must lie in (0, 1]"],
        );
    }
    let o = render("cornell", &d.join("out"), &["--alpha", "1"]);
    assert!(o.status.success(), "alpha 1 is valid: {}", text(&o).1);
}

#[test]
fn negative_or_zero_radius() {
    let d = temp_dir("radius");
    for r in ["-1", "0", "inf"] {
        fails(
            &render("cornell", &d.join("out"), &["--radius", r]),
            &[
                "--radius must be a positive finite number",
                &format!("got {r}"),
            ],
        );
    }
}

#[test]
fn workgroup_zero_or_not_a_power_of_two() {
    let d = temp_dir("workgroup");
    fails(
        &render("cornell", &d.join("out"), &["--workgroup", "0"]),
        &["--workgroup must be a power of two", "got 0"],
    );
    fails(
        &render("cornell", &d.join("out"), &["--workgroup", "48"]),
        &["--workgroup must be a power of two", "got 48"],
    );
}

#[test]
fn workgroup_smaller_than_a_packet() {
    let d = temp_dir("workgroup-packet");
    fails(
        &render(
            "cornell",
            &d.join("out"),
            &["--gather", "grid-packet", "--workgroup", "8"],
        ),
        &[
            "--workgroup 8",
            "grid-packet gathers packets of 16 slots",
            "expected a workgroup of 16 or more",
        ],
    );
    // bench-gather (built with OpenCL) refuses it before any work.
    #[cfg(feature = "opencl")]
    fails(
        &run(&[
            "bench-gather",
            "--sizes",
            "16x16",
            "--workgroup",
            "8",
            "--variants",
            "grid-thread,grid-packet",
            "--no-cpu",
            "--out",
            d.join("bench").to_str().unwrap(),
        ]),
        &["--variants grid-packet: --workgroup 8", "16 or more"],
    );
}

#[test]
fn packet_lanes_not_a_built_width() {
    let d = temp_dir("packet-lanes");
    for bad in ["0", "5", "32"] {
        fails(
            &render("cornell", &d.join("out"), &["--packet-lanes", bad]),
            &[
                "--packet-lanes must be one of [4, 8, 16]",
                &format!("got {bad}"),
            ],
        );
    }
    // The workgroup must hold whole packets of the width asked for.
    fails(
        &render(
            "cornell",
            &d.join("out"),
            &[
                "--gather",
                "grid-packet",
                "--workgroup",
                "4",
                "--packet-lanes",
                "8",
            ],
        ),
        &[
            "--workgroup 4",
            "packets of 8 slots",
            "expected a workgroup of 8 or more",
        ],
    );
    #[cfg(feature = "opencl")]
    fails(
        &run(&[
            "bench-gather",
            "--sizes",
            "16x16",
            "--packet-lanes",
            "12",
            "--variants",
            "grid-packet",
            "--no-cpu",
            "--out",
            d.join("bench").to_str().unwrap(),
        ]),
        &[
            "--variants grid-packet",
            "--packet-lanes must be one of [4, 8, 16]",
            "got 12",
        ],
    );
}

#[test]
fn workgroup_above_the_device_maximum() {
    if !common::opencl() {
        return;
    }
    let d = temp_dir("workgroupmax");
    let o = run(&[
        "render",
        "--backend",
        "opencl",
        "--scene",
        "cornell",
        "--width",
        "8",
        "--height",
        "8",
        "--photons",
        "200",
        "--iterations",
        "1",
        "--workgroup",
        "65536",
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    let err = fails(&o, &["--workgroup", "65536"]);
    assert!(
        err.to_lowercase().contains("max"),
        "the message should name the device maximum:\n{err}"
    );
}

#[test]
fn zero_grid_divisions() {
    let d = temp_dir("grid");
    fails(
        &render("cornell", &d.join("out"), &["--grid-divisions", "0"]),
        &["--grid-divisions must be at least 1"],
    );
}

#[test]
fn cell_radii_out_of_range() {
    let d = temp_dir("cell-radii");
    for bad in ["0", "-1", "inf", "100"] {
        let flag = format!("--cell-radii={bad}");
        fails(
            &render("cornell", &d.join("out"), &[flag.as_str()]),
            &[
                "--cell-radii",
                "expected a cell width of 0.125 to 64 mean radii",
            ],
        );
    }
}

#[test]
fn unknown_gather_lists_the_valid_ones() {
    let d = temp_dir("gather");
    fails(
        &render("cornell", &d.join("out"), &["--gather", "fastest"]),
        &["--gather", "unknown gather 'fastest'", "naive, local, photon-sorted, hitpoint-sorted, hitpoint-sorted-local, grid, grid-thread, grid-adaptive, grid-packet, stochastic-hash, scatter"],
    );
}

#[test]
fn unknown_partitioner_lists_the_valid_ones() {
    let d = temp_dir("partitioner");
    fails(
        &render("cornell", &d.join("out"), &["--partitioner", "voronoi"]),
        &["--partitioner voronoi", "hilbert", "morton", "kmeans"],
    );
}

#[test]
fn unknown_backend_lists_the_valid_ones() {
    let d = temp_dir("backend");
    let out = d.join("out");
    fails(
        &run(&["render", "--backend", "gpu", "--out", out.to_str().unwrap()]),
        &["--backend", "unknown backend 'gpu'", "auto, cpu, opencl"],
    );
}

#[test]
fn output_directory_that_cannot_be_written() {
    // Under a regular file: not creatable even as root.
    let d = temp_dir("outdir");
    let file = d.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let under = file.join("x");
    fails(
        &render("cornell", &under, &[]),
        &[
            "--out",
            under.to_str().unwrap(),
            "cannot create the output directory",
        ],
    );
    // A file in place of the directory.
    fails(
        &render("cornell", &file, &[]),
        &[
            "--out",
            file.to_str().unwrap(),
            "cannot create the output directory",
        ],
    );
    if Path::new("/etc/hostname").is_file() {
        fails(
            &render("cornell", Path::new("/etc/hostname/x"), &[]),
            &["--out /etc/hostname/x"],
        );
    }
}

#[test]
fn camera_that_sees_nothing_renders_black_and_says_so() {
    let d = good_scene("blind");
    std::fs::write(
        d.join("away.toml"),
        "obj = \"s.obj\"\n[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 10]\n",
    )
    .unwrap();
    let p = d.join("away.toml");
    warns(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &["the camera sees no diffuse surface", "black"],
    );
    let img = ppmlab::image::Image::read_exr(&d.join("out/render.exr")).unwrap();
    assert!(
        img.data.iter().all(|p| *p == [0.0; 3]),
        "expected a black image"
    );
}

#[test]
fn bad_camera_is_refused() {
    let d = good_scene("badcamera");
    std::fs::write(
        d.join("c.toml"),
        "obj = \"s.obj\"\n[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 5]\n",
    )
    .unwrap();
    let p = d.join("c.toml");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[
            p.to_str().unwrap(),
            "camera.eye and camera.look_at must differ",
        ],
    );
    std::fs::write(
        d.join("f.toml"),
        "obj = \"s.obj\"\n[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 180\n",
    )
    .unwrap();
    let p = d.join("f.toml");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[p.to_str().unwrap(), "camera.fov must lie in (0, 180)"],
    );
}

#[test]
fn toml_naming_a_missing_obj() {
    let d = fixture("tomlobj", &[("t.toml", "obj = \"gone.obj\"\n")]);
    let p = d.join("t.toml");
    fails(
        &render(p.to_str().unwrap(), &d.join("out"), &[]),
        &[p.to_str().unwrap(), "gone.obj", "cannot read"],
    );
}

#[test]
fn bad_snapshot_and_checkpoint_flags() {
    let d = temp_dir("snapshots");
    fails(
        &render("cornell", &d.join("out"), &["--snapshots", "0"]),
        &["--snapshots 0", "1..=2"],
    );
    fails(
        &render("cornell", &d.join("out"), &["--snapshots", "1,3"]),
        &["--snapshots 3", "1..=2"],
    );
    fails(
        &render("cornell", &d.join("out"), &["--checkpoint-every", "0"]),
        &["--checkpoint-every must be at least 1"],
    );
}

#[test]
fn resume_without_a_checkpoint() {
    let d = temp_dir("noresume");
    let o = run(&["render", "--resume", d.to_str().unwrap()]);
    fails(
        &o,
        &[
            d.join("checkpoint.bin").to_str().unwrap(),
            "cannot read the checkpoint",
        ],
    );
}

#[test]
fn compare_refuses_a_variance_of_another_size() {
    let d = good_scene("compare-variance");
    for (dir, size) in [("a", "8"), ("b", "6")] {
        let o = render(
            d.join("s.obj").to_str().unwrap(),
            &d.join(dir),
            &["--width", size, "--height", size],
        );
        assert!(o.status.success(), "{}", text(&o).1);
    }
    let (a, b) = (d.join("a/render.exr"), d.join("b/render.exr"));
    let o = run(&[
        "compare",
        a.to_str().unwrap(),
        a.to_str().unwrap(),
        "--variance",
        b.to_str().unwrap(),
    ]);
    fails(&o, &["--variance", "6×6", "8×8", "expected equal sizes"]);
    let missing = d.join("nope.exr");
    let o = run(&[
        "compare",
        a.to_str().unwrap(),
        a.to_str().unwrap(),
        "--variance",
        missing.to_str().unwrap(),
    ]);
    fails(&o, &["nope.exr"]);
    // The same image against itself with its own "variance": corrected RMSE 0, and it says so.
    let o = run(&[
        "compare",
        a.to_str().unwrap(),
        a.to_str().unwrap(),
        "--variance",
        a.to_str().unwrap(),
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("corrected_rmse 0.000000") && out.contains("reference_noise_rmse"),
        "{out}"
    );
}

#[test]
fn packet_box_without_grid_packet() {
    let d = temp_dir("packet-box");
    for gather in ["grid-thread", "naive"] {
        fails(
            &render(
                "cornell",
                &d.join("out"),
                &["--gather", gather, "--packet-box"],
            ),
            &[
                "--packet-box",
                "the packet box is grid-packet's",
                &format!("the gather is {gather}"),
            ],
        );
    }
}
