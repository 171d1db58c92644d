//! Tests of the obvhs backend: analytic hits, watertightness, motion, agreement with brute force.

use std::collections::HashMap;
use std::f32::consts::{FRAC_1_SQRT_2, FRAC_PI_2};

use glam::Quat;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::*;
use crate::geometry::motion::box_corners;
use crate::geometry::{InstanceMotion, Object, QuatDecomposition, TimeRange, TriangleMesh};

fn object(mesh: u32, placement: Placement, time_range: TimeRange) -> Object {
    Object::mesh(mesh, placement, time_range)
}

/// One world-space mesh, existing at all times.
fn world(mesh: TriangleMesh) -> Geometry {
    Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![mesh].into(),
        objects: vec![object(0, Placement::World, TimeRange::FULL)],
    }
}

fn build(g: &Geometry) -> BvhAccel {
    BvhAccel::build(g).expect("build")
}

fn ray(o: Vec3, d: Vec3, time: f32) -> Ray {
    Ray::new(o, d, time)
}

/// The world-space point of `hit` from its barycentrics, through the shared geometry code.
fn hit_point(g: &Geometry, hit: &Hit, time: f32) -> Vec3 {
    let [a, b, c] = g.world_triangle(hit.geom_id, hit.prim_id, time);
    a * (1.0 - hit.u - hit.v) + b * hit.u + c * hit.v
}

/// The 12-triangle surface of a box.
fn box_mesh(lo: Vec3, hi: Vec3) -> TriangleMesh {
    // Corner i has x = hi if i & 4, y = hi if i & 2, z = hi if i & 1.
    let faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
    let indices = faces.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
    TriangleMesh::new(box_corners(lo, hi).to_vec(), indices)
}

/// A quad `[x0, x0+1] × [0, 1]` at height `z` for each time step (two triangles).
fn moving_quad(steps: &[(f32, f32)]) -> TriangleMesh {
    let positions = steps
        .iter()
        .map(|&(x, z)| {
            vec![
                Vec3::new(x, 0.0, z),
                Vec3::new(x + 1.0, 0.0, z),
                Vec3::new(x + 1.0, 1.0, z),
                Vec3::new(x, 1.0, z),
            ]
        })
        .collect();
    TriangleMesh {
        positions,
        normals: None,
        uvs: None,
        colors: None,
        tangents: None,
        alphas: None,
        alpha_mask: None,
        indices: vec![[0, 1, 2], [0, 2, 3]],
    }
}

/// The closed surface of the cube `[-n/2, n/2]³` split into `n × n` quads per face, with shared
/// (welded) vertices at integer coordinates, so positions and edge midpoints are exact.
fn lattice_cube(n: i32) -> TriangleMesh {
    let mut index: HashMap<[i32; 3], u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    let mut vertex = |p: [i32; 3]| {
        *index.entry(p).or_insert_with(|| {
            positions.push(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) - Vec3::splat(n as f32 / 2.0));
            positions.len() as u32 - 1
        })
    };
    for axis in 0..3 {
        for side in [0, n] {
            for i in 0..n {
                for j in 0..n {
                    let at = |di: i32, dj: i32| {
                        let mut p = [0; 3];
                        p[axis] = side;
                        p[(axis + 1) % 3] = i + di;
                        p[(axis + 2) % 3] = j + dj;
                        p
                    };
                    let q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)].map(&mut vertex);
                    indices.push([q[0], q[1], q[2]]);
                    indices.push([q[0], q[2], q[3]]);
                }
            }
        }
    }
    TriangleMesh::new(positions, indices)
}

/// A unit icosphere (the scene loader's), with welded vertices and no shading normals.
fn icosphere(levels: u32) -> TriangleMesh {
    let mut m = crate::geometry::shapes::sphere(Vec3::ZERO, 1.0, levels);
    m.normals = None;
    m
}

