//! The light tree: a bounding volume hierarchy over the scene's lights that picks a light per
//! shading point with probability roughly proportional to what it contributes there (pbrt-v4
//! §12.6.3, `BVHLightSampler`; Conty Estevez and Kulla 2018, "Importance Sampling of Many
//! Lights with Adaptive Tree Splitting"; Cycles' light tree is the same idea).
//!
//! Every finite light gets [`LightBounds`]: a box around everything it can emit from, its power
//! `φ`, and an orientation cone — the axis `w` and half-angle `θ_o` that hold every emitting
//! normal, plus the emission spread `θ_e` beyond them (π/2 for surfaces that emit over their
//! hemisphere). A node bounds its subtree's lights. Seen from a point `p` with normal `n`, a
//! node's *importance* is
//!
//! `I = φ · cos θ' / d² · cos θ'_i`,
//!
//! where `d` is the distance to the box's centre (not below half its diagonal, so nodes that
//! contain `p` do not blow up), `θ'` is the smallest angle the cone can make with the direction
//! to `p` given the box's angular size `θ_b` (zero importance when even that is beyond
//! `θ_o + θ_e`), and `θ'_i` the smallest angle between `n` and the box (no `n`: 1). Both angles
//! are reduced by `θ_b`, so the importance is zero only where no light of the node can shine on
//! `p`'s side; it is therefore safe to skip those nodes (an unbiased estimator).
//!
//! Sampling walks from the root, choosing each child with probability proportional to its
//! importance and remapping `u` into the chosen interval (pbrt-v4 §A.1), so the probability of a
//! light is the product of the choices on its path. [`LightTree::pmf`] recomputes that product
//! along the light's stored *bit trail* (one bit per level: 0 = first child), which is what MIS
//! needs when a BSDF-sampled ray hits the light. Lights at infinity are not in the tree: each is
//! chosen with probability `1/(n_∞ + 1)` and the tree with the rest.
//!
//! The tree is built top-down with pbrt-v4's surface-area-orientation heuristic (SAOH): a split
//! of a node's lights along an axis into 12 buckets of centroids, costed by each side's
//! `φ · M_Ω · area`, where `M_Ω` is the solid angle of the cone's emission.

use glam::Vec3;

use std::f32::consts::{FRAC_PI_2, PI};

/// An orientation cone: axis `w` and the cosine of its half-angle (−1: every direction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    pub w: Vec3,
    pub cos_theta: f32,
}

impl Cone {
    /// Every direction.
    pub const ALL: Cone = Cone { w: Vec3::Z, cos_theta: -1.0 };

    /// The smallest cone holding both (pbrt-v4 §3.8.4, `Union(DirectionCone, DirectionCone)`).
    pub fn union(self, other: Cone) -> Cone {
        let theta_a = self.cos_theta.clamp(-1.0, 1.0).acos();
        let theta_b = other.cos_theta.clamp(-1.0, 1.0).acos();
        let theta_d = angle_between(self.w, other.w);
        if (theta_d + theta_b).min(PI) <= theta_a {
            return self;
        }
        if (theta_d + theta_a).min(PI) <= theta_b {
            return other;
        }
        let theta_o = (theta_a + theta_d + theta_b) / 2.0;
        if theta_o >= PI {
            return Cone::ALL;
        }
        // Rotate self's axis towards other's by θ_o − θ_a, about their common normal.
        let axis = self.w.cross(other.w);
        if axis.length_squared() == 0.0 {
            return Cone::ALL;
        }
        let k = axis.normalize();
        let (s, c) = (theta_o - theta_a).sin_cos();
        let w = self.w * c + k.cross(self.w) * s + k * k.dot(self.w) * (1.0 - c);
        Cone { w: w.normalize(), cos_theta: theta_o.cos() }
    }
}

/// The angle between unit vectors, accurate also when they are nearly parallel.
fn angle_between(a: Vec3, b: Vec3) -> f32 {
    if a.dot(b) < 0.0 {
        PI - 2.0 * ((a + b).length() / 2.0).clamp(-1.0, 1.0).asin()
    } else {
        2.0 * ((b - a).length() / 2.0).clamp(-1.0, 1.0).asin()
    }
}

/// What the tree knows of a light, or of a subtree's lights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBounds {
    /// A box around every point that can emit.
    pub lo: Vec3,
    pub hi: Vec3,
    /// Emitted power (the same luminance-weighted scalar as power-proportional selection).
    pub phi: f32,
    /// Every emitting normal (or, for a spot light, the central direction) lies in this cone.
    pub normals: Cone,
    /// Cosine of how far beyond the normal cone light leaves (π/2 for surfaces).
    pub cos_theta_e: f32,
    /// Emits on both sides of its normals.
    pub two_sided: bool,
}

