//! A bounding volume hierarchy: binned SAH build, flattened depth-first nodes, ordered traversal.

use super::wide::{each_lane, Wide, F16};
use super::{Aabb, Ray};
use glam::{Vec3A, Vec4};
use rayon::prelude::*;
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

/// Rays a packet traversal takes at once ([`Bvh::closest_packet`], [`Bvh::any_packet`]).
pub(crate) const PACKET_LANES: usize = 16;

/// Up to [`PACKET_LANES`] rays as the packet traversals read them: the origins' and the
/// reciprocal directions' x, y and z, sixteen lanes each (`1/d`, as [`Bvh::closest`] forms
/// it), lanes past the rays zero.
#[derive(Clone, Copy)]
pub(crate) struct PacketRays {
    o: [F16; 3],
    inv: [F16; 3],
}

impl PacketRays {
    /// The rays in lanes `0..rays.len()` (at most [`PACKET_LANES`]).
    #[inline]
    pub(crate) fn new(rays: &[Ray]) -> PacketRays {
        debug_assert!(rays.len() <= PACKET_LANES);
        let mut p = PacketRays {
            o: [F16::splat(0.0); 3],
            inv: [F16::splat(0.0); 3],
        };
        for (k, r) in rays.iter().enumerate() {
            let inv = r.dir.recip();
            for a in 0..3 {
                p.o[a].0[k] = r.origin[a];
                p.inv[a].0[k] = inv[a];
            }
        }
        p
    }

    /// The origins' x, y and z, sixteen lanes each.
    #[inline(always)]
    pub(crate) fn origins(&self) -> &[F16; 3] {
        &self.o
    }

    /// Lane `k`'s direction signs per axis, as [`Bvh::closest`] orders children by them
    /// (`1/d < 0`).
    #[inline]
    pub(crate) fn neg(&self, k: usize) -> [bool; 3] {
        [0, 1, 2].map(|a| self.inv[a].0[k] < 0.0)
    }

    /// The lanes of `lanes` split by their signs: each mask holds lanes of one sign pattern,
    /// as [`Bvh::closest_packet`] asks.
    #[inline]
    pub(crate) fn signs(&self, lanes: u16) -> impl Iterator<Item = u16> + '_ {
        let mut left = lanes;
        std::iter::from_fn(move || {
            if left == 0 {
                return None;
            }
            let first = self.neg(left.trailing_zeros() as usize);
            let mut same = 0u16;
            for k in each_lane(left) {
                if self.neg(k) == first {
                    same |= 1 << k;
                }
            }
            left &= !same;
            Some(same)
        })
    }
}

/// [`PacketRays`] in registers of lanes `W`, for one walk.
#[derive(Clone, Copy)]
struct Loaded<W> {
    o: [W; 3],
    inv: [W; 3],
}

