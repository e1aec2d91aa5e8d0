"""A GIF writer that keeps replays small: one palette for all frames and unchanged pixels
written as transparency.

Matplotlib's ``PillowWriter`` gives every frame its own adaptive palette and no frame
differencing, so a 25 s arena clip is several MB. Here the frames are mapped, without
dithering, onto one palette taken from a sample of them; identical source pixels then get
identical indices and Pillow's ``optimize`` writes them as transparent (a few hundred KB).
Frames are held in memory until :meth:`finish` (3 bytes a pixel): GIFs are for short clips.
"""

from __future__ import annotations

from io import BytesIO

import numpy as np
from matplotlib.animation import AbstractMovieWriter
from PIL import Image

#: Palette size: 255 colours, leaving one index for transparency.
_COLOURS = 255
_TRANSPARENT = 255
#: Frames sampled to choose the palette.
_PALETTE_SAMPLES = 12


class PaletteGifWriter(AbstractMovieWriter):
    """``matplotlib.animation`` writer for small GIFs (see the module docstring)."""

    def __init__(self, fps: float = 10.0) -> None:
        super().__init__(fps=fps)
        self._frames: list[np.ndarray] = []

    def setup(self, fig, outfile, dpi=None) -> None:
        super().setup(fig, outfile, dpi=dpi)
        self._frames = []

    def grab_frame(self, **savefig_kwargs) -> None:
        buffer = BytesIO()
        self.fig.savefig(buffer, **{**savefig_kwargs, "format": "rgba", "dpi": self.dpi})
        width, height = (int(v) for v in self.frame_size)
        rgba = np.frombuffer(buffer.getbuffer(), np.uint8).reshape(height, width, 4)
        self._frames.append(rgba[..., :3].copy())

    def finish(self) -> None:
        if not self._frames:
            raise ValueError("no frame was grabbed")
        pick = np.linspace(0, len(self._frames) - 1,
                           min(_PALETTE_SAMPLES, len(self._frames))).astype(int)
        montage = Image.fromarray(np.concatenate([self._frames[i] for i in pick], axis=0))
        palette = montage.quantize(_COLOURS, method=Image.Quantize.MEDIANCUT)
        images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE)
                  for f in self._frames]
        images[0].save(self.outfile, save_all=True, append_images=images[1:],
                       duration=round(1000 / self.fps), loop=0, optimize=True,
                       transparency=_TRANSPARENT)
        self._frames = []
