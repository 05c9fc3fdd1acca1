//! Built-in scenes, embedded in the binary so the default render needs no files.
//!
//! `cornell`: the published Cornell box (Cornell University Program of Computer Graphics,
//! "Cornell Box Data": 556 × 548.8 × 559.2 room, the short and tall blocks' vertices, the
//! 130 × 105 ceiling light) with the usual albedos and emission of Mitsuba's rendition.
//! `cornell-caustics`: the same room with a tessellated mirror sphere and glass sphere.
//! `furnace`: a closed box whose walls all emit Le = 1 with albedo 0.5 (analytic radiance 2).
//! All are written as OBJ/MTL text and loaded through the same loader as files.

use super::{camera::Camera, obj, RenderDefaults, SceneDesc};
use glam::Vec3;
use std::f32::consts::PI;
use std::fmt::Write;

/// Names of the built-in scenes.
pub const NAMES: &[&str] = &["cornell", "cornell-caustics", "furnace"];

const MTL: &str = "\
newmtl white\nKd 0.725 0.71 0.68\n\
newmtl red\nKd 0.63 0.065 0.05\n\
newmtl green\nKd 0.14 0.45 0.091\n\
newmtl light\nKd 0.78 0.78 0.78\nKe 17 12 4\n\
newmtl mirror\nillum 3\nKs 0.95 0.95 0.95\n\
newmtl glass\nillum 7\nNi 1.5\n";

/// Builds OBJ text one object at a time.
#[derive(Default)]
pub struct ObjWriter {
    text: String,
    vertices: usize,
}

impl ObjWriter {
    /// Starts a new object with a material.
    pub fn object(&mut self, name: &str, material: &str) -> &mut Self {
        let _ = writeln!(self.text, "o {name}\nusemtl {material}");
        self
    }
    fn vertex(&mut self, p: Vec3) -> usize {
        let _ = writeln!(self.text, "v {} {} {}", p.x, p.y, p.z);
        self.vertices += 1;
        self.vertices
    }
    /// A triangle; its normal follows the right-hand rule (matters for emitters).
    pub fn triangle(&mut self, a: Vec3, b: Vec3, c: Vec3) -> &mut Self {
        let (i, j, k) = (self.vertex(a), self.vertex(b), self.vertex(c));
        let _ = writeln!(self.text, "f {i} {j} {k}");
        self
    }
    /// A planar quad a-b-c-d as two triangles.
    pub fn quad(&mut self, a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> &mut Self {
        self.triangle(a, b, c).triangle(a, c, d)
    }
    /// A UV sphere with outward normals.
    pub fn sphere(
        &mut self,
        center: Vec3,
        radius: f32,
        segments: usize,
        rings: usize,
    ) -> &mut Self {
        let at = |i: usize, j: usize| {
            let theta = PI * j as f32 / rings as f32;
            let phi = 2.0 * PI * i as f32 / segments as f32;
            center
                + Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                ) * radius
        };
        for j in 0..rings {
            for i in 0..segments {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                if j > 0 {
                    self.triangle(a, b, c);
                }
                if j + 1 < rings {
                    self.triangle(a, c, d);
                }
            }
        }
        self
    }
    /// A block from its top quad (y = height, counter-clockwise seen from above) down to y = 0,
    /// without a bottom face.
    pub fn block(&mut self, top: [Vec3; 4]) -> &mut Self {
        let bottom = top.map(|p| Vec3::new(p.x, 0.0, p.z));
        self.quad(top[0], top[1], top[2], top[3]);
        for i in 0..4 {
            let j = (i + 1) % 4;
            self.quad(bottom[i], bottom[j], top[j], top[i]);
        }
        self
    }
    /// The OBJ text written so far.
    pub fn finish(self) -> String {
        format!("mtllib builtin.mtl\n{}", self.text)
    }
}

fn v(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z)
}

fn room(w: &mut ObjWriter) {
    let (x, y, z) = (556.0, 548.8, 559.2);
    w.object("floor", "white")
        .quad(v(0., 0., 0.), v(0., 0., z), v(x, 0., z), v(x, 0., 0.));
    w.object("ceiling", "white")
        .quad(v(0., y, 0.), v(x, y, 0.), v(x, y, z), v(0., y, z));
    w.object("back", "white")
        .quad(v(0., 0., z), v(0., y, z), v(x, y, z), v(x, 0., z));
    w.object("left_red", "red")
        .quad(v(x, 0., 0.), v(x, 0., z), v(x, y, z), v(x, y, 0.));
    w.object("right_green", "green")
        .quad(v(0., 0., 0.), v(0., y, 0.), v(0., y, z), v(0., 0., z));
    let ly = y - 0.5;
    w.object("light", "light").quad(
        v(213., ly, 227.),
        v(343., ly, 227.),
        v(343., ly, 332.),
        v(213., ly, 332.),
    );
}

