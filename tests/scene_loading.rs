//! OBJ/MTL loading: material mapping, object ids, Ke emission, a missing MTL.

use ppmlab::scene::{file::load_scene, obj, Scene};
use ppmlab::types::material_kind;
use std::path::PathBuf;

const OBJ: &str = "mtllib m.mtl
o floor
v 0 0 0
v 1 0 0
v 1 0 1
v 0 0 1
usemtl grey
f 1 3 2
f 1 4 3
o lamp
v 0 1 0
v 1 1 0
v 1 1 1
usemtl lamp
f 5 6 7
g mirror_a
usemtl chrome
f 1 2 5
g mirror_b
usemtl chrome2
f 2 3 6
o ball
usemtl glass
f 3 4 7
";

const MTL: &str = "newmtl grey
Kd 0.5 0.6 0.7
Ns 10
newmtl lamp
Kd 0.1 0.1 0.1
Ke 4 5 6
newmtl chrome
illum 3
Ks 0.9 0.9 0.9
newmtl chrome2
Ks 0.8 0.8 0.8
newmtl glass
illum 7
Ni 1.33
";

fn scene(obj_text: &str, mtl: Option<&str>) -> Scene {
    let desc = obj::load_text(obj_text, mtl, "test.obj").expect("loads");
    Scene::build(desc, "test.obj").expect("builds")
}

#[test]
fn materials_map_from_mtl() {
    let s = scene(OBJ, Some(MTL));
    let mat_of = |object: &str| {
        let id = s.objects.iter().position(|o| o.name == object).unwrap() as u32;
        let t = s.triangles.iter().find(|t| t.object == id).unwrap();
        s.materials[t.material as usize]
    };
    let grey = mat_of("floor");
    assert_eq!(grey.kind, material_kind::DIFFUSE);
    assert_eq!(&grey.albedo[..3], &[0.5, 0.6, 0.7]);
    let lamp = mat_of("lamp");
    assert_eq!(&lamp.emission[..3], &[4.0, 5.0, 6.0], "Ke read as emission");
    assert!(lamp.is_emitter());
    assert_eq!(
        mat_of("mirror_a").kind,
        material_kind::MIRROR,
        "illum 3 → mirror"
    );
    assert_eq!(
        mat_of("mirror_b").kind,
        material_kind::MIRROR,
        "Ks without Kd → mirror"
    );
    let glass = mat_of("ball");
    assert_eq!(glass.kind, material_kind::GLASS);
    assert!((glass.ior - 1.33).abs() < 1e-6);
    assert_eq!(s.emitters.len(), 1, "one emitting triangle");
    assert!(
        s.warnings.iter().any(|w| w.contains("Ns")),
        "unsupported key named: {:?}",
        s.warnings
    );
    assert_eq!(
        s.warnings
            .iter()
            .filter(|w| w.contains("unsupported"))
            .count(),
        1,
        "named once"
    );
}

#[test]
fn object_ids_follow_obj_objects_and_groups() {
    let s = scene(OBJ, Some(MTL));
    let names: Vec<&str> = s.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["floor", "lamp", "mirror_a", "mirror_b", "ball"]);
    let floor_tris = s.triangles.iter().filter(|t| t.object == 0).count();
    assert_eq!(floor_tris, 2);
    assert_eq!(s.objects[0].min, [0.0, 0.0, 0.0]);
    assert_eq!(s.objects[0].max, [1.0, 0.0, 1.0]);
}

#[test]
fn missing_mtl_gives_grey_default_and_a_warning() {
    // A point light keeps the scene lit without the MTL's emitter.
    let dir = std::env::temp_dir().join(format!("ppmlab-missing-mtl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obj_path: PathBuf = dir.join("scene.obj");
    std::fs::write(&obj_path, OBJ).unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        "obj = \"scene.obj\"\n[[point_light]]\nposition = [0.5, 0.5, 0.5]\npower = [10, 10, 10]\n",
    )
    .unwrap();
    let s = load_scene(dir.join("scene.toml").to_str().unwrap()).expect("loads with a warning");
    assert!(
        s.warnings.iter().any(|w| w.contains("material library")
            && w.contains("m.mtl")
            && w.contains("not loaded")
            && w.contains("grey")),
        "{:?}",
        s.warnings
    );
    for t in &s.triangles {
        let m = s.materials[t.material as usize];
        assert_eq!(m.kind, material_kind::DIFFUSE);
        assert_eq!(&m.albedo[..3], &[0.5, 0.5, 0.5]);
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn built_in_scenes_load_with_expected_objects() {
    let c = load_scene("cornell").unwrap();
    assert_eq!(c.objects.len(), 8);
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    let light = c.objects.iter().position(|o| o.name == "light").unwrap() as u32;
    let t = c.triangles.iter().find(|t| t.object == light).unwrap();
    assert!(t.normal[1] < -0.99, "the ceiling light faces down");
    let cc = load_scene("cornell-caustics").unwrap();
    let kinds: Vec<u32> = cc.materials.iter().map(|m| m.kind).collect();
    assert!(kinds.contains(&material_kind::MIRROR) && kinds.contains(&material_kind::GLASS));
    assert!(load_scene("furnace").unwrap().emitters.len() == 12);
}