fn unit_vector(rng: &mut Pcg64Mcg) -> Vec3 {
    let z = rng.random_range(-1.0f32..1.0);
    let phi = rng.random_range(0.0f32..std::f32::consts::TAU);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

#[test]
fn single_triangle_analytic_hit_miss_and_bounds() {
    let tri = vec![Vec3::new(0.0, 0.0, 2.0), Vec3::new(1.0, 0.0, 2.0), Vec3::new(0.0, 1.0, 2.0)];
    let g = world(TriangleMesh::new(tri, vec![[0, 1, 2]]));
    let a = build(&g);
    assert_eq!(a.backend(), Backend::Bvh);

    // Straight up at (0.2, 0.3): t = 2, u = 0.2 (weight of v1), v = 0.3 (weight of v2).
    let h = a.intersect(&ray(Vec3::new(0.2, 0.3, 0.0), Vec3::Z, 0.5)).expect("hit");
    assert_eq!((h.geom_id, h.prim_id), (0, 0));
    assert!((h.t - 2.0).abs() < 1e-6 && (h.u - 0.2).abs() < 1e-6 && (h.v - 0.3).abs() < 1e-6, "{h:?}");

    // From behind (double-sided), with an unnormalised direction: t scales with 1/|d|.
    let h = a.intersect(&ray(Vec3::new(0.2, 0.3, 4.0), Vec3::new(0.0, 0.0, -4.0), 0.5)).expect("back hit");
    assert!((h.t - 0.5).abs() < 1e-6 && (h.u - 0.2).abs() < 1e-6 && (h.v - 0.3).abs() < 1e-6, "{h:?}");

    // Oblique: from (0.1, 0.1, 0) towards (0.5, 0.25, 2).
    let d = Vec3::new(0.4, 0.15, 2.0);
    let h = a.intersect(&ray(Vec3::new(0.1, 0.1, 0.0), d, 0.5)).expect("oblique hit");
    assert!((h.t - 1.0).abs() < 1e-6 && (h.u - 0.5).abs() < 1e-6 && (h.v - 0.25).abs() < 1e-6, "{h:?}");

    // Misses: beyond the hypotenuse, left of the triangle, pointing away.
    for (o, d) in [
        (Vec3::new(0.6, 0.6, 0.0), Vec3::Z),
        (Vec3::new(-0.1, 0.5, 0.0), Vec3::Z),
        (Vec3::new(0.2, 0.3, 0.0), -Vec3::Z),
        (Vec3::new(0.2, 0.3, 3.0), Vec3::Z),
    ] {
        assert_eq!(a.intersect(&ray(o, d, 0.5)), None, "{o} {d}");
        assert!(!a.occluded(&ray(o, d, 0.5)));
    }

    // The interval is (t_min, t_max]: a hit at exactly t_max counts, at exactly t_min does not.
    let base = ray(Vec3::new(0.2, 0.3, 0.0), Vec3::Z, 0.5);
    for (t_min, t_max, expect) in
        [(0.0, 1.99, false), (0.0, 2.0, true), (1.99, 2.01, true), (2.0, 3.0, false), (2.01, 9.0, false)]
    {
        let r = Ray { t_min, t_max, ..base };
        assert_eq!(a.intersect(&r).is_some(), expect, "[{t_min}, {t_max}]");
        assert_eq!(a.occluded(&r), expect, "[{t_min}, {t_max}]");
    }
}

#[test]
fn negative_zero_directions_and_very_close_hits() {
    // obvhs's own node test misses both of these (see the module docs).
    let tri = vec![Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
    let g = world(TriangleMesh::new(tri, vec![[0, 1, 2]]));
    let a = build(&g);
    for d in [-Vec3::Z, Vec3::new(-0.0, -0.0, -1.0), Vec3::new(-0.0, 0.0, -2.0)] {
        let h = a.intersect(&ray(Vec3::new(0.1, 0.1, 3.0), d, 0.0)).expect("hit with -0.0 components");
        assert!((h.t * d.length() - 3.0).abs() < 1e-6);
    }
    let h = a.intersect(&ray(Vec3::new(0.1, 0.1, 5e-5), -Vec3::Z, 0.0)).expect("hit at t = 5e-5");
    assert!((h.t - 5e-5).abs() < 1e-9);
    assert!(a.occluded(&ray(Vec3::new(0.1, 0.1, 1e-6), -Vec3::Z, 0.0)));
}

/// Fires `n` rays from inside the closed `mesh`, from `origin(k, rng)` for ray `k`, in random
/// directions and aimed exactly at its vertices, edge midpoints and points along its edges,
/// and checks that every one hits it at a point `on_surface` accepts and that `occluded`
/// agrees.
fn assert_watertight(
    name: &str,
    mesh: &TriangleMesh,
    rng: &mut Pcg64Mcg,
    n: usize,
    mut origin: impl FnMut(usize, &mut Pcg64Mcg) -> Vec3,
    on_surface: impl Fn(Vec3) -> bool,
) {
    let a = build(&world(mesh.clone()));
    let verts = &mesh.positions[0];
    for k in 0..n {
        let o = origin(k, rng);
        let tri = mesh.indices[rng.random_range(0..mesh.len())];
        let (i, j) = (tri[rng.random_range(0..3)] as usize, tri[rng.random_range(0..3)] as usize);
        let d = match k % 4 {
            0 => unit_vector(rng),
            1 => verts[i] - o,
            // An edge midpoint (a vertex if i == j).
            2 => (verts[i] + verts[j]) * 0.5 - o,
            _ => verts[i].lerp(verts[j], rng.random::<f32>()) - o,
        };
        let r = ray(o, d, 0.5);
        let h = a.intersect(&r).unwrap_or_else(|| panic!("ray {k} escaped the {name}: {r:?}"));
        let p = r.at(h.t);
        assert!(on_surface(p), "ray {k}: hit at {p} (radius {}) is not on the {name}", p.length());
        assert!(a.occluded(&r), "ray {k}: occluded disagrees");
    }
}

/// Every ray from inside a closed mesh hits it, including rays aimed exactly at vertices and
/// edges shared by several triangles.
#[test]
fn closed_meshes_are_watertight() {
    let mut rng = Pcg64Mcg::seed_from_u64(0x5eed_0001);
    const N: usize = 100_000;

    // Lattice cube [-4, 4]³: integer vertices, half-integer edge midpoints, both exact.
    let lattice_point = |k: usize, rng: &mut Pcg64Mcg| match k % 3 {
        // Lattice points inside: ray directions through vertices are exact integers.
        0 => Vec3::new(
            rng.random_range(-3..=3) as f32,
            rng.random_range(-3..=3) as f32,
            rng.random_range(-3..=3) as f32,
        ),
        _ => Vec3::new(
            rng.random_range(-3.99..3.99),
            rng.random_range(-3.99..3.99),
            rng.random_range(-3.99..3.99),
        ),
    };
    let on_cube = |p: Vec3| (p.abs().max_element() - 4.0).abs() < 1e-4;
    assert_watertight("cube", &lattice_cube(8), &mut rng, N, lattice_point, on_cube);

    // Icosphere: 20·4⁴ = 5120 triangles; its faces are at least 0.99 from the centre.
    let inside = |k: usize, rng: &mut Pcg64Mcg| {
        if k.is_multiple_of(10) {
            Vec3::ZERO
        } else {
            unit_vector(rng) * rng.random_range(0.0f32..0.9)
        }
    };
    let on_sphere = |p: Vec3| (0.99..=1.0001).contains(&p.length());
    assert_watertight("sphere", &icosphere(4), &mut rng, N, inside, on_sphere);
}

#[test]
fn deforming_mesh_is_hit_where_the_interpolated_mesh_is() {
    // Three steps at t = 0, 0.5, 1: x offset 0 → 2 → 6, height 1 → 2 → 0.
    let g = world(moving_quad(&[(0.0, 1.0), (2.0, 2.0), (6.0, 0.0)]));
    let a = build(&g);
    let up = |x: f32, time: f32| ray(Vec3::new(x, 0.5, -5.0), Vec3::Z, time);
    // (time, x offset, height) of the linearly interpolated quad.
    for (time, x0, z) in
        [(0.0, 0.0, 1.0), (0.25, 1.0, 1.5), (0.5, 2.0, 2.0), (0.75, 4.0, 1.0), (1.0, 6.0, 0.0)]
    {
        for x in [x0 + 0.01, x0 + 0.5, x0 + 0.99] {
            let h = a.intersect(&up(x, time)).unwrap_or_else(|| panic!("miss at time {time}, x {x}"));
            assert!((h.t - (z + 5.0)).abs() < 1e-5, "time {time}: t = {}", h.t);
            let p = hit_point(&g, &h, time);
            assert!((p - Vec3::new(x, 0.5, z)).length() < 1e-5, "time {time}: hit at {p}");
        }
        for x in [x0 - 0.01, x0 + 1.01] {
            assert_eq!(a.intersect(&up(x, time)), None, "time {time}, x {x}");
            assert!(!a.occluded(&up(x, time)));
        }
    }
}

#[test]
fn time_range_limits_existence_and_spreads_steps() {
    // A static quad that exists for [0.25, 0.75) only.
    let range = TimeRange { start: 0.25, end: 0.75 };
    let quad = TriangleMesh::new(
        vec![
            Vec3::new(-9.0, -9.0, 1.0),
            Vec3::new(9.0, -9.0, 1.0),
            Vec3::new(9.0, 9.0, 1.0),
            Vec3::new(-9.0, 9.0, 1.0),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    let g = Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![quad].into(),
        objects: vec![object(0, Placement::World, range)],
    };
    let a = build(&g);
    for (time, expect) in [
        (0.1, false),
        (0.2499, false),
        (0.25, true),
        (0.5, true),
        (0.7499, true),
        (0.75, false),
        (0.8, false),
    ] {
        let r = ray(Vec3::ZERO, Vec3::Z, time);
        assert_eq!(a.intersect(&r).is_some(), expect, "time {time}");
        assert_eq!(a.occluded(&r), expect, "time {time}");
    }

    // Two steps spread over [0.25, 0.75): at time 0.375 the quad is a quarter of the way from
    // x = 0 to x = 2, so it covers [0.5, 1.5].
    let g = Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![moving_quad(&[(0.0, 1.0), (2.0, 1.0)])].into(),
        objects: vec![object(0, Placement::World, range)],
    };
    let a = build(&g);
    let up = |x: f32, time: f32| ray(Vec3::new(x, 0.5, 0.0), Vec3::Z, time);
    assert!(a.intersect(&up(0.51, 0.375)).is_some() && a.intersect(&up(1.49, 0.375)).is_some());
    assert!(a.intersect(&up(0.49, 0.375)).is_none() && a.intersect(&up(1.51, 0.375)).is_none());
    let h = a.intersect(&up(0.75, 0.375)).unwrap();
    assert!((hit_point(&g, &h, 0.375) - Vec3::new(0.75, 0.5, 1.0)).length() < 1e-5);
}

#[test]
fn instance_translation_keys() {
    let quad = moving_quad(&[(0.0, 0.0)]);
    let keys = [Vec3::ZERO, Vec3::new(4.0, 0.0, 2.0)];
    let motions = [
        InstanceMotion::Matrices(keys.map(Affine3A::from_translation).to_vec()),
        InstanceMotion::Quaternions(
            keys.map(|t| QuatDecomposition::from_trs(t, Quat::IDENTITY, Vec3::ONE)).to_vec(),
        ),
    ];
    for motion in motions {
        let g = Geometry {
            spheres: Vec::new(),
            segments: Vec::new(),
            disks: Vec::new(),
            meshes: vec![quad.clone()].into(),
            objects: vec![object(0, Placement::Instance(Box::new(motion)), TimeRange::FULL)],
        };
        let a = build(&g);
        // At time 0.5 the quad is translated by (2, 0, 1): x in [2, 3] at height 1.
        let h = a.intersect(&ray(Vec3::new(2.5, 0.5, -5.0), Vec3::Z, 0.5)).expect("hit");
        assert!((h.t - 6.0).abs() < 1e-5, "t = {}", h.t);
        assert!((hit_point(&g, &h, 0.5) - Vec3::new(2.5, 0.5, 1.0)).length() < 1e-5);
        assert!(a.intersect(&ray(Vec3::new(1.9, 0.5, -5.0), Vec3::Z, 0.5)).is_none());
        // At time 0 and 1, the keys themselves.
        assert!((a.intersect(&ray(Vec3::new(0.5, 0.5, -5.0), Vec3::Z, 0.0)).unwrap().t - 5.0).abs() < 1e-5);
        assert!((a.intersect(&ray(Vec3::new(4.5, 0.5, -5.0), Vec3::Z, 1.0)).unwrap().t - 7.0).abs() < 1e-5);
    }
}

/// A bar of length 2 along +x spins 90° about y. Half-way, quaternion keys put its tip at the
/// 45° position at full length; matrix keys (entry-wise lerp) at length 2·cos 45°.
#[test]
fn instance_rotation_quaternion_vs_matrix_keys() {
    let (len, w) = (2.0, 0.1);
    let bar = box_mesh(Vec3::new(0.0, -w, -w), Vec3::new(len, w, w));
    let spin = Quat::from_rotation_y(FRAC_PI_2); // x → −z
    let quat = InstanceMotion::Quaternions(vec![
        QuatDecomposition::default(),
        QuatDecomposition::from_trs(Vec3::ZERO, spin, Vec3::ONE),
    ]);
    let matrix = InstanceMotion::Matrices(vec![Affine3A::IDENTITY, Affine3A::from_quat(spin)]);
    let g = Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![bar].into(),
        objects: vec![
            object(0, Placement::Instance(Box::new(quat)), TimeRange::FULL),
            object(0, Placement::Instance(Box::new(matrix)), TimeRange::FULL),
        ],
    };
    let only = |i: usize| Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: g.meshes.clone(),
        objects: vec![g.objects[i].clone()],
    };
    let (gq, gm) = (only(0), only(1));
    let (aq, am) = (build(&gq), build(&gm));
    let diag = Vec3::new(FRAC_1_SQRT_2, 0.0, -FRAC_1_SQRT_2);

    // Along the 45° line towards the pivot: the bar's end face.
    let r = ray(diag * 5.0, -diag, 0.5);
    let hq = aq.intersect(&r).expect("quaternion bar");
    let hm = am.intersect(&r).expect("matrix bar");
    assert!((hq.t - (5.0 - len)).abs() < 1e-4, "quaternion tip at {}", 5.0 - hq.t);
    assert!((hm.t - (5.0 - len * FRAC_1_SQRT_2)).abs() < 1e-4, "matrix tip at {}", 5.0 - hm.t);
    assert!((hit_point(&gq, &hq, 0.5) - diag * len).length() < 1e-4);
    assert!((hit_point(&gm, &hm, 0.5) - diag * len * FRAC_1_SQRT_2).length() < 1e-4);

    // Straight down at radius 1.9 on the 45° line: only the full-length bar is there.
    let down = ray(diag * 1.9 + Vec3::Y * 5.0, -Vec3::Y, 0.5);
    let h = aq.intersect(&down).expect("quaternion bar from above");
    assert!((h.t - (5.0 - w)).abs() < 1e-4);
    assert!(am.intersect(&down).is_none() && !am.occluded(&down));

    // At the keys both agree: tip at (2, 0, 0) at time 0 and (0, 0, −2) at time 1.
    for (time, tip) in [(0.0, Vec3::new(len, 0.0, 0.0)), (1.0, Vec3::new(0.0, 0.0, -len))] {
        let r = ray(tip * 2.5, -tip, time);
        for a in [&aq, &am] {
            assert!((a.intersect(&r).unwrap().t - 1.5).abs() < 1e-4, "time {time}");
        }
    }

    // Both together: the closest is the quaternion bar, object 0.
    let both = build(&g);
    let h = both.intersect(&r).unwrap();
    assert_eq!(h.geom_id, 0);
    assert!((h.t - hq.t).abs() < 1e-6);
}

