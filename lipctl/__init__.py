"""The paper's linear inverted pendulum (LIP), its MDP, a Q(lambda) learner and the learned policy tables.

Pure numerics: nothing in this package imports MuJoCo. Units follow the paper: mm, mm/s, ms.
"""

from lipctl import numba_cache as _numba_cache  # noqa: F401, E402 (before any kernel: the cache's stamp)


def register_gym_env(env_id: str, entry_point: str) -> None:
    """With gymnasium installed (the `.[gym]` extra), register `env_id` (its module is imported only by
    gymnasium.make); without it, nothing. Each package registers its own environment at import."""
    try:
        import gymnasium
    except ImportError:
        return
    if env_id not in gymnasium.registry:
        gymnasium.register(id=env_id, entry_point=entry_point)


register_gym_env("biped_feet/Lip-v0", "lipctl.envs:LipEnv")
