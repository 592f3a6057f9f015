"""The circle with every redundancy resolver: pseudo-inverse, null space, augmentation, priority, DLS."""

from peintre import PlanarArm
from peintre.experiments import get

arm = PlanarArm.default()
for name in ("ik-pinv", "ik-nullspace", "ik-augmented", "ik-augmented-conflict", "ik-priority", "ik-dls"):
    m = get(name).run(arm).metrics
    print(f"{name:24s} tracking error {m['task_error_max_tracking']:9.2e} m   "
          f"max joint speed {m['joint_speed_max']:9.3g} rad/s   band {100 * m['band_fraction_q1_q4']:5.1f} %")
