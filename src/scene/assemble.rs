//! Assembling a [`Scene`] from a [`SceneDesc`]: triangles with areas computed in f64 (so that
//! a scene at 1e10 or at 1e-15 keeps its faces), the BVH, and the emitter distribution with
//! every emitted power checked to fit f32.

use super::{with_warnings, Camera, ObjectInfo, Scene, SceneDesc};
use crate::geometry::v3;
use crate::sampling::luminance;
use crate::types::{Emitter, Material, PointLight, Triangle};
use glam::Vec3;

/// A triangle's area and unit normal. Decided in f64 from its f32 corners, where nothing
/// overflows or underflows (a product of two f32 fits f64), so the test is scale-free: None when
/// the area is zero or below the rounding of the corners (under 1e-12 of the squared edge
/// lengths: collinear). Where f32 holds the cross product's squared length as a normal number
/// with all its precision, the area and normal are the f32 ones (as before this test was made
/// scale-free: the same triangles as ever); else they are rounded from f64. The area may be
/// infinite or below `f32::MIN_POSITIVE`; the caller decides.
// `!(x > y)` is deliberate: it also rejects NaN.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn area_normal(p: [Vec3; 3]) -> Option<(f32, Vec3)> {
    let q = p.map(|v| v.as_dvec3());
    let (e1, e2) = (q[1] - q[0], q[2] - q[0]);
    let cross = e1.cross(e2);
    let len = cross.length();
    if !(len * 0.5 > 1e-12 * (e1.length_squared() + e2.length_squared())) {
        return None;
    }
    let c32 = (p[1] - p[0]).cross(p[2] - p[0]);
    let l2 = c32.length_squared();
    if l2.is_finite() && l2 >= f32::MIN_POSITIVE * (1u32 << 24) as f32 {
        return Some((0.5 * c32.length(), c32.normalize()));
    }
    Some(((0.5 * len) as f32, (cross / len).as_vec3().normalize()))
}

/// Triangles left out of a scene, by reason.
#[derive(Default)]
struct Skipped {
    zero: usize,
    too_small: usize,
    too_large: usize,
}

