//! Property tests over the scene loaders: random and mutated OBJ, MTL and TOML text goes into
//! `scene::obj::load_text`, `scene::file::parse` and `Scene::build` (and, when a scene builds, a
//! tiny eye pass and photon pass); errors are fine, panics are not. Case counts are bounded so
//! the whole file runs in a few seconds.

use ppmlab::scene::{builtin, file, obj, Scene, SceneDesc};
use ppmlab::types::PointLight;
use proptest::prelude::*;
use proptest::test_runner::Config;

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    }
}

/// Numbers as an OBJ might hold them, good and bad.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-3.0f32..3.0).prop_map(|v| format!("{v}")),
        1 => (-1e6f32..1e6).prop_map(|v| format!("{v:e}")),
        1 => prop::sample::select(vec!["0", "-0", "1", "nan", "NaN", "inf", "-inf", "1e38", "-3e38", "1e39", "1e-45", "x", "", "0x1", "1,5", "--1", "+2"]).prop_map(String::from),
    ]
}

/// A face vertex reference: v, v/t, v//n, v/t/n, negative, zero or garbage.
fn face_ref() -> impl Strategy<Value = String> {
    let idx = prop_oneof![6 => 1i64..12, 2 => -6i64..0, 1 => Just(0i64), 1 => Just(i64::MAX), 1 => Just(4_294_967_297i64)];
    prop_oneof![
        6 => idx.clone().prop_map(|i| i.to_string()),
        1 => (idx.clone(), idx.clone()).prop_map(|(a, b)| format!("{a}/{b}")),
        1 => (idx.clone(), idx.clone()).prop_map(|(a, b)| format!("{a}//{b}")),
        1 => (idx.clone(), idx.clone(), idx).prop_map(|(a, b, c)| format!("{a}/{b}/{c}")),
        1 => prop::sample::select(vec!["/", "//", "a", "1/", "/1", "1.5", ""]).prop_map(String::from),
    ]
}

fn obj_line() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => prop::collection::vec(number(), 2..5).prop_map(|c| format!("v {}", c.join(" "))),
        1 => prop::collection::vec(number(), 1..4).prop_map(|c| format!("vt {}", c.join(" "))),
        1 => prop::collection::vec(number(), 2..4).prop_map(|c| format!("vn {}", c.join(" "))),
        6 => prop::collection::vec(face_ref(), 1..6).prop_map(|r| format!("f {}", r.join(" "))),
        1 => "[a-z_]{0,6}".prop_map(|n| format!("o {n}")),
        1 => "[a-z_]{0,6}".prop_map(|n| format!("g {n}")),
        1 => prop::sample::select(vec!["white", "light", "mirror", "glass", "nosuch", ""]).prop_map(|m| format!("usemtl {m}")),
        1 => prop::sample::select(vec!["mtllib m.mtl", "s 1", "s off", "l 1 2", "p 1", "# comment", "", "   ", "\t", "v", "f", "vp 1 2"]).prop_map(String::from),
        1 => "[ -~]{0,20}",
    ]
}

fn mtl_line() -> impl Strategy<Value = String> {
    let key = prop::sample::select(vec![
        "Kd", "Ks", "Ke", "Ka", "Ni", "Ns", "d", "Tr", "illum", "map_Kd", "Tf", "Pr",
    ]);
    prop_oneof![
        3 => prop::sample::select(vec!["white", "light", "mirror", "glass"]).prop_map(|n| format!("newmtl {n}")),
        6 => (key, prop::collection::vec(number(), 0..4)).prop_map(|(k, v)| format!("{k} {}", v.join(" "))),
        1 => "[ -~]{0,20}",
    ]
}

fn lines(
    s: impl Strategy<Value = String>,
    n: std::ops::Range<usize>,
) -> impl Strategy<Value = String> {
    prop::collection::vec(s, n).prop_map(|l| l.join("\n"))
}

/// A small valid scene to mutate.
const SMALL_OBJ: &str = "mtllib m.mtl\no floor\nusemtl white\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\no light\nusemtl light\nv -0.2 -0.2 1\nv -0.2 0.2 1\nv 0.2 0.2 1\nv 0.2 -0.2 1\nf 5 6 7 8\nf -1 -2 -3\n";
const SMALL_MTL: &str = "newmtl white\nKd 0.7 0.7 0.7\nnewmtl light\nKd 0 0 0\nKe 10 10 10\nnewmtl mirror\nillum 3\nKs 1 1 1\nnewmtl glass\nillum 7\nNi 1.5\n";
const SMALL_TOML: &str = "name = \"fuzz\"\nobj = \"m.obj\"\n[camera]\neye = [0, 0, 3]\nlook_at = [0, 0, 0]\nup = [0, 1, 0]\nfov = 40\n[[point_light]]\nposition = [0, 0, 1]\npower = [1, 1, 1]\n[render]\nwidth = 8\nheight = 8\nphotons = 10\niterations = 1\nalpha = 0.7\nradius = 0.1\n";

/// Byte-level mutations: replace, insert, delete or duplicate a span.
fn mutate(base: &'static str) -> impl Strategy<Value = String> {
    let op = (
        0u8..4,
        any::<prop::sample::Index>(),
        any::<prop::sample::Index>(),
        prop::sample::select(b" \n/-.0123456789eEvfn#[]=\"{},aix".to_vec()),
    );
    prop::collection::vec(op, 1..8).prop_map(move |ops| {
        let mut b = base.as_bytes().to_vec();
        for (kind, at, len, byte) in ops {
            if b.is_empty() {
                b.push(byte);
                continue;
            }
            let i = at.index(b.len());
            match kind {
                0 => b[i] = byte,
                1 => b.insert(i, byte),
                2 => {
                    let n = len.index(8.min(b.len() - i)) + 1;
                    b.drain(i..(i + n).min(b.len()));
                }
                _ => {
                    let n = len.index(24.min(b.len() - i)) + 1;
                    let span: Vec<u8> = b[i..(i + n).min(b.len())].to_vec();
                    b.splice(i..i, span);
                }
            }
        }
        String::from_utf8_lossy(&b).into_owned()
    })
}

