//! A bounding volume hierarchy: binned SAH build, flattened depth-first nodes, ordered traversal.

use super::{Aabb, Ray};
use glam::{Vec3A, Vec4};
use std::mem::MaybeUninit;
use std::sync::atomic::{AtomicBool, Ordering};

/// Bins per axis in the SAH sweep.
const BINS: usize = 16;
/// Leaves hold at most this many primitives.
const MAX_LEAF: usize = 4;
/// Cost of one traversal step relative to one primitive test.
const TRAVERSAL_COST: f32 = 1.0;
/// Deeper than this the build makes leaves (or, past a leaf's capacity, median splits, which
/// add at most log2(65,536) = 16 levels), so the traversal stack below never overflows.
const MAX_BUILD_DEPTH: usize = 100;
/// Traversal stack size: one slot per level at most.
const STACK: usize = MAX_BUILD_DEPTH + 24;

/// One node, 32 bytes. Interior: the left child is the next node, the right child is at
/// `offset`, `count` is 0 and `axis` is the split axis. Leaf: primitives `offset .. offset + count`.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct Node {
    min: [f32; 3],
    offset: u32,
    max: [f32; 3],
    count: u16,
    axis: u16,
}

/// A BVH over primitives given by their bounds. It stores only the tree and the order of the
/// primitives (`order[i]` is the caller's index of the i-th primitive in leaf order); the caller
/// keeps the primitives, ideally reordered by [`Bvh::order`] so leaves are contiguous in memory.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Packed>,
    order: Vec<u32>,
}

/// A [`Node`] as traversal reads it: two aligned 16-byte loads give the box's corners, whose
/// fourth lanes carry the offset and the count and axis.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Packed {
    lo: [f32; 4],
    hi: [f32; 4],
}

impl Packed {
    fn new(n: &Node) -> Packed {
        let [a, b, c] = n.min;
        let [d, e, f] = n.max;
        let meta = u32::from(n.count) | (u32::from(n.axis) << 16);
        Packed {
            lo: [a, b, c, f32::from_bits(n.offset)],
            hi: [d, e, f, f32::from_bits(meta)],
        }
    }
    #[inline(always)]
    fn offset(&self) -> u32 {
        self.lo[3].to_bits()
    }
    #[inline(always)]
    fn count(&self) -> u32 {
        self.hi[3].to_bits() & 0xffff
    }
    #[inline(always)]
    fn axis(&self) -> usize {
        (self.hi[3].to_bits() >> 16) as usize
    }
}

struct Build<'a> {
    bounds: &'a [Aabb],
    centroids: Vec<Vec3A>,
    /// Set to stop: the rest of the tree is then leaves of [`MAX_LEAF`] (a valid tree that
    /// misses primitives, for a render that is being abandoned anyway).
    cancel: Option<&'a AtomicBool>,
}

/// Subtrees over at least this many primitives look at the cancel flag first.
const CANCEL_CHECK: usize = 1024;

/// Subtrees over at least this many primitives build their two children in parallel (each
/// into a node list of its own, appended in depth-first order: the same tree as one thread's).
const PARALLEL_BUILD: usize = 4096;

impl Bvh {
    /// Build over primitives with these bounds (SAH, binned). Empty input gives an empty tree.
    #[must_use]
    pub fn build(bounds: &[Aabb]) -> Bvh {
        Bvh::build_cancellable(bounds, None)
    }

    /// [`Bvh::build`], stopping soon after `cancel` is set (it is looked at before each
    /// subtree of 1024 primitives or more). A stopped build still gives a valid tree, but one
    /// that misses primitives: only for work that is being abandoned.
    #[must_use]
    pub fn build_cancellable(bounds: &[Aabb], cancel: Option<&AtomicBool>) -> Bvh {
        let mut order: Vec<u32> = (0..bounds.len() as u32).collect();
        if bounds.is_empty() {
            return Bvh::default();
        }
        let b = Build {
            bounds,
            centroids: bounds.iter().map(Aabb::center).collect(),
            cancel,
        };
        let mut nodes = Vec::with_capacity(2 * bounds.len() / MAX_LEAF + 1);
        b.node(&mut order, 0, 0, &mut nodes);
        Bvh {
            nodes: nodes.iter().map(Packed::new).collect(),
            order,
        }
    }