/// See [`Scene::build`].
pub(super) fn build(desc: SceneDesc, origin: &str) -> anyhow::Result<Scene> {
    let mut warnings = desc.warnings.clone();
    assemble(desc, origin, &mut warnings).map_err(|e| with_warnings(e, &warnings))
}

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn assemble(desc: SceneDesc, origin: &str, warnings: &mut Vec<String>) -> anyhow::Result<Scene> {
    let mut triangles = Vec::new();
    let mut objects = Vec::new();
    let mut skipped = Skipped::default();
    for (oid, obj) in desc.objects.iter().enumerate() {
        if let Some((i, p)) = obj
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| !p.is_finite())
        {
            anyhow::bail!("{origin}: object '{}' vertex {} has a non-finite coordinate {:?}; expected finite numbers", obj.name, i + 1, p.to_array());
        }
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let mut count = 0;
        for (f, face) in obj.faces.iter().enumerate() {
            let p = face.map(|i| obj.positions[i as usize]);
            let Some((a, n)) = area_normal(p) else {
                skipped.zero += 1;
                continue;
            };
            if a < f32::MIN_POSITIVE {
                skipped.too_small += 1;
                continue;
            }
            if !a.is_finite() {
                skipped.too_large += 1;
                continue;
            }
            for q in p {
                lo = lo.min(q);
                hi = hi.max(q);
            }
            count += 1;
            triangles.push(Triangle {
                v0: p[0].extend(0.0).into(),
                v1: p[1].extend(0.0).into(),
                v2: p[2].extend(0.0).into(),
                normal: n.extend(a).into(),
                material: obj.face_materials[f],
                object: oid as u32,
                spawn_delta: 0.0, // geometry::spawn_constants, below
                normal_codes: ppmlab_clustering::lit_side::normal_codes(n.to_array()),
            });
        }
        if count == 0 {
            lo = Vec3::ZERO;
            hi = Vec3::ZERO;
        }
        objects.push(ObjectInfo {
            name: obj.name.clone(),
            min: lo.into(),
            max: hi.into(),
            triangles: count,
        });
    }
    if skipped.zero > 0 {
        warnings.push(format!(
            "{origin}: skipped {} zero-area triangle(s)",
            skipped.zero
        ));
    }
    if skipped.too_small > 0 {
        warnings.push(format!("{origin}: skipped {} triangle(s) whose area is below f32's smallest normal number ({:e}); expected a scene scaled up", skipped.too_small, f32::MIN_POSITIVE));
    }
    if skipped.too_large > 0 {
        warnings.push(format!("{origin}: skipped {} triangle(s) whose area overflows f32 ({:e}); expected a scene scaled down", skipped.too_large, f32::MAX));
    }
    if triangles.is_empty() {
        anyhow::bail!("{origin}: the scene has no faces (no triangles of non-zero area); expected at least one 'f' line");
    }
    check_point_lights(&desc.point_lights, origin)?;
    check_emitted_power(&desc, &triangles, origin)?;
    crate::geometry::spawn_constants(&mut triangles);
    if objects.len() > crate::types::Hitpoint::MAX_CODED as usize {
        anyhow::bail!(
            "{origin}: {} objects ('o' / 'g' groups, empty ones included); a hitpoint codes its \
             object id below {}",
            objects.len(),
            crate::types::Hitpoint::MAX_CODED
        );
    }
    if triangles.len() > crate::types::bvh4_ref::MAX_FIRST as usize {
        anyhow::bail!(
            "{origin}: {} triangles; the BVH addresses at most {}",
            triangles.len(),
            crate::types::bvh4_ref::MAX_FIRST
        );
    }
    let bvh = super::bvh4::build(&mut triangles);
    let stack = super::bvh4::stack_bound(&bvh);
    if stack > crate::geometry::BVH_STACK {
        anyhow::bail!(
            "{origin}: the BVH needs a traversal stack of {stack} entries; the kernels hold {}",
            crate::geometry::BVH_STACK
        );
    }
    let (emitters, total_power) =
        emitter_distribution(&triangles, &desc.materials, &desc.point_lights);
    if emitters.is_empty() {
        anyhow::bail!("{origin}: the scene has no emitter; expected a material with Ke > 0 or a [[point_light]]");
    }
    if !(luminance(total_power) > 0.0) {
        anyhow::bail!(
            "{origin}: the emitters have zero total power; expected Ke or point-light power above 0"
        );
    }
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for o in objects.iter().filter(|o| o.triangles > 0) {
        lo = lo.min(Vec3::from(o.min));
        hi = hi.max(Vec3::from(o.max));
    }
    let camera = desc.camera.unwrap_or_else(|| Camera::framing(lo, hi));
    camera
        .validate()
        .map_err(|e| anyhow::anyhow!("{origin}: {e}"))?;
    check_extent(lo, hi, &camera, &desc.point_lights, origin)?;
    Ok(Scene {
        name: desc.name,
        triangles,
        bvh,
        materials: desc.materials,
        material_info: desc.material_info,
        objects,
        point_lights: desc.point_lights,
        emitters,
        total_power,
        camera,
        bounds: (lo, hi),
        defaults: desc.defaults,
        warnings: std::mem::take(warnings),
    })
}

/// The largest extent of a scene (the diagonal of the box around its faces, camera and point
/// lights) that the ray–triangle test carries in f32: its determinant and scaled t are sums of
/// products of three coordinates relative to the ray origin (up to about 42·L³ after the shear),
/// so above 2e12 they can overflow. Measured on `cornell` (diagonal 1.6e3 with its camera):
/// scaled by 8e9 it renders as at scale 1, by 1e10 its mean radiance drops 22%.
pub const MAX_EXTENT: f32 = 2e12;

/// The smallest extent: below 1e-12 the same products (≈ L³) fall towards f32's subnormals
/// and lose their precision. Measured on `cornell`: scaled by 1e-15 (extent 1.6e-12) it renders
/// as at scale 1 (1.5e-6 relative), by 1e-16 its mean radiance is 0.4% off, by 3e-17 39%.
pub const MIN_EXTENT: f32 = 1e-12;

