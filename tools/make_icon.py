#!/usr/bin/env python3
"""Draws assets/icon.png (128x128 RGBA): a steering wheel on a rounded blue tile.

Uses only the standard library (zlib + struct) so the icon can be regenerated anywhere:
    python3 tools/make_icon.py
"""
import math
import struct
import zlib

SIZE = 128


def pixel(x, y):
    cx = cy = (SIZE - 1) / 2
    dx, dy = x - cx, y - cy
    r = math.hypot(dx, dy)
    # rounded-square tile
    corner = 22
    qx = max(abs(dx) - (SIZE / 2 - corner), 0)
    qy = max(abs(dy) - (SIZE / 2 - corner), 0)
    if math.hypot(qx, qy) > corner:
        return (0, 0, 0, 0)
    bg = (28, 64, 120, 255)
    wheel = (236, 240, 246, 255)
    accent = (255, 170, 40, 255)
    if 44 <= r <= 54:  # rim
        return wheel
    if r <= 11:  # hub
        return accent if r <= 6 else wheel
    angle = math.degrees(math.atan2(dy, dx))  # y down: 90 = bottom
    if r < 46:
        for spoke in (0.0, 180.0, 90.0):
            diff = abs((angle - spoke + 180) % 360 - 180)
            if r * math.radians(diff) <= 5:
                return wheel
    # small torque arrow arc outside the rim (top)
    if 57 <= r <= 61 and -150 <= angle <= -30:
        return accent
    return bg


def png(width, height, rows):
    raw = b"".join(b"\x00" + bytes(c for px in row for c in px) for row in rows)

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


rows = [[pixel(x, y) for x in range(SIZE)] for y in range(SIZE)]
with open("assets/icon.png", "wb") as f:
    f.write(png(SIZE, SIZE, rows))