    /// The caller's primitive index for each position in leaf order.
    #[must_use]
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Number of nodes.
    #[must_use]
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Visit the leaves the ray may hit, nearest first, calling `test(i, t_max)` for each
    /// primitive position `i` (in leaf order) in them; `test` returns the primitive's hit
    /// distance if it is closer than `t_max`, which then shrinks the search.
    #[inline]
    pub fn closest(
        &self,
        ray: &Ray,
        t_min: f32,
        mut t_max: f32,
        mut test: impl FnMut(u32, f32) -> Option<f32>,
    ) -> f32 {
        if self.nodes.is_empty() {
            return t_max;
        }
        let inv = ray.dir.recip();
        let neg = [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0];
        // Slots below `sp` are written before they are read; nothing else is (no zeroing of
        // the stack on every ray).
        let mut stack = [MaybeUninit::<u32>::uninit(); STACK];
        let mut sp = 0usize;
        let mut at = 0u32;
        loop {
            let node = &self.nodes[at as usize];
            if node.count() > 0 {
                for i in node.offset()..node.offset() + node.count() {
                    if let Some(t) = test(i, t_max) {
                        t_max = t;
                    }
                }
            } else {
                let left = at + 1;
                let right = node.offset();
                let (near, far) = if neg[node.axis()] {
                    (right, left)
                } else {
                    (left, right)
                };
                let hn = self.slab(near, ray.origin, inv, t_min, t_max);
                let hf = self.slab(far, ray.origin, inv, t_min, t_max);
                match (hn, hf) {
                    (true, true) => {
                        stack[sp].write(far);
                        sp += 1;
                        at = near;
                        continue;
                    }
                    (true, false) => {
                        at = near;
                        continue;
                    }
                    (false, true) => {
                        at = far;
                        continue;
                    }
                    (false, false) => {}
                }
            }
            // Pop the next node still in reach: t_max may have shrunk since it was pushed.
            loop {
                if sp == 0 {
                    return t_max;
                }
                sp -= 1;
                // SAFETY: slot `sp` was written when `sp` last moved past it.
                let n = unsafe { stack[sp].assume_init() };
                if self.slab(n, ray.origin, inv, t_min, t_max) {
                    at = n;
                    break;
                }
            }
        }
    }

    /// Whether `test(i)` holds for any primitive in a leaf the ray reaches within (`t_min`,
    /// `t_max`); stops at the first.
    #[inline]
    pub fn any(&self, ray: &Ray, t_min: f32, t_max: f32, test: impl FnMut(u32) -> bool) -> bool {
        let inv = ray.dir.recip();
        self.walk(|at| self.slab(at, ray.origin, inv, t_min, t_max), test)
    }

    /// Call `leaf(i)` for every primitive position `i` in the leaves whose every ancestor's
    /// box (and their own) passes `keep(min, max)`: the primitives a bundle of rays can meet,
    /// when `keep` is a conservative test against the bundle's bounds.
    pub fn collect(&self, mut keep: impl FnMut(Vec3A, Vec3A) -> bool, mut leaf: impl FnMut(u32)) {
        self.walk(
            |at| {
                let n = &self.nodes[at as usize];
                keep(
                    Vec3A::from_vec4(Vec4::from_array(n.lo)),
                    Vec3A::from_vec4(Vec4::from_array(n.hi)),
                )
            },
            |i| {
                leaf(i);
                false
            },
        );
    }

