"""The grid of a sweep: axes ``name=start:stop:n`` and the points they span.

Every check raises :class:`ValueError` with one sentence naming the option, so that the command
line can print it and stop before any work.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["MAX_POINTS", "Axis", "iter_points", "parse_axis", "seed_axis", "shape"]

#: More points than this is a typo rather than a sweep (a 1000 x 1000 map).
MAX_POINTS = 1_000_000


@dataclass(frozen=True)
class Axis:
    """One swept parameter and its values.

    Parameters
    ----------
    name : str
        Parameter name (:func:`scenarios.sweep.params.parameters`).
    values : tuple of float
        The grid values, increasing (``numpy.linspace(start, stop, n)``).
    """

    name: str
    values: tuple[float, ...]

    @property
    def spec(self) -> str:
        """The text form ``name=start:stop:n`` (stored with the sweep, compared on resume)."""
        return f"{self.name}={self.values[0]!r}:{self.values[-1]!r}:{len(self.values)}"


def parse_axis(text: str) -> Axis:
    """Parse ``name=start:stop:n`` (``n`` points from ``start`` to ``stop``, both included).

    Parameters
    ----------
    text : str
        One ``--grid`` value; ``n = 1`` needs ``start == stop``.

    Returns
    -------
    Axis

    Raises
    ------
    ValueError
        If the form, a number, ``n`` or the order of ``start`` and ``stop`` is wrong.

    Examples
    --------
    >>> parse_axis("beta_1=0:1:3").values
    (0.0, 0.5, 1.0)
    """
    name, sep, rng = text.partition("=")
    parts = rng.split(":")
    name = name.strip()
    if not sep or not name or len(parts) != 3:
        raise ValueError(f"--grid expects name=start:stop:n, got {text!r}")
    try:
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"--grid {text}: start and stop must be numbers") from None
    try:
        n = int(parts[2])
    except ValueError:
        raise ValueError(f"--grid {text}: n must be an integer >= 1") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ValueError(f"--grid {text}: start and stop must be finite")
    if n < 1:
        raise ValueError(f"--grid {text}: the range is empty (n must be >= 1)")
    if stop < start:
        raise ValueError(f"--grid {text}: the range is reversed (start must be <= stop)")
    if n == 1 and stop != start:
        raise ValueError(f"--grid {text}: one point (n = 1) needs start == stop")
    if n > 1 and stop == start:
        raise ValueError(f"--grid {text}: the range is empty (start == stop with n > 1)")
    if n > MAX_POINTS:
        raise ValueError(f"--grid {text}: n must be <= {MAX_POINTS}")
    values = tuple(float(v) for v in np.linspace(start, stop, n))
    return Axis(name, values)


def seed_axis(n_seeds: int) -> Axis:
    """The ``seed`` axis of ``--seeds N``: seeds ``1 … N`` (seed 1 is ``wnc sim``'s default).

    Parameters
    ----------
    n_seeds : int
        Number of seeds, >= 1.

    Returns
    -------
    Axis

    Raises
    ------
    ValueError
        If ``n_seeds < 1`` or too large.
    """
    if not 1 <= n_seeds <= MAX_POINTS:
        raise ValueError(f"--seeds must be between 1 and {MAX_POINTS}, got {n_seeds}")
    return Axis("seed", tuple(float(s) for s in range(1, n_seeds + 1)))


def shape(axes: Sequence[Axis]) -> tuple[int, ...]:
    """Number of values of each axis (the shape of every stored variable).

    Parameters
    ----------
    axes : sequence of Axis
        The swept parameters.

    Returns
    -------
    tuple of int
    """
    return tuple(len(a.values) for a in axes)


def iter_points(axes: Sequence[Axis]) -> Iterator[tuple[tuple[int, ...], dict[str, float]]]:
    """Every grid point, C order: ``(index tuple, {name: value})``.

    Parameters
    ----------
    axes : sequence of Axis
        The swept parameters (distinct names).

    Yields
    ------
    tuple
        The index of the point in the store and its parameter values.
    """
    for index in itertools.product(*(range(len(a.values)) for a in axes)):
        yield index, {a.name: a.values[i] for a, i in zip(axes, index, strict=True)}
