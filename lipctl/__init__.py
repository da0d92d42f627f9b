"""The paper's linear inverted pendulum (LIP), its MDP, a Q(lambda) learner and the learned policy tables.

Pure numerics: nothing in this package imports MuJoCo. Units follow the paper: mm, mm/s, ms.
"""

from lipctl import numba_cache as _numba_cache  # noqa: F401, E402 (before any kernel: the cache's stamp)


def _register_gym_envs() -> None:
    """With gymnasium installed (the `.[gym]` extra), register `biped_feet/Lip-v0` (lipctl.envs.LipEnv; the module
    itself is imported only by gymnasium.make)."""
    try:
        import gymnasium
    except ImportError:
        return
    if "biped_feet/Lip-v0" not in gymnasium.registry:
        gymnasium.register(id="biped_feet/Lip-v0", entry_point="lipctl.envs:LipEnv")


_register_gym_envs()
