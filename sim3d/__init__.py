"""MuJoCo side of the testbed: robot specs, physics wrapper, Pinocchio kinematics, gait, estimator, controller.

Units here are SI (m, s, rad, N); the paper's mm/ms live in lipctl and are converted at this package's boundary.
"""

from lipctl import numba_cache as _numba_cache  # noqa: F401, E402 (before any kernel: the cache's stamp)


def _register_gym_envs() -> None:
    """With gymnasium installed (the `.[gym]` extra), register `biped_feet/StepObstacle-v0` (sim3d.envs; the module
    itself is imported only by gymnasium.make)."""
    try:
        import gymnasium
    except ImportError:
        return
    if "biped_feet/StepObstacle-v0" not in gymnasium.registry:
        gymnasium.register(id="biped_feet/StepObstacle-v0", entry_point="sim3d.envs:StepObstacleEnv")


_register_gym_envs()
