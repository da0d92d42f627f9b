"""A policy table from a file of either format: the project's .npz (lipctl.policy) or UNSW's 2011 `controller.rl`
(lipctl.rl2011). The one loader the CLIs and scenarios call, so that neither format's module imports the other's."""

from __future__ import annotations

import os
from pathlib import Path

from lipctl.policy import Policy, load_npz
from lipctl.rl2011 import load_rl


def load_policy(path: str | os.PathLike, goal: str | None = None) -> Policy:
    """Load a .npz policy, or the 2011 `.rl` table (then `goal` picks one of its three goals; default balance).

    For a .npz, a given `goal` must match the file's. Raises lipctl.policy.PolicyError naming the file."""
    path = Path(path)
    if path.suffix == ".rl":
        return load_rl(path, goal or "balance")
    return load_npz(path, goal)
