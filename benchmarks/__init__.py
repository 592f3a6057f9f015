"""peintre benchmarks against Pinocchio, MuJoCo, Robotics Toolbox and Modern Robotics (see README.md)."""
