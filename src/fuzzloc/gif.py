"""GIF animations on the Agg canvas: the still parts drawn once, frames taken from the
canvas, one palette for all frames."""

from __future__ import annotations

import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.artist import Artist
from PIL import Image

__all__ = ["CanvasGifWriter", "freeze"]


class _Still(Artist):
    """Pixels drawn once, copied back into the canvas at each draw (under everything else)."""

    def __init__(self, region):
        super().__init__()
        self._region = region
        self.set_zorder(-100)

    def draw(self, renderer):
        renderer.restore_region(self._region)


def freeze(fig, still, moving):
    """Draw ``fig`` once without the ``moving`` artists, then show those pixels instead of the
    ``still`` artists: each later draw renders only what moves.

    The layout engine is switched off after that draw (the axes stay where it put them).
    ``still`` must not include an axes' patch drawn over the pixels: hide axes with
    ``ax.set_axis_off()`` after the call. Returns the RGBA pixels ``(h, w, 4)``.
    """
    for a in moving:
        a.set_visible(False)
    canvas = fig.canvas
    canvas.draw()
    fig.set_layout_engine("none")
    pixels = np.asarray(canvas.buffer_rgba()).copy()
    for a in still:
        a.set_visible(False)
    for a in moving:
        a.set_visible(True)
    if hasattr(canvas, "copy_from_bbox"):
        fig.add_artist(_Still(canvas.copy_from_bbox(fig.bbox)))
    else:  # a canvas without regions: the pixels as an image
        fig.figimage(pixels, origin="upper", zorder=-100)
    return pixels


class CanvasGifWriter(PillowWriter):
    """A ``PillowWriter`` that takes each frame from the canvas and maps all to one palette.

    ``Animation.save`` draws every frame (``draw_idle``, at once on Agg) before
    ``grab_frame``: ``PillowWriter`` would draw it a second time through ``savefig``, and
    Pillow would then find a palette per frame (a median cut costs as much as the drawing).

    Parameters
    ----------
    fps : float
        Frames per second.
    palette_source : ndarray of uint8, shape (..., 3)
        Pixels holding the animation's colours (a still frame, swatches of the colours that
        come and go): their median-cut palette serves every frame, without dithering.
    """

    def __init__(self, fps, palette_source, **kwargs):
        super().__init__(fps=fps, **kwargs)
        pixels = np.ascontiguousarray(np.asarray(palette_source, np.uint8).reshape(-1, 1, 3))
        self._palette = Image.fromarray(pixels).quantize(colors=256, dither=Image.Dither.NONE)

    def grab_frame(self, **savefig_kwargs):
        canvas = self.fig.canvas
        if hasattr(canvas, "buffer_rgba") and canvas.get_width_height() == tuple(self.frame_size):
            im = Image.frombuffer("RGBA", self.frame_size, canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")
        else:  # another canvas, or another size than the canvas: drawn again by savefig
            super().grab_frame(**savefig_kwargs)
            im = self._frames.pop().convert("RGB")
        self._frames.append(im.quantize(palette=self._palette, dither=Image.Dither.NONE))
