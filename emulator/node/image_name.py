"""Names of the plant-side node's host images: one per node description, not per plant.

Several node descriptions may describe one plant (``quadrotor.toml`` and
``quadrotor-grouped.toml``: the same signals, other slot groups), so the host image that
:mod:`emulator.node._build` compiles from ``build/firmware/<node>/wnc_app_config.h`` is named
after the description; its name (the file's stem) may hold characters a module name cannot.
Apart from :mod:`emulator.node._build` so that the emulated node finds its image without
importing the compiler side (cffi's FFI builder).
"""

from __future__ import annotations

import re

__all__ = ["module_name", "module_suffix"]


def module_suffix(node: str) -> str:
    """The Python identifier part of a node description's name (``quadrotor-grouped`` ->
    ``quadrotor_grouped``): every character outside ``[A-Za-z0-9_]`` becomes ``_``.

    Parameters
    ----------
    node : str
        Name of the node description (the stem of ``firmware/config/<node>.toml``).

    Returns
    -------
    str
        The suffix of the extension's module name.

    Raises
    ------
    ValueError
        If ``node`` is empty.

    Examples
    --------
    >>> module_suffix("quadrotor-grouped")
    'quadrotor_grouped'
    """
    if not node:
        raise ValueError("a node description needs a name")
    return re.sub(r"\W", "_", node, flags=re.ASCII)


def module_name(node: str) -> str:
    """Importable name of the host image of node description ``node`` (:func:`module_suffix`)."""
    return f"emulator.node._app_{module_suffix(node)}"
