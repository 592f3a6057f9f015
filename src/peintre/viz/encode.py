"""Encoding animation frames: a fixed GIF palette, exact and fast quantisation, GIF (Pillow), MP4 (ffmpeg).

GIF frames are mapped to one fixed palette (the style colours blended with white, and greys; no
dithering), so consecutive frames differ only where something moved; pixels unchanged since the previous
frame are written as the transparent index, which the GIF's LZW compresses to almost nothing. Frame delays
are whole hundredths of a second in a GIF (25 fps is exact). MP4 frames are piped as raw RGB(A) to the
ffmpeg executable that the ``imageio-ffmpeg`` package ships (``imageio_ffmpeg.get_ffmpeg_exe()``), so no
system ffmpeg is needed.
"""

from __future__ import annotations

import functools
import io as _io
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
from matplotlib.colors import to_rgb
from PIL import Image

from ..errors import ConfigError, RenderFailed
from .style import COLORS, JOINT_COLORS

__all__ = ["gif_palette", "quantize", "quantize_rgba", "write_gif", "encode_indexed_gif", "write_mp4"]

_BLEND_LEVELS = 8  # colour + (white - colour) * k / 8, k = 0..7


def gif_palette() -> Image.Image:
    """The fixed GIF palette: every style colour blended with white in 8 steps, plus 16 greys.

    Ordered by priority: the pure style colours first, then their blends, then the greys; a colour whose
    6-bit RGB cell is taken by an earlier one is left out, so :func:`quantize` maps each to itself.

    Returns
    -------
    PIL.Image.Image
        A 1x1 ``"P"`` image holding the palette (fewer than 256 colours, so one index stays free
        for transparency).

    Examples
    --------
    >>> len(gif_palette().getpalette()) // 3 < 256
    True
    """
    base = [to_rgb(c) for c in (*COLORS.values(), *JOINT_COLORS)]
    cols: list[tuple[int, int, int]] = []
    for k in range(_BLEND_LEVELS):  # by priority: the pure colours first
        f = k / _BLEND_LEVELS
        for c in base:
            cols.append(tuple(int(round(255 * (v + (1.0 - v) * f))) for v in c))  # type: ignore[misc]
    cols += [(v, v, v) for v in np.linspace(0, 255, 16).round().astype(int).tolist()]
    # one colour per 6-bit RGB cell (see quantize), so that every palette colour maps to itself
    by_cell: dict[tuple[int, int, int], tuple[int, int, int]] = {}
    for c in cols:
        by_cell.setdefault((c[0] >> 2, c[1] >> 2, c[2] >> 2), c)
    uniq = list(by_cell.values())[:255]
    pal = Image.new("P", (1, 1))
    pal.putpalette([v for c in uniq for v in c])
    return pal


@functools.lru_cache(maxsize=1)
def _palette_lut() -> tuple[np.ndarray, np.ndarray]:
    """(palette (P, 3) uint8, lookup table (64**3,) uint8): nearest palette colour of each 6-bit RGB cell."""
    from scipy.spatial import cKDTree

    pal = np.array(gif_palette().getpalette(), dtype=np.uint8).reshape(-1, 3)
    centre = np.arange(64) * 4 + 1.5
    cells = np.stack(np.meshgrid(centre, centre, centre, indexing="ij"), axis=-1).reshape(-1, 3)
    _, nearest = cKDTree(pal.astype(float)).query(cells)
    lut = nearest.astype(np.uint8)
    # Exact palette colours map to themselves; where two share a cell, the earlier (purer) one wins.
    for i in range(len(pal) - 1, -1, -1):
        lut[_cell_index(pal[i][None, None, :])[0, 0]] = i
    return pal, lut


def _cell_index(rgb: np.ndarray) -> np.ndarray:
    c = (rgb >> 2).astype(np.uint32)
    return (c[..., 0] << 12) | (c[..., 1] << 6) | c[..., 2]