/// Refuses a scene whose extent lies outside [[`MIN_EXTENT`], [`MAX_EXTENT`]].
fn check_extent(
    lo: Vec3,
    hi: Vec3,
    camera: &Camera,
    lights: &[PointLight],
    origin: &str,
) -> anyhow::Result<()> {
    let (mut lo, mut hi) = (lo.as_dvec3(), hi.as_dvec3());
    for p in std::iter::once(camera.eye).chain(
        lights
            .iter()
            .map(|l| [l.position[0], l.position[1], l.position[2]]),
    ) {
        let p = Vec3::from(p).as_dvec3();
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let extent = (hi - lo).length();
    if extent > MAX_EXTENT as f64 || extent < MIN_EXTENT as f64 {
        anyhow::bail!(
            "{origin}: the scene spans {extent:.3e} units (the diagonal of the box around its faces, camera and point lights); ray–triangle tests in f32 multiply three coordinates and hold only scenes spanning {MIN_EXTENT:e} to {MAX_EXTENT:e}; expected the scene's coordinates scaled by {:.0e} or so",
            if extent > MAX_EXTENT as f64 { 1e3 / extent } else { 1.0 / extent }
        );
    }
    Ok(())
}

// `!(x > 0.0)` is deliberate: it also rejects NaN.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn check_point_lights(lights: &[PointLight], origin: &str) -> anyhow::Result<()> {
    for (i, l) in lights.iter().enumerate() {
        let n = i + 1;
        if l.position.iter().chain(&l.power).any(|v| !v.is_finite())
            || l.power[..3].iter().any(|&p| p < 0.0)
        {
            anyhow::bail!("{origin}: point light {n} ([[point_light]] {n}) has non-finite or negative values; expected finite position and power ≥ 0");
        }
        if l.power[..3].iter().all(|&p| p == 0.0) {
            anyhow::bail!("{origin}: point light {n} has zero power; expected a power above 0");
        }
    }
    let total: f64 = lights
        .iter()
        .map(|l| l.power[..3].iter().map(|&p| p as f64).fold(0.0, f64::max))
        .sum();
    if total > f32::MAX as f64 {
        anyhow::bail!("{origin}: [[point_light]] power: the lights' total power {total:e} overflows f32 ({:e}); expected smaller powers", f32::MAX);
    }
    Ok(())
}

/// Refuses an emitter whose power π·A·Ke (summed over its triangles, or over all emitters)
/// overflows f32, naming the material's Ke (file and line).
fn check_emitted_power(desc: &SceneDesc, tris: &[Triangle], origin: &str) -> anyhow::Result<()> {
    let mut per_material = vec![0f64; desc.materials.len()];
    for t in tris {
        let m = &desc.materials[t.material as usize];
        if m.is_emitter() {
            let ke = m.emission[..3]
                .iter()
                .map(|&e| e as f64)
                .fold(0.0, f64::max);
            per_material[t.material as usize] += std::f64::consts::PI * t.normal[3] as f64 * ke;
        }
    }
    let lights: f64 = desc
        .point_lights
        .iter()
        .map(|l| l.power[..3].iter().map(|&p| p as f64).fold(0.0, f64::max))
        .sum();
    let total = per_material.iter().sum::<f64>() + lights;
    if total <= f32::MAX as f64 {
        return Ok(());
    }
    let (worst, p) =
        per_material.iter().enumerate().fold(
            (0, 0.0),
            |acc, (i, &p)| if p > acc.1 { (i, p) } else { acc },
        );
    let key = desc.material_info.get(worst).map_or_else(
        || format!("{origin}: material {worst} Ke"),
        |m| m.emission_key(),
    );
    let ke = desc.materials[worst].emission;
    anyhow::bail!(
        "{key} {:?} {:?} {:?}: the emitted power π·A·Ke ({p:e} W for this material, {total:e} W in all) overflows f32 ({:e}); expected a smaller Ke or a smaller scene",
        ke[0], ke[1], ke[2], f32::MAX
    )
}

/// Emitters sampled proportionally to their luminous power: π·A·Le for one-sided diffuse area
/// emitters, Φ for point lights.
fn emitter_distribution(
    tris: &[Triangle],
    mats: &[Material],
    lights: &[PointLight],
) -> (Vec<Emitter>, Vec3) {
    let mut out = Vec::new();
    let mut total = Vec3::ZERO;
    for (i, t) in tris.iter().enumerate() {
        let m = &mats[t.material as usize];
        if m.is_emitter() {
            let p = v3(m.emission) * (std::f32::consts::PI * t.normal[3]);
            total += p;
            out.push(Emitter {
                power_pdf: p.extend(0.0).into(),
                cdf: 0.0,
                triangle: i as u32,
                light: 0,
                _pad: 0,
            });
        }
    }
    for (i, l) in lights.iter().enumerate() {
        let p = v3(l.power);
        total += p;
        out.push(Emitter {
            power_pdf: p.extend(0.0).into(),
            cdf: 0.0,
            triangle: u32::MAX,
            light: i as u32,
            _pad: 0,
        });
    }
    out.retain(|e| luminance(v3(e.power_pdf)) > 0.0);
    let sum: f64 = out.iter().map(|e| luminance(v3(e.power_pdf)) as f64).sum();
    let mut acc = 0.0f64;
    for e in &mut out {
        let pdf = luminance(v3(e.power_pdf)) as f64 / sum;
        acc += pdf;
        e.power_pdf[3] = pdf as f32;
        e.cdf = acc as f32;
    }
    if let Some(last) = out.last_mut() {
        last.cdf = 1.0;
    }
    (out, total)
}
