//! Shape tessellation: quads, disks, tubes, boxes and icospheres as triangle meshes (the
//! icosphere by repeated midpoint subdivision projected onto the sphere; pbrt-v4 §6 keeps
//! analytic shapes, Strata traces triangles only, see ARCHITECTURE.md "Spheres are icospheres").

use glam::{Vec2, Vec3};

use super::TriangleMesh;

/// A quad `v0 v1 v2 v3` as triangles (v0,v1,v2), (v0,v2,v3): front normal `(v1−v0)×(v2−v0)`.
pub fn quad(v: &[Vec3]) -> TriangleMesh {
    let mut m = TriangleMesh::new(v.to_vec(), vec![[0, 1, 2], [0, 2, 3]]);
    m.uvs = Some(vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)]);
    m
}

/// A disk of `radius` around `center` facing `normal`, as a fan of `segments` triangles (the
/// polygon's area is `(n/2π)·sin(2π/n)` of the circle's: 1 − 1.0·10⁻⁴ for 256 segments).
pub fn disk(center: Vec3, normal: Vec3, radius: f32, segments: u32) -> TriangleMesh {
    let frame = super::Frame::from_normal(normal.normalize());
    let mut positions = vec![center];
    let mut uvs = vec![Vec2::splat(0.5)];
    for i in 0..segments {
        let phi = std::f32::consts::TAU * i as f32 / segments as f32;
        let (s, c) = phi.sin_cos();
        positions.push(center + (frame.s * c + frame.t * s) * radius);
        uvs.push(Vec2::new(0.5 + 0.5 * c, 0.5 + 0.5 * s));
    }
    let indices = (0..segments).map(|i| [0, 1 + i, 1 + (i + 1) % segments]).collect();
    let mut m = TriangleMesh::new(positions, indices);
    m.uvs = Some(uvs);
    m
}

/// An open tube (a line light's emitter): a cylinder of `radius` around the segment
/// `from → to`, `segments` facets around, outward-facing; its area element is `r dφ · ℓ dt`,
/// so area sampling is exactly uniform sampling of the line parameter `t` and the angle `φ`.
pub fn tube(from: Vec3, to: Vec3, radius: f32, segments: u32) -> TriangleMesh {
    let axis = to - from;
    let frame = super::Frame::from_normal(axis.normalize());
    let mut positions = Vec::with_capacity(2 * segments as usize);
    let mut normals = Vec::with_capacity(2 * segments as usize);
    for i in 0..segments {
        let phi = std::f32::consts::TAU * i as f32 / segments as f32;
        let (s, c) = phi.sin_cos();
        let n = frame.s * c + frame.t * s;
        positions.extend([from + n * radius, to + n * radius]);
        normals.extend([n, n]);
    }
    let mut indices = Vec::with_capacity(2 * segments as usize);
    for i in 0..segments {
        let (a, b) = (2 * i, 2 * ((i + 1) % segments));
        // Wound so that (v1 − v0) × (v2 − v0) points outwards.
        indices.push([a, b, b + 1]);
        indices.push([a, b + 1, a + 1]);
    }
    let mut m = TriangleMesh::new(positions, indices);
    m.normals = Some(vec![normals]);
    m
}

/// The cube `[−1, 1]³` with outward-facing triangles, flat-shaded (24 vertices).
pub fn unit_box() -> TriangleMesh {
    let mut positions = Vec::with_capacity(24);
    let mut indices = Vec::with_capacity(12);
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = Vec3::from_array(std::array::from_fn(|i| if i == axis { sign } else { 0.0 }));
            // Two tangents with t1 × t2 = n, so the face winds outwards.
            let t1 = Vec3::from_array(std::array::from_fn(|i| if i == (axis + 1) % 3 { 1.0 } else { 0.0 }));
            let t2 = n.cross(t1);
            let base = positions.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                positions.push(n + t1 * a + t2 * b);
            }
            indices.push([base, base + 1, base + 2]);
            indices.push([base, base + 2, base + 3]);
        }
    }
    TriangleMesh::new(positions, indices)
}

/// An icosphere: an icosahedron subdivided `level` times and projected onto the sphere, with
/// smooth normals.
pub fn sphere(center: Vec3, radius: f32, level: u32) -> TriangleMesh {
    let t = (1.0 + 5.0f32.sqrt()) / 2.0;
    let mut verts: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoint = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, verts: &mut Vec<Vec3>| -> u32 {
            *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                verts.push(((verts[a as usize] + verts[b as usize]) * 0.5).normalize());
                verts.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = mid(a, b, &mut verts);
            let bc = mid(b, c, &mut verts);
            let ca = mid(c, a, &mut verts);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let normals = verts.clone();
    let positions = verts.iter().map(|n| center + *n * radius).collect();
    let mut m = TriangleMesh::new(positions, faces);
    m.normals = Some(vec![normals]);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_faces_point_outwards() {
        let b = unit_box();
        for t in &b.indices {
            let [a, c, d] = t.map(|i| b.positions[0][i as usize]);
            let n = (c - a).cross(d - a);
            let centre = (a + c + d) / 3.0;
            assert!(n.dot(centre) > 0.0);
        }
        assert_eq!(b.len(), 12);
    }

    #[test]
    fn sphere_area_converges() {
        let s = sphere(Vec3::ZERO, 2.0, 5);
        let p = &s.positions[0];
        let area: f32 = s
            .indices
            .iter()
            .map(|t| {
                0.5 * (p[t[1] as usize] - p[t[0] as usize])
                    .cross(p[t[2] as usize] - p[t[0] as usize])
                    .length()
            })
            .sum();
        let exact = 4.0 * std::f32::consts::PI * 4.0;
        assert!((area / exact - 1.0).abs() < 2e-3, "{area} vs {exact}");
    }
}
