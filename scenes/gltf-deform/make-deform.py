#!/usr/bin/env python3
"""Writes deform.glb: a glTF 2.0 asset that deforms over its first second, for scene.toml.

- `floor` (white), a still 4 x 4 square at y = 0;
- `finger` (orange), a square tube 0.3 wide and 1.6 tall at x = -0.8, skinned to two joints:
  `root` at its foot and `tip` 0.8 up, which turns 0 -> 90 degrees about +z over 0..1 s (LINEAR).
  Rings below y = 0.6 follow the root, above 1.0 the tip, between they blend linearly: the
  upper half bends over and blurs along its arc;
- `stretch` (blue), a 0.6 cube at x = 0.8 with one morph target raising its top face by 0.6,
  its weight 0 -> 1 over 0..1 s (LINEAR): the top blurs into a straight streak upwards.
No NORMAL: flat-shaded, as the importer's face normals per time step. Standard library only;
deterministic."""
import json
import math
import struct

blob = b""
views, accessors = [], []


def add(values, fmt, kind, ctype, bounds=False):
    global blob
    data = b"".join(struct.pack("<" + fmt, *(v if isinstance(v, list) else [v])) for v in values)
    views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
    blob += data + b"\0" * (-len(data) % 4)
    acc = {"bufferView": len(views) - 1, "componentType": ctype, "count": len(values), "type": kind}
    if bounds:
        k = len(values[0])
        acc["min"] = [min(v[i] for v in values) for i in range(k)]
        acc["max"] = [max(v[i] for v in values) for i in range(k)]
    accessors.append(acc)
    return len(accessors) - 1


FLOAT, UBYTE, USHORT = 5126, 5121, 5123

# The floor.
floor_p = add([[-2, 0, 2], [2, 0, 2], [2, 0, -2], [-2, 0, -2]], "3f", "VEC3", FLOAT, bounds=True)
floor_i = add([0, 1, 2, 0, 2, 3], "H", "SCALAR", USHORT)

# The finger: rings of 4 corners (counter-clockwise seen from above) at 9 heights, in the bind
# pose's world space (the spec's skinned vertices are in the space the inverse bind matrices
# expect: here the joints' bind-pose world transforms are translations).
X, H, RINGS = -0.8, 0.15, 9
corners = [(-H, H), (H, H), (H, -H), (-H, -H)]
fp, fj, fw, fi = [], [], [], []
for r in range(RINGS):
    y = 1.6 * r / (RINGS - 1)
    tip = min(1.0, max(0.0, (y - 0.6) / 0.4))
    for cx, cz in corners:
        fp.append([X + cx, y, cz])
        fj.append([0, 1, 0, 0])
        fw.append([1.0 - tip, tip, 0.0, 0.0])
for r in range(RINGS - 1):
    for c in range(4):
        a, b = r * 4 + c, r * 4 + (c + 1) % 4
        fi += [a, a + 4, b + 4, a, b + 4, b]
top = (RINGS - 1) * 4
fi += [top, top + 1, top + 2, top, top + 2, top + 3]
finger_p = add(fp, "3f", "VEC3", FLOAT, bounds=True)
finger_j = add(fj, "4B", "VEC4", UBYTE)
finger_w = add(fw, "4f", "VEC4", FLOAT)
finger_i = add(fi, "H", "SCALAR", USHORT)
# Inverse bind matrices (column-major): the inverses of root at (X, 0, 0) and tip at (X, 0.8, 0).
ibm = [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -X, 0, 0, 1], [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -X, -0.8, 0, 1]]
ibm_a = add(ibm, "16f", "MAT4", FLOAT)

# The stretching cube: 8 corners, the target raising the top four by 0.6.
cube = [[x, y, z] for y in (-0.3, 0.3) for z in (0.3, -0.3) for x in (-0.3, 0.3)]
# Vertex k = x + 2 z + 4 y (x, z, y in {0, 1} for the two values above).
ci = []
for a, b, c, d in [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]:
    ci += [a, b, c, a, c, d]
cube_p = add(cube, "3f", "VEC3", FLOAT, bounds=True)
cube_t = add([[0.0, 0.6 if p[1] > 0 else 0.0, 0.0] for p in cube], "3f", "VEC3", FLOAT, bounds=True)
cube_i = add(ci, "H", "SCALAR", USHORT)

times = add([0.0, 1.0], "f", "SCALAR", FLOAT)
accessors[times].update(min=[0.0], max=[1.0])
half = math.radians(90.0) / 2
turn = add([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, math.sin(half), math.cos(half)]], "4f", "VEC4", FLOAT)
weights = add([0.0, 1.0], "f", "SCALAR", FLOAT)


def material(name, color):
    return {"name": name, "pbrMetallicRoughness": {"baseColorFactor": color + [1.0],
            "metallicFactor": 0.0, "roughnessFactor": 0.6}}


doc = {
    "asset": {"version": "2.0", "generator": "strata scenes/gltf-deform/make-deform.py"},
    "scene": 0,
    "scenes": [{"nodes": [0, 1, 2, 4]}],
    "nodes": [
        {"name": "floor", "mesh": 0},
        {"name": "finger", "mesh": 1, "skin": 0},
        {"name": "root", "translation": [X, 0.0, 0.0], "children": [3]},
        {"name": "tip", "translation": [0.0, 0.8, 0.0]},
        {"name": "stretch", "mesh": 2, "translation": [0.8, 0.3, 0.2]},
    ],
    "skins": [{"name": "finger", "joints": [2, 3], "inverseBindMatrices": ibm_a, "skeleton": 2}],
    "meshes": [
        {"name": "floor", "primitives": [{"attributes": {"POSITION": floor_p}, "indices": floor_i, "material": 0}]},
        {"name": "finger", "primitives": [{"attributes": {"POSITION": finger_p, "JOINTS_0": finger_j,
                                           "WEIGHTS_0": finger_w}, "indices": finger_i, "material": 1}]},
        {"name": "stretch", "primitives": [{"attributes": {"POSITION": cube_p}, "indices": cube_i,
                                            "targets": [{"POSITION": cube_t}], "material": 2}],
         "weights": [0.0]},
    ],
    "materials": [material("white", [0.8, 0.8, 0.8]), material("orange", [0.9, 0.35, 0.08]),
                  material("blue", [0.15, 0.3, 0.75])],
    "animations": [{"name": "bend and stretch",
                    "samplers": [{"input": times, "output": turn, "interpolation": "LINEAR"},
                                 {"input": times, "output": weights, "interpolation": "LINEAR"}],
                    "channels": [{"sampler": 0, "target": {"node": 3, "path": "rotation"}},
                                 {"sampler": 1, "target": {"node": 4, "path": "weights"}}]}],
    "buffers": [{"byteLength": len(blob)}],
    "bufferViews": views,
    "accessors": accessors,
}
js = json.dumps(doc, separators=(",", ":")).encode()
js += b" " * (-len(js) % 4)
glb = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(js) + 8 + len(blob))
glb += struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(blob), 0x004E4942) + blob
with open("deform.glb", "wb") as f:
    f.write(glb)
