"""Fast text for animation frames: monospace glyphs rendered once by matplotlib, then composited with numpy.

Matplotlib renders text glyph by glyph on every draw (about 40 microseconds a glyph), which would make
the readouts (time stamp, errors) the slowest part of a frame. :class:`GlyphText` renders each character
of a monospace font once into a coverage tile and writes a text box into an RGB frame by pasting tiles:
the result looks like matplotlib text at the same size, in a few microseconds per line.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.transforms import IdentityTransform

__all__ = ["GlyphText"]

_CHARS = "".join(chr(c) for c in range(32, 127)) + "°±−‖σ·…"


class GlyphText:
    """Monospace text boxes pasted into RGB frames.

    Parameters
    ----------
    fontsize : float
        Font size (points).
    dpi : float
        Pixels per inch of the frames.
    family : str, optional
        A monospace font family known to matplotlib. Default ``"DejaVu Sans Mono"`` (ships with it).

    Attributes
    ----------
    cell_width, line_height : int
        Character cell size (pixels).

    Examples
    --------
    >>> g = GlyphText(8, 80)
    >>> img = np.full((40, 100, 3), 255, dtype=np.uint8)
    >>> box = g.draw(img, ["t = 1.00 s"], 2, 2)
    >>> bool((img[box[1]:box[3], box[0]:box[2]] < 128).any())
    True
    """

    def __init__(self, fontsize: float, dpi: float, *, family: str = "DejaVu Sans Mono") -> None:
        prop = FontProperties(family=family, size=fontsize)
        fig = Figure(dpi=dpi)
        canvas = FigureCanvasAgg(fig)
        renderer = canvas.get_renderer()
        w10, _, _ = renderer.get_text_width_height_descent("M" * 10, prop, ismath=False)
        cw = max(1, int(round(w10 / 10)))
        _, h, d = renderer.get_text_width_height_descent("ÉMgjpq|_", prop, ismath=False)
        asc, desc = int(math.ceil(h - d)), int(math.ceil(d))
        th = asc + desc + 2
        pitch = 2 * cw + 4
        width, height = pitch * len(_CHARS) + 8, th + 8
        fig.set_size_inches(width / dpi, height / dpi)
        canvas.draw()  # settle the size
        width, height = canvas.get_width_height()
        base_y = 4 + desc + 1  # baseline, in display pixels from the bottom
        for k, ch in enumerate(_CHARS):
            fig.text(4 + k * pitch, base_y, ch, transform=IdentityTransform(), fontproperties=prop,
                     color="black", ha="left", va="baseline")
        canvas.draw()
        grey = np.asarray(canvas.buffer_rgba())[:, :, 0].astype(np.float32)
        cov = (255.0 - grey) / 255.0
        top = height - base_y - asc - 1
        self._tiles = {ch: cov[top:top + th, 4 + k * pitch: 4 + k * pitch + cw].copy()
                       for k, ch in enumerate(_CHARS)}
        self.cell_width = cw
        self.line_height = th

    def size(self, n_chars: int, n_lines: int, *, pad: int = 3) -> tuple[int, int]:
        """Pixel size ``(width, height)`` of a box for ``n_lines`` lines of ``n_chars`` characters.

        Examples
        --------
        >>> g = GlyphText(8, 80)
        >>> g.size(10, 2, pad=0) == (10 * g.cell_width, 2 * g.line_height)
        True
        """
        return n_chars * self.cell_width + 2 * pad, n_lines * self.line_height + 2 * pad

    def coverage(self, lines: list[str], n_chars: int | None = None) -> np.ndarray:
        """Ink coverage in [0, 1] of the text, shape ``(len(lines) * line_height, n_chars * cell_width)``.

        Examples
        --------
        >>> g = GlyphText(8, 80)
        >>> c = g.coverage(["ab", " "])
        >>> c.shape == (2 * g.line_height, 2 * g.cell_width), float(c[g.line_height:].max())
        (True, 0.0)
        """
        n = max((len(s) for s in lines), default=0) if n_chars is None else int(n_chars)
        cw, th = self.cell_width, self.line_height
        out = np.zeros((len(lines) * th, n * cw), dtype=np.float32)
        blank = self._tiles[" "]
        for r, line in enumerate(lines):
            for c, ch in enumerate(line[:n]):
                tile = self._tiles.get(ch, self._tiles["?"])
                if tile is not blank:
                    out[r * th:(r + 1) * th, c * cw:(c + 1) * cw] = tile
        return out

    def draw(self, img: np.ndarray, lines: list[str], x: int, y: int, *, n_chars: int | None = None,
             color: str = "#111111", face: str = "#ffffff", edge: str | None = "#dddddd",
             pad: int = 3) -> tuple[int, int, int, int]:
        """Paint an opaque text box with its top-left corner at pixel ``(x, y)`` of ``img`` (in place).

        Parameters
        ----------
        img : ndarray of uint8, shape (H, W, 3)
        lines : list of str
        x, y : int
            Column and row (from the top) of the box corner.
        n_chars : int, optional
            Box width in characters (default: the longest line), to keep a box steady across frames.
        color, face, edge : str
            Text, fill and border colours (``edge=None``: no border).
        pad : int
            Padding (pixels).

        Returns
        -------
        (x0, y0, x1, y1)
            The box, clipped to the image (pixels, end exclusive).
        """
        n = max((len(s) for s in lines), default=0) if n_chars is None else int(n_chars)
        bw, bh = self.size(n, len(lines), pad=pad)
        h, w = img.shape[:2]
        x0, y0, x1, y1 = max(x, 0), max(y, 0), min(x + bw, w), min(y + bh, h)
        if x1 <= x0 or y1 <= y0:
            return x0, y0, x0, y0
        box = np.empty((bh, bw, 3), dtype=np.float32)
        box[:] = np.array(to_rgb(face), dtype=np.float32) * 255
        if edge is not None:
            e = np.array(to_rgb(edge), dtype=np.float32) * 255
            box[0, :], box[-1, :], box[:, 0], box[:, -1] = e, e, e, e
        cov = self.coverage(lines, n)[..., None]
        ink = np.array(to_rgb(color), dtype=np.float32) * 255
        inner = box[pad:pad + cov.shape[0], pad:pad + cov.shape[1]]
        box[pad:pad + cov.shape[0], pad:pad + cov.shape[1]] = inner * (1 - cov) + ink * cov
        img[y0:y1, x0:x1] = np.round(box[y0 - y:y1 - y, x0 - x:x1 - x]).astype(np.uint8)
        return x0, y0, x1, y1
