//! OBJ loading, written for files as exporters and people write them: a UTF-8 byte-order mark,
//! tabs or runs of spaces between words, CRLF or CR line endings, `#` comments after a
//! statement, `\` continuations, vertex colours (ignored), `v x y z w`, negative indices,
//! `mtllib` anywhere in the file (materials are looked up by name once every library is read)
//! and n-gons, concave ones included ([`super::polygon`]). Every error and warning names the
//! file and line.
//!
//! This parser replaced tobj, which read the files above wrongly or not at all: a BOM hid the
//! `mtllib` (or the first `v`), `usemtl<TAB>name` was a "material parse error" without a line,
//! a material named before its `mtllib` came out grey, a concave polygon was fanned outside its
//! outline and a vertex colour on one vertex failed the file. The statements ppmlab needs are
//! few; reading them here gives every message its line.
//!
//! Objects: one object id per `o`/`g` name, in order of first faces; consecutive runs of the
//! same name are one object. Faces before any `o`/`g` belong to "unnamed". Lines (`l`), points
//! (`p`) and free-form geometry are skipped with a warning; texture coordinates and normals are
//! not used.

use super::mtl::{self, MtlMaterial};
use super::polygon::{self, Triangulated};
use super::text::{self, Line};
use super::{MaterialInfo, MeshObject, SceneDesc};
use anyhow::{bail, Context};
use glam::Vec3;
use std::collections::{BTreeSet, HashMap};
use std::path::Path;

pub use mtl::DEFAULT_GREY;

/// Where `mtllib` files are read from.
enum Libraries<'a> {
    /// Files next to the OBJ.
    Dir(&'a Path),
    /// The one library text given (built-in scenes, tests), whatever the name; None: none.
    Text(Option<&'a str>),
}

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

/// A count of skipped or flagged statements with their first line.
#[derive(Default)]
struct Tally {
    count: usize,
    first: usize,
}

impl Tally {
    fn add(&mut self, line: usize) {
        if self.count == 0 {
            self.first = line;
        }
        self.count += 1;
    }
}

/// A `usemtl` name and the first face line that used it.
struct Slot {
    name: String,
    line: usize,
    first_face: Option<usize>,
}

/// One `mtllib` library as read.
struct Library {
    name: String,
    line: usize,
    /// Index range of its materials in the material list.
    range: std::ops::Range<usize>,
}

/// An object's name and its triangles (vertex indices, `usemtl` slot).
type ObjectFaces = (String, Vec<([u32; 3], Option<usize>)>);

struct Parser<'a> {
    origin: &'a str,
    libraries: Libraries<'a>,
    warnings: Vec<String>,
    positions: Vec<Vec3>,
    objects: Vec<ObjectFaces>,
    name: String,
    slot: Option<usize>,
    slots: Vec<Slot>,
    slot_of: HashMap<String, usize>,
    materials: Vec<MtlMaterial>,
    libs: Vec<Library>,
    faces: usize,
    skipped: Tally,
    free_form: Tally,
    self_intersecting: Tally,
    too_long: Tally,
    non_planar: Tally,
    empty_usemtl: Tally,
}

impl<'a> Parser<'a> {
    fn new(origin: &'a str, libraries: Libraries<'a>) -> Self {
        Parser {
            origin,
            libraries,
            warnings: Vec::new(),
            positions: Vec::new(),
            objects: Vec::new(),
            name: "unnamed".into(),
            slot: None,
            slots: Vec::new(),
            slot_of: HashMap::new(),
            materials: Vec::new(),
            libs: Vec::new(),
            faces: 0,
            skipped: Tally::default(),
            free_form: Tally::default(),
            self_intersecting: Tally::default(),
            too_long: Tally::default(),
            non_planar: Tally::default(),
            empty_usemtl: Tally::default(),
        }
    }

    fn at(&self, no: usize) -> String {
        format!("{}:{no}", self.origin)
    }

