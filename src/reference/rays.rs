//! Shadow rays against every occluding triangle, in f64: Möller and Trumbore's test on each
//! triangle a bounding-volume hierarchy cannot rule out. The hierarchy only skips triangles
//! whose box the ray misses (boxes grown a little, so a ray grazing one is still tested), so
//! the answer is the one a test of every triangle gives, at a cost a room of 300,000
//! triangles can afford for every sample.

use glam::DVec3;

/// Triangles a leaf holds at most.
const LEAF_SIZE: usize = 4;

/// The occluders and a hierarchy of boxes over them.
pub struct Occluders {
    triangles: Vec<[DVec3; 3]>,
    nodes: Vec<Node>,
}

/// A box and what it holds: its triangles, or two child nodes.
struct Node {
    lo: DVec3,
    hi: DVec3,
    holds: Holds,
}

enum Holds {
    /// `triangles[first..first + count]`.
    Triangles {
        first: usize,
        count: usize,
    },
    Children(usize, usize),
}

impl Occluders {
    pub fn new(mut triangles: Vec<[DVec3; 3]>) -> Self {
        let mut nodes = Vec::new();
        if !triangles.is_empty() {
            let count = triangles.len();
            build(&mut triangles, &mut nodes, 0, count);
        }
        Self { triangles, nodes }
    }

    /// Whether any occluder meets the ray `origin + t · ray` for t in (0, reach).
    pub fn blocked(&self, origin: DVec3, ray: DVec3, reach: f64) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        // A subtree's depth is at most about log2 of the triangles it holds: far inside this.
        let mut stack = [0usize; 96];
        let mut held = 1;
        while held > 0 {
            held -= 1;
            let node = &self.nodes[stack[held]];
            if !ray_meets_box(origin, ray, reach, node.lo, node.hi) {
                continue;
            }
            match node.holds {
                Holds::Triangles { first, count } => {
                    let triangles = &self.triangles[first..first + count];
                    if triangles.iter().any(|t| meets(t, origin, ray, reach)) {
                        return true;
                    }
                }
                Holds::Children(left, right) => {
                    stack[held] = right;
                    stack[held + 1] = left;
                    held += 2;
                }
            }
        }
        false
    }
}

/// Makes the node for `triangles[first..first + count]` and its subtree, split at the median
/// centroid along the widest axis of the centroids, and returns its index in `nodes`.
fn build(triangles: &mut [[DVec3; 3]], nodes: &mut Vec<Node>, first: usize, count: usize) -> usize {
    let held = &mut triangles[first..first + count];
    let (lo, hi) = held
        .iter()
        .flatten()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    // Grown by a millionth of its size and many roundings of where it lies.
    let grow = (hi - lo).max_element() * 1e-6 + lo.abs().max(hi.abs()).max_element() * 1e-12;
    let index = nodes.len();
    nodes.push(Node {
        lo: lo - DVec3::splat(grow),
        hi: hi + DVec3::splat(grow),
        holds: Holds::Triangles { first, count },
    });
    if count <= LEAF_SIZE {
        return index;
    }
    let centroid = |t: &[DVec3; 3]| t[0] + t[1] + t[2];
    let (c_lo, c_hi) = held
        .iter()
        .map(centroid)
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), c| {
            (lo.min(c), hi.max(c))
        });
    let axis = (c_hi - c_lo).max_position();
    let half = count / 2;
    held.select_nth_unstable_by(half, |a, b| centroid(a)[axis].total_cmp(&centroid(b)[axis]));
    let left = build(triangles, nodes, first, half);
    let right = build(triangles, nodes, first + half, count - half);
    nodes[index].holds = Holds::Children(left, right);
    index
}

/// Whether the ray over t in [0, reach] passes through the box.
fn ray_meets_box(origin: DVec3, ray: DVec3, reach: f64, lo: DVec3, hi: DVec3) -> bool {
    let (mut near, mut far) = (0.0f64, reach);
    for axis in 0..3 {
        let (o, d) = (origin[axis], ray[axis]);
        if d == 0.0 {
            if o < lo[axis] || o > hi[axis] {
                return false;
            }
            continue;
        }
        let (a, b) = ((lo[axis] - o) / d, (hi[axis] - o) / d);
        near = near.max(a.min(b));
        far = far.min(a.max(b));
        if near > far {
            return false;
        }
    }
    true
}

/// Möller and Trumbore's test: whether the ray meets the triangle for t in (0, reach).
fn meets([a, b, c]: &[DVec3; 3], origin: DVec3, ray: DVec3, reach: f64) -> bool {
    let (e1, e2) = (*b - *a, *c - *a);
    let p = ray.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return false;
    }
    let s = origin - *a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = ray.dot(q) / det;
    let t = e2.dot(q) / det;
    (0.0..=1.0).contains(&u) && v >= 0.0 && u + v <= 1.0 && t > 1e-9 && t < reach * (1.0 - 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hierarchy_answers_as_a_test_of_every_triangle_does() {
        // Small triangles strewn through a box, and rays from all over it, some grazing a
        // triangle's plane along an axis (a zero component): the hierarchy must neither miss a
        // triangle a ray meets nor find one it does not.
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut unit = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut point = || DVec3::new(unit(), unit(), unit()) * 10.0;
        let triangles: Vec<[DVec3; 3]> = (0..2000)
            .map(|_| {
                let a = point();
                [a, a + (point() - 5.0) * 0.1, a + (point() - 5.0) * 0.1]
            })
            .collect();
        let occluders = Occluders::new(triangles.clone());
        let mut met = 0;
        for k in 0..4000 {
            let origin = point();
            let mut ray = point() - 5.0;
            if k % 4 == 0 {
                ray[k % 3] = 0.0;
            }
            let reach = if k % 2 == 0 { 1.0 } else { f64::INFINITY };
            let every = triangles.iter().any(|t| meets(t, origin, ray, reach));
            assert_eq!(occluders.blocked(origin, ray, reach), every, "ray {k}");
            met += usize::from(every);
        }
        assert!((400..3600).contains(&met), "{met} of 4000 rays blocked");
    }
}
