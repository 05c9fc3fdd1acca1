//! MTL material libraries: parsing with file and line for every key, and the mapping onto
//! ppmlab's three materials.
//!
//! Material mapping (nothing else is used; an unsupported key is named once in a warning):
//! Kd → Lambertian albedo; illum 3, or Ks without Kd → perfect mirror; illum 4/6/7 with Ni →
//! smooth glass with Fresnel; Ke → area emitter. Values the renderer cannot take as written
//! (a Kd outside [0, 0.999], a negative Ke or Ks, an Ks above 1, an Ni below 1) are clamped
//! with a warning naming the file, line and material.

use super::text::{lines, Line};
use crate::types::{material_kind, Material};
use anyhow::bail;
use glam::Vec3;
use std::collections::BTreeSet;

/// Albedo of the grey default material used for faces without a material.
pub const DEFAULT_GREY: f32 = 0.5;

/// The largest diffuse albedo: Russian roulette continues a path with probability max(Kd), so
/// it must stay below 1 for paths to end.
pub const MAX_ALBEDO: f32 = 0.999;

/// A value of an MTL key with the line it was read from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct At<T> {
    /// The value.
    pub value: T,
    /// Its line in the MTL file.
    pub line: usize,
}

/// One `newmtl` block as written.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlMaterial {
    /// Name after `newmtl`.
    pub name: String,
    /// The MTL file's name, for messages.
    pub file: String,
    /// Line of its `newmtl`.
    pub line: usize,
    /// Kd.
    pub kd: Option<At<Vec3>>,
    /// Ks.
    pub ks: Option<At<Vec3>>,
    /// Ke.
    pub ke: Option<At<Vec3>>,
    /// Ni.
    pub ni: Option<At<f32>>,
    /// illum.
    pub illum: Option<At<u32>>,
    /// Keys present that ppmlab does not use.
    pub unsupported: BTreeSet<String>,
}

impl MtlMaterial {
    /// `file:line` of a key of this material.
    pub fn at(&self, line: usize) -> String {
        format!("{}:{line}", self.file)
    }
}

/// Keys with three colour values (or the `spectral` / `xyz` forms, which are not supported).
const COLOUR_KEYS: [&str; 4] = ["Ka", "Kd", "Ks", "Ke"];
/// Keys with one number.
const SCALAR_KEYS: [&str; 4] = ["Ni", "Ns", "d", "Tr"];

fn number(v: &str, key: &str, at: &str, form: &str) -> anyhow::Result<f32> {
    let x: f32 = v.parse().map_err(|_| {
        anyhow::anyhow!("{at}: '{key}' value '{v}' is not a number; expected {form}")
    })?;
    if !x.is_finite() {
        bail!("{at}: '{key}' value '{v}' is NaN or infinite; expected a finite number");
    }
    Ok(x)
}

/// Reads one statement into `cur`.
fn read_key(cur: &mut MtlMaterial, key: &str, rest: &str, no: usize) -> anyhow::Result<()> {
    let at = cur.at(no);
    let values: Vec<&str> = rest.split_whitespace().collect();
    if COLOUR_KEYS.contains(&key) {
        if matches!(values.first(), Some(&"spectral" | &"xyz")) {
            cur.unsupported.insert(format!("{key} {}", values[0]));
            return Ok(());
        }
        let form = format!("'{key} r g b'");
        if values.len() < 3 {
            bail!(
                "{at}: '{key}' has {} value(s); expected {form}",
                values.len()
            );
        }
        let mut c = [0f32; 3];
        for (k, v) in values[..3].iter().enumerate() {
            c[k] = number(v, key, &at, &form)?;
        }
        let value = At {
            value: Vec3::from(c),
            line: no,
        };
        match key {
            "Kd" => cur.kd = Some(value),
            "Ks" => cur.ks = Some(value),
            "Ke" => cur.ke = Some(value),
            _ => {
                cur.unsupported.insert(key.to_string());
            }
        }
    } else if SCALAR_KEYS.contains(&key) {
        let form = format!("'{key} value'");
        let Some(v) = values.first() else {
            bail!("{at}: '{key}' has 0 value(s); expected {form}");
        };
        let x = number(v, key, &at, &form)?;
        if key == "Ni" {
            cur.ni = Some(At { value: x, line: no });
        } else {
            cur.unsupported.insert(key.to_string());
        }
    } else if key == "illum" {
        let Some(n) = values.first().and_then(|v| v.parse::<u32>().ok()) else {
            bail!("{at}: 'illum' needs an integer illumination model; expected 'illum n'");
        };
        cur.illum = Some(At { value: n, line: no });
    } else {
        cur.unsupported.insert(key.to_string());
    }
    Ok(())
}

