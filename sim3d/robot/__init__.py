"""The simulated robot: its spec (`specs`), the MuJoCo physics wrapper with named measurements and truth kept apart
(`physics`), Pinocchio kinematics of the same MJCF (`kinematics`, `leg_ik`), what it senses (`sensors`), the
sensor and actuator faults (`faults`) and when it has fallen (`fall`). SI units (m, s, rad, N)."""