#[test]
fn closest_hit_across_objects_and_shared_meshes() {
    let cube = box_mesh(Vec3::splat(-0.5), Vec3::splat(0.5));
    let wall = TriangleMesh::new(
        vec![Vec3::new(3.0, -5.0, -5.0), Vec3::new(3.0, 5.0, -5.0), Vec3::new(3.0, 0.0, 5.0)],
        vec![[0, 1, 2]],
    );
    let at = |x: f32| {
        Placement::Instance(Box::new(InstanceMotion::Static(Affine3A::from_translation(Vec3::new(
            x, 0.0, 0.0,
        )))))
    };
    let g = Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![cube, TriangleMesh::new(vec![], vec![]), wall].into(),
        objects: vec![
            object(0, at(10.0), TimeRange::FULL),
            object(0, at(4.5), TimeRange::FULL),
            object(1, Placement::World, TimeRange::FULL), // no triangles: skipped
            object(2, Placement::World, TimeRange::FULL), // the wall at x = 3
            object(0, at(7.0), TimeRange::FULL),
            object(0, at(1.5), TimeRange { start: 0.6, end: 1.0 }), // nearest, but only late
        ],
    };
    let a = build(&g);
    assert_eq!(a.blas.iter().flatten().count(), 2, "the shared cube is built once");

    let r = |time: f32| ray(Vec3::new(-1.0, 0.1, 0.2), Vec3::X, time);
    let h = a.intersect(&r(0.3)).unwrap();
    assert_eq!((h.geom_id, h.t), (3, 4.0));
    let h = a.intersect(&r(0.7)).unwrap();
    assert_eq!(h.geom_id, 5);
    assert!((h.t - 2.0).abs() < 1e-6);
    assert!((hit_point(&g, &h, 0.7) - Vec3::new(1.0, 0.1, 0.2)).length() < 1e-6);
    // Behind the wall: the cube at 4.5 (faces at x = 4, 5), then at 7 (faces at 6.5, 7.5).
    let h = a.intersect(&Ray { t_min: 4.5, ..r(0.3) }).unwrap();
    assert_eq!(h.geom_id, 1);
    assert!((h.t - 5.0).abs() < 1e-6);
    let h = a.intersect(&Ray { t_min: 5.5, ..r(0.3) }).unwrap();
    assert_eq!((h.geom_id, h.t), (1, 6.0), "exit face of the same cube");
    // The near bound is exclusive: from t_min = 6 the next cube's entry face at 7.5.
    let h = a.intersect(&Ray { t_min: 6.0, ..r(0.3) }).unwrap();
    assert_eq!((h.geom_id, h.t), (4, 7.5));
    assert!(a.intersect(&Ray { t_max: 3.9, ..r(0.3) }).is_none());
    assert!(!a.occluded(&Ray { t_max: 3.9, ..r(0.3) }));
    assert!(a.occluded(&Ray { t_max: 4.0, ..r(0.3) }));
}