/// `cos(max(0, a − b))` from the sines and cosines of `a` and `b` in [0, π].
#[inline]
fn cos_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        1.0
    } else {
        cos_a * cos_b + sin_a * sin_b
    }
}

/// `sin(max(0, a − b))` from the sines and cosines of `a` and `b` in [0, π].
#[inline]
fn sin_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        0.0
    } else {
        sin_a * cos_b - cos_a * sin_b
    }
}

#[inline]
fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

impl LightBounds {
    /// The bounds of two lights or subtrees together.
    pub fn union(&self, other: &LightBounds) -> LightBounds {
        if self.phi == 0.0 {
            return *other;
        }
        if other.phi == 0.0 {
            return *self;
        }
        LightBounds {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
            phi: self.phi + other.phi,
            normals: self.normals.union(other.normals),
            cos_theta_e: self.cos_theta_e.min(other.cos_theta_e),
            two_sided: self.two_sided || other.two_sided,
        }
    }

    fn centroid(&self) -> Vec3 {
        (self.lo + self.hi) * 0.5
    }

    /// The importance of these lights for a point `p` with normal `n` (`Vec3::ZERO`: none);
    /// zero only when none of them can shine on `p` (see the module doc).
    #[inline]
    pub fn importance(&self, p: Vec3, n: Vec3) -> f32 {
        Importance::new(self).at(p, n)
    }
}

/// The parts of [`LightBounds`] that [`LightBounds::importance`] reads, with what depends only
/// on the bounds (centre, squared bounding radius, the normal cone's sine) computed once per
/// tree node instead of at every shading point.
#[derive(Clone, Copy, Debug)]
struct Importance {
    centre: Vec3,
    /// Squared half-diagonal of the box (its bounding sphere's squared radius).
    r2: f32,
    phi: f32,
    axis: Vec3,
    cos_o: f32,
    sin_o: f32,
    cos_theta_e: f32,
    two_sided: bool,
}

impl Importance {
    fn new(b: &LightBounds) -> Importance {
        let half_diagonal = (b.hi - b.lo).length() * 0.5;
        let cos_o = b.normals.cos_theta;
        Importance {
            centre: b.centroid(),
            r2: half_diagonal * half_diagonal,
            phi: b.phi,
            axis: b.normals.w,
            cos_o,
            sin_o: safe_sqrt(1.0 - cos_o * cos_o),
            cos_theta_e: b.cos_theta_e,
            two_sided: b.two_sided,
        }
    }

    /// [`LightBounds::importance`].
    #[inline]
    fn at(&self, p: Vec3, n: Vec3) -> f32 {
        let pc = self.centre;
        let dist2 = p.distance_squared(pc);
        let d2 = dist2.max(self.r2);
        if d2 == 0.0 {
            // A point light at p itself: treat every direction as possible.
            return self.phi;
        }
        // The angle between the cone axis and the direction from the box to p.
        let wi = (p - pc).normalize_or_zero();
        let mut cos_w = self.axis.dot(wi);
        if self.two_sided {
            cos_w = cos_w.abs();
        }
        let sin_w = safe_sqrt(1.0 - cos_w * cos_w);
        // The box's angular radius seen from p (all directions when p is inside its sphere).
        let (sin_b, cos_b) = if dist2 <= self.r2 {
            (0.0, -1.0)
        } else {
            let s2 = self.r2 / dist2;
            (s2.sqrt(), safe_sqrt(1.0 - s2))
        };
        // θ' = max(0, θ_w − θ_o − θ_b).
        let (cos_o, sin_o) = (self.cos_o, self.sin_o);
        let cos_x = cos_sub_clamped(sin_w, cos_w, sin_o, cos_o);
        let sin_x = sin_sub_clamped(sin_w, cos_w, sin_o, cos_o);
        let cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
        if cos_p <= self.cos_theta_e {
            return 0.0;
        }
        let mut importance = self.phi * cos_p / d2;
        if n != Vec3::ZERO {
            // θ'_i = max(0, θ_i − θ_b), with θ_i between n and the direction to the box.
            let cos_i = n.dot(wi).abs();
            let sin_i = safe_sqrt(1.0 - cos_i * cos_i);
            importance *= cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
        }
        importance.max(0.0)
    }
}

