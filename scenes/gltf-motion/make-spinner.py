#!/usr/bin/env python3
"""Writes spinner.glb: an animated glTF 2.0 asset with its own materials, for scene.toml.

One unit cube mesh [-1, 1]^3 (24 vertices with face normals, 36 indices) placed by five nodes:
- `floor` (white, rough dielectric), still;
- `post` (steel: metallic 1, roughness 0.3), still, under the hub;
- `hub` at (0, 1.1, 0), no mesh, turning about +z through 0, 45 and 90 degrees at 0, 0.5 and
  1 s (rotation, LINEAR: slerp between keys);
- `arm` (orange, metallic 0, roughness 0.5), the hub's child, reaching from it along +x:
  it sweeps a quarter circle and blurs along the arc;
- `slider` (blue rough dielectric), translated along +x by 0.9 over 0..1 s (LINEAR): a straight
  streak.
Standard library only; deterministic. The loader fuzzer (cli/tests/loader_fuzz.rs) damages the
file, so it also reaches the material and animation readers."""
import json
import math
import struct

# The cube: 6 faces x 4 vertices, counter-clockwise seen from outside.
pos, nrm, idx = [], [], []
for axis in range(3):
    for sign in (1.0, -1.0):
        n = [0.0, 0.0, 0.0]
        n[axis] = sign
        u, v = [0.0] * 3, [0.0] * 3
        u[(axis + 1) % 3] = 1.0
        v[(axis + 2) % 3] = sign
        base = len(pos)
        for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos.append([n[i] + a * u[i] + b * v[i] for i in range(3)])
            nrm.append(n)
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]

times = [0.0, 0.5, 1.0]
rot = []
for t in times:
    half = math.radians(90.0 * t) / 2  # quaternion (x, y, z, w) about +z
    rot.append([0.0, 0.0, math.sin(half), math.cos(half)])
slide_times = [0.0, 1.0]
slide = [[-1.2, 0.3, 0.6], [-0.3, 0.3, 0.6]]

blob = b""
views, accessors = [], []


def add(values, fmt, count, kind, ctype, target=None, bounds=False):
    global blob
    data = b"".join(struct.pack("<" + fmt, *(v if isinstance(v, list) else [v])) for v in values)
    view = {"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)}
    if target:
        view["target"] = target
    views.append(view)
    blob += data + b"\0" * (-len(data) % 4)
    acc = {"bufferView": len(views) - 1, "componentType": ctype, "count": count, "type": kind}
    if bounds:
        acc["min"] = [min(v[i] for v in values) for i in range(3)]
        acc["max"] = [max(v[i] for v in values) for i in range(3)]
    accessors.append(acc)
    return len(accessors) - 1


FLOAT, USHORT = 5126, 5123
p = add(pos, "3f", len(pos), "VEC3", FLOAT, 34962, bounds=True)
n = add(nrm, "3f", len(nrm), "VEC3", FLOAT, 34962)
i = add(idx, "H", len(idx), "SCALAR", USHORT, 34963)
t_rot = add(times, "f", len(times), "SCALAR", FLOAT)
accessors[t_rot].update(min=[times[0]], max=[times[-1]])
v_rot = add(rot, "4f", len(rot), "VEC4", FLOAT)
t_slide = add(slide_times, "f", len(slide_times), "SCALAR", FLOAT)
accessors[t_slide].update(min=[slide_times[0]], max=[slide_times[-1]])
v_slide = add(slide, "3f", len(slide), "VEC3", FLOAT)


def material(name, color, metallic, roughness):
    return {"name": name, "pbrMetallicRoughness": {"baseColorFactor": color + [1.0],
            "metallicFactor": metallic, "roughnessFactor": roughness}}


materials = [material("white", [0.8, 0.8, 0.8], 0.0, 1.0), material("orange", [0.9, 0.35, 0.08], 0.0, 0.5),
             material("blue", [0.15, 0.3, 0.75], 0.0, 0.5), material("steel", [0.75, 0.75, 0.78], 1.0, 0.3)]
meshes = [{"name": m["name"], "primitives": [{"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": k}]}
          for k, m in enumerate(materials)]
nodes = [
    {"name": "floor", "mesh": 0, "translation": [0, -0.05, 0], "scale": [2.5, 0.05, 1.6]},
    {"name": "post", "mesh": 3, "translation": [0, 0.55, -0.15], "scale": [0.06, 0.55, 0.06]},
    {"name": "hub", "translation": [0, 1.1, 0], "children": [3]},
    {"name": "arm", "mesh": 1, "translation": [0.6, 0, 0], "scale": [0.6, 0.07, 0.07]},
    {"name": "slider", "mesh": 2, "translation": slide[0], "scale": [0.3, 0.3, 0.3]},
]
doc = {
    "asset": {"version": "2.0", "generator": "scenes/gltf-motion/make-spinner.py"},
    "scene": 0,
    "scenes": [{"nodes": [0, 1, 2, 4]}],
    "nodes": nodes,
    "meshes": meshes,
    "materials": materials,
    "accessors": accessors,
    "bufferViews": views,
    "buffers": [{"byteLength": len(blob)}],
    "animations": [{"name": "spin and slide",
                    "samplers": [{"input": t_rot, "output": v_rot, "interpolation": "LINEAR"},
                                 {"input": t_slide, "output": v_slide, "interpolation": "LINEAR"}],
                    "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}},
                                 {"sampler": 1, "target": {"node": 4, "path": "translation"}}]}],
}
js = json.dumps(doc, separators=(",", ":")).encode()
js += b" " * (-len(js) % 4)
glb = b"glTF" + struct.pack("<II", 2, 12 + 8 + len(js) + 8 + len(blob))
glb += struct.pack("<I", len(js)) + b"JSON" + js + struct.pack("<I", len(blob)) + b"BIN\0" + blob
open("spinner.glb", "wb").write(glb)
