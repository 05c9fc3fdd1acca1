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

mod finish;

use super::mtl::{self, MtlMaterial};
use super::polygon::{self, Triangulated};
use super::text::{self, Line};
use super::SceneDesc;
use anyhow::{bail, Context};
use glam::Vec3;
use std::collections::HashMap;
use std::path::Path;

pub use mtl::DEFAULT_GREY;

/// Where `mtllib` files are read from.
enum Libraries<'a> {
    /// Files next to the OBJ.
    Dir(&'a Path),
    /// The one library text given (built-in scenes, tests), whatever the name; None: none.
    Text(Option<&'a str>),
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
                if n == 0 {
                    bail!("{at}: face index {i} refers to a vertex, but no 'v' line comes before this face; expected the vertices first");
                }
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
