"""MuJoCo side of the testbed: robot specs, physics wrapper, Pinocchio kinematics, gait, estimator, controller.

Units here are SI (m, s, rad, N); the paper's mm/ms live in lipctl and are converted at this package's boundary.
"""
