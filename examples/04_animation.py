"""Plot and animate a run (headless): figures as PNG and the arm drawing its path as a GIF."""

import sys
import tempfile
from pathlib import Path

from peintre import PlanarArm, viz
from peintre.experiments import get

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="peintre-example-"))
result = get("ik-priority").run(PlanarArm.default()).result
for path in viz.save_figures(result, out):
    print("figure:", path)
print("animation:", viz.animate(result, out / "ik-priority.gif", fps=10))