    fn statement(&mut self, line: &Line) -> anyhow::Result<()> {
        let Some((key, rest)) = line.split() else {
            return Ok(());
        };
        let no = line.no;
        match key {
            "v" => self.vertex(rest, no)?,
            "f" | "fo" => self.face(rest, no)?,
            "o" | "g" => {
                self.name = if rest.is_empty() {
                    "unnamed".into()
                } else {
                    rest.to_string()
                };
            }
            "usemtl" => self.usemtl(rest, no),
            "mtllib" => self.mtllib(rest, no)?,
            "l" | "p" => self.skipped.add(no),
            "curv" | "curv2" | "surf" | "cstype" => self.free_form.add(no),
            _ => {}
        }
        Ok(())
    }

    fn vertex(&mut self, rest: &str, no: usize) -> anyhow::Result<()> {
        let at = self.at(no);
        let words: Vec<&str> = rest.split_whitespace().collect();
        if words.len() < 3 {
            bail!(
                "{at}: vertex has {} coordinate(s); expected 'v x y z'",
                words.len()
            );
        }
        let mut values = Vec::with_capacity(words.len());
        for c in &words {
            let v: f32 = c.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{at}: vertex coordinate '{c}' is not a number; expected 'v x y z' with numbers"
                )
            })?;
            if !v.is_finite() {
                bail!("{at}: vertex coordinate '{c}' is NaN or infinite; expected a finite number");
            }
            values.push(v);
        }
        let mut p = Vec3::new(values[0], values[1], values[2]);
        // One more value is the homogeneous w; three or more are a vertex colour (ignored).
        if values.len() == 4 {
            let w = values[3];
            if w == 0.0 {
                bail!("{at}: vertex weight w is 0; expected 'v x y z' or 'v x y z w' with w ≠ 0");
            }
            p /= w;
            if !p.is_finite() {
                bail!("{at}: vertex x/w, y/w, z/w overflow; expected coordinates that fit f32");
            }
        }
        self.positions.push(p);
        Ok(())
    }

    fn face(&mut self, rest: &str, no: usize) -> anyhow::Result<()> {
        let at = self.at(no);
        let refs: Vec<&str> = rest.split_whitespace().collect();
        if refs.len() < 3 {
            bail!(
                "{at}: face has {} vertex reference(s); expected at least 3",
                refs.len()
            );
        }
        let n = self.positions.len() as i64;
        let mut idx = Vec::with_capacity(refs.len());
        for r in refs {
            let first = r.split('/').next().unwrap_or("");
            let i: i64 = first.parse().map_err(|_| anyhow::anyhow!("{at}: face index '{r}' is not an integer; expected 'f i j k' with vertex indices"))?;
            let resolved = if i < 0 { n + 1 + i } else { i };
            if i == 0 || resolved < 1 || resolved > n {
                bail!("{at}: face index {i} is out of range; expected 1..={n} (or -1..=-{n}), the vertices defined so far");
            }
            idx.push((resolved - 1) as u32);
        }
        let tri = if idx.len() == 3 {
            Triangulated {
                triangles: vec![[0, 1, 2]],
                ..Default::default()
            }
        } else {
            let pts: Vec<Vec3> = idx.iter().map(|&i| self.positions[i as usize]).collect();
            polygon::triangulate(&pts)
        };
        for (flag, tally) in [
            (tri.self_intersecting, &mut self.self_intersecting),
            (tri.too_long, &mut self.too_long),
            (tri.non_planar, &mut self.non_planar),
        ] {
            if flag {
                tally.add(no);
            }
        }
        if self.objects.last().is_none_or(|o| o.0 != self.name) {
            self.objects.push((self.name.clone(), Vec::new()));
        }
        if let Some(s) = self.slot {
            self.slots[s].first_face.get_or_insert(no);
        }
        let obj = &mut self.objects.last_mut().expect("just pushed").1;
        for t in tri.triangles {
            obj.push((t.map(|k| idx[k]), self.slot));
        }
        self.faces += 1;
        Ok(())
    }

    fn usemtl(&mut self, rest: &str, no: usize) {
        if rest.is_empty() {
            self.empty_usemtl.add(no);
            self.slot = None;
            return;
        }
        let next = self.slots.len();
        let s = *self.slot_of.entry(rest.to_string()).or_insert(next);
        if s == next {
            self.slots.push(Slot {
                name: rest.to_string(),
                line: no,
                first_face: None,
            });
        }
        self.slot = Some(s);
    }

    fn mtllib(&mut self, rest: &str, no: usize) -> anyhow::Result<()> {
        if rest.is_empty() {
            self.warnings.push(format!(
                "{}: 'mtllib' names no file; expected 'mtllib file.mtl'",
                self.at(no)
            ));
            return Ok(());
        }
        let names: Vec<String> = match &self.libraries {
            // A name with spaces is one file if it exists, else a list of files.
            Libraries::Dir(base) if !base.join(rest).is_file() => {
                rest.split_whitespace().map(str::to_string).collect()
            }
            _ => vec![rest.to_string()],
        };
        for name in names {
            let (text, file) = match &self.libraries {
                Libraries::Dir(base) => {
                    let path = base.join(&name);
                    let file = path.display().to_string();
                    match std::fs::read(&path) {
                        Ok(bytes) => (text::decode(&bytes, &file, &mut self.warnings)?, file),
                        Err(e) => {
                            self.not_loaded(&name, no, &format!("cannot read {file}: {e}"));
                            continue;
                        }
                    }
                }
                Libraries::Text(Some(t)) => (t.to_string(), format!("{} (MTL)", self.origin)),
                Libraries::Text(None) => {
                    self.not_loaded(&name, no, "no library given");
                    continue;
                }
            };
            let start = self.materials.len();
            let parsed = mtl::parse(&text, &file, &mut self.warnings)
                .with_context(|| format!("{}: malformed material library", self.at(no)))?;
            self.materials.extend(parsed);
            self.libs.push(Library {
                name,
                line: no,
                range: start..self.materials.len(),
            });
        }
        Ok(())
    }

    fn not_loaded(&mut self, name: &str, no: usize, why: &str) {
        self.warnings.push(format!(
            "{}: material library '{name}' not loaded ({why}); faces using its materials get the grey default (albedo {DEFAULT_GREY})",
            self.at(no)
        ));
    }

    /// Resolves material names and assembles the description.
    fn finish(mut self) -> SceneDesc {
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

fn parse(
    text: &str,
    origin: &str,
    libraries: Libraries,
    warnings: Vec<String>,
) -> anyhow::Result<SceneDesc> {
    let mut p = Parser::new(origin, libraries);
    p.warnings = warnings;
    for line in text::lines(text) {
        if let Err(e) = p.statement(&line) {
            return Err(super::with_warnings(e, &p.warnings));
        }
    }
    Ok(p.finish())
}

/// Loads an OBJ file (and its MTL libraries, relative to it) from disk.
pub fn load_file(path: &Path) -> anyhow::Result<SceneDesc> {
    let origin = path.display().to_string();
    let bytes =
        std::fs::read(path).with_context(|| format!("{origin}: cannot read the OBJ file"))?;
    let mut warnings = Vec::new();
    let text = text::decode(&bytes, &origin, &mut warnings)?;
    let base = path.parent().unwrap_or(Path::new(""));
    let mut desc = parse(&text, &origin, Libraries::Dir(base), warnings)?;
    desc.name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(desc)
}

/// Loads OBJ text with its MTL text, used for every `mtllib` line (built-in scenes, tests).
pub fn load_text(obj: &str, mtl: Option<&str>, origin: &str) -> anyhow::Result<SceneDesc> {
    let obj = obj.strip_prefix('\u{feff}').unwrap_or(obj);
    parse(obj, origin, Libraries::Text(mtl), Vec::new())
}
