//! A compact binned-SAH binary BVH over triangles (Wald 2007, "On fast Construction of SAH-based
//! Bounding Volume Hierarchies"), flattened to an array; `scene::bvh4` collapses it into the
//! 4-wide tree both backends traverse.

use crate::geometry::v3;
use crate::types::{bvh4_ref::MAX_LEAF_COUNT, Triangle};
use glam::Vec3;

/// A binary node: an inner node holds its left child at `left_first` (the right child follows
/// it); a leaf holds `count > 0` triangles from `left_first` in the BVH's triangle order.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BvhNode {
    /// Box minimum.
    pub min: Vec3,
    /// Box maximum.
    pub max: Vec3,
    /// Left child index (inner) or first triangle (leaf).
    pub left_first: u32,
    /// Triangle count; 0 marks an inner node.
    pub count: u32,
}

impl BvhNode {
    /// Surface area of the node's box.
    pub fn area(&self) -> f32 {
        Aabb {
            min: self.min,
            max: self.max,
        }
        .area()
    }
}

const BINS: usize = 12;
/// Leaves of at most 2 triangles: the photon kernel on `cornell` took 123.8 / 125.8 ms for 393 216
/// paths against 146.9 / 147.7 with 4 (1 ties 2 there and loses on `cornell-caustics`, 8 is
/// slower), measured against 6ea7e52.
const LEAF_SIZE: usize = 2;

#[derive(Clone, Copy)]
struct Aabb {
    min: Vec3,
    max: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };
    fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    fn union(&mut self, b: &Aabb) {
        self.min = self.min.min(b.min);
        self.max = self.max.max(b.max);
    }
    fn area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }
}

fn tri_box(t: &Triangle) -> Aabb {
    let mut b = Aabb::EMPTY;
    b.grow(v3(t.v0));
    b.grow(v3(t.v1));
    b.grow(v3(t.v2));
    b
}

/// Builds the BVH, reordering `tris` into leaf order; returns the flattened nodes.
pub fn build(tris: &mut Vec<Triangle>) -> Vec<BvhNode> {
    if tris.is_empty() {
        return Vec::new();
    }
    let boxes: Vec<Aabb> = tris.iter().map(tri_box).collect();
    let centroids: Vec<Vec3> = boxes.iter().map(|b| (b.min + b.max) * 0.5).collect();
    let mut order: Vec<usize> = (0..tris.len()).collect();
    let mut nodes = vec![BvhNode::default()];
    let mut work = vec![(0usize, 0usize, tris.len())];
    while let Some((node, start, end)) = work.pop() {
        let mut bounds = Aabb::EMPTY;
        let mut cbounds = Aabb::EMPTY;
        for &i in &order[start..end] {
            bounds.union(&boxes[i]);
            cbounds.grow(centroids[i]);
        }
        let split = if end - start > LEAF_SIZE {
            sah_split(&order[start..end], &boxes, &centroids, &cbounds, &bounds)
        } else {
            None
        };
        // Coincident centroids cannot be binned apart: more than a leaf holds are halved.
        let split = match split {
            None if end - start > MAX_LEAF_COUNT as usize => Some((0, f32::NEG_INFINITY)),
            s => s,
        };
        let n = &mut nodes[node];
        (n.min, n.max) = (bounds.min, bounds.max);
        match split {
            None => {
                n.left_first = start as u32;
                n.count = (end - start) as u32;
            }
            Some((axis, pos)) => {
                let slice = &mut order[start..end];
                let mut mid = itertools_partition(slice, |&i| centroids[i][axis] < pos);
                if mid == 0 || mid == slice.len() {
                    mid = slice.len() / 2;
                }
                let left = nodes.len();
                nodes[node].left_first = left as u32;
                nodes[node].count = 0;
                nodes.push(BvhNode::default());
                nodes.push(BvhNode::default());
                work.push((left, start, start + mid));
                work.push((left + 1, start + mid, end));
            }
        }
    }
    let reordered: Vec<Triangle> = order.iter().map(|&i| tris[i]).collect();
    *tris = reordered;
    nodes
}

fn itertools_partition(s: &mut [usize], pred: impl Fn(&usize) -> bool) -> usize {
    let mut i = 0;
    for j in 0..s.len() {
        if pred(&s[j]) {
            s.swap(i, j);
            i += 1;
        }
    }
    i
}

/// Best binned SAH split (axis, position), or None when a leaf is cheaper.
#[allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
fn sah_split(
    idx: &[usize],
    boxes: &[Aabb],
    cent: &[Vec3],
    cb: &Aabb,
    bounds: &Aabb,
) -> Option<(usize, f32)> {
    let mut best: Option<(f32, usize, f32)> = None;
    for axis in 0..3 {
        let (lo, hi) = (cb.min[axis], cb.max[axis]);
        // Relative: centroids a few ulps apart cannot be binned apart, at any scale.
        if !(hi - lo > 4.0 * f32::EPSILON * lo.abs().max(hi.abs())) {
            continue;
        }
        let mut bin_box = [Aabb::EMPTY; BINS];
        let mut bin_n = [0usize; BINS];
        let scale = BINS as f32 / (hi - lo);
        for &i in idx {
            let b = (((cent[i][axis] - lo) * scale) as usize).min(BINS - 1);
            bin_n[b] += 1;
            bin_box[b].union(&boxes[i]);
        }
        for s in 1..BINS {
            let (mut l, mut r) = (Aabb::EMPTY, Aabb::EMPTY);
            let (mut nl, mut nr) = (0, 0);
            for b in 0..s {
                l.union(&bin_box[b]);
                nl += bin_n[b];
            }
            for b in s..BINS {
                r.union(&bin_box[b]);
                nr += bin_n[b];
            }
            if nl == 0 || nr == 0 {
                continue;
            }
            let cost = l.area() * nl as f32 + r.area() * nr as f32;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, lo + s as f32 / scale));
            }
        }
    }
    let leaf_cost = bounds.area() * idx.len() as f32;
    best.filter(|(c, _, _)| *c < leaf_cost || idx.len() > MAX_LEAF_COUNT as usize)
        .map(|(_, a, p)| (a, p))
}
