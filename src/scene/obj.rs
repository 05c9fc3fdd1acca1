//! OBJ + MTL loading through tobj, with a line-checking pre-pass so that malformed input is
//! reported with its file and line.
//!
//! Material mapping (nothing else is used; an unsupported key is named once in a warning):
//! Kd → Lambertian albedo; illum 3, or Ks without Kd → perfect mirror; illum 4/6/7 with Ni →
//! smooth glass with Fresnel; Ke → area emitter.

use super::{MeshObject, SceneDesc};
use crate::types::{material_kind, Material};
use anyhow::{bail, Context};
use glam::Vec3;
use std::collections::BTreeSet;
use std::path::Path;

/// Albedo of the grey default material used when an MTL file is missing.
pub const DEFAULT_GREY: f32 = 0.5;

/// Checks vertex and face lines, naming file and line of the first error.
pub fn check_obj_text(text: &str, origin: &str) -> anyhow::Result<()> {
    let mut vertices: i64 = 0;
    for (no, line) in text.lines().enumerate() {
        let line_no = no + 1;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let coords: Vec<&str> = words.collect();
                if coords.len() < 3 {
                    bail!(
                        "{origin}:{line_no}: vertex has {} coordinate(s); expected 'v x y z'",
                        coords.len()
                    );
                }
                for c in &coords[..3] {
                    let v: f32 = c.parse().map_err(|_| anyhow::anyhow!("{origin}:{line_no}: vertex coordinate '{c}' is not a number; expected 'v x y z' with numbers"))?;
                    if !v.is_finite() {
                        bail!("{origin}:{line_no}: vertex coordinate '{c}' is NaN or infinite; expected a finite number");
                    }
                }
                vertices += 1;
            }
            Some("f") => {
                let refs: Vec<&str> = words.collect();
                if refs.len() < 3 {
                    bail!(
                        "{origin}:{line_no}: face has {} vertex reference(s); expected at least 3",
                        refs.len()
                    );
                }
                for r in refs {
                    let first = r.split('/').next().unwrap_or("");
                    let idx: i64 = first.parse().map_err(|_| anyhow::anyhow!("{origin}:{line_no}: face index '{r}' is not an integer; expected 'f i j k' with vertex indices"))?;
                    let resolved = if idx < 0 { vertices + 1 + idx } else { idx };
                    if idx == 0 || resolved < 1 || resolved > vertices {
                        bail!("{origin}:{line_no}: face index {idx} is out of range; expected 1..={vertices} (or -1..=-{vertices}), the vertices defined so far");
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Checks the MTL lines ppmlab reads (Ka, Kd, Ks, Ke: three finite numbers; Ni, Ns, d, Tr: one;
/// illum: an integer), naming file and line of the first error.
pub fn check_mtl_text(text: &str, origin: &str) -> anyhow::Result<()> {
    for (no, line) in text.lines().enumerate() {
        let line_no = no + 1;
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let values: Vec<&str> = words.collect();
        let want = match key {
            "Ka" | "Kd" | "Ks" | "Ke" => 3,
            "Ni" | "Ns" | "d" | "Tr" => 1,
            "illum" => {
                if values.first().and_then(|v| v.parse::<u32>().ok()).is_none() {
                    bail!("{origin}:{line_no}: 'illum' needs an integer illumination model; expected 'illum n'");
                }
                continue;
            }
            _ => continue,
        };
        let form = if want == 3 {
            format!("'{key} r g b'")
        } else {
            format!("'{key} value'")
        };
        if values.len() < want {
            bail!(
                "{origin}:{line_no}: '{key}' has {} value(s); expected {form}",
                values.len()
            );
        }
        for v in &values[..want] {
            let x: f32 = v.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{origin}:{line_no}: '{key}' value '{v}' is not a number; expected {form}"
                )
            })?;
            if !x.is_finite() {
                bail!("{origin}:{line_no}: '{key}' value '{v}' is NaN or infinite; expected a finite number");
            }
        }
    }
    Ok(())
}

fn map_material(m: &tobj::Material, unsupported: &mut BTreeSet<String>) -> Material {
    let note = |set: &mut BTreeSet<String>, key: &str, present: bool| {
        if present {
            set.insert(key.to_string());
        }
    };
    note(unsupported, "Ka", m.ambient.is_some());
    note(unsupported, "Ns", m.shininess.is_some());
    note(unsupported, "d", m.dissolve.is_some());
    for (key, tex) in [
        ("map_Ka", &m.ambient_texture),
        ("map_Kd", &m.diffuse_texture),
        ("map_Ks", &m.specular_texture),
        ("map_Bump", &m.normal_texture),
        ("map_Ns", &m.shininess_texture),
        ("map_d", &m.dissolve_texture),
    ] {
        note(unsupported, key, tex.is_some());
    }
    for k in m.unknown_param.keys() {
        unsupported.insert(k.clone());
    }
    let kd = m.diffuse.map(Vec3::from);
    let ks = m.specular.map(Vec3::from);
    let illum = m.illumination_model;
    let emission = m
        .emissive
        .map(Vec3::from)
        .unwrap_or(Vec3::ZERO)
        .max(Vec3::ZERO);
    let has_kd = kd.is_some_and(|k| k.max_element() > 0.0);
    let has_ks = ks.is_some_and(|k| k.max_element() > 0.0);
    let (kind, albedo, ior) = if matches!(illum, Some(4 | 6 | 7)) && m.optical_density.is_some() {
        (
            material_kind::GLASS,
            Vec3::ONE,
            m.optical_density.unwrap_or(1.5).max(1.0001),
        )
    } else if illum == Some(3) || (has_ks && !has_kd) {
        (
            material_kind::MIRROR,
            ks.filter(|_| has_ks).unwrap_or(Vec3::ONE).min(Vec3::ONE),
            1.0,
        )
    } else {
        (
            material_kind::DIFFUSE,
            kd.unwrap_or(Vec3::splat(DEFAULT_GREY))
                .clamp(Vec3::ZERO, Vec3::splat(0.999)),
            1.0,
        )
    };
    if kind != material_kind::DIFFUSE && has_kd {
        unsupported.insert("Kd (ignored on specular materials)".into());
    }
    Material {
        albedo: albedo.extend(0.0).into(),
        emission: emission.extend(0.0).into(),
        kind,
        ior,
        _pad: [0; 2],
    }
}

fn grey() -> Material {
    Material {
        albedo: [DEFAULT_GREY, DEFAULT_GREY, DEFAULT_GREY, 0.0],
        ..Default::default()
    }
}

/// Turns tobj's models and materials into a scene description; one object id per OBJ
/// object/group name.
pub fn desc_from_tobj(
    models: Vec<tobj::Model>,
    materials: Result<Vec<tobj::Material>, tobj::LoadError>,
    origin: &str,
) -> SceneDesc {
    desc_from_tobj_named(models, materials, origin, "")
}

/// The `mtllib` names of OBJ text, for messages.
fn mtllib_names(text: &str) -> String {
    let names: Vec<&str> = text
        .lines()
        .filter_map(|l| l.trim_start().strip_prefix("mtllib "))
        .map(str::trim)
        .collect();
    names.join(", ")
}

fn desc_from_tobj_named(
    models: Vec<tobj::Model>,
    materials: Result<Vec<tobj::Material>, tobj::LoadError>,
    origin: &str,
    mtl: &str,
) -> SceneDesc {
    let mut desc = SceneDesc::default();
    let mut unsupported = BTreeSet::new();
    match materials {
        Ok(ms) => {
            desc.materials = ms
                .iter()
                .map(|m| map_material(m, &mut unsupported))
                .collect()
        }
        Err(e) => {
            let which = if mtl.is_empty() {
                String::new()
            } else {
                format!(" '{mtl}'")
            };
            desc.warnings.push(format!("{origin}: material library{which} not loaded ({e}); using grey diffuse (albedo {DEFAULT_GREY}) for every face"))
        }
    }
    let default_id = desc.materials.len() as u32;
    desc.materials.push(grey());
    for model in models {
        let mesh = &model.mesh;
        let mat = mesh
            .material_id
            .filter(|&i| i < default_id as usize)
            .map(|i| i as u32)
            .unwrap_or(default_id);
        let name = if model.name.is_empty() {
            "unnamed".to_string()
        } else {
            model.name.clone()
        };
        if desc
            .objects
            .last()
            .is_none_or(|o: &MeshObject| o.name != name)
        {
            desc.objects.push(MeshObject {
                name,
                ..Default::default()
            });
        }
        let obj = desc.objects.last_mut().expect("just pushed");
        let base = obj.positions.len() as u32;
        obj.positions.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        for f in mesh.indices.chunks_exact(3) {
            obj.faces.push([base + f[0], base + f[1], base + f[2]]);
            obj.face_materials.push(mat);
        }
    }
    if !unsupported.is_empty() {
        let keys: Vec<String> = unsupported.into_iter().collect();
        desc.warnings.push(format!(
            "{origin}: unsupported MTL keys ignored: {}",
            keys.join(", ")
        ));
    }
    desc
}

fn load_options() -> tobj::LoadOptions {
    tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    }
}

/// Loads an OBJ file (and its MTL) from disk.
pub fn load_file(path: &Path) -> anyhow::Result<SceneDesc> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{origin}: cannot read the OBJ file"))?;
    check_obj_text(&text, &origin)?;
    // tobj's own file loading, but with the MTL checked first (tobj panics on some bad lines).
    let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
    let mtl_error = std::cell::RefCell::new(None);
    let loaded = tobj::load_obj_buf(
        &mut std::io::BufReader::new(text.as_bytes()),
        &load_options(),
        |p| {
            let mtl_path = base.join(p);
            let Ok(mtl) = std::fs::read_to_string(&mtl_path) else {
                return Err(tobj::LoadError::OpenFileFailed);
            };
            match check_mtl_text(&mtl, &mtl_path.display().to_string()) {
                Ok(()) => tobj::load_mtl_buf(&mut std::io::BufReader::new(mtl.as_bytes())),
                Err(e) => {
                    mtl_error.borrow_mut().get_or_insert(e);
                    Err(tobj::LoadError::MaterialParseError)
                }
            }
        },
    );
    if let Some(e) = mtl_error.into_inner() {
        return Err(e.context(format!("{origin}: malformed material library")));
    }
    let (models, mats) = loaded.map_err(|e| anyhow::anyhow!("{origin}: malformed OBJ: {e}"))?;
    let mut desc = desc_from_tobj_named(models, mats, &origin, &mtllib_names(&text));
    desc.name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(desc)
}

/// Loads OBJ text with its MTL text (built-in scenes, tests).
pub fn load_text(obj: &str, mtl: Option<&str>, origin: &str) -> anyhow::Result<SceneDesc> {
    check_obj_text(obj, origin)?;
    if let Some(m) = mtl {
        check_mtl_text(m, &format!("{origin} (MTL)"))?;
    }
    let mut reader = std::io::BufReader::new(obj.as_bytes());
    let (models, mats) = tobj::load_obj_buf(&mut reader, &load_options(), |_| match mtl {
        Some(m) => tobj::load_mtl_buf(&mut std::io::BufReader::new(m.as_bytes())),
        None => Err(tobj::LoadError::OpenFileFailed),
    })
    .map_err(|e| anyhow::anyhow!("{origin}: malformed OBJ: {e}"))?;
    Ok(desc_from_tobj_named(
        models,
        mats,
        origin,
        &mtllib_names(obj),
    ))
}
