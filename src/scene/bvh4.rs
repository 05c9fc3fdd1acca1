//! The 4-wide BVH both backends traverse: the binary SAH tree of `scene::bvh` collapsed so that
//! each node holds up to four children (Wald, Benthin, Boulos 2008, "Getting rid of packets";
//! Dammertz et al. 2008, "Shallow bounding volume hierarchies"): an inner node's two children
//! are opened, largest surface area first, until it has four or only leaves are left. One node
//! tests its four boxes in one vector slab test, and the traversal visits about half the nodes
//! of the binary tree, whose inner nodes were latency-bound (one box pair per pointer chase).

use super::bvh::{self, BvhNode};
use crate::types::{bvh4_ref, Bvh4Node, Triangle};

/// Builds the binary BVH (reordering `tris` into leaf order) and collapses it.
pub fn build(tris: &mut Vec<Triangle>) -> Vec<Bvh4Node> {
    collapse(&bvh::build(tris))
}

/// The binary children a wide node over binary inner node `b` takes, in tree order: the inner
/// child of largest area is replaced by its two children (in place) while fewer than four.
fn lanes(bin: &[BvhNode], b: usize) -> Vec<usize> {
    let left = bin[b].left_first as usize;
    let mut lanes = vec![left, left + 1];
    while lanes.len() < 4 {
        let open = (0..lanes.len())
            .filter(|&k| bin[lanes[k]].count == 0)
            .max_by(|&i, &j| {
                bin[lanes[i]]
                    .area()
                    .total_cmp(&bin[lanes[j]].area())
                    .then(j.cmp(&i))
            });
        let Some(k) = open else { break };
        let l = bin[lanes[k]].left_first as usize;
        lanes.splice(k..=k, [l, l + 1]);
    }
    lanes
}

fn leaf_ref(n: &BvhNode) -> u32 {
    bvh4_ref::LEAF | n.count << bvh4_ref::LEAF_COUNT_SHIFT | n.left_first
}

/// Collapses a binary BVH (root at 0) into 4-wide nodes in depth-first order, root at 0; a
/// binary root that is a leaf becomes a wide root with one lane.
pub fn collapse(bin: &[BvhNode]) -> Vec<Bvh4Node> {
    if bin.is_empty() {
        return Vec::new();
    }
    let empty = Bvh4Node {
        min_x: [f32::INFINITY; 4],
        min_y: [f32::INFINITY; 4],
        min_z: [f32::INFINITY; 4],
        max_x: [f32::NEG_INFINITY; 4],
        max_y: [f32::NEG_INFINITY; 4],
        max_z: [f32::NEG_INFINITY; 4],
        child: [bvh4_ref::EMPTY; 4],
    };
    let mut wide = vec![empty];
    // (wide node to fill, binary node whose children it takes, or the binary root leaf)
    let mut work = vec![(0usize, 0usize)];
    while let Some((w, b)) = work.pop() {
        let members = if bin[b].count > 0 {
            vec![b]
        } else {
            lanes(bin, b)
        };
        let mut node = empty;
        for (k, &m) in members.iter().enumerate() {
            let n = &bin[m];
            (node.min_x[k], node.min_y[k], node.min_z[k]) = (n.min.x, n.min.y, n.min.z);
            (node.max_x[k], node.max_y[k], node.max_z[k]) = (n.max.x, n.max.y, n.max.z);
            node.child[k] = if n.count > 0 {
                leaf_ref(n)
            } else {
                wide.push(empty);
                work.push((wide.len() - 1, m));
                (wide.len() - 1) as u32
            };
        }
        wide[w] = node;
    }
    wide
}

