//! The end of an OBJ read: material names resolved against every library read (last definition
//! wins), the warnings about undefined, late, repeated and unsupported materials and about
//! skipped or flagged faces, and the [`SceneDesc`] with each object's vertices renumbered.

use super::{mtl, polygon, Parser, DEFAULT_GREY};
use crate::scene::{MaterialInfo, MeshObject, SceneDesc};
use std::collections::{BTreeSet, HashMap};

/// The first few `(name, line)` items of a list, for a warning.
fn listed(items: &[(String, usize)]) -> String {
    const SHOWN: usize = 8;
    let mut s: Vec<String> = items
        .iter()
        .take(SHOWN)
        .map(|(n, l)| format!("'{n}' (line {l})"))
        .collect();
    if items.len() > SHOWN {
        s.push(format!("and {} more", items.len() - SHOWN));
    }
    s.join(", ")
}

impl Parser<'_> {
    /// Resolves material names and assembles the description.
    pub(super) fn finish(mut self) -> SceneDesc {
        let origin = self.origin;
        // Last definition of a name wins; a repeated name is named.
        let mut index: HashMap<&str, usize> = HashMap::new();
        let mut repeated = Vec::new();
        for (i, m) in self.materials.iter().enumerate() {
            if let Some(prev) = index.insert(&m.name, i) {
                let p = &self.materials[prev];
                repeated.push(format!(
                    "'{}' ({} and {})",
                    m.name,
                    p.at(p.line),
                    m.at(m.line)
                ));
            }
        }
        if !repeated.is_empty() {
            self.warnings.push(format!(
                "{origin}: material(s) defined more than once, the last definition used: {}",
                repeated.join(", ")
            ));
        }
        let grey_id = self.materials.len() as u32;
        let mut undefined = Vec::new();
        let mut late: Vec<Vec<(String, usize)>> = vec![Vec::new(); self.libs.len()];
        let resolved: Vec<u32> = self
            .slots
            .iter()
            .map(|s| match index.get(s.name.as_str()) {
                Some(&i) => {
                    let lib = self.libs.iter().position(|l| l.range.contains(&i));
                    if let (Some(k), Some(face)) = (lib, s.first_face) {
                        if face < self.libs[k].line {
                            late[k].push((s.name.clone(), face));
                        }
                    }
                    i as u32
                }
                None => {
                    if s.first_face.is_some() {
                        undefined.push((s.name.clone(), s.line));
                    }
                    grey_id
                }
            })
            .collect();
        for (lib, names) in self.libs.iter().zip(&late) {
            if !names.is_empty() {
                self.warnings.push(format!(
                    "{origin}:{}: mtllib '{}' comes after faces that use its materials: {}; ppmlab applies them by name (readers that go in file order show those faces grey)",
                    lib.line,
                    lib.name,
                    listed(names)
                ));
            }
        }
        if !undefined.is_empty() {
            self.warnings.push(format!(
                "{origin}: usemtl names a material no library defines: {}; those faces get the grey default (albedo {DEFAULT_GREY})",
                listed(&undefined)
            ));
        }
        self.tally_warnings();
        let mut unsupported = BTreeSet::new();
        let mut desc = SceneDesc::default();
        for m in &self.materials {
            desc.materials
                .push(mtl::to_material(m, &mut unsupported, &mut self.warnings));
            desc.material_info.push(MaterialInfo {
                name: m.name.clone(),
                origin: m.at(m.line),
                emission_at: m.ke.map(|k| m.at(k.line)),
            });
        }
        desc.materials.push(mtl::grey());
        desc.material_info.push(MaterialInfo {
            name: "(grey default)".into(),
            origin: origin.to_string(),
            emission_at: None,
        });
        if !unsupported.is_empty() {
            let keys: Vec<String> = unsupported.into_iter().collect();
            self.warnings.push(format!(
                "{origin}: unsupported MTL keys ignored: {}",
                keys.join(", ")
            ));
        }
        for (name, faces) in self.objects {
            // Only the vertices an object uses, renumbered.
            let mut local: HashMap<u32, u32> = HashMap::new();
            let mut obj = MeshObject {
                name,
                ..Default::default()
            };
            for (tri, slot) in faces {
                let t = tri.map(|g| {
                    *local.entry(g).or_insert_with(|| {
                        obj.positions.push(self.positions[g as usize]);
                        obj.positions.len() as u32 - 1
                    })
                });
                obj.faces.push(t);
                obj.face_materials
                    .push(slot.map_or(grey_id, |s| resolved[s]));
            }
            desc.objects.push(obj);
        }
        desc.warnings = self.warnings;
        desc
    }

    fn tally_warnings(&mut self) {
        let origin = self.origin;
        let notes = [
            (&self.skipped, "line or point element(s) ('l', 'p') skipped: ppmlab renders faces only".to_string()),
            (&self.free_form, "free-form geometry statement(s) (curv, surf, cstype) skipped: ppmlab renders polygon faces only".to_string()),
            (&self.self_intersecting, "face(s) whose outline crosses itself, triangulated as a fan (the triangles overlap)".to_string()),
            (&self.too_long, format!("face(s) of more than {} vertices, triangulated as a fan without checking", polygon::MAX_EAR_CLIPPED)),
            (&self.non_planar, format!("non-planar face(s) (off their best-fit plane by more than {} of their size), triangulated in that plane", polygon::NON_PLANAR)),
            (&self.empty_usemtl, format!("'usemtl' without a name: the faces after it get the grey default (albedo {DEFAULT_GREY})")),
        ];
        let w: Vec<String> = notes
            .into_iter()
            .filter(|(t, _)| t.count > 0)
            .map(|(t, what)| format!("{origin}:{}: {} {what}", t.first, t.count))
            .collect();
        self.warnings.extend(w);
    }
}
