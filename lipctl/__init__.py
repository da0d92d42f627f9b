"""The paper's linear inverted pendulum (LIP), its MDP, a Q(lambda) learner and the learned policy tables.

Pure numerics: nothing in this package imports MuJoCo. Units follow the paper: mm, mm/s, ms.
"""

from lipctl import numba_cache as _numba_cache  # noqa: F401, E402 (before any kernel: the cache's stamp)