fn cornell_camera() -> Camera {
    Camera {
        eye: [278.0, 273.0, -800.0],
        look_at: [278.0, 273.0, 0.0],
        up: [0.0, 1.0, 0.0],
        fov: 39.3,
    }
}

/// OBJ text of the Cornell box.
pub fn cornell_obj() -> String {
    let mut w = ObjWriter::default();
    room(&mut w);
    w.object("short_block", "white").block([
        v(130., 165., 65.),
        v(82., 165., 225.),
        v(240., 165., 272.),
        v(290., 165., 114.),
    ]);
    w.object("tall_block", "white").block([
        v(423., 330., 247.),
        v(265., 330., 296.),
        v(314., 330., 456.),
        v(472., 330., 406.),
    ]);
    w.finish()
}

/// OBJ text of the Cornell box with a mirror and a glass sphere.
pub fn cornell_caustics_obj() -> String {
    let mut w = ObjWriter::default();
    room(&mut w);
    w.object("mirror_sphere", "mirror")
        .sphere(v(170., 100., 350.), 100.0, 48, 24);
    w.object("glass_sphere", "glass")
        .sphere(v(390., 100., 180.), 100.0, 48, 24);
    w.finish()
}

/// OBJ and MTL text of a closed unit box whose six walls emit `le` with albedo `albedo`
/// (inward-facing normals).
pub fn furnace_obj(le: f32, albedo: f32) -> (String, String) {
    let mut w = ObjWriter::default();
    let c = |x: f32, y: f32, z: f32| v(x, y, z);
    // One object per wall, each wound so its normal points into the box.
    w.object("floor", "wall")
        .quad(c(0., 0., 0.), c(0., 0., 1.), c(1., 0., 1.), c(1., 0., 0.));
    w.object("ceiling", "wall")
        .quad(c(0., 1., 0.), c(1., 1., 0.), c(1., 1., 1.), c(0., 1., 1.));
    w.object("wall_x0", "wall")
        .quad(c(0., 0., 0.), c(0., 1., 0.), c(0., 1., 1.), c(0., 0., 1.));
    w.object("wall_x1", "wall")
        .quad(c(1., 0., 0.), c(1., 0., 1.), c(1., 1., 1.), c(1., 1., 0.));
    w.object("wall_z0", "wall")
        .quad(c(0., 0., 0.), c(1., 0., 0.), c(1., 1., 0.), c(0., 1., 0.));
    w.object("wall_z1", "wall")
        .quad(c(0., 0., 1.), c(0., 1., 1.), c(1., 1., 1.), c(1., 0., 1.));
    let mtl = format!("newmtl wall\nKd {albedo} {albedo} {albedo}\nKe {le} {le} {le}\n");
    (w.finish(), mtl)
}

/// Loads a built-in scene by name; an unknown name lists the valid ones.
pub fn load(name: &str) -> anyhow::Result<SceneDesc> {
    let origin = format!("built-in scene '{name}'");
    let (mut desc, camera) = match name {
        "cornell" => (obj::load_text(&cornell_obj(), Some(MTL), &origin)?, cornell_camera()),
        "cornell-caustics" => (obj::load_text(&cornell_caustics_obj(), Some(MTL), &origin)?, cornell_camera()),
        "furnace" => {
            let (o, m) = furnace_obj(1.0, 0.5);
            let cam = Camera { eye: [0.5, 0.5, 0.5], look_at: [0.5, 0.5, 1.0], up: [0.0, 1.0, 0.0], fov: 90.0 };
            (obj::load_text(&o, Some(&m), &origin)?, cam)
        }
        _ => anyhow::bail!("unknown built-in scene '{name}'; expected one of: {}, or a path to a .obj or .toml file", NAMES.join(", ")),
    };
    desc.name = name.to_string();
    desc.camera = Some(camera);
    desc.defaults = RenderDefaults {
        width: Some(320),
        height: Some(280),
        photons: Some(100_000),
        iterations: Some(64),
        alpha: Some(0.7),
        radius: None,
    };
    Ok(desc)
}