    /// Depth first, in no particular order: the subtrees of the nodes that pass `keep(node)`,
    /// calling `stop(i)` for each primitive position `i` in their leaves until it says `true`
    /// (then `true`). The traversal of [`Bvh::any`] and [`Bvh::collect`].
    #[inline]
    fn walk(&self, mut keep: impl FnMut(u32) -> bool, mut stop: impl FnMut(u32) -> bool) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let mut stack = [MaybeUninit::<u32>::uninit(); STACK];
        stack[0].write(0);
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            // SAFETY: slots below `sp` have been written (slot 0 above, the others below).
            let at = unsafe { stack[sp].assume_init() };
            if !keep(at) {
                continue;
            }
            let node = &self.nodes[at as usize];
            if node.count() > 0 {
                if (node.offset()..node.offset() + node.count()).any(&mut stop) {
                    return true;
                }
            } else {
                stack[sp].write(at + 1);
                stack[sp + 1].write(node.offset());
                sp += 2;
            }
        }
        false
    }

    #[inline]
    fn slab(&self, node: u32, origin: Vec3A, inv: Vec3A, t_min: f32, t_max: f32) -> bool {
        let n = &self.nodes[node as usize];
        let t0 = (Vec3A::from_vec4(Vec4::from_array(n.lo)) - origin) * inv;
        let t1 = (Vec3A::from_vec4(Vec4::from_array(n.hi)) - origin) * inv;
        let near = t0.min(t1).max_element().max(t_min);
        let far = t0.max(t1).min_element().min(t_max);
        near <= far
    }
}

/// Node `n` of a subtree built on its own, moved to start at index `base`: an interior node's
/// right child moves with it (a leaf's offset is a position in the primitive order, already
/// absolute).
fn moved(mut n: Node, base: u32) -> Node {
    if n.count == 0 {
        n.offset += base;
    }
    n
}

