//! Scene files as exporters and people write them (issue 14, "Scene files from the wild"): each
//! case is read by the loader (what it built is checked) and, where it matters, run through the
//! CLI (the message must name the file, the line and what was expected; nothing panics).

mod inputs;

use inputs::{fails, fixture, obj_text, quiet, render, warns, MTL};
use ppmlab::scene::file::load_scene;
use ppmlab::scene::Scene;
use std::path::Path;

const BOM: &str = "\u{feff}";

fn load(p: &Path) -> Scene {
    load_scene(p.to_str().unwrap()).expect("the scene loads")
}

/// Names of the materials of the scene's triangles, per object name.
fn materials_of(scene: &Scene, object: &str) -> Vec<String> {
    let oid = scene.objects.iter().position(|o| o.name == object).unwrap() as u32;
    let mut v: Vec<String> = scene
        .triangles
        .iter()
        .filter(|t| t.object == oid)
        .map(|t| scene.material_info[t.material as usize].name.clone())
        .collect();
    v.dedup();
    v
}

/// Total area of an object's triangles.
fn area_of(scene: &Scene, object: &str) -> f64 {
    let oid = scene.objects.iter().position(|o| o.name == object).unwrap() as u32;
    scene
        .triangles
        .iter()
        .filter(|t| t.object == oid)
        .map(|t| t.normal[3] as f64)
        .sum()
}

