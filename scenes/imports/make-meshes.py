#!/usr/bin/env python3
"""Writes torus.ply: a torus (major radius 1, minor radius 0.35, axis +y, 32 x 16 quads) as a
binary little-endian PLY with per-vertex normals and uvs (u around the axis, v around the
tube), the quads as 4-index polygons (Strata fan-triangulates them). Standard library only;
deterministic. The loader fuzzer (cli/tests/loader_fuzz.rs) damages this file too."""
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
