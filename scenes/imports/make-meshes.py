#!/usr/bin/env python3
"""Writes torus.ply and stack.glb.

torus.ply: a torus (major radius 1, minor radius 0.35, axis +y, 32 x 16 quads) as a
binary little-endian PLY with per-vertex normals and uvs (u around the axis, v around the
tube), the quads as 4-index polygons (Strata fan-triangulates them). Standard library only;
deterministic.

stack.glb: a binary glTF 2.0 file with one flat-shaded unit cube mesh (no normals, 36
unindexed vertices) placed three times by a node hierarchy: a root node (TRS: translation,
rotation about y, scale) with a child cube node given by a matrix and a grandchild by TRS, so
both transform forms and their nesting are exercised. The loader fuzzer
(cli/tests/loader_fuzz.rs) damages both files."""
import json
import math
import struct

R, r, NU, NV = 1.0, 0.35, 32, 16
verts, faces = [], []
for i in range(NU + 1):
    a = 2 * math.pi * i / NU
    for j in range(NV + 1):
        b = 2 * math.pi * j / NV
        n = (math.cos(a) * math.cos(b), math.sin(b), math.sin(a) * math.cos(b))
        p = (R * math.cos(a) + r * n[0], r * n[1], R * math.sin(a) + r * n[2])
        verts.append(p + n + (i / NU, j / NV))
for i in range(NU):
    for j in range(NV):
        k = i * (NV + 1) + j
        # Counter-clockwise seen from outside: the front is the outward side.
        faces.append((k, k + 1, k + NV + 2, k + NV + 1))

header = (
    "ply\nformat binary_little_endian 1.0\ncomment written by make-meshes.py\n"
    f"element vertex {len(verts)}\n"
    + "".join(f"property float {c}\n" for c in ("x", "y", "z", "nx", "ny", "nz", "u", "v"))
    + f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n"
)
out = bytearray(header.encode())
for v in verts:
    out += struct.pack("<8f", *v)
for f in faces:
    out += struct.pack("<B4i", 4, *f)
open("torus.ply", "wb").write(out)


# stack.glb: a cube [-0.5, 0.5]^3 (12 triangles, counter-clockwise from outside).
cube = []
for axis in range(3):
    for sign in (-1.0, 1.0):
        u, v = (axis + 1) % 3, (axis + 2) % 3
        corners = []
        for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            p = [0.0, 0.0, 0.0]
            p[axis], p[u], p[v] = 0.5 * sign, 0.5 * a, 0.5 * b * sign
            corners.append(p)
        for t in ((0, 1, 2), (0, 2, 3)):
            cube.extend(corners[i] for i in t)
bin_ = b"".join(struct.pack("<3f", *p) for p in cube)
s2 = math.sqrt(0.5)
doc = {
    "asset": {"version": "2.0", "generator": "scenes/imports/make-meshes.py"},
    "buffers": [{"byteLength": len(bin_)}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(bin_)}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(cube), "type": "VEC3",
                   "min": [-0.5] * 3, "max": [0.5] * 3}],
    "meshes": [{"name": "cube", "primitives": [{"attributes": {"POSITION": 0}}]}],
    "nodes": [
        {"name": "base", "mesh": 0, "translation": [-1.7, 0.0, 0.3], "rotation": [0.0, math.sin(0.3), 0.0, math.cos(0.3)],
         "scale": [0.9, 0.7, 0.9], "children": [1]},
        {"name": "middle", "mesh": 0, "matrix": [s2, 0, -s2, 0, 0, 1, 0, 0, s2, 0, s2, 0, 0, 0.9, 0, 1], "children": [2]},
        {"name": "top", "mesh": 0, "translation": [0.0, 0.8, 0.0], "scale": [0.6, 0.6, 0.6]},
    ],
    "scenes": [{"nodes": [0]}],
    "scene": 0,
}
js = json.dumps(doc, separators=(",", ":")).encode()
js += b" " * (-len(js) % 4)
bin_ += b"\0" * (-len(bin_) % 4)
glb = b"glTF" + struct.pack("<II", 2, 12 + 8 + len(js) + 8 + len(bin_))
glb += struct.pack("<I", len(js)) + b"JSON" + js + struct.pack("<I", len(bin_)) + b"BIN\0" + bin_
open("stack.glb", "wb").write(glb)
