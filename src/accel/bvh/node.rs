//! The CWBVH node test of the obvhs backend, in place of obvhs's `CwBvhNode::intersect_ray`
//! (see the module doc of [`super`] for why): conservative under rounding, honouring `t_min`.

use glam::{Vec3, Vec3A, Vec4};
use obvhs::cwbvh::node::{extract_byte64, CwBvhNode};

/// Largest magnitude used for a reciprocal direction component (for components that are zero or
/// nearly so). Finite, so that `0 · inv` is never NaN in the slab test; large enough that the slab
/// of a box up to ~10⁸ units across still spans every `t` that matters.
const MAX_INV_DIR: f32 = 1.0e30;

/// Relative widening of each slab interval: the slab test's rounding error (about 4 ulps of the
/// quantities it sums) and the builder's quantisation rounding (about 1 ulp of the node extent),
/// with margin.
const SLAB_SLACK: f32 = 8.0 * f32::EPSILON;
/// A ray prepared for the CWBVH node test.
pub(super) struct NodeRay {
    pub(super) o: Vec3A,
    /// Reciprocal direction, sign taken from the direction's sign bit, magnitude ≤ [`MAX_INV_DIR`].
    inv: Vec3A,
    /// Per axis: whether the direction's sign bit is set (then the near plane is the box's max).
    neg: [bool; 3],
    /// obvhs's child-ordering octant code, from the same sign bits.
    pub(super) oct_inv4: u32,
    t_min: f32,
}

impl NodeRay {
    #[inline]
    pub(super) fn new(o: Vec3, d: Vec3, t_min: f32) -> Self {
        let inv =
            d.to_array().map(|c| if c.abs() > 1.0 / MAX_INV_DIR { 1.0 / c } else { MAX_INV_DIR.copysign(c) });
        let neg = d.to_array().map(f32::is_sign_negative);
        // obvhs's encoding: each byte holds the bits of the axes the ray runs *up* (x = 4, y = 2, z = 1).
        let oct_inv4 = (if neg[0] { 0 } else { 0x0404_0404 })
            | (if neg[1] { 0 } else { 0x0202_0202 })
            | (if neg[2] { 0 } else { 0x0101_0101 });
        NodeRay { o: o.into(), inv: Vec3A::from_array(inv), neg, oct_inv4, t_min }
    }
}

/// Which of a CWBVH node's eight children `ray` enters within `[ray.t_min, t_max]`, as the hit
/// mask obvhs's `traverse!` expects (inner children in the top byte, leaf triangles in the low
/// 24 bits).
///
/// Slab test on the quantised child boxes (Ylitie et al. 2017), four children at a time,
/// with each slab interval widened by [`SLAB_SLACK`] times the magnitudes it was computed from,
/// so that rounding never culls a box the ray touches.
#[inline(always)]
pub(super) fn intersect_node(node: &CwBvhNode, ray: &NodeRay, t_max: f32) -> u32 {
    // Child plane q (0..=255 on the node grid) is at p + q·e, so its t is q·a + b.
    let a = node.compute_extent() * ray.inv;
    let b = (Vec3A::from(node.p) - ray.o) * ray.inv;
    let slack = (b.abs() + a.abs() * 255.0) * SLAB_SLACK;
    let (b_near, b_far) = (b - slack, b + slack);

    let (child_bits8, bit_index8) = node.get_child_and_index_bits(ray.oct_inv4);
    let t_min4 = Vec4::splat(ray.t_min);
    let t_max4 = Vec4::splat(t_max);

    // The near and far t of one axis for four children.
    #[inline(always)]
    fn slab(
        lo: &[u8; 8],
        hi: &[u8; 8],
        i: usize,
        neg: bool,
        a: f32,
        b_near: f32,
        b_far: f32,
    ) -> (Vec4, Vec4) {
        let q = |v: &[u8; 8]| Vec4::new(v[i] as f32, v[i + 1] as f32, v[i + 2] as f32, v[i + 3] as f32);
        let (near, far) = if neg { (q(hi), q(lo)) } else { (q(lo), q(hi)) };
        (near * a + Vec4::splat(b_near), far * a + Vec4::splat(b_far))
    }

    let mut hit_mask = 0;
    for i in [0, 4] {
        let (nx, fx) = slab(&node.child_min_x, &node.child_max_x, i, ray.neg[0], a.x, b_near.x, b_far.x);
        let (ny, fy) = slab(&node.child_min_y, &node.child_max_y, i, ray.neg[1], a.y, b_near.y, b_far.y);
        let (nz, fz) = slab(&node.child_min_z, &node.child_max_z, i, ray.neg[2], a.z, b_near.z, b_far.z);
        let near = nx.max(ny).max(nz).max(t_min4);
        let far = fx.min(fy).min(fz).min(t_max4);
        let mask = near.cmple(far).bitmask();
        for j in 0..4 {
            if mask & (1 << j) != 0 {
                hit_mask |= extract_byte64(child_bits8, i + j) << extract_byte64(bit_index8, i + j);
            }
        }
    }
    hit_mask
}