/// The stack `geometry::trace` needs: a popped inner node writes four entries from the top
/// (its lanes hit, then the lanes missed above them) and keeps those hit, so along a root-to-leaf
/// path a node writes up to the entries its ancestors left plus four.
pub fn stack_bound(nodes: &[Bvh4Node]) -> usize {
    if nodes.is_empty() {
        return 0;
    }
    let mut reach = 0;
    // (node, entries on the stack once it is popped)
    let mut work = vec![(0usize, 0usize)];
    while let Some((i, held)) = work.pop() {
        reach = reach.max(held + 4);
        let used = nodes[i]
            .child
            .iter()
            .filter(|&&c| c != bvh4_ref::EMPTY)
            .count();
        for &c in &nodes[i].child {
            if c & bvh4_ref::LEAF == 0 {
                work.push((c as usize, held + used - 1));
            }
        }
    }
    reach
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::leaf_range;
    use crate::scene::file::load_scene;

    /// Every triangle is in exactly one leaf lane, every inner lane names a node, and a node
    /// leaves lanes unused only when all its children are leaves.
    #[test]
    fn collapse_keeps_every_leaf_once() {
        for name in ["cornell", "cornell-caustics"] {
            let scene = load_scene(name).unwrap();
            let mut seen = vec![0u32; scene.triangles.len()];
            for n in &scene.bvh {
                for &c in n.child.iter().filter(|&&c| c != bvh4_ref::EMPTY) {
                    if c & bvh4_ref::LEAF != 0 {
                        let leaf = leaf_range(c);
                        assert!((1..=bvh4_ref::MAX_LEAF_COUNT)
                            .contains(&leaf.len().try_into().unwrap()));
                        for t in leaf {
                            seen[t as usize] += 1;
                        }
                    } else {
                        assert!((c as usize) < scene.bvh.len());
                    }
                }
            }
            assert!(
                seen.iter().all(|&s| s == 1),
                "{name}: a triangle in no leaf or two"
            );
            // A node has an unused lane only when nothing was left to open: all its lanes leaves.
            for n in scene
                .bvh
                .iter()
                .filter(|n| n.child.contains(&bvh4_ref::EMPTY))
            {
                assert!(
                    n.child.iter().all(|&c| c & bvh4_ref::LEAF != 0),
                    "{name}: {n:?}"
                );
            }
        }
    }

    /// A chain of full nodes, each with one inner lane and three leaves: a node at depth d is
    /// popped with the 3·d entries its ancestors left and writes 4 more.
    #[test]
    fn stack_bound_of_a_chain() {
        let leaf = bvh4_ref::LEAF | 1 << bvh4_ref::LEAF_COUNT_SHIFT;
        let depth = 10;
        let nodes: Vec<Bvh4Node> = (0..depth)
            .map(|d| Bvh4Node {
                child: if d + 1 < depth {
                    [leaf, (d + 1) as u32, leaf, leaf]
                } else {
                    [leaf; 4]
                },
                ..Default::default()
            })
            .collect();
        assert_eq!(stack_bound(&nodes), 3 * (depth - 1) + 4);
        assert_eq!(stack_bound(&nodes[depth - 1..]), 4);
        assert_eq!(stack_bound(&[]), 0);
    }

    #[test]
    fn coincident_centroids_split_into_capped_leaves() {
        let tri = Triangle {
            v0: [-1.0, 0.0, 0.0, 0.0],
            v1: [1.0, 0.0, 0.0, 0.0],
            v2: [0.0, 1.0, -1.0, 0.0],
            ..Default::default()
        };
        // 40 triangles with one centroid: no SAH split, so halved down to leaves of <= 16.
        let mut tris = vec![tri; 40];
        let nodes = build(&mut tris);
        let leaves: Vec<u32> = nodes
            .iter()
            .flat_map(|n| n.child)
            .filter(|&c| c != bvh4_ref::EMPTY && c & bvh4_ref::LEAF != 0)
            .map(|c| leaf_range(c).len() as u32)
            .collect();
        assert_eq!(leaves.iter().sum::<u32>(), 40);
        assert!(
            leaves.iter().all(|&c| c <= bvh4_ref::MAX_LEAF_COUNT),
            "{leaves:?}"
        );
        assert!(stack_bound(&nodes) >= 1);
    }
}