#[test]
fn empty_geometry_misses_everything() {
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let empty_mesh = Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![TriangleMesh::new(vec![], vec![])].into(),
        objects: vec![object(0, Placement::World, TimeRange::FULL)],
    };
    let unused = Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![box_mesh(Vec3::ZERO, Vec3::ONE)].into(),
        objects: vec![],
    };
    for g in [Geometry::default(), empty_mesh, unused] {
        let a = build(&g);
        for _ in 0..100 {
            let r = ray(unit_vector(&mut rng), unit_vector(&mut rng), rng.random());
            assert_eq!(a.intersect(&r), None);
            assert!(!a.occluded(&r));
        }
    }
}

/// A random scene of static, moving and deforming objects: the BVH's answer equals a brute-force
/// loop over every triangle in world space, and `occluded` agrees with `intersect`.
#[test]
fn random_rays_match_brute_force() {
    let mut rng = Pcg64Mcg::seed_from_u64(0x5eed_0002);
    let v = |rng: &mut Pcg64Mcg, s: f32| {
        Vec3::new(rng.random_range(-s..s), rng.random_range(-s..s), rng.random_range(-s..s))
    };
    let mut meshes = vec![icosphere(1), box_mesh(Vec3::splat(-0.5), Vec3::new(0.5, 2.0, 0.3))];
    // A deforming soup of triangles (3 steps).
    let soup: Vec<Vec3> = (0..60).map(|_| v(&mut rng, 6.0)).collect();
    let steps = (0..3).map(|_| soup.iter().map(|&p| p + v(&mut rng, 0.5)).collect()).collect();
    meshes.push(TriangleMesh {
        positions: steps,
        normals: None,
        uvs: None,
        colors: None,
        tangents: None,
        alphas: None,
        alpha_mask: None,
        indices: (0..20).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect(),
    });
    let mut objects = vec![object(2, Placement::World, TimeRange::FULL)];
    for i in 0..30 {
        let key = |rng: &mut Pcg64Mcg| {
            QuatDecomposition::from_trs(
                v(rng, 5.0),
                Quat::from_axis_angle(unit_vector(rng), rng.random_range(0.0..3.0)),
                Vec3::splat(rng.random_range(0.3..1.5)),
            )
        };
        let motion = match i % 3 {
            0 => InstanceMotion::Static(key(&mut rng).to_affine()),
            1 => InstanceMotion::Matrices((0..3).map(|_| key(&mut rng).to_affine()).collect()),
            _ => InstanceMotion::Quaternions((0..2).map(|_| key(&mut rng)).collect()),
        };
        let start = if i % 4 == 0 { rng.random_range(0.0..0.5) } else { 0.0 };
        let end = if i % 4 == 0 { start + 0.5 } else { 1.0 };
        objects.push(object(i % 2, Placement::Instance(Box::new(motion)), TimeRange { start, end }));
    }
    let g = Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: meshes.into(),
        objects,
    };
    let a = build(&g);

    let brute = |r: &Ray| {
        let mut best: Option<Hit> = None;
        let sheared = ShearedRay::new(r.o, r.d);
        for (i, o) in g.objects.iter().enumerate() {
            if !o.time_range.contains(r.time) {
                continue;
            }
            for prim in 0..g.meshes.get(o.mesh_id().unwrap()).len() as u32 {
                let tri = g.world_triangle(i as u32, prim, r.time);
                let t_max = best.map_or(r.t_max, |h| h.t);
                if let Some((t, u, v)) = intersect_triangle(&sheared, &tri, r.t_min, t_max) {
                    best = Some(Hit { t, geom_id: i as u32, prim_id: prim, u, v });
                }
            }
        }
        best
    };
    let near_edge = |h: &Hit| h.u.min(h.v).min(1.0 - h.u - h.v) < 1e-4;

    let (mut hits, mut edge_cases) = (0, 0);
    for k in 0..10_000 {
        let mut r = ray(v(&mut rng, 8.0), unit_vector(&mut rng) * rng.random_range(0.5..2.0), rng.random());
        if k % 2 == 0 {
            r.t_min = rng.random_range(0.0..2.0);
            r.t_max = r.t_min + rng.random_range(0.0..10.0);
        }
        let (got, want) = (a.intersect(&r), brute(&r));
        assert_eq!(a.occluded(&r), got.is_some(), "ray {k}: occluded disagrees with intersect");
        match (got, want) {
            (Some(x), Some(y)) => {
                hits += 1;
                assert!(
                    (x.t - y.t).abs() <= 1e-4 * x.t.max(1.0),
                    "ray {k}: t {} vs brute force {}",
                    x.t,
                    y.t
                );
                if (x.geom_id, x.prim_id) != (y.geom_id, y.prim_id) {
                    // Only a tie (a shared edge, or touching objects) may pick another triangle.
                    assert!(
                        near_edge(&x) || (x.t - y.t).abs() <= 1e-5 * x.t.max(1.0),
                        "ray {k}: {x:?} vs {y:?}"
                    );
                    edge_cases += 1;
                }
            }
            (None, None) => {}
            (x, y) => {
                // Rounding differs between object and world space: only grazing hits may differ.
                let h = x.or(y).unwrap();
                assert!(near_edge(&h), "ray {k}: {x:?} vs brute force {y:?}");
                edge_cases += 1;
            }
        }
    }
    assert!(hits > 2_000, "too few hits ({hits}) to mean anything");
    assert!(edge_cases < 20, "{edge_cases} edge cases");
}

/// Issue 10: the backend traverses the world's geometry, not a copy of it: `build_shared`
/// keeps one more reference to the same `Geometry`, dropped with the accelerator.
#[test]
fn build_shared_keeps_a_reference_not_a_copy() {
    let geometry = std::sync::Arc::new(world(crate::geometry::shapes::unit_box()));
    let accel = BvhAccel::build_shared(&geometry).unwrap();
    assert!(std::sync::Arc::ptr_eq(&accel.geometry, &geometry));
    assert_eq!(std::sync::Arc::strong_count(&geometry), 2);
    let hit = accel.intersect(&ray(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z, 0.5)).expect("the box is hit");
    assert_eq!(hit.geom_id, 0);
    drop(accel);
    assert_eq!(std::sync::Arc::strong_count(&geometry), 1);
}
