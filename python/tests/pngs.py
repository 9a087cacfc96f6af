# A minimal PNG writer and reader for the tests (8-bit RGB and 16-bit grey, no interlace), so that
# the tests' images go to and come from files without the library under test or an image package.
import struct
import zlib

import numpy as np


def _chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def write_png(path, img):
    """uint8 (H, W, 3) as 8-bit RGB, uint16 (H, W) as 16-bit grey; every row with filter 0."""
    img = np.ascontiguousarray(img)
    h, w = img.shape[:2]
    if img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3:
        depth, colour, rows = 8, 2, img.reshape(h, w * 3)
    elif img.dtype == np.uint16 and img.ndim == 2:
        depth, colour, rows = 16, 0, img.astype(">u2").view(np.uint8).reshape(h, w * 2)
    else:
        raise ValueError("write_png: uint8 (H, W, 3) or uint16 (H, W)")
    raw = b"".join(b"\x00" + rows[y].tobytes() for y in range(h))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, colour, 0, 0, 0)) +
                _chunk(b"IDAT", zlib.compress(raw)) + _chunk(b"IEND", b""))


def read_png(path):
    """8-bit RGB / grey or 16-bit grey, non-interlaced, any row filters."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat = 8, b""
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    assert interlace == 0 and colour in (0, 2) and depth in (8, 16), (path, colour, depth)
    channels = 3 if colour == 2 else 1
    bpp = channels * depth // 8
    stride = w * bpp
    raw = zlib.decompress(idat)
    out = np.zeros((h, stride), np.uint8)
    prev = np.zeros(stride, np.int64)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int64)
        cur = np.zeros(stride, np.int64)
        for x in range(stride):
            a = cur[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if f == 0:
                pred = 0
            elif f == 1:
                pred = a
            elif f == 2:
                pred = b
            elif f == 3:
                pred = (a + b) // 2
            else:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            cur[x] = (line[x] + pred) & 0xFF
        out[y] = cur
        prev = cur
    if depth == 16:
        return out.view(">u2").reshape(h, w).astype(np.uint16)
    return out.reshape(h, w, channels) if channels == 3 else out.reshape(h, w)