impl<W: Wide> Loaded<W> {
    // No closures or `array::map` here nor below in the walks: a closure is a function of
    // its own, compiled without the caller's target features, so AVX-512's operations in it
    // would be calls.
    #[inline(always)]
    fn of(rays: &PacketRays) -> Loaded<W> {
        let (o, inv) = (&rays.o, &rays.inv);
        Loaded {
            o: [W::load(&o[0]), W::load(&o[1]), W::load(&o[2])],
            inv: [W::load(&inv[0]), W::load(&inv[1]), W::load(&inv[2])],
        }
    }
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
    /// The node's box.
    fn bounds(&self) -> Aabb {
        Aabb {
            min: Vec3A::from_vec4(Vec4::from_array(self.lo)),
            max: Vec3A::from_vec4(Vec4::from_array(self.hi)),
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
    /// An interior node's children (the node is at `at`), near one first for a direction
    /// whose components are negative where `neg` says: the left child first unless the
    /// direction points down the split axis. The one order of every ordered traversal.
    #[inline(always)]
    fn children(&self, at: u32, neg: [bool; 3]) -> (u32, u32) {
        let (left, right) = (at + 1, self.offset());
        if neg[self.axis()] {
            (right, left)
        } else {
            (left, right)
        }
    }
}

/// A primitive as the build moves it: its box and the caller's index. The build partitions
/// these in place, so every pass over a node reads memory in order (gathering boxes and
/// centroids through an index array cost a cache miss per primitive per pass on a large mesh).
/// The index rides in the low corner's unused fourth lane, so a primitive is 32 bytes, not 48:
/// the top nodes' passes over a large mesh move a third less memory. Its bits are flipped by
/// [`Ref::W_BITS`] so that the lane holds a normal float, not a subnormal one (the centre's
/// arithmetic runs on that lane too, and subnormals are slow on some processors).
#[derive(Clone, Copy)]
struct Ref {
    /// The low corner in x, y, z; the index's bits in w.
    min: Vec4,
    max: Vec3A,
}

impl Ref {
    /// Flipped in the index's bits: indices below 2^30 then read as floats of 2 and more.
    const W_BITS: u32 = 1 << 30;

    #[inline(always)]
    fn new(b: Aabb, index: u32) -> Ref {
        Ref {
            min: b.min.extend(f32::from_bits(index ^ Ref::W_BITS)),
            max: b.max,
        }
    }

    /// The box. Its low corner carries the index in the lane a `Vec3A` does not use (the
    /// conversion keeps the register as it is, and glam ignores that lane).
    #[inline(always)]
    fn b(&self) -> Aabb {
        Aabb {
            min: Vec3A::from_vec4(self.min),
            max: self.max,
        }
    }

    #[inline(always)]
    fn index(&self) -> u32 {
        self.min.w.to_bits() ^ Ref::W_BITS
    }
}

/// What a node's build knows of its primitives before it looks at them: their bounds and the
/// range of their centroids. A split hands each child its own, found while binning and
/// partitioning, so a node makes two passes over its primitives (bin, partition), not four.
#[derive(Clone, Copy)]
struct Extent {
    bounds: Aabb,
    lo: Vec3A,
    hi: Vec3A,
}

impl Extent {
    const EMPTY: Extent = Extent {
        bounds: Aabb::EMPTY,
        lo: Vec3A::splat(f32::INFINITY),
        hi: Vec3A::splat(f32::NEG_INFINITY),
    };

    #[inline]
    fn add(self, r: &Ref) -> Extent {
        let c = r.b().center();
        Extent {
            bounds: self.bounds.union(r.b()),
            lo: self.lo.min(c),
            hi: self.hi.max(c),
        }
    }

    fn union(self, o: Extent) -> Extent {
        Extent {
            bounds: self.bounds.union(o.bounds),
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    /// The extent of `refs`, in parallel chunks when there are many (min and max are exact, so
    /// any grouping gives the same numbers).
    fn of(refs: &[Ref]) -> Extent {
        if refs.len() < PARALLEL_PASS {
            return refs.iter().fold(Extent::EMPTY, Extent::add);
        }
        refs.par_chunks(PARALLEL_PASS / 4)
            .map(|c| c.iter().fold(Extent::EMPTY, Extent::add))
            .reduce(|| Extent::EMPTY, Extent::union)
    }
}

/// The boxes and counts of a node's primitives in each of the [`BINS`] bins of each axis.
#[derive(Clone, Copy)]
struct Bins {
    bounds: [[Aabb; BINS]; 3],
    count: [[u32; BINS]; 3],
}

impl Bins {
    const EMPTY: Bins = Bins {
        bounds: [[Aabb::EMPTY; BINS]; 3],
        count: [[0; BINS]; 3],
    };

    fn merge(mut self, o: Bins) -> Bins {
        self.merge_in(&o);
        self
    }

    /// `o`'s boxes and counts added into these.
    fn merge_in(&mut self, o: &Bins) {
        for axis in 0..3 {
            for bin in 0..BINS {
                self.bounds[axis][bin] = self.bounds[axis][bin].union(o.bounds[axis][bin]);
                self.count[axis][bin] += o.count[axis][bin];
            }
        }
    }
}

/// A node's best split: along `axis`, the primitives whose centroid falls in a bin below `bin`
/// go left; `lo` and `scale` place a centroid in its bin; `left` and `right` are the two
/// children's bounds.
struct Split {
    axis: usize,
    bin: usize,
    lo: f32,
    scale: f32,
    left: Aabb,
    right: Aabb,
}

/// Whether a centroid coordinate on the split's axis falls in a bin below the split's. A
/// centroid's bin on an axis is `t = (c - lo) · scale` truncated, at most `BINS - 1` (see
/// [`bin`]); on a usable axis `t` is in [0, BINS], so its bin is below `bin` (itself at most
/// `BINS - 1`) exactly when `t < bin`, and no conversion is needed.
#[inline(always)]
fn goes_left(c: f32, split: &Split) -> bool {
    (c - split.lo) * split.scale < split.bin as f32
}

struct Build<'a> {
    /// Set to stop: the rest of the tree is then leaves of [`MAX_LEAF`] (a valid tree that
    /// misses primitives, for a render that is being abandoned anyway).
    cancel: Option<&'a AtomicBool>,
    /// No primitive's box has a NaN coordinate.
    nan_free: bool,
}

/// Subtrees over at least this many primitives look at the cancel flag first.
const CANCEL_CHECK: usize = 1024;

/// Subtrees over at least this many primitives build their two children in parallel (each
/// into node lists of its own, appended in depth-first order: the same tree as one thread's).
const PARALLEL_BUILD: usize = 4096;

/// Nodes over at least this many primitives bin them (and find their extent) in parallel
/// chunks; the partition stays serial, so the order it makes is one thread's.
const PARALLEL_PASS: usize = 1 << 16;

/// The nodes of a subtree as the build makes them: lists appended in depth-first order, so a
/// parallel subtree's nodes join its parent's without being copied. An interior node's
/// `offset` is here its right child's distance from it, which does not change when a subtree
/// moves; [`Bvh::build_cancellable`] makes it absolute in its one pass over the nodes.
#[derive(Default)]
struct Nodes {
    lists: Vec<Vec<Node>>,
    len: usize,
}

impl Nodes {
    fn push(&mut self, n: Node) -> u32 {
        match self.lists.last_mut() {
            Some(l) => l.push(n),
            None => self.lists.push(vec![n]),
        }
        self.len += 1;
        (self.len - 1) as u32
    }

    fn append(&mut self, o: Nodes) {
        self.lists.extend(o.lists);
        self.len += o.len;
    }

    fn get_mut(&mut self, index: u32) -> &mut Node {
        // The node just pushed before its children is in the last list or, after a parallel
        // append, an earlier one: count back from the end.
        let mut end = self.len;
        for l in self.lists.iter_mut().rev() {
            let start = end - l.len();
            if index as usize >= start {
                return &mut l[index as usize - start];
            }
            end = start;
        }
        unreachable!("node {index} was pushed")
    }
}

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
        Bvh::build_over(bounds.len(), |i| bounds[i], cancel)
    }

    /// [`Bvh::build_cancellable`] over `count` primitives, the `i`th bounded by `bounds(i)`:
    /// each box is made where the build first stores it, so a large mesh's boxes are not
    /// first collected into a list of their own (32 bytes a triangle, touched once).
    pub(crate) fn build_over(
        count: usize,
        bounds: impl Fn(usize) -> Aabb + Sync,
        cancel: Option<&AtomicBool>,
    ) -> Bvh {
        if count == 0 {
            return Bvh::default();
        }
        let mut refs: Vec<Ref> = (0..count)
            .into_par_iter()
            .map(|i| Ref::new(bounds(i), i as u32))
            .collect();
        // Whether a box holds a NaN: then every bin boundary is weighed (see `best_split`).
        let nan_free = !refs.par_iter().any(|r| {
            let b = r.b();
            b.min.is_nan_mask().any() || b.max.is_nan_mask().any()
        });
        let b = Build { cancel, nan_free };
        let mut nodes = Nodes::default();
        let extent = Extent::of(&refs);
        b.node(&mut refs, 0, 0, extent, &mut nodes);
        // The lists packed in parallel, each into its own stretch of the one array, written
        // once (not first filled with placeholders on one thread: 20 MB for mesh-1m).
        let mut packed: Vec<Packed> = Vec::with_capacity(nodes.len);
        let mut stretches = Vec::with_capacity(nodes.lists.len());
        let (mut rest, mut start) = (&mut packed.spare_capacity_mut()[..nodes.len], 0);
        for list in &nodes.lists {
            let (stretch, after) = rest.split_at_mut(list.len());
            stretches.push((list, stretch, start));
            (rest, start) = (after, start + list.len());
        }
        assert_eq!(start, nodes.len, "the lists hold the nodes counted");
        stretches
            .into_par_iter()
            .for_each(|(list, stretch, start)| {
                for (k, (n, p)) in list.iter().zip(stretch).enumerate() {
                    let mut n = *n;
                    if n.count == 0 {
                        n.offset += (start + k) as u32;
                    }
                    p.write(Packed::new(&n));
                }
            });
        // SAFETY: the stretches are the lists laid end to end, `nodes.len` elements in all (as
        // asserted), and every element of each was written.
        unsafe { packed.set_len(nodes.len) };
        Bvh {
            nodes: packed,
            order: refs.par_iter().map(Ref::index).collect(),
        }
    }

    /// The caller's primitive index for each position in leaf order.
    #[must_use]
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The tree's surface area heuristic cost (Goldsmith and Salmon, 1987; MacDonald and
    /// Booth, 1990), in units of one primitive test: the expected work of a ray that crosses
    /// the root's box, each node counted by the chance that such a ray crosses its box too
    /// (its surface area over the root's):
    /// `Σ_interior A(n)/A(root)·TRAVERSAL_COST + Σ_leaf A(n)/A(root)·count(n)`, with the
    /// build's traversal cost of 1. It measures a build's quality (smaller is better); 0 for
    /// an empty tree.
    ///
    /// ```
    /// use glam::Vec3A;
    /// use illum::geometry::{Aabb, Bvh};
    /// let unit = |x: f32| Aabb { min: Vec3A::new(x, 0.0, 0.0), max: Vec3A::new(x + 1.0, 1.0, 1.0) };
    /// // Three boxes fit one leaf (at most four): one node, crossed by every ray, three tests.
    /// assert_eq!(Bvh::build(&[unit(0.0), unit(2.0), unit(4.0)]).sah_cost(), 3.0);
    /// // Eight boxes in a row, 0..1, 2..3, …, 14..15: split in the middle into two leaves of
    /// // four, each 7 long against the root's 15 (half areas 1 + 2·7 = 15 and 1 + 2·15 = 31):
    /// // 1 + 2 · 4 · 15/31 = 4.870968.
    /// let row: Vec<Aabb> = (0..8).map(|i| unit(2.0 * i as f32)).collect();
    /// assert!((Bvh::build(&row).sah_cost() - (1.0 + 8.0 * 15.0 / 31.0)).abs() < 1e-9);
    /// ```
    #[must_use]
    pub fn sah_cost(&self) -> f64 {
        let half_area = |n: &Packed| f64::from(n.bounds().half_area());
        let Some(root) = self.nodes.first() else {
            return 0.0;
        };
        let root = half_area(root).max(f64::MIN_POSITIVE);
        self.nodes
            .iter()
            .map(|n| {
                let weight = if n.count() > 0 {
                    f64::from(n.count())
                } else {
                    f64::from(TRAVERSAL_COST)
                };
                half_area(n) / root * weight
            })
            .sum()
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
                let (near, far) = node.children(at, neg);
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
                let b = self.nodes[at as usize].bounds();
                keep(b.min, b.max)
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

    /// [`Bvh::closest`] for the rays of a packet at once, in lanes `W`: one traversal,
    /// visiting a node when any lane of `lanes` would, and calling `test(i, mask, t_max)` for
    /// each primitive position `i` of a leaf with the lanes that reach it (`test` shrinks
    /// `t_max` lane by lane, as [`Bvh::closest`]'s `test` does).
    ///
    /// Each lane sees exactly what [`Bvh::closest`] shows its ray: the same primitives, in
    /// the same order, each with the reach it would have there. A lane enters a node when it
    /// entered the parent and its own slab test passes at that moment, with its own `t_max`
    /// (a far child pushed on the stack is tested again when popped, as the scalar traversal
    /// tests it again); children are visited near first by the sign of the direction on the
    /// split axis, which is why all of `lanes` must share their signs ([`PacketRays::signs`]).
    /// The slab test repeats [`Bvh::closest`]'s float operations lane by lane, NaN included
    /// (a direction component of zero gives an infinite reciprocal and, on a box face through
    /// the origin, a NaN that `min`/`max` must drop the same way).
    #[inline(always)]
    pub(crate) fn closest_packet<W: Wide>(
        &self,
        rays: &PacketRays,
        lanes: u16,
        t_min: f32,
        t_max: &mut F16,
        mut test: impl FnMut(u32, u16, &mut F16),
    ) {
        if self.nodes.is_empty() || lanes == 0 {
            return;
        }
        let neg = rays.neg(lanes.trailing_zeros() as usize);
        debug_assert!(
            (0..PACKET_LANES).all(|k| lanes & (1 << k) == 0 || rays.neg(k) == neg),
            "lanes of different signs"
        );
        let r = Loaded::<W>::of(rays);
        let t_min = W::splat(t_min);
        let mut stack = [MaybeUninit::<(u32, u16)>::uninit(); STACK];
        let mut sp = 0usize;
        let (mut at, mut mask) = (0u32, lanes);
        loop {
            let node = &self.nodes[at as usize];
            if node.count() > 0 {
                for i in node.offset()..node.offset() + node.count() {
                    test(i, mask, t_max);
                }
            } else {
                let (near, far) = node.children(at, neg);
                let reach = W::load(t_max);
                let hn = self.slab_packet(near, &r, mask, t_min, reach);
                let hf = self.slab_packet(far, &r, mask, t_min, reach);
                if hn != 0 {
                    if hf != 0 {
                        stack[sp].write((far, hf));
                        sp += 1;
                    }
                    (at, mask) = (near, hn);
                    continue;
                }
                if hf != 0 {
                    (at, mask) = (far, hf);
                    continue;
                }
            }
            loop {
                if sp == 0 {
                    return;
                }
                sp -= 1;
                // SAFETY: slot `sp` was written when `sp` last moved past it.
                let (n, m) = unsafe { stack[sp].assume_init() };
                let m = self.slab_packet(n, &r, m, t_min, W::load(t_max));
                if m != 0 {
                    (at, mask) = (n, m);
                    break;
                }
            }
        }
    }

    /// [`Bvh::any`] for the rays of a packet at once, in lanes `W`: the lanes of `lanes` for
    /// which `test(i, mask)` (the lanes of `mask` primitive `i` stops) stops one, each lane
    /// seeing the primitives [`Bvh::any`] would show its ray (the leaves it reaches within
    /// (`t_min`, `t_max`); the order does not change which). Stops when every lane is stopped.
    #[inline(always)]
    pub(crate) fn any_packet<W: Wide>(
        &self,
        rays: &PacketRays,
        lanes: u16,
        t_min: f32,
        t_max: &F16,
        mut test: impl FnMut(u32, u16) -> u16,
    ) -> u16 {
        if self.nodes.is_empty() || lanes == 0 {
            return 0;
        }
        let r = Loaded::<W>::of(rays);
        let (t_min, reach) = (W::splat(t_min), W::load(t_max));
        let mut stack = [MaybeUninit::<(u32, u16)>::uninit(); STACK];
        stack[0].write((0, lanes));
        let mut sp = 1usize;
        let mut stopped = 0u16;
        while sp > 0 {
            sp -= 1;
            // SAFETY: slots below `sp` have been written (slot 0 above, the others below).
            let (at, m) = unsafe { stack[sp].assume_init() };
            let m = self.slab_packet(at, &r, m & !stopped, t_min, reach);
            if m == 0 {
                continue;
            }
            let node = &self.nodes[at as usize];
            if node.count() > 0 {
                for i in node.offset()..node.offset() + node.count() {
                    stopped |= test(i, m & !stopped);
                    if stopped == lanes {
                        return stopped;
                    }
                }
            } else {
                stack[sp].write((at + 1, m));
                stack[sp + 1].write((node.offset(), m));
                sp += 2;
            }
        }
        stopped
    }

    /// The lanes of `mask` whose ray passes [`Bvh::slab`] on `node`: the same operations,
    /// sixteen lanes at a time. glam's `min_element` is min(min(x, z), min(y, z)) and
    /// `max_element` max(max(x, z), max(y, z)), each `min`/`max` SSE's (the second operand
    /// when either is NaN); `f32::max(near, t_min)` and `f32::min(far, t_max)` return the
    /// non-NaN operand, as SSE's does with the bound second.
    #[inline(always)]
    fn slab_packet<W: Wide>(
        &self,
        node: u32,
        rays: &Loaded<W>,
        mask: u16,
        t_min: W,
        t_max: W,
    ) -> u16 {
        let n = &self.nodes[node as usize];
        let [ox, oy, oz] = rays.o;
        let [ix, iy, iz] = rays.inv;
        let (x0, x1) = ((W::splat(n.lo[0]) - ox) * ix, (W::splat(n.hi[0]) - ox) * ix);
        let (y0, y1) = ((W::splat(n.lo[1]) - oy) * iy, (W::splat(n.hi[1]) - oy) * iy);
        let (z0, z1) = ((W::splat(n.lo[2]) - oz) * iz, (W::splat(n.hi[2]) - oz) * iz);
        let (mnx, mny, mnz) = (x0.min(x1), y0.min(y1), z0.min(z1));
        let (mxx, mxy, mxz) = (x0.max(x1), y0.max(y1), z0.max(z1));
        let near = mnx.max(mnz).max(mny.max(mnz)).max(t_min);
        let far = mxx.min(mxz).min(mxy.min(mxz)).min(t_max);
        near.le(far) & mask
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

impl Build<'_> {
    /// Build the subtree over `refs` (a slice of the order starting at `first`, whose extent
    /// is `extent`) at the end of `nodes`; returns its index.
    fn node(
        &self,
        refs: &mut [Ref],
        first: usize,
        depth: usize,
        extent: Extent,
        nodes: &mut Nodes,
    ) -> u32 {
        // Abandoned (cancelled): a leaf of the first few, so the tree stays valid.
        let (refs, extent) = if refs.len() >= CANCEL_CHECK
            && self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
        {
            let few = &mut refs[..MAX_LEAF];
            let e = Extent::of(few);
            (few, e)
        } else {
            (refs, extent)
        };
        let index = nodes.push(Node {
            min: extent.bounds.min.to_array(),
            offset: first as u32,
            max: extent.bounds.max.to_array(),
            count: refs.len() as u16,
            axis: 0,
        });
        if refs.len() <= MAX_LEAF {
            return index;
        }
        let fits_leaf = refs.len() <= u16::MAX as usize;
        let split = if depth >= MAX_BUILD_DEPTH {
            None
        } else {
            best_split(refs, &extent, self.nan_free)
        };
        let Some(split) = split else {
            if fits_leaf && (refs.len() <= 4 * MAX_LEAF || depth >= MAX_BUILD_DEPTH) {
                return index;
            }
            // No useful SAH split (all centroids equal, say): split in the middle by count.
            let mid = refs.len() / 2;
            let extents = [Extent::of(&refs[..mid]), Extent::of(&refs[mid..])];
            return self.interior(index, refs, first, (mid, 0), depth, extents, nodes);
        };
        // Partition by bin, noting each side's centroid range.
        let axis = split.axis;
        let (mut mid, mut left, mut right) = match axis {
            0 => partition::<0>(refs, &split),
            1 => partition::<1>(refs, &split),
            _ => partition::<2>(refs, &split),
        };
        let extents = if mid == 0 || mid == refs.len() {
            mid = refs.len() / 2;
            [Extent::of(&refs[..mid]), Extent::of(&refs[mid..])]
        } else {
            left.bounds = split.left;
            right.bounds = split.right;
            [left, right]
        };
        self.interior(index, refs, first, (mid, axis), depth, extents, nodes)
    }

    /// Make node `index` an interior node split at `mid` along `axis`: its left child follows
    /// it, its right child follows the left subtree.
    #[allow(clippy::too_many_arguments)]
    fn interior(
        &self,
        index: u32,
        refs: &mut [Ref],
        first: usize,
        (mid, axis): (usize, usize),
        depth: usize,
        [le, re]: [Extent; 2],
        nodes: &mut Nodes,
    ) -> u32 {
        let parallel = refs.len() >= PARALLEL_BUILD;
        let (l, r) = refs.split_at_mut(mid);
        let right = if parallel {
            let subtree = |refs: &mut [Ref], first: usize, e: Extent| {
                // A subtree built on one thread makes at most 2m − 1 nodes over m primitives
                // (a leaf holds at least one), all in this list: room for them at once, so the
                // list is not copied as it grows. A larger one keeps only its root here.
                let room = if refs.len() < PARALLEL_BUILD {
                    2 * refs.len() - 1
                } else {
                    1
                };
                let mut v = Nodes {
                    lists: vec![Vec::with_capacity(room)],
                    len: 0,
                };
                self.node(refs, first, depth + 1, e, &mut v);
                v
            };
            let (left, right) =
                rayon::join(|| subtree(l, first, le), || subtree(r, first + mid, re));
            let right_index = (nodes.len + left.len) as u32;
            nodes.append(left);
            nodes.append(right);
            right_index
        } else {
            self.node(l, first, depth + 1, le, nodes);
            self.node(r, first + mid, depth + 1, re, nodes)
        };
        let n = nodes.get_mut(index);
        n.count = 0;
        n.offset = right - index;
        n.axis = axis as u16;
        index
    }
}

/// Partition `refs` by [`goes_left`] on axis `AXIS`: the left-goers are swapped to the front
/// in turn (element `i` with the first element not yet taken, `mid`), which is
/// `refs.swap(i, mid)` for each; returns `mid` and each side's centroid range. One copy of
/// the loop for each axis, so that the axis is not chosen again for every primitive, and the
/// swap through registers (a `swap` went through the stack).
#[inline(always)]
fn partition<const AXIS: usize>(refs: &mut [Ref], split: &Split) -> (usize, Extent, Extent) {
    let (mut mid, mut left, mut right) = (0, Extent::EMPTY, Extent::EMPTY);
    for i in 0..refs.len() {
        let r = refs[i];
        let c = r.b().center();
        if goes_left(c[AXIS], split) {
            refs[i] = refs[mid];
            refs[mid] = r;
            mid += 1;
            (left.lo, left.hi) = (left.lo.min(c), left.hi.max(c));
        } else {
            (right.lo, right.hi) = (right.lo.min(c), right.hi.max(c));
        }
    }
    (mid, left, right)
}

/// The boxes and counts of `refs` in the bins of each axis (in parallel chunks when there
/// are many: unions and counts do not depend on the grouping). All three axes are binned,
/// without a test per primitive; the bins of an axis that cannot split (see [`best_split`])
/// are never read. They are filled into `bins`, which must be empty: a small node's bins are
/// then filled in place, not copied out (1.7 kB, as much as binning a few primitives).
fn bin(refs: &[Ref], lo: Vec3A, scale: [f32; 3], bins: &mut Bins) {
    // A centroid's bin on each axis: `t = (c - lo) · scale`, clamped to [0, BINS - 1] and
    // truncated (on a usable axis `t` is in [0, BINS]; on another the clamp makes its NaN or
    // infinity a bin in range too).
    let scale_v = Vec3A::from_array(scale);
    let add = |bins: &mut Bins, r: &Ref| {
        let t = ((r.b().center() - lo) * scale_v)
            .max(Vec3A::ZERO)
            .min(Vec3A::splat((BINS - 1) as f32));
        for (axis, &t) in truncate(t)[..3].iter().enumerate() {
            let bin = t as usize & (BINS - 1);
            bins.bounds[axis][bin] = bins.bounds[axis][bin].union(r.b());
            bins.count[axis][bin] += 1;
        }
    };
    // A chunk's primitives alternate between two sets of bins, merged at the end: neighbours
    // in a mesh tend to fall in the same bin, and each one's update waited for the last one's
    // store. (The same unions grouped otherwise, as the parallel chunks are.) Small nodes keep
    // one set: the second's clearing and merging would cost more than it saves.
    let fill = |bins: &mut Bins, refs: &[Ref]| {
        if refs.len() < 64 {
            for r in refs {
                add(bins, r);
            }
            return;
        }
        let mut odd = Bins::EMPTY;
        let mut pairs = refs.chunks_exact(2);
        for p in &mut pairs {
            add(bins, &p[0]);
            add(&mut odd, &p[1]);
        }
        for r in pairs.remainder() {
            add(bins, r);
        }
        bins.merge_in(&odd);
    };
    if refs.len() < PARALLEL_PASS {
        fill(bins, refs);
        return;
    }
    *bins = refs
        .par_chunks(PARALLEL_PASS / 4)
        .map(|chunk| {
            let mut b = Bins::EMPTY;
            fill(&mut b, chunk);
            b
        })
        .reduce(|| Bins::EMPTY, Bins::merge);
}

/// Each lane of `t` (in [0, [`BINS`] - 1]) truncated to an integer, as `t as usize` would:
/// one instruction for the three lanes instead of a checked conversion each.
#[inline(always)]
fn truncate(t: Vec3A) -> [i32; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{__m128i, _mm_cvttps_epi32};
        // SAFETY: SSE2 is part of the x86-64 baseline, so the instruction always exists; the
        // two types are both 128 bits of plain data.
        unsafe { std::mem::transmute::<__m128i, [i32; 4]>(_mm_cvttps_epi32(t.into())) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let [x, y, z] = t.to_array();
        [x as i32, y as i32, z as i32, 0]
    }
}

/// The axis and bin boundary with the lowest SAH cost, if it beats a leaf.
///
/// With `skip_empty` (every primitive's box free of NaN) only the boundaries just above an
/// occupied bin are weighed: one above an empty bin splits the primitives as the boundary below
/// it does, into boxes of the same bits (a union with an empty bin changes no bit of a box
/// without NaN), so it weighs the same and cannot displace the first. A small node fills few
/// of its bins, and every bin boundary was weighed for each one.
fn best_split(refs: &[Ref], extent: &Extent, skip_empty: bool) -> Option<Split> {
    let leaf_cost = refs.len() as f32;
    let parent_area = extent.bounds.half_area().max(f32::MIN_POSITIVE);
    let (lo, hi) = (extent.lo, extent.hi);
    let usable = [0, 1, 2].map(|a| hi[a] > lo[a] && (hi[a] - lo[a]).is_finite());
    let scale = [0, 1, 2].map(|a| BINS as f32 / (hi[a] - lo[a]));
    let mut bins = Bins::EMPTY;
    bin(refs, lo, scale, &mut bins);
    struct Best {
        cost: f32,
        weighted: f32,
        split: Split,
    }
    let mut best: Option<Best> = None;
    // The boundary below bin `split` of `axis`, with `cnt` primitives in the box `left` below
    // it and `right_count` in `right` above, weighed against the best so far.
    let mut weigh =
        |axis: usize, split: usize, (left, cnt): (Aabb, u32), (right, right_count): (Aabb, u32)| {
            let weighted = left.half_area() * cnt as f32 + right.half_area() * right_count as f32;
            // The cost rises with `weighted` (a division by the same positive area, rounded),
            // so a split that weighs no less than the best one cannot cost less: only the
            // others pay for the division.
            if best.as_ref().is_some_and(|b| weighted >= b.weighted) {
                return;
            }
            let cost = TRAVERSAL_COST + weighted / parent_area;
            if best.as_ref().is_none_or(|b| cost < b.cost) {
                let s = Split {
                    axis,
                    bin: split,
                    lo: lo[axis],
                    scale: scale[axis],
                    left,
                    right,
                };
                best = Some(Best {
                    cost,
                    weighted,
                    split: s,
                });
            }
        };
    for axis in (0..3).filter(|&a| usable[a]) {
        let (bin_bounds, bin_count) = (&bins.bounds[axis], &bins.count[axis]);
        // The bins swept, as bits: the occupied ones, or all (then an empty bin's union
        // reaches the sums, as it must when a box has a NaN).
        let swept = if skip_empty {
            (0..BINS).fold(0u32, |m, b| m | u32::from(bin_count[b] != 0) << b)
        } else {
            (1 << BINS) - 1
        };
        // Sweep from the right (bins 1 and up), then from the left; the boundary above
        // swept bin `b` has the next swept one's sums on its right.
        let mut right_box = [Aabb::EMPTY; BINS];
        let mut right_count = [0u32; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        let mut down = swept & !1;
        while down != 0 {
            let b = (u32::BITS - 1 - down.leading_zeros()) as usize;
            down &= !(1 << b);
            acc = acc.union(bin_bounds[b]);
            cnt += bin_count[b];
            right_box[b] = acc;
            right_count[b] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        let mut up = swept;
        while up != 0 {
            let b = up.trailing_zeros() as usize;
            up &= up - 1;
            if up == 0 {
                break;
            }
            let next = up.trailing_zeros() as usize;
            acc = acc.union(bin_bounds[b]);
            cnt += bin_count[b];
            if cnt == 0 || right_count[next] == 0 {
                continue;
            }
            weigh(
                axis,
                b + 1,
                (acc, cnt),
                (right_box[next], right_count[next]),
            );
        }
    }
    match best {
        Some(b) if b.cost < leaf_cost || refs.len() > u16::MAX as usize => Some(b.split),
        _ => None,
    }
}

#[cfg(test)]
mod build_tests {
    use super::*;

    /// A fixed, irregular set of boxes (a 32-bit LCG), and the tree built over it: its leaf
    /// order and node boxes hashed. The expected value is the tree the per-axis build (before
    /// the single-pass binning) made, so the faster build makes the very same tree — and so the
    /// same triangle order for meshes.
    fn boxes(n: usize) -> Vec<Aabb> {
        let mut s = 12345u32;
        let mut next = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1u32 << 24) as f32
        };
        (0..n)
            .map(|i| {
                let c = Vec3A::new(next() * 10.0, next() * (1.0 + (i % 7) as f32), next() * 3.0);
                let h = Vec3A::new(next(), next(), next()) * 0.2;
                Aabb {
                    min: c - h,
                    max: c + h,
                }
            })
            .collect()
    }

    /// Weighing only the boundaries above occupied bins picks the split that weighing every
    /// boundary picks, bit for bit: on 20,000 random nodes of 5 to 200 boxes, their centroids
    /// clustered so that most bins are empty, some boxes flat or repeated.
    #[test]
    fn skipping_empty_bins_picks_the_same_split() {
        let mut s = 99u32;
        let mut next = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1u32 << 24) as f32
        };
        let mut splits = 0;
        for node in 0..20_000 {
            let n = 5 + (next() * 196.0) as usize;
            let clusters = 1 + (next() * 4.0) as usize;
            let centres: Vec<Vec3A> = (0..clusters)
                .map(|_| Vec3A::new(next(), next(), next()) * 10.0)
                .collect();
            let refs: Vec<Ref> = (0..n)
                .map(|i| {
                    let c = centres[i % clusters] + Vec3A::new(next(), next(), next()) * 0.01;
                    let h = Vec3A::new(next(), next() * f32::from(u8::from(node % 3 != 0)), next());
                    Ref::new(
                        Aabb {
                            min: c - h,
                            max: c + h,
                        },
                        i as u32,
                    )
                })
                .collect();
            let extent = Extent::of(&refs);
            let all = best_split(&refs, &extent, false);
            let occupied = best_split(&refs, &extent, true);
            let key = |s: &Option<Split>| {
                s.as_ref().map(|s| {
                    let b = [s.left.min, s.left.max, s.right.min, s.right.max];
                    (s.axis, s.bin, b.map(|v| v.to_array().map(f32::to_bits)))
                })
            };
            assert_eq!(key(&all), key(&occupied), "node {node}");
            splits += usize::from(all.is_some());
        }
        // Most nodes split (the comparison is not of two `None`s).
        assert!(splits > 15_000, "{splits} splits");
    }

    /// The node count and an FNV-1a hash of the leaf order and every node's box and fields.
    fn fingerprint(bvh: &Bvh) -> (usize, u64) {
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
        (bvh.node_count(), hash)
    }

    /// A build over boxes of which some have a NaN coordinate weighs every bin boundary, as the
    /// build before the occupied-bins sweep did: its tree is that build's (the hash computed
    /// with it, at f1f6024).
    #[test]
    fn a_build_over_nan_boxes_makes_the_tree_it_made() {
        let mut b = boxes(5000);
        for (i, x) in b.iter_mut().enumerate() {
            match i % 97 {
                0 => x.min.y = f32::NAN,
                1 => x.max.z = f32::NAN,
                _ => {}
            }
        }
        let got = fingerprint(&Bvh::build(&b));
        assert_eq!(got, (3165, 6_119_654_661_754_265_543));
    }

    #[test]
    fn the_build_makes_the_same_tree_as_before() {
        assert_eq!(
            fingerprint(&Bvh::build(&boxes(5000))),
            (3321, 11_504_996_692_599_852_930)
        );
    }

    /// The tree does not depend on the number of threads that build it: on 200,000 boxes
    /// (where the top nodes bin in parallel chunks and subtrees build in parallel) a pool of
    /// one thread, of two and of three make the same nodes, order and SAH cost; and it is the
    /// tree the first, index-gathering build made (its hash, computed with that build).
    #[test]
    fn the_tree_is_the_same_on_any_number_of_threads() {
        let b = boxes(200_000);
        let build = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| Bvh::build(&b))
        };
        let one = build(1);
        let expected = (134_039, 3_915_229_843_006_064_583);
        assert_eq!(fingerprint(&one), expected);
        for threads in [2, 3] {
            let many = build(threads);
            assert_eq!(fingerprint(&many), expected, "{threads} threads");
            assert_eq!(many.sah_cost().to_bits(), one.sah_cost().to_bits());
        }
    }
}