/// A node: its bounds and, for an interior node, where its second child is (the first follows
/// it), for a leaf the light it holds.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Importance,
    leaf: bool,
    /// Interior: index of the second child. Leaf: the light's index in the light set.
    index: u32,
}

/// How deep a light's bit trail can go (bits of a `u64`).
const MAX_DEPTH: usize = 64;

/// Buckets per axis of the SAOH split.
const BUCKETS: usize = 12;

/// The light tree over the finite lights of a scene.
#[derive(Clone, Debug, Default)]
pub struct LightTree {
    nodes: Vec<Node>,
    /// Per light of the set: its path from the root (bit `d` set: second child at depth `d`),
    /// or `None` for lights not in the tree (at infinity, or emitting nothing).
    trails: Vec<Option<u64>>,
    /// How many lights at infinity share the selection with the tree.
    infinite: Vec<usize>,
}

impl LightTree {
    /// The tree over `bounds[i]` (`None`: light `i` is at infinity or emits nothing; those at
    /// infinity are listed in `infinite`).
    pub fn build(bounds: &[Option<LightBounds>], infinite: &[usize]) -> LightTree {
        let mut items: Vec<(u32, LightBounds)> = bounds
            .iter()
            .enumerate()
            .filter_map(|(i, b)| b.filter(|b| b.phi > 0.0).map(|b| (i as u32, b)))
            .collect();
        let mut tree =
            LightTree { nodes: Vec::new(), trails: vec![None; bounds.len()], infinite: infinite.to_vec() };
        if !items.is_empty() {
            tree.build_node(&mut items, 0, 0);
        }
        tree
    }

    /// Builds the subtree of `items` at `depth`, reached by `trail`; returns its node index.
    fn build_node(&mut self, items: &mut [(u32, LightBounds)], trail: u64, depth: usize) -> usize {
        let at = self.nodes.len();
        if items.len() == 1 {
            let (light, bounds) = items[0];
            self.nodes.push(Node { bounds: Importance::new(&bounds), leaf: true, index: light });
            self.trails[light as usize] = Some(trail);
            return at;
        }
        let bounds = items.iter().skip(1).fold(items[0].1, |acc, (_, b)| acc.union(b));
        self.nodes.push(Node { bounds: Importance::new(&bounds), leaf: false, index: 0 });
        let mid = split(items, &bounds, depth);
        let (first, second) = items.split_at_mut(mid);
        self.build_node(first, trail, depth + 1);
        let second_at = self.build_node(second, trail | (1u64 << depth), depth + 1);
        self.nodes[at].index = second_at as u32;
        at
    }

    /// Whether there is nothing to choose.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty() && self.infinite.is_empty()
    }

    /// Probability of choosing each light at infinity (the same for every point).
    #[inline]
    pub fn infinite_probability(&self) -> f32 {
        1.0 / (self.infinite.len() + usize::from(!self.nodes.is_empty())) as f32
    }

    /// Chooses a light for point `p` (normal `n`, or zero) with `u` in [0, 1): its index in the
    /// light set, its probability, and `u` remapped to [0, 1) for reuse. `None` when no light
    /// can shine on `p`.
    #[inline]
    pub fn choose(&self, u: f32, p: Vec3, n: Vec3) -> Option<(usize, f32, f32)> {
        let p_inf = self.infinite.len() as f32 * self.infinite_probability();
        if u < p_inf {
            let x = u / p_inf * self.infinite.len() as f32;
            let k = (x as usize).min(self.infinite.len() - 1);
            return Some((self.infinite[k], self.infinite_probability(), below_one(x - k as f32)));
        }
        if self.nodes.is_empty() {
            return None;
        }
        let mut u = below_one((u - p_inf) / (1.0 - p_inf));
        let mut pmf = 1.0 - p_inf;
        let mut node = 0;
        loop {
            let nd = &self.nodes[node];
            if nd.leaf {
                if node > 0 || nd.bounds.at(p, n) > 0.0 {
                    return Some((nd.index as usize, pmf, u));
                }
                return None;
            }
            let (a, b) = (node + 1, nd.index as usize);
            let ia = self.nodes[a].bounds.at(p, n);
            let ib = self.nodes[b].bounds.at(p, n);
            if ia + ib <= 0.0 {
                return None;
            }
            let pa = ia / (ia + ib);
            if u < pa {
                u = below_one(u / pa);
                pmf *= pa;
                node = a;
            } else {
                u = below_one((u - pa) / (1.0 - pa));
                pmf *= 1.0 - pa;
                node = b;
            }
        }
    }

    /// The probability with which [`LightTree::choose`] picks light `light` at `p` (normal `n`).
    #[inline]
    pub fn pmf(&self, light: usize, p: Vec3, n: Vec3) -> f32 {
        if self.infinite.contains(&light) {
            return self.infinite_probability();
        }
        let Some(mut trail) = self.trails.get(light).copied().flatten() else { return 0.0 };
        let p_inf = self.infinite.len() as f32 * self.infinite_probability();
        let mut pmf = 1.0 - p_inf;
        let mut node = 0;
        loop {
            let nd = &self.nodes[node];
            if nd.leaf {
                return if node > 0 || nd.bounds.at(p, n) > 0.0 { pmf } else { 0.0 };
            }
            let (a, b) = (node + 1, nd.index as usize);
            let ia = self.nodes[a].bounds.at(p, n);
            let ib = self.nodes[b].bounds.at(p, n);
            if ia + ib <= 0.0 {
                return 0.0;
            }
            let pa = ia / (ia + ib);
            if trail & 1 == 0 {
                pmf *= pa;
                node = a;
            } else {
                pmf *= 1.0 - pa;
                node = b;
            }
            trail >>= 1;
        }
    }

    /// How many nodes the tree has (for tests and statistics).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
}

