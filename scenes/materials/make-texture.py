#!/usr/bin/env python3
"""Writes texture.png (128 x 64, 8-bit sRGB): a hue sweep from left to right, darker towards the
bottom, with a grid every 16 pixels -- a test card for Strata's image textures (bilinear
lookup, sRGB decoding, uv orientation: the red end is u = 0, the bright row is v = 1).
Standard library only (zlib, struct); deterministic."""
import colorsys
import struct
import zlib

W, H = 128, 64


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


rows = []
for y in range(H):
    row = bytearray([0])  # filter: none
    for x in range(W):
        r, g, b = colorsys.hsv_to_rgb(0.8 * x / (W - 1), 0.75, 1.0 - 0.6 * y / (H - 1))
        if x % 16 == 0 or y % 16 == 0:
            r, g, b = r * 0.25, g * 0.25, b * 0.25
        row += bytes(round(255 * c) for c in (r, g, b))
    rows.append(bytes(row))

png = b"\x89PNG\r\n\x1a\n"
png += chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0))
png += chunk(b"IDAT", zlib.compress(b"".join(rows), 9))
png += chunk(b"IEND", b"")
with open(__file__.replace("make-texture.py", "texture.png"), "wb") as f:
    f.write(png)