def quantize(rgb: np.ndarray) -> np.ndarray:
    """Palette indices (H, W) uint8 of an RGB frame: the nearest :func:`gif_palette` colour (6-bit cells).

    Parameters
    ----------
    rgb : ndarray of uint8, shape (H, W, 3)

    Examples
    --------
    >>> pal = np.array(gif_palette().getpalette()).reshape(-1, 3)
    >>> white = np.full((1, 1, 3), 255, dtype=np.uint8)
    >>> pal[quantize(white)[0, 0]].tolist()
    [255, 255, 255]
    """
    arr = np.asarray(rgb)
    if arr.dtype != np.uint8 or arr.ndim != 3 or arr.shape[2] != 3:
        raise ConfigError(f"expected an (H, W, 3) uint8 RGB image, got {arr.dtype} {arr.shape}", key="frames")
    return _palette_lut()[1][_cell_index(arr)]


def quantize_rgba(rgba: np.ndarray) -> np.ndarray:
    """:func:`quantize` of an (H, W, 4) uint8 RGBA image (alpha ignored), reading each pixel as one uint32.

    Examples
    --------
    >>> rgba = np.zeros((2, 3, 4), dtype=np.uint8); rgba[..., 1] = 200
    >>> bool(np.array_equal(quantize_rgba(rgba), quantize(np.ascontiguousarray(rgba[..., :3]))))
    True
    """
    if sys.byteorder != "little" or not rgba.flags.c_contiguous:
        return quantize(np.ascontiguousarray(rgba[:, :, :3]))
    v = rgba.view(np.uint32)[:, :, 0]
    cell = ((v >> 2) & 0x3F) << 12
    cell |= ((v >> 10) & 0x3F) << 6
    cell |= (v >> 18) & 0x3F
    return _palette_lut()[1][cell]


def write_gif(frames: Iterable[np.ndarray], fps: float) -> bytes:
    """Encode RGB frames as an animated GIF (fixed palette, no dithering, loops forever).

    Parameters
    ----------
    frames : iterable of ndarray, shape (H, W, 3), uint8
        All of one size.
    fps : float
        Frames per second (a GIF stores the delay in whole 10 ms).

    Returns
    -------
    bytes
        The GIF file, with exactly one GIF frame per input frame.

    Notes
    -----
    Each frame is mapped to :func:`gif_palette` (nearest colour, :func:`quantize`). From the second frame
    on, pixels equal to the previous frame's become the transparent index, so a frame stores only what
    moved (the first frame is complete; frames are kept in place, GIF disposal 1). A frame equal to the
    previous one keeps one pixel (of the same colour) opaque, so that it is not merged with it and the
    frame count holds.

    Examples
    --------
    >>> frames = [np.full((8, 8, 3), v, dtype=np.uint8) for v in (0, 255, 255)]
    >>> Image.open(_io.BytesIO(write_gif(frames, 10))).n_frames
    3
    """
    return encode_indexed_gif((quantize(np.asarray(f)) for f in frames), fps)


def encode_indexed_gif(indexed: Iterable[np.ndarray], fps: float) -> bytes:
    """The GIF of frames given as :func:`gif_palette` indices, each (H, W) uint8 (see :func:`write_gif`).

    Examples
    --------
    >>> frames = [np.zeros((4, 4), dtype=np.uint8), np.ones((4, 4), dtype=np.uint8)]
    >>> Image.open(_io.BytesIO(encode_indexed_gif(frames, 25))).n_frames
    2
    """
    pal = gif_palette()
    clear = len(pal.getpalette()) // 3  # first unused index: transparent
    full = pal.getpalette() + [255, 255, 255]
    images: list[Image.Image] = []
    prev: np.ndarray | None = None
    for k, idx in enumerate(indexed):
        if prev is not None and idx.shape != prev.shape:
            raise ConfigError(f"frame {k} has shape {idx.shape}, expected {prev.shape}", key="frames")
        if prev is None:
            out = idx
        else:
            out = np.where(idx == prev, np.uint8(clear), idx)
            if not np.any(out != clear):
                out[0, k % out.shape[1]] = idx[0, k % out.shape[1]]
        prev = idx
        im = Image.fromarray(np.ascontiguousarray(out, dtype=np.uint8), "P")
        im.putpalette(full)
        images.append(im)
    if not images:
        raise ConfigError("no frames to write", key="frames")
    buf = _io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=1000.0 / fps,
                   loop=0, optimize=False, disposal=1, transparency=clear)
    return buf.getvalue()


