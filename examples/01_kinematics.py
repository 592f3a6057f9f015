"""Forward and differential kinematics of the reference arm, checked against finite differences."""

import numpy as np

import peintre

arm = peintre.PlanarArm.default()
print(arm)
q = np.array([0.3, -0.2, 0.5, 0.1])
print("tip:", peintre.forward_kinematics(arm, q), "m")
J = peintre.jacobian(arm, q)
h = 1e-6
J_fd = np.column_stack([(peintre.forward_kinematics(arm, q + h * e) - peintre.forward_kinematics(arm, q - h * e))
                        / (2 * h) for e in np.eye(arm.n)])
print("Jacobian (2 x 4):\n", J.round(4))
print(f"|J - J_fd| = {np.abs(J - J_fd).max():.1e}")
print(f"manipulability {float(peintre.manipulability(arm, q)):.4f} m^2, "
      f"singular values {peintre.singular_values(arm, q).round(4)}")
