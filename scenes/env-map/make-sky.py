#!/usr/bin/env python3
"""Writes sky.hdr: a 128x64 lat-long sky (Radiance RGBE), generated so it can be shipped freely.

A blue gradient overhead, a warm horizon, a small bright sun 35 degrees above the horizon, and
a dim brown ground. Mapping as Strata reads it: u = (pi + atan2(x, -z)) / 2pi, v = acos(y) / pi."""
import math
import pathlib
import struct

W, H = 128, 64
sun_dir = (math.cos(math.radians(35)) * math.sin(math.radians(40)), math.sin(math.radians(35)),
           -math.cos(math.radians(35)) * math.cos(math.radians(40)))


def radiance(x, y, z):
    if y < 0:
        return (0.12, 0.09, 0.06)
    t = y ** 0.5
    sky = (0.9 * (1 - t) + 0.25 * t, 0.85 * (1 - t) + 0.45 * t, 0.75 * (1 - t) + 1.0 * t)
    cos_sun = x * sun_dir[0] + y * sun_dir[1] + z * sun_dir[2]
    if cos_sun > math.cos(math.radians(3)):
        return (400.0, 360.0, 300.0)
    glow = 2.0 * max(0.0, cos_sun) ** 64
    return tuple(c + glow for c in sky)


def rgbe(r, g, b):
    m = max(r, g, b)
    if m < 1e-32:
        return bytes((0, 0, 0, 0))
    mant, exp = math.frexp(m)
    scale = mant * 256.0 / m
    return bytes((int(r * scale), int(g * scale), int(b * scale), exp + 128))


out = bytearray(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n" + f"-Y {H} +X {W}\n".encode())
for j in range(H):
    theta = math.pi * (j + 0.5) / H
    for i in range(W):
        phi = 2 * math.pi * (i + 0.5) / W - math.pi
        x, y, z = math.sin(theta) * math.sin(phi), math.cos(theta), -math.sin(theta) * math.cos(phi)
        out += rgbe(*radiance(x, y, z))
(pathlib.Path(__file__).parent / "sky.hdr").write_bytes(bytes(out))
