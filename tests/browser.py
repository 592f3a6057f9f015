"""What the real-browser tests share (not collected as tests): the chromium, its flags and the ink probe.

Import it from a test module with ``from browser import CHROMIUM, FLAGS, INK`` (pytest puts ``tests/`` on
``sys.path``).
"""

from __future__ import annotations

import shutil

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]

#: ``(i) => n``: pixels of the i-th player's arm canvas that differ from its background
INK = """(i) => {
  const c = document.querySelectorAll('canvas.pp-arm')[i];
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let k = 0; k < d.length; k += 4) {
    if (Math.abs(d[k] - 251) + Math.abs(d[k + 1] - 252) + Math.abs(d[k + 2] - 254) > 30) n++;
  }
  return n;
}"""
