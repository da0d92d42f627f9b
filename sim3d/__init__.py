"""MuJoCo side of the testbed: robot specs, physics wrapper, Pinocchio kinematics, gait, estimator, controller.

Units here are SI (m, s, rad, N); the paper's mm/ms live in lipctl and are converted at this package's boundary.
"""

from lipctl import numba_cache as _numba_cache  # noqa: F401, E402 (before any kernel: the cache's stamp)
from lipctl import register_gym_env

register_gym_env("biped_feet/StepObstacle-v0", "sim3d.envs:StepObstacleEnv")
