"""Time loops: integrators, the kinematic (CLIK) loop and the dynamic loop with a controller.

These are the only rooms that loop over time.
"""