/// Parses MTL text. `file` names it in messages; warnings (keys before any `newmtl`) are pushed
/// to `warnings`. Errors name the file and line.
pub fn parse(
    text: &str,
    file: &str,
    warnings: &mut Vec<String>,
) -> anyhow::Result<Vec<MtlMaterial>> {
    let mut out: Vec<MtlMaterial> = Vec::new();
    let mut orphans: Vec<usize> = Vec::new();
    for line in lines(text) {
        let Line { no, .. } = line;
        let Some((key, rest)) = line.split() else {
            continue;
        };
        if key == "newmtl" {
            if rest.is_empty() {
                bail!("{file}:{no}: 'newmtl' needs a material name; expected 'newmtl name'");
            }
            out.push(MtlMaterial {
                name: rest.to_string(),
                file: file.to_string(),
                line: no,
                ..Default::default()
            });
            continue;
        }
        match out.last_mut() {
            Some(cur) => read_key(cur, key, rest, no)?,
            None => {
                // Still checked, so that a malformed value is an error wherever it stands.
                let mut scratch = MtlMaterial {
                    file: file.to_string(),
                    ..Default::default()
                };
                read_key(&mut scratch, key, rest, no)?;
                orphans.push(no);
            }
        }
    }
    if let Some(first) = orphans.first() {
        warnings.push(format!(
            "{file}:{first}: {} statement(s) before the first 'newmtl' belong to no material and are ignored",
            orphans.len()
        ));
    }
    Ok(out)
}

/// Pushes a clamp warning when `clamped` differs from `v`.
fn note_clamp(
    m: &MtlMaterial,
    key: &str,
    v: At<Vec3>,
    clamped: Vec3,
    why: &str,
    warnings: &mut Vec<String>,
) {
    if clamped != v.value {
        warnings.push(format!(
            "{}: material '{}': {key} {:?} {:?} {:?} clamped to {:?} {:?} {:?} ({why})",
            m.at(v.line),
            m.name,
            v.value.x,
            v.value.y,
            v.value.z,
            clamped.x,
            clamped.y,
            clamped.z
        ));
    }
}

/// ppmlab's material for `m`; unused keys go to `unsupported`, clamps to `warnings`.
pub fn to_material(
    m: &MtlMaterial,
    unsupported: &mut BTreeSet<String>,
    warnings: &mut Vec<String>,
) -> Material {
    unsupported.extend(m.unsupported.iter().cloned());
    let illum = m.illum.map(|i| i.value);
    let has = |k: Option<At<Vec3>>| k.is_some_and(|k| k.value.max_element() > 0.0);
    let (has_kd, has_ks) = (has(m.kd), has(m.ks));
    let emission = match m.ke {
        Some(ke) => {
            let e = ke.value.max(Vec3::ZERO);
            note_clamp(m, "Ke", ke, e, "emission cannot be negative", warnings);
            e
        }
        None => Vec3::ZERO,
    };
    let (kind, albedo, ior) = if let (Some(4 | 6 | 7), Some(ni)) = (illum, m.ni) {
        let ior = ni.value.max(1.0001);
        if ni.value < 1.0 {
            warnings.push(format!(
                "{}: material '{}': Ni {} raised to {ior} (ppmlab's glass is denser than its surroundings)",
                m.at(ni.line),
                m.name,
                ni.value
            ));
        }
        (material_kind::GLASS, Vec3::ONE, ior)
    } else if illum == Some(3) || (has_ks && !has_kd) {
        let albedo = match m.ks.filter(|_| has_ks) {
            Some(ks) => {
                let a = ks.value.clamp(Vec3::ZERO, Vec3::ONE);
                note_clamp(
                    m,
                    "Ks",
                    ks,
                    a,
                    "a mirror reflects between 0 and 1",
                    warnings,
                );
                a
            }
            None => Vec3::ONE,
        };
        (material_kind::MIRROR, albedo, 1.0)
    } else {
        let albedo = match m.kd {
            Some(kd) => {
                let a = kd.value.clamp(Vec3::ZERO, Vec3::splat(MAX_ALBEDO));
                let why = format!("a diffuse albedo lies in [0, {MAX_ALBEDO}] so that paths end");
                note_clamp(m, "Kd", kd, a, &why, warnings);
                a
            }
            None => Vec3::splat(DEFAULT_GREY),
        };
        (material_kind::DIFFUSE, albedo, 1.0)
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

/// The grey default material.
pub fn grey() -> Material {
    Material {
        albedo: [DEFAULT_GREY, DEFAULT_GREY, DEFAULT_GREY, 0.0],
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_keep_their_lines_and_tabs_separate() {
        let mut w = Vec::new();
        let m = parse(
            "\u{feff}newmtl\tred\nKd\t0.5 0 0\nKe 1 2 3\nmap_Kd a.png\n",
            "a.mtl",
            &mut w,
        )
        .unwrap();
        assert_eq!(m.len(), 1);
        assert_eq!(m[0].name, "red");
        assert_eq!(m[0].kd.unwrap().line, 2);
        assert_eq!(m[0].ke.unwrap().value, Vec3::new(1., 2., 3.));
        assert!(m[0].unsupported.contains("map_Kd"));
        assert!(w.is_empty());
    }

    #[test]
    fn clamps_are_named() {
        let mut w = Vec::new();
        let m = parse("newmtl a\nKd 1.2 -0.1 0.5\nKe -1 0 2\n", "a.mtl", &mut w).unwrap();
        let mat = to_material(&m[0], &mut BTreeSet::new(), &mut w);
        assert_eq!(mat.albedo[..3], [MAX_ALBEDO, 0.0, 0.5]);
        assert_eq!(mat.emission[..3], [0.0, 0.0, 2.0]);
        assert!(
            w.iter().any(|s| s.starts_with("a.mtl:2: material 'a': Kd")),
            "{w:?}"
        );
        assert!(
            w.iter().any(|s| s.starts_with("a.mtl:3: material 'a': Ke")),
            "{w:?}"
        );
    }
}
