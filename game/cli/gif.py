"""A GIF written one frame at a time (``buildaface animate``): each frame is quantized and
LZW-coded by Pillow on its own and appended to the file with its own colour table, so memory
stays at one frame whatever the timeline's length (Pillow's ``save_all`` keeps every frame).
"""

from __future__ import annotations

import io
import struct
from typing import BinaryIO

import numpy as np


def _skip_sub_blocks(data: bytes, i: int) -> int:
    while True:
        n = data[i]
        i += 1
        if n == 0:
            return i
        i += n


def _image_block(gif: bytes) -> bytes:
    """The image descriptor, its colour table (the file's global one moved in as a local one
    when needed) and the LZW data of a one-frame GIF written by Pillow."""
    packed = gif[10]
    i = 13
    table = b""
    if packed & 0x80:
        size = 3 * (2 ** ((packed & 0x07) + 1))
        table, bits = gif[i : i + size], packed & 0x07
        i += size
    while i < len(gif):
        tag = gif[i]
        if tag == 0x21:  # an extension: Pillow's own control block; ours replaces it
            i = _skip_sub_blocks(gif, i + 2)
        elif tag == 0x2C:
            desc = bytearray(gif[i : i + 10])
            i += 10
            local = b""
            if desc[9] & 0x80:
                size = 3 * (2 ** ((desc[9] & 0x07) + 1))
                local = gif[i : i + size]
                i += size
            elif table:
                desc[9] = (desc[9] & 0x40) | 0x80 | bits
                local = table
            start = i
            i = _skip_sub_blocks(gif, i + 1)  # the LZW minimum code size, then the data
            return bytes(desc) + local + gif[start:i]
        else:
            break
    raise ValueError("not a one-frame GIF")


class GifStream:
    """``with GifStream(fh, (w, h)) as g: g.add(rgb, delay_ms)``; loops for ever."""

    def __init__(self, fh: BinaryIO, size: tuple[int, int]) -> None:
        self.fh = fh
        self.size = size
        self.frames = 0
        w, h = size
        fh.write(b"GIF89a" + struct.pack("<HHBBB", w, h, 0, 0, 0))
        fh.write(b"\x21\xff\x0bNETSCAPE2.0\x03\x01" + struct.pack("<H", 0) + b"\x00")

    def add(self, rgb: np.ndarray, delay_ms: int) -> None:
        from PIL import Image

        img = Image.fromarray(np.ascontiguousarray(rgb[..., :3]), "RGB")
        if img.size != self.size:
            raise ValueError(f"frame of {img.size}, the GIF is {self.size}")
        buf = io.BytesIO()
        img.convert("P", palette=Image.Palette.ADAPTIVE, colors=256).save(buf, "GIF")
        centis = max(0, int(round(delay_ms / 10)))
        self.fh.write(b"\x21\xf9\x04\x04" + struct.pack("<H", centis) + b"\x00\x00")
        self.fh.write(_image_block(buf.getvalue()))
        self.frames += 1

    def close(self) -> None:
        self.fh.write(b"\x3b")

    def __enter__(self) -> GifStream:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