def write_mp4(frames: Iterable[np.ndarray], path: str | os.PathLike[str], fps: float, *,
              crf: int = 23) -> int:
    """Encode frames as an H.264 MP4 with the ffmpeg shipped by ``imageio-ffmpeg`` (raw RGB piped in).

    Parameters
    ----------
    frames : iterable of ndarray, shape (H, W, 3) or (H, W, 4), uint8
        RGB (or RGBA, alpha ignored) frames, all of one shape; odd sides are padded by one pixel (yuv420p
        needs even sides). Each frame is written before the next is taken, so a frame may be a view of a
        buffer that the iterator reuses.
    path : path-like
        Target file, written through a temporary file and a rename.
    fps : float
    crf : int, optional
        x264 quality (lower is better). Default 23.

    Returns
    -------
    int
        Frames written.

    Examples
    --------
    >>> import imageio_ffmpeg, tempfile
    >>> frames = [np.full((16, 16, 3), v, dtype=np.uint8) for v in (0, 128, 255)]
    >>> with tempfile.TemporaryDirectory() as d:
    ...     n = write_mp4(frames, Path(d) / "a.mp4", 10)
    ...     n, imageio_ffmpeg.count_frames_and_secs(str(Path(d) / "a.mp4"))[0]
    (3, 3)
    """
    import imageio_ffmpeg

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    it = iter(frames)
    first = next(it, None)
    if first is None:
        raise ConfigError("no frames to write", key="frames")
    if first.ndim != 3 or first.shape[2] not in (3, 4):
        raise ConfigError(f"expected (H, W, 3) or (H, W, 4) frames, got shape {first.shape}", key="frames")
    h, w, ch = first.shape
    ph, pw = h + h % 2, w + w % 2
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".mp4", dir=path.parent)
    os.close(fd)
    pix_in = "rgb24" if ch == 3 else "rgba"
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-hide_banner", "-loglevel", "error",
           "-f", "rawvideo", "-pix_fmt", pix_in, "-s", f"{pw}x{ph}", "-r", f"{fps:g}", "-i", "-",
           "-an", "-c:v", "libx264", "-preset", "veryfast", "-crf", str(int(crf)), "-pix_fmt", "yuv420p",
           "-threads", "1", "-movflags", "+faststart", tmp]
    n = 0
    try:
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        try:
            for f in _chain(first, it):
                if f.shape != first.shape:
                    raise ConfigError(f"frame {n} has shape {f.shape}, expected {first.shape}", key="frames")
                if (ph, pw) != (h, w):
                    f = np.pad(f, ((0, ph - h), (0, pw - w), (0, 0)), mode="edge")
                proc.stdin.write(np.ascontiguousarray(f, dtype=np.uint8).tobytes())  # type: ignore[union-attr]
                n += 1
        finally:
            proc.stdin.close()  # type: ignore[union-attr]
            err = proc.stderr.read().decode(errors="replace")  # type: ignore[union-attr]
            code = proc.wait()
        if code != 0:
            raise RenderFailed(f"ffmpeg failed (exit {code}) writing {path}: {err.strip()[-500:]}")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp made it private
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return n


def _chain(first: np.ndarray, rest: Iterator[np.ndarray]) -> Iterator[np.ndarray]:
    yield first
    yield from rest