/// Loads OBJ + MTL text and, when it builds, renders a 4×4 eye pass and one tiny photon pass.
fn exercise_obj(obj_text: &str, mtl: Option<&str>) {
    let Ok(desc) = obj::load_text(obj_text, mtl, "fuzz.obj") else {
        return;
    };
    exercise_desc(desc);
}

fn exercise_desc(desc: SceneDesc) {
    let Ok(scene) = Scene::build(desc, "fuzz") else {
        return;
    };
    let samples = ppmlab::cpu::eye::eye_pass(&scene, 4, 4, 1);
    assert_eq!(samples.direct.len(), 16);
    assert!(samples.hitpoints.len() <= 16 * ppmlab::pipeline::max_eye_branches(&scene) as usize);
    assert_eq!(samples.hitpoints.len(), samples.distances.len());
    let photons = ppmlab::cpu::photon::photon_pass(&scene, 1, 0, 16);
    for p in &photons {
        assert!(
            p.object < scene.objects.len() as u32,
            "photon on object {} of {}",
            p.object,
            scene.objects.len()
        );
    }
}

/// Parses TOML text; when it parses, its camera and lights are put on a good OBJ and built.
fn exercise_toml(text: &str) {
    let Ok(spec) = file::parse(text, "fuzz.toml") else {
        return;
    };
    if let Some(c) = &spec.camera {
        let _ = c.validate();
    }
    let mut desc =
        obj::load_text(SMALL_OBJ, Some(SMALL_MTL), "fuzz.obj").expect("the base scene loads");
    desc.camera = spec.camera;
    desc.point_lights = spec
        .point_light
        .iter()
        .map(|l| PointLight {
            position: [l.position[0], l.position[1], l.position[2], 0.0],
            power: [l.power[0], l.power[1], l.power[2], 0.0],
        })
        .collect();
    desc.defaults = spec.render;
    exercise_desc(desc);
}

#[test]
fn base_fixtures_are_valid() {
    let desc = obj::load_text(SMALL_OBJ, Some(SMALL_MTL), "small.obj").unwrap();
    Scene::build(desc, "small").unwrap();
    let spec = file::parse(SMALL_TOML, "small.toml").unwrap();
    assert!(spec.camera.is_some());
    exercise_toml(SMALL_TOML);
}

proptest! {
    #![proptest_config(config(1500))]

    #[test]
    fn random_obj_text_never_panics(text in lines(obj_line(), 0..40), mtl in lines(mtl_line(), 0..12), with_mtl in any::<bool>()) {
        exercise_obj(&text, if with_mtl { Some(&mtl) } else { None });
    }

    #[test]
    fn random_obj_over_valid_materials_never_panics(text in lines(obj_line(), 0..40)) {
        exercise_obj(&format!("mtllib m.mtl\nusemtl light\n{text}"), Some(SMALL_MTL));
    }

    #[test]
    fn mutated_obj_never_panics(text in mutate(SMALL_OBJ)) {
        exercise_obj(&text, Some(SMALL_MTL));
    }

    #[test]
    fn mutated_mtl_never_panics(mtl in mutate(SMALL_MTL)) {
        exercise_obj(SMALL_OBJ, Some(&mtl));
    }

    #[test]
    fn mutated_toml_never_panics(text in mutate(SMALL_TOML)) {
        exercise_toml(&text);
    }

    #[test]
    fn random_toml_never_panics(text in lines(toml_line(), 0..12)) {
        exercise_toml(&text);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let text = String::from_utf8_lossy(&bytes);
        exercise_obj(&text, Some(&text));
        exercise_toml(&text);
    }
}

fn toml_value() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => number(),
        2 => prop::collection::vec(number(), 0..5).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => prop::sample::select(vec!["\"m.obj\"", "\"\"", "true", "nan", "-inf", "1e400", "{}", "[[1]]", "'x'", "4294967296", "-1"]).prop_map(String::from),
    ]
}

fn toml_line() -> impl Strategy<Value = String> {
    let key = prop::sample::select(vec![
        "name",
        "obj",
        "eye",
        "look_at",
        "up",
        "fov",
        "position",
        "power",
        "width",
        "height",
        "photons",
        "iterations",
        "alpha",
        "radius",
        "extra",
    ]);
    prop_oneof![
        6 => (key, toml_value()).prop_map(|(k, v)| format!("{k} = {v}")),
        2 => prop::sample::select(vec!["[camera]", "[[point_light]]", "[render]", "[camera.x]", "[[camera]]", "[render]\n[render]"]).prop_map(String::from),
        1 => "[ -~]{0,20}",
    ]
}

/// The built-in scenes' OBJ text survives small mutations too (bigger inputs).
#[test]
fn mutated_builtin_obj_never_panics() {
    let base: &'static str = Box::leak(builtin::cornell_obj().into_boxed_str());
    let mut runner = proptest::test_runner::TestRunner::new(config(150));
    runner
        .run(&mutate(base), |text| {
            exercise_obj(&text, None);
            Ok(())
        })
        .unwrap();
}
