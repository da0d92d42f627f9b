"""Named views of a compiled kernel's state vector: the Python objects of the control loop (the gait's state, the
tilt filter) keep their state in one float64 array that their numba kernels update in place, and expose each slot
as an attribute."""

from __future__ import annotations


class Slot:
    """An attribute that reads and writes `obj.v[index]`, read as `kind` (float, int or bool)."""

    def __init__(self, index: int, kind: type = float) -> None:
        self.index, self.kind = index, kind

    def __get__(self, obj, owner=None):  # noqa: ANN001, ANN204
        return self if obj is None else self.kind(obj.v[self.index])

    def __set__(self, obj, value) -> None:  # noqa: ANN001
        obj.v[self.index] = value
