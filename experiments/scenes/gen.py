#!/usr/bin/env python3
"""Writes the adversarial scenes of experiments/stability.toml (OBJ + MTL + scene TOML).
Run from this folder: python3 gen.py. The outputs are committed; this script documents them."""
import math

MTL = """newmtl white
Kd 0.725 0.71 0.68
newmtl red
Kd 0.63 0.065 0.05
newmtl green
Kd 0.14 0.45 0.091
newmtl glass
illum 7
Ni 1.5
"""

class Obj:
    def __init__(self):
        self.lines = ["mtllib scenes.mtl"]
        self.n = 0
    def obj(self, name, mat):
        self.lines += [f"o {name}", f"usemtl {mat}"]
        return self
    def v(self, p):
        self.lines.append("v %g %g %g" % tuple(p)); self.n += 1; return self.n
    def tri(self, a, b, c):
        i, j, k = self.v(a), self.v(b), self.v(c); self.lines.append(f"f {i} {j} {k}"); return self
    def quad(self, a, b, c, d):
        return self.tri(a, b, c).tri(a, c, d)
    def box(self, lo, hi):
        (x0, y0, z0), (x1, y1, z1) = lo, hi
        P = lambda x, y, z: (x, y, z)
        self.quad(P(x0,y1,z0), P(x0,y1,z1), P(x1,y1,z1), P(x1,y1,z0))  # top
        self.quad(P(x0,y0,z0), P(x1,y0,z0), P(x1,y0,z1), P(x0,y0,z1))  # bottom
        self.quad(P(x0,y0,z0), P(x0,y1,z0), P(x1,y1,z0), P(x1,y0,z0))  # front
        self.quad(P(x0,y0,z1), P(x1,y0,z1), P(x1,y1,z1), P(x0,y1,z1))  # back
        self.quad(P(x0,y0,z0), P(x0,y0,z1), P(x0,y1,z1), P(x0,y1,z0))  # left
        self.quad(P(x1,y0,z0), P(x1,y1,z0), P(x1,y1,z1), P(x1,y0,z1))  # right
        return self
    def sphere(self, c, r, seg=48, rings=24):
        at = lambda i, j: (c[0] + r*math.sin(math.pi*j/rings)*math.cos(2*math.pi*i/seg),
                           c[1] + r*math.cos(math.pi*j/rings),
                           c[2] + r*math.sin(math.pi*j/rings)*math.sin(2*math.pi*i/seg))
        for j in range(rings):
            for i in range(seg):
                a, b, cc, d = at(i, j), at(i+1, j), at(i+1, j+1), at(i, j+1)
                if j > 0: self.tri(a, b, cc)
                if j + 1 < rings: self.tri(a, cc, d)
        return self
    def write(self, path):
        open(path, "w").write("\n".join(self.lines) + "\n")

def room(o):
    x, y, z = 556.0, 548.8, 559.2
    o.obj("floor", "white").quad((0,0,0), (0,0,z), (x,0,z), (x,0,0))
    o.obj("ceiling", "white").quad((0,y,0), (x,y,0), (x,y,z), (0,y,z))
    o.obj("back", "white").quad((0,0,z), (0,y,z), (x,y,z), (x,0,z))
    o.obj("left_red", "red").quad((x,0,0), (x,0,z), (x,y,z), (x,y,0))
    o.obj("right_green", "green").quad((0,0,0), (0,y,0), (0,y,z), (0,0,z))

def scene(name, obj, eye, look_at, lights, fov=39.3, up=(0,1,0)):
    t = [f'name = "{name}"', f'obj = "{obj}"', "[camera]",
         f"eye = {list(eye)}", f"look_at = {list(look_at)}", f"up = {list(up)}", f"fov = {fov}"]
    for p, w in lights:
        t += ["[[point_light]]", f"position = {list(p)}", f"power = {list(w)}"]
    t += ["[render]", "width = 320", "height = 280"]
    open(f"{name}.toml", "w").write("\n".join(t) + "\n")

open("scenes.mtl", "w").write(MTL)

# 1. One huge object beside a tiny one: a 20 km floor and a 2-unit cube.
o = Obj()
o.obj("huge_floor", "white").quad((-10000,0,-10000), (-10000,0,10000), (10000,0,10000), (10000,0,-10000))
o.obj("tiny_cube", "red").box((-1,0,-1), (1,2,1))
o.write("huge_tiny.obj")
scene("huge_tiny", "huge_tiny.obj", (0, 6, -12), (0, 1, 0), [((0, 50, -20), (4e5, 4e5, 4e5))])

# 2. Many objects, each seen by fewer hitpoints than W: a 24×16 array of small cubes.
o = Obj()
o.obj("backdrop", "white").quad((-30,-20,10), (-30,20,10), (30,20,10), (30,-20,10))
for i in range(24):
    for j in range(16):
        x, y = -23 + 2*i, -15 + 2*j
        o.obj(f"cube_{i}_{j}", "green" if (i + j) % 2 else "red").box((x-0.3, y-0.3, -0.3), (x+0.3, y+0.3, 0.3))
o.write("many_small.obj")
scene("many_small", "many_small.obj", (0, 0, -60), (0, 0, 0), [((0, 0, -40), (2e5, 2e5, 2e5))])

# 3. A caustic that crowds photons into a few cells: a point light right above a big glass
#    sphere on a small floor.
o = Obj()
o.obj("floor", "white").quad((-200,0,-200), (-200,0,200), (200,0,200), (200,0,-200))
o.obj("glass_sphere", "glass").sphere((0, 100, 0), 90)
o.write("caustic.obj")
scene("caustic", "caustic.obj", (0, 260, -420), (0, 40, 0), [((0, 330, 0), (3e6, 3e6, 3e6))])

# 4. A grazing camera: the Cornell room seen from just above the floor, looking along it.
o = Obj()
room(o)
o.obj("short_block", "white").box((130, 0, 65), (290, 165, 225))
o.write("grazing.obj")
scene("grazing", "grazing.obj", (278, 3, -300), (278, 0, 560), [((278, 500, 280), (3e6, 3e6, 3e6))], fov=50)