#[test]
fn a_bom_before_mtllib_keeps_the_library() {
    let obj = format!("{BOM}{}", obj_text("s.mtl"));
    let d = fixture(
        "bom-mtllib",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    let s = load(&d.join("s.obj"));
    assert_eq!(materials_of(&s, "floor"), ["white"]);
    assert_eq!(materials_of(&s, "light"), ["light"]);
    quiet(&render(&d.join("s.obj"), &d.join("out"), &[]));
}

#[test]
fn a_bom_before_the_first_vertex_keeps_the_indices() {
    // No mtllib: the first line is a vertex. Without the BOM accepted, vertex 1 would be lost
    // and every index shifted.
    let obj = format!("{BOM}v 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\no q\nf 1 2 3 4\n");
    let toml = "obj = \"s.obj\"\n[[point_light]]\nposition = [1, 1, 1]\npower = [10, 10, 10]\n";
    let d = fixture(
        "bom-v",
        &[("s.obj", obj.as_bytes()), ("s.toml", toml.as_bytes())],
    );
    let s = load(&d.join("s.toml"));
    assert!(
        (area_of(&s, "q") - 4.0).abs() < 1e-6,
        "{}",
        area_of(&s, "q")
    );
    assert_eq!(s.objects[0].min, [0.0, 0.0, 0.0]);
}

#[test]
fn a_bom_in_the_mtl_keeps_its_first_material() {
    let mtl = format!("{BOM}{MTL}");
    let d = fixture(
        "bom-mtl",
        &[
            ("s.obj", obj_text("s.mtl").as_bytes()),
            ("s.mtl", mtl.as_bytes()),
        ],
    );
    let s = load(&d.join("s.obj"));
    assert_eq!(materials_of(&s, "floor"), ["white"]);
    quiet(&render(&d.join("s.obj"), &d.join("out"), &[]));
}

#[test]
fn tabs_separate_words_in_obj_and_mtl() {
    let obj = obj_text("s.mtl")
        .replace("usemtl ", "usemtl\t")
        .replace("v -1 -1 0", "v\t-1\t-1  0")
        .replace("f 1 2 3", "f\t1\t2\t3");
    let mtl = MTL
        .replace("newmtl white", "newmtl\twhite")
        .replace("Kd 0.7", "Kd\t0.7");
    let d = fixture(
        "tabs",
        &[("s.obj", obj.as_bytes()), ("s.mtl", mtl.as_bytes())],
    );
    let s = load(&d.join("s.obj"));
    assert_eq!(materials_of(&s, "floor"), ["white"]);
    quiet(&render(&d.join("s.obj"), &d.join("out"), &[]));
}

#[test]
fn crlf_cr_comments_and_continuations() {
    let obj = obj_text("s.mtl")
        .replace("f 1 2 3\n", "f 1 \\\n 2 3 # first half\r\n")
        .replace("f 1 3 4\n", "f 1 3 4\r");
    let d = fixture(
        "endings",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    let s = load(&d.join("s.obj"));
    assert!((area_of(&s, "floor") - 4.0).abs() < 1e-6);
}

#[test]
fn an_undefined_material_is_named_with_its_line() {
    let obj = obj_text("s.mtl").replace("usemtl white", "usemtl chalk");
    let d = fixture(
        "undefined",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    let p = d.join("s.obj");
    warns(
        &render(&p, &d.join("out"), &[]),
        &[
            "warning:",
            p.to_str().unwrap(),
            "usemtl names a material no library defines: 'chalk' (line 3)",
            "grey default",
        ],
    );
}

#[test]
fn a_mtllib_after_the_faces_applies_and_is_named() {
    let obj = format!(
        "{}mtllib s.mtl\n",
        obj_text("s.mtl").replace("mtllib s.mtl\n", "")
    );
    let d = fixture(
        "late",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    let p = d.join("s.obj");
    let s = load(&p);
    assert_eq!(materials_of(&s, "floor"), ["white"]);
    assert_eq!(materials_of(&s, "light"), ["light"]);
    warns(
        &render(&p, &d.join("out"), &[]),
        &[
            &format!("{}:17: mtllib 's.mtl' comes after faces", p.display()),
            "'white' (line 7)",
        ],
    );
}

#[test]
fn material_warnings_are_printed_with_a_later_error() {
    // The only emitter's material is misspelt: the scene fails with "no emitter", and the
    // warning that explains why must come with the error.
    let obj = obj_text("s.mtl").replace("usemtl light", "usemtl lihgt");
    let d = fixture(
        "warn-then-fail",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    let p = d.join("s.obj");
    fails(
        &render(&p, &d.join("out"), &[]),
        &["no emitter", "warnings while loading", "'lihgt' (line 11)"],
    );
    // A parse error after it names its own line (materials are resolved once the file is read).
    let obj = obj_text("s.mtl")
        .replace("usemtl light", "usemtl lihgt")
        .replace("f 5 7 8", "f 5 7 99");
    let d = fixture(
        "warn-then-parse-error",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    let p = d.join("s.obj");
    fails(
        &render(&p, &d.join("out"), &[]),
        &[
            &format!("{}:17: face index 99 is out of range", p.display()),
            "expected 1..=8",
        ],
    );
}

#[test]
fn concave_polygons_are_cut_inside_their_outline() {
    // An L of area 3 as one face; a fan from vertex 1 would cover the notch (area 3.5 with an
    // overlap) and light the notch.
    let obj = "mtllib s.mtl\no l\nusemtl white\nv 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\n\
               f 1 2 3 4 5 6\no light\nusemtl light\nv 0.2 0.2 1\nv 0.2 0.4 1\nv 0.4 0.4 1\nf 7 8 9\n";
    let d = fixture(
        "concave",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    let s = load(&d.join("s.obj"));
    assert!(
        (area_of(&s, "l") - 3.0).abs() < 1e-6,
        "{}",
        area_of(&s, "l")
    );
    assert_eq!(s.triangles.iter().filter(|t| t.object == 0).count(), 4);
    // No triangle covers the notch's centre (1.5, 1.5).
    for t in s.triangles.iter().filter(|t| t.object == 0) {
        let [a, b, c] = [t.v0, t.v1, t.v2].map(|v| glam::Vec2::new(v[0], v[1]));
        let p = glam::Vec2::new(1.5, 1.5);
        let side = |a: glam::Vec2, b: glam::Vec2| (b - a).perp_dot(p - a);
        let (x, y, z) = (side(a, b), side(b, c), side(c, a));
        assert!(!((x > 0.0 && y > 0.0 && z > 0.0) || (x < 0.0 && y < 0.0 && z < 0.0)));
    }
}

#[test]
fn a_self_intersecting_face_is_warned_with_its_line() {
    let obj = obj_text("s.mtl").replace("f 1 2 3\nf 1 3 4\n", "f 1 3 2 4\n");
    let d = fixture(
        "bowtie",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    let p = d.join("s.obj");
    warns(
        &render(&p, &d.join("out"), &[]),
        &[&format!(
            "{}:8: 1 face(s) whose outline crosses itself",
            p.display()
        )],
    );
}

#[test]
fn vertex_colours_are_ignored() {
    // A colour on one vertex only (tobj failed the file with "face vertex color index out of
    // bounds").
    let obj = obj_text("s.mtl").replace("v 1 -1 0\n", "v 1 -1 0 0.9 0.1 0.1\n");
    let d = fixture(
        "colours",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    let s = load(&d.join("s.obj"));
    assert!((area_of(&s, "floor") - 4.0).abs() < 1e-6);
    quiet(&render(&d.join("s.obj"), &d.join("out"), &[]));
}

#[test]
fn a_homogeneous_w_divides_and_w_zero_is_an_error() {
    let obj = obj_text("s.mtl").replace("v 1 1 0\n", "v 2 2 0 2\n");
    let d = fixture("w", &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())]);
    assert!((area_of(&load(&d.join("s.obj")), "floor") - 4.0).abs() < 1e-6);
    let obj = obj_text("s.mtl").replace("v 1 1 0\n", "v 1 1 0 0\n");
    let d = fixture(
        "w0",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    let p = d.join("s.obj");
    fails(
        &render(&p, &d.join("out"), &[]),
        &[&format!("{}:6: vertex weight w is 0", p.display())],
    );
}

#[test]
fn negative_indices_count_back() {
    let obj = obj_text("s.mtl").replace("f 1 2 3\nf 1 3 4\n", "f -4 -3 -2\nf -4 -2 -1\n");
    let d = fixture(
        "negative",
        &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
    );
    assert!((area_of(&load(&d.join("s.obj")), "floor") - 4.0).abs() < 1e-6);
}

#[test]
fn bad_statements_name_their_line() {
    for (tag, from, to, needles) in [
        (
            "short-v",
            "v 1 1 0\n",
            "v 1 1\n",
            vec![":6: vertex has 2 coordinate(s)", "expected 'v x y z'"],
        ),
        (
            "short-f",
            "f 1 3 4\n",
            "f 1 3\n",
            vec![":9: face has 2 vertex reference(s)", "expected at least 3"],
        ),
        (
            "word-f",
            "f 1 3 4\n",
            "f 1 three 4\n",
            vec![":9: face index 'three' is not an integer"],
        ),
        (
            "zero-f",
            "f 1 3 4\n",
            "f 0 3 4\n",
            vec![":9: face index 0 is out of range"],
        ),
        (
            "early-f",
            "o floor\n",
            "o floor\nf 1 2 3\n",
            vec![":3: face index 1 refers to a vertex, but no 'v' line comes before this face"],
        ),
    ] {
        let obj = obj_text("s.mtl").replace(from, to);
        let d = fixture(tag, &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())]);
        let p = d.join("s.obj");
        let mut n: Vec<String> = needles
            .iter()
            .map(|s| {
                format!(
                    "{}{s}",
                    if s.starts_with(':') {
                        p.display().to_string()
                    } else {
                        String::new()
                    }
                )
            })
            .collect();
        n.push(String::new());
        let n: Vec<&str> = n.iter().map(String::as_str).collect();
        fails(&render(&p, &d.join("out"), &[]), &n);
    }
}

#[test]
fn bad_mtl_values_name_the_library_line() {
    for (tag, from, to, needle) in [
        (
            "kd-word",
            "Kd 0.7 0.7 0.7",
            "Kd 0.7 grey 0.7",
            ":2: 'Kd' value 'grey' is not a number",
        ),
        (
            "ke-inf",
            "Ke 10 10 10",
            "Ke 10 inf 10",
            ":5: 'Ke' value 'inf' is NaN or infinite",
        ),
        (
            "illum-word",
            "Kd 0 0 0",
            "illum two",
            ":4: 'illum' needs an integer",
        ),
        (
            "newmtl-empty",
            "newmtl light",
            "newmtl",
            ":3: 'newmtl' needs a material name",
        ),
    ] {
        let mtl = MTL.replace(from, to);
        let d = fixture(
            tag,
            &[
                ("s.obj", obj_text("s.mtl").as_bytes()),
                ("s.mtl", mtl.as_bytes()),
            ],
        );
        let p = d.join("s.obj");
        let m = format!("{}{needle}", d.join("s.mtl").display());
        fails(
            &render(&p, &d.join("out"), &[]),
            &[&m, &format!("{}:1", p.display())],
        );
    }
}

#[test]
fn unsupported_keys_and_elements_are_named_once() {
    let obj = format!("{}l 1 2\np 3\n", obj_text("s.mtl"));
    let mtl = MTL.replace("Kd 0.7 0.7 0.7", "Kd 0.7 0.7 0.7\nmap_Kd wood.png\nNs 10");
    let d = fixture(
        "unsupported",
        &[("s.obj", obj.as_bytes()), ("s.mtl", mtl.as_bytes())],
    );
    let p = d.join("s.obj");
    let err = warns(
        &render(&p, &d.join("out"), &[]),
        &[
            "unsupported MTL keys ignored: Ns, map_Kd",
            &format!("{}:18: 2 line or point element(s)", p.display()),
        ],
    );
    assert_eq!(err.matches("unsupported MTL keys").count(), 1, "{err}");
}

#[test]
fn utf16_is_refused_and_latin1_is_read_with_a_warning() {
    let mut utf16 = vec![0xFF, 0xFE];
    for u in obj_text("s.mtl").encode_utf16() {
        utf16.extend(u.to_le_bytes());
    }
    let d = fixture("utf16", &[("s.obj", &utf16), ("s.mtl", MTL.as_bytes())]);
    let p = d.join("s.obj");
    fails(
        &render(&p, &d.join("out"), &[]),
        &[p.to_str().unwrap(), "UTF-16", "expected UTF-8"],
    );
    let mut latin1 = obj_text("s.mtl").into_bytes();
    latin1.extend(b"# caf\xe9\n");
    let d = fixture("latin1", &[("s.obj", &latin1), ("s.mtl", MTL.as_bytes())]);
    let p = d.join("s.obj");
    warns(
        &render(&p, &d.join("out"), &[]),
        &[&format!("{}:18: the file is not valid UTF-8", p.display())],
    );
}

#[test]
fn far_and_tiny_triangles_keep_their_area() {
    // f32 cross products overflow at 1e10 (|e|⁴ ≈ 1e40) and underflow at 1e-15 (1e-60); the
    // areas are decided in f64. One triangle of legs s: area s²/2.
    for s in [1e10f32, 1e-15] {
        let p = [
            glam::Vec3::ZERO,
            glam::Vec3::new(s, 0.0, 0.0),
            glam::Vec3::new(0.0, s, 0.0),
        ];
        let (a, n) = ppmlab::scene::area_normal(p).expect("not zero-area");
        let want = 0.5 * s as f64 * s as f64;
        assert!(
            ((a as f64) - want).abs() < 1e-6 * want,
            "scale {s:e}: area {a:e}, want {want:e}"
        );
        assert_eq!(n, glam::Vec3::Z);
        // Collinear at that scale is still zero.
        assert!(ppmlab::scene::area_normal([p[0], p[1], p[1] * 2.0]).is_none());
    }
    // Through the CLI: the scene of the other tests scaled by 1e-11 renders with no zero-area
    // warning; by 1e-15 (2.3e-15 across) it is refused for its extent, not for its areas.
    for (s, ok) in [(1e-11, true), (1e-15, false)] {
        let mut obj = String::new();
        for l in obj_text("s.mtl").lines() {
            match l.strip_prefix("v ") {
                Some(v) => {
                    let c: Vec<f64> = v
                        .split(' ')
                        .map(|x| x.parse::<f64>().unwrap() * s)
                        .collect();
                    obj += &format!("v {:e} {:e} {:e}\n", c[0], c[1], c[2]);
                }
                None => obj += &format!("{l}\n"),
            }
        }
        let d = fixture(
            "tiny",
            &[("s.obj", obj.as_bytes()), ("s.mtl", MTL.as_bytes())],
        );
        let o = render(&d.join("s.obj"), &d.join("out"), &[]);
        if ok {
            quiet(&o);
        } else {
            let e = fails(
                &o,
                &[
                    "the scene spans",
                    "expected the scene's coordinates scaled by",
                ],
            );
            assert!(!e.contains("zero-area"), "{e}");
        }
    }
}
