"""An animated GIF written frame by frame, so memory does not grow with the number of frames.

Pillow's own GIF writer holds every frame until the end; this one writes the header with a
fixed global palette (the view's two colour maps and greys) and then each frame as it comes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def palette(colour_maps, extra=()) -> np.ndarray:
    """(256, 3) uint8: 96 colours of each colour map, the ``extra`` RGB colours, greys for the rest."""
    rows = [np.asarray(cm(np.linspace(0.0, 1.0, 96)))[:, :3] for cm in colour_maps]
    rows.append(np.asarray(extra, dtype=float).reshape(-1, 3))
    n_grey = 256 - sum(len(r) for r in rows)
    rows.append(np.repeat(np.linspace(0.0, 1.0, n_grey)[:, None], 3, axis=1))
    return np.round(np.concatenate(rows) * 255).astype(np.uint8)


class GifStream:
    """``add`` (height, width, 3) uint8 frames of one size; ``close`` ends the file."""

    def __init__(self, path: Path, size_px: tuple[int, int], fps: float, colours: np.ndarray):
        from PIL import Image

        self.size = size_px
        self.duration_ms = int(round(1000.0 / fps))
        self._palette = Image.new("P", (1, 1))
        self._palette.putpalette(colours.ravel().tolist())
        self.frames = 0
        self._fh = open(path, "wb")
        w, h = size_px
        self._fh.write(b"GIF89a" + w.to_bytes(2, "little") + h.to_bytes(2, "little")
                       + bytes([0xF7, 0, 0]) + colours.tobytes()
                       + b"!\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00")  # loop for ever

    def add(self, rgb: np.ndarray) -> None:
        from PIL import GifImagePlugin, Image

        im = Image.fromarray(rgb, "RGB")
        if im.size != self.size:
            raise ValueError(f"frame of {im.size} pixels in a GIF of {self.size}")
        indexed = im.quantize(palette=self._palette, dither=Image.Dither.NONE)
        for chunk in GifImagePlugin.getdata(indexed, duration=self.duration_ms):
            self._fh.write(chunk)
        self.frames += 1

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.write(b";")
            self._fh.close()

    def __enter__(self) -> "GifStream":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
