#!/usr/bin/env python3
"""Writes chart.obj: a resolution chart in the plane z = 0, facing +z (counter-clockwise).

A Siemens star (36 white wedges, radius 0.62, centre (0, 0.3)) whose spokes get thinner than a
pixel towards the centre, and five groups of vertical bars 4, 2, 1.5, 1 and 0.75 pixels wide
(at 256 pixels across 2 units) along the bottom: the 1-spp box render aliases both (jagged
spokes, moire in the centre, bars that merge or beat), the filtered supersampled one does not.
"""
import math

PX = 2.0 / 256.0
verts, faces = [], []


def tri(a, b, c):
    base = len(verts)
    verts.extend([a, b, c])
    faces.append((base + 1, base + 2, base + 3))


def quad(x0, y0, x1, y1):
    tri((x0, y0), (x1, y0), (x1, y1))
    tri((x0, y0), (x1, y1), (x0, y1))


cx, cy, r, n = 0.0, 0.3, 0.62, 36
for k in range(n):
    a0 = 2 * math.pi * k / n
    a1 = 2 * math.pi * (k + 0.5) / n
    tri((cx, cy), (cx + r * math.cos(a0), cy + r * math.sin(a0)), (cx + r * math.cos(a1), cy + r * math.sin(a1)))

x = -0.92
for width_px in [4, 2, 1.5, 1, 0.75]:
    w = width_px * PX
    for i in range(5):
        quad(x, -0.9, x + w, -0.45)
        x += 2 * w
    x += 10 * PX
# A slanted edge (5 degrees off vertical) for edge-spread comparisons.
tri((0.55, -0.9), (0.95, -0.9), (0.95, -0.45))
tri((0.55, -0.9), (0.95, -0.45), (0.55 + 0.45 * math.tan(math.radians(5)), -0.45))

with open("chart.obj", "w") as f:
    f.write("# Resolution chart written by make-chart.py\n")
    for (vx, vy) in verts:
        f.write(f"v {vx:.6f} {vy:.6f} 0\n")
    for (a, b, c) in faces:
        f.write(f"f {a} {b} {c}\n")