/// `x` kept below 1 (the remapped `u` of a choice must stay in [0, 1)).
#[inline]
fn below_one(x: f32) -> f32 {
    x.clamp(0.0, 1.0 - f32::EPSILON / 2.0)
}

/// The solid angle of emission of a cone of normals `θ_o` spreading `θ_e` beyond (pbrt-v4's
/// `M_Ω` of the SAOH).
fn cone_measure(b: &LightBounds) -> f32 {
    let theta_o = b.normals.cos_theta.clamp(-1.0, 1.0).acos();
    let theta_e = b.cos_theta_e.clamp(-1.0, 1.0).acos();
    let theta_w = (theta_o + theta_e).min(PI);
    let (sin_o, cos_o) = theta_o.sin_cos();
    2.0 * PI * (1.0 - cos_o)
        + FRAC_PI_2
            * (2.0 * theta_w * sin_o - (theta_o - 2.0 * theta_w).cos() - 2.0 * theta_o * sin_o + cos_o)
}

/// Surface area of a box (a point or flat box counts its faces, possibly zero).
fn surface_area(lo: Vec3, hi: Vec3) -> f32 {
    let d = hi - lo;
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

/// SAOH cost of a side of a split along `axis` of a node whose box diagonal is `diag`.
fn cost(b: &LightBounds, diag: Vec3, axis: usize) -> f32 {
    // Long thin nodes split across their long side are penalised (pbrt-v4's K_r).
    let kr = if diag[axis] > 0.0 { diag.max_element() / diag[axis] } else { 1.0 };
    b.phi * cone_measure(b) * kr * surface_area(b.lo, b.hi).max(f32::MIN_POSITIVE)
}

/// Reorders `items` and returns where the second child's lights start (in 1..len): the
/// cheapest SAOH bucket split over the three axes, or halves by count when no split is
/// possible (equal centroids) or the trail is about to run out of bits.
fn split(items: &mut [(u32, LightBounds)], bounds: &LightBounds, depth: usize) -> usize {
    let n = items.len();
    let halves = |items: &mut [(u32, LightBounds)]| {
        let axis = {
            let (lo, hi) = centroid_box(items);
            (hi - lo).max_position()
        };
        items.select_nth_unstable_by(n / 2, |a, b| a.1.centroid()[axis].total_cmp(&b.1.centroid()[axis]));
        n / 2
    };
    // Leave room for a balanced split of what is left below this depth.
    if depth + (usize::BITS - n.leading_zeros()) as usize + 1 >= MAX_DEPTH {
        return halves(items);
    }
    let (clo, chi) = centroid_box(items);
    let diag = bounds.hi - bounds.lo;
    let mut best: Option<(f32, usize, f32)> = None; // (cost, axis, split coordinate)
    for axis in 0..3 {
        let (lo, hi) = (clo[axis], chi[axis]);
        if hi <= lo {
            continue;
        }
        let bucket_of = |c: f32| (((c - lo) / (hi - lo) * BUCKETS as f32) as usize).min(BUCKETS - 1);
        let mut buckets: [Option<LightBounds>; BUCKETS] = [None; BUCKETS];
        for (_, b) in items.iter() {
            let k = bucket_of(b.centroid()[axis]);
            buckets[k] = Some(buckets[k].map_or(*b, |acc| acc.union(b)));
        }
        for cut in 1..BUCKETS {
            let side = |range: std::ops::Range<usize>| {
                buckets[range]
                    .iter()
                    .flatten()
                    .fold(None::<LightBounds>, |acc, b| Some(acc.map_or(*b, |a| a.union(b))))
            };
            let (Some(a), Some(b)) = (side(0..cut), side(cut..BUCKETS)) else { continue };
            let c = cost(&a, diag, axis) + cost(&b, diag, axis);
            if best.is_none_or(|(bc, _, _)| c < bc) {
                best = Some((c, axis, lo + (hi - lo) * cut as f32 / BUCKETS as f32));
            }
        }
    }
    let Some((_, axis, at)) = best else { return halves(items) };
    let bucket_edge = |b: &LightBounds| {
        let (lo, hi) = (clo[axis], chi[axis]);
        let k = (((b.centroid()[axis] - lo) / (hi - lo) * BUCKETS as f32) as usize).min(BUCKETS - 1);
        lo + (hi - lo) * k as f32 / BUCKETS as f32 >= at
    };
    // Partition by bucket (the same rule that built the buckets, so both sides are non-empty).
    let mut first = 0;
    for i in 0..n {
        if !bucket_edge(&items[i].1) {
            items.swap(i, first);
            first += 1;
        }
    }
    if first == 0 || first == n {
        return halves(items);
    }
    first
}

/// The box of the lights' centroids.
fn centroid_box(items: &[(u32, LightBounds)]) -> (Vec3, Vec3) {
    items.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), (_, b)| {
        let c = b.centroid();
        (lo.min(c), hi.max(c))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(p: Vec3, phi: f32) -> LightBounds {
        LightBounds { lo: p, hi: p, phi, normals: Cone::ALL, cos_theta_e: 0.0, two_sided: false }
    }

    #[test]
    fn cone_union_holds_both_cones() {
        let a = Cone { w: Vec3::Z, cos_theta: 0.9 };
        let b = Cone { w: Vec3::X, cos_theta: 0.95 };
        let u = a.union(b);
        let half = u.cos_theta.acos();
        for (c, w) in [(a, Vec3::Z), (b, Vec3::X)] {
            // Each cone's axis plus its half-angle stays inside the union.
            assert!(angle_between(u.w, w) + c.cos_theta.acos() <= half + 1e-5, "{u:?}");
        }
        assert_eq!(a.union(Cone::ALL), Cone::ALL);
        assert_eq!(a.union(a), a);
    }

    #[test]
    fn probabilities_along_the_tree_sum_to_one() {
        let lights: Vec<Option<LightBounds>> = (0..37)
            .map(|i| Some(point(Vec3::new(i as f32 * 0.7, (i % 5) as f32, (i % 3) as f32), 1.0 + i as f32)))
            .collect();
        let tree = LightTree::build(&lights, &[]);
        assert_eq!(tree.node_count(), 2 * 37 - 1);
        let p = Vec3::new(3.0, 9.0, -2.0);
        let total: f32 = (0..37).map(|i| tree.pmf(i, p, Vec3::Y)).sum();
        assert!((total - 1.0).abs() < 1e-5, "{total}");
    }

    #[test]
    fn a_light_behind_a_one_sided_emitter_is_never_chosen() {
        // A light facing +y only, seen from below: importance zero.
        let facing_up = LightBounds {
            lo: Vec3::new(-1.0, 0.0, -1.0),
            hi: Vec3::new(1.0, 0.0, 1.0),
            phi: 1.0,
            normals: Cone { w: Vec3::Y, cos_theta: 1.0 },
            cos_theta_e: 0.0,
            two_sided: false,
        };
        assert_eq!(facing_up.importance(Vec3::new(0.0, -2.0, 0.0), Vec3::ZERO), 0.0);
        assert!(facing_up.importance(Vec3::new(0.0, 2.0, 0.0), Vec3::ZERO) > 0.0);
        // Grazing from the side but above the plane: still possible.
        assert!(facing_up.importance(Vec3::new(5.0, 0.01, 0.0), Vec3::ZERO) > 0.0);
        let two = LightBounds { two_sided: true, ..facing_up };
        assert!(two.importance(Vec3::new(0.0, -2.0, 0.0), Vec3::ZERO) > 0.0);
    }
}