impl Build<'_> {
    /// Build the subtree over `prims` (a slice of the order starting at `first`) at the end of
    /// `nodes`; returns its index.
    fn node(&self, prims: &mut [u32], first: usize, depth: usize, nodes: &mut Vec<Node>) -> u32 {
        let index = nodes.len() as u32;
        // Abandoned (cancelled): a leaf of the first few, so the tree stays valid.
        let prims = if prims.len() >= CANCEL_CHECK
            && self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
        {
            &mut prims[..MAX_LEAF]
        } else {
            prims
        };
        let bounds = prims
            .iter()
            .fold(Aabb::EMPTY, |b, &p| b.union(self.bounds[p as usize]));
        nodes.push(Node {
            min: bounds.min.to_array(),
            offset: first as u32,
            max: bounds.max.to_array(),
            count: prims.len() as u16,
            axis: 0,
        });
        if prims.len() <= MAX_LEAF {
            return index;
        }
        let fits_leaf = prims.len() <= u16::MAX as usize;
        let split = if depth >= MAX_BUILD_DEPTH {
            None
        } else {
            self.best_split(prims, &bounds)
        };
        let Some((axis, split, lo, hi)) = split else {
            if fits_leaf && (prims.len() <= 4 * MAX_LEAF || depth >= MAX_BUILD_DEPTH) {
                return index;
            }
            // No useful SAH split (all centroids equal, say): split in the middle by count.
            let mid = prims.len() / 2;
            return self.interior(index, prims, first, (mid, 0), depth, nodes);
        };
        // Partition by bin.
        let scale = BINS as f32 / (hi - lo);
        let mut mid = 0;
        for i in 0..prims.len() {
            let c = self.centroids[prims[i] as usize][axis];
            let bin = (((c - lo) * scale) as usize).min(BINS - 1);
            if bin < split {
                prims.swap(i, mid);
                mid += 1;
            }
        }
        if mid == 0 || mid == prims.len() {
            mid = prims.len() / 2;
        }
        self.interior(index, prims, first, (mid, axis), depth, nodes)
    }

    /// Make node `index` an interior node split at `mid` along `axis`: its left child follows
    /// it, its right child follows the left subtree.
    fn interior(
        &self,
        index: u32,
        prims: &mut [u32],
        first: usize,
        (mid, axis): (usize, usize),
        depth: usize,
        nodes: &mut Vec<Node>,
    ) -> u32 {
        let parallel = prims.len() >= PARALLEL_BUILD;
        let (l, r) = prims.split_at_mut(mid);
        let right = if parallel {
            let subtree = |prims: &mut [u32], first: usize| {
                let mut v = Vec::with_capacity(2 * prims.len() / MAX_LEAF + 1);
                self.node(prims, first, depth + 1, &mut v);
                v
            };
            let (left, right) = rayon::join(|| subtree(l, first), || subtree(r, first + mid));
            // Their node indices count from their own roots: move them to where they land.
            let base = nodes.len() as u32;
            nodes.extend(left.into_iter().map(|n| moved(n, base)));
            let right_base = nodes.len() as u32;
            nodes.extend(right.into_iter().map(|n| moved(n, right_base)));
            right_base
        } else {
            self.node(l, first, depth + 1, nodes);
            self.node(r, first + mid, depth + 1, nodes)
        };
        let n = &mut nodes[index as usize];
        n.count = 0;
        n.offset = right;
        n.axis = axis as u16;
        index
    }

    /// The axis and bin boundary with the lowest SAH cost, if it beats a leaf, with that axis's
    /// centroid range (which the partition bins by).
    fn best_split(&self, prims: &[u32], bounds: &Aabb) -> Option<(usize, usize, f32, f32)> {
        let leaf_cost = prims.len() as f32;
        let parent_area = bounds.half_area().max(f32::MIN_POSITIVE);
        // The centroid range on all three axes in one pass, then all three axes binned in
        // another (the same numbers as a pass per axis, in a third of the passes).
        let (lo, hi) = prims.iter().fold(
            (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| {
                let c = self.centroids[p as usize];
                (lo.min(c), hi.max(c))
            },
        );
        let usable = [0, 1, 2].map(|a| hi[a] > lo[a] && (hi[a] - lo[a]).is_finite());
        let scale = [0, 1, 2].map(|a| BINS as f32 / (hi[a] - lo[a]));
        let mut bin_bounds = [[Aabb::EMPTY; BINS]; 3];
        let mut bin_count = [[0u32; BINS]; 3];
        for &p in prims {
            let c = self.centroids[p as usize];
            let b = self.bounds[p as usize];
            for axis in 0..3 {
                if usable[axis] {
                    let bin = (((c[axis] - lo[axis]) * scale[axis]) as usize).min(BINS - 1);
                    bin_bounds[axis][bin] = bin_bounds[axis][bin].union(b);
                    bin_count[axis][bin] += 1;
                }
            }
        }
        let mut best: Option<(f32, usize, usize)> = None;
        for axis in (0..3).filter(|&a| usable[a]) {
            let (bin_bounds, bin_count) = (&bin_bounds[axis], &bin_count[axis]);
            // Sweep from the right, then from the left.
            let mut right_area = [0f32; BINS];
            let mut right_count = [0u32; BINS];
            let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
            for b in (1..BINS).rev() {
                acc = acc.union(bin_bounds[b]);
                cnt += bin_count[b];
                right_area[b] = acc.half_area();
                right_count[b] = cnt;
            }
            let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
            for split in 1..BINS {
                acc = acc.union(bin_bounds[split - 1]);
                cnt += bin_count[split - 1];
                if cnt == 0 || right_count[split] == 0 {
                    continue;
                }
                let cost = TRAVERSAL_COST
                    + (acc.half_area() * cnt as f32
                        + right_area[split] * right_count[split] as f32)
                        / parent_area;
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, split));
                }
            }
        }
        match best {
            Some((cost, axis, split)) if cost < leaf_cost || prims.len() > u16::MAX as usize => {
                Some((axis, split, lo[axis], hi[axis]))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod build_tests {
    use super::*;

    /// A fixed, irregular set of boxes (a 32-bit LCG), and the tree built over it: its leaf
    /// order and node boxes hashed. The expected value is the tree the per-axis build (before
    /// the single-pass binning) made, so the faster build makes the very same tree — and so the
    /// same triangle order for meshes.
    #[test]
    fn the_build_makes_the_same_tree_as_before() {
        let mut s = 12345u32;
        let mut next = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1u32 << 24) as f32
        };
        let boxes: Vec<Aabb> = (0..5000)
            .map(|i| {
                let c = Vec3A::new(next() * 10.0, next() * (1.0 + (i % 7) as f32), next() * 3.0);
                let h = Vec3A::new(next(), next(), next()) * 0.2;
                Aabb {
                    min: c - h,
                    max: c + h,
                }
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let mut hash = 0xcbf2_9ce4_8422_2325u64;
        let mut eat = |x: u32| {
            for b in x.to_le_bytes() {
                hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        };
        for &o in bvh.order() {
            eat(o);
        }
        for n in &bvh.nodes {
            for v in n.lo.iter().chain(&n.hi) {
                eat(v.to_bits());
            }
        }
        assert_eq!((bvh.node_count(), hash), (3321, 11_504_996_692_599_852_930));
    }
}
