"""Joint-space control of the dynamic arm: PD + gravity, PD + feedforward and computed torque on one spline."""

import numpy as np

import peintre

arm = peintre.PlanarArm.default()
spline = peintre.JointSpline([0, -np.pi / 4, -np.pi / 4, -np.pi / 4], [np.pi / 2, -np.pi / 4, -np.pi / 4, -np.pi / 4],
                             duration=5.0)
q0 = spline.q0
for ctrl in (peintre.PDGravity(spline), peintre.PDFeedforward(spline), peintre.ComputedTorque(spline)):
    res = peintre.simulate(arm, q0, np.zeros(4), 6.0, controller=ctrl)
    err = np.abs(res["q_d"] - res.q).max()
    print(f"{type(ctrl).__name__:16s} max joint error {err:.2e} rad, peak torque {np.abs(res.tau).max():6.1f} N m, "
          f"{1e3 * res.meta['wall_time_s']:.1f} ms")
