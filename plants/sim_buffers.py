"""Preallocated ring buffer that holds the history of a delayed, batched signal.

The delay simulator keeps the recent past of the measured outputs ``ψ`` and of the controller
commands ``u`` here. Samples are addressed by an absolute integer index (grid step ``k`` or
half-step ``2k + s``); the buffer stores the last ``capacity`` of them in a fixed numpy array and
maps an index to a slot with ``index % capacity``. Nothing is allocated after construction.

Examples
--------
>>> import numpy as np
>>> buf = RingBuffer(3, (1, 2), history=lambda i: np.full((1, 2), -1.0), oldest_index=-2)
>>> buf.write(0, np.ones((1, 2)))
>>> buf.read(-1).tolist(), buf.read(0).tolist()
([[-1.0, -1.0]], [[1.0, 1.0]])
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["RingBuffer"]

Array = NDArray[np.float64]


class RingBuffer:
    """Fixed-capacity history of a signal of shape ``shape`` addressed by absolute index.

    Parameters
    ----------
    capacity : int
        Number of samples kept. A read of index ``i`` is valid while no index ``>= i + capacity``
        has been written; the simulator sizes it as (largest lag) + 2.
    shape : tuple of int
        Shape of one sample, e.g. ``(batch, n_psi)``.
    history : callable, optional
        ``history(i) -> array`` giving the sample for the negative indices
        ``oldest_index, ..., -1`` (the signal before the simulation starts). Called once per
        index at construction.
    oldest_index : int
        Most negative index that will be read (``-lag``); ignored without ``history``.

    Notes
    -----
    Hand-written because neither numpy nor scipy has a fixed-size, index-addressed ring buffer
    (``collections.deque`` stores Python objects and allocates on append).
    """

    def __init__(
        self,
        capacity: int,
        shape: tuple[int, ...],
        history: Callable[[int], Array] | None = None,
        oldest_index: int = 0,
    ) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        self.capacity = capacity
        self._data = np.zeros((capacity, *shape))
        if history is not None:
            if -oldest_index > capacity:
                raise ValueError("history longer than the buffer capacity")
            for i in range(oldest_index, 0):
                self._data[i % capacity] = history(i)

    def write(self, index: int, value: Array) -> None:
        """Store ``value`` (copied) as sample ``index``. Cost: one copy of one sample.

        Parameters
        ----------
        index : int
            Absolute sample index (overwrites index ``index - capacity``).
        value : ndarray
            The sample, of the buffer's sample shape (or broadcastable to it).
        """
        self._data[index % self.capacity] = value

    def read(self, index: int) -> Array:
        """Sample ``index`` as a view (valid until that slot is overwritten). Cost: O(1).

        Parameters
        ----------
        index : int
            Absolute sample index; not checked: an index older than ``capacity`` samples
            silently returns a newer sample.

        Returns
        -------
        ndarray
            View of the stored sample.
        """
        return self._data[index % self.capacity]
