"""A disk cache of costly, deterministic designs: arrays in, arrays out, keyed by their inputs.

Every process of a sweep (each Dask worker, each ``wnc sim``) needs the same loop design, and
the quadrotor's exact precompensator (:func:`scenarios.controllers.quadrotor_precompensator`,
sympy) costs about 1 s of CPU and the sympy import: with a worker per core, that is a second of
every core per sweep. The design is a pure function of a few float64 arrays, so its result is
kept in ``build/cache/designs/<name>-<key>.npz`` (``WNC_DESIGN_CACHE`` overrides the folder), where
the key is the SHA-256 of the input arrays' bytes, shapes and dtypes and of the function's
source text: a changed input or a changed function is a new key, never a stale result. npz holds
float64 exactly, so a cached design is the computed one bit for bit. No pickle: a file in the
folder can only be read as arrays.

A cache that cannot be written (read-only tree) or a file that cannot be read (torn, corrupt)
is not an error: the design is computed as without the cache.
"""

from __future__ import annotations

import hashlib
import inspect
import os
import tempfile
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["cache_dir", "cached_arrays", "design_key"]

Arrays = dict[str, NDArray[np.float64]]

_ROOT = Path(__file__).resolve().parents[1]


def cache_dir() -> Path:
    """The cache folder: ``$WNC_DESIGN_CACHE`` or ``build/cache/designs`` of the repository."""
    env = os.environ.get("WNC_DESIGN_CACHE")
    return Path(env) if env else _ROOT / "build" / "cache" / "designs"


def design_key(fn: Callable[..., object], inputs: Mapping[str, NDArray[np.float64]]) -> str:
    """SHA-256 (hex) of ``fn``'s source and of every input array (name, dtype, shape, bytes).

    Parameters
    ----------
    fn : callable
        The design function (its source text is part of the key).
    inputs : mapping
        ``{name: array}`` the design depends on, all of them.

    Returns
    -------
    str
    """
    h = hashlib.sha256(inspect.getsource(fn).encode())
    for name in sorted(inputs):
        a = np.ascontiguousarray(inputs[name])
        h.update(f"\0{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def cached_arrays(
    name: str,
    fn: Callable[..., object],
    inputs: Mapping[str, NDArray[np.float64]],
    compute: Callable[[], Arrays],
) -> Arrays:
    """``compute()``, or its result stored under the key of ``fn`` and ``inputs``.

    Parameters
    ----------
    name : str
        File name prefix (letters, digits, ``-``, ``_``).
    fn : callable
        The design function ``compute`` calls (keyed by its source).
    inputs : mapping
        Every input of the design, as arrays.
    compute : callable
        Returns ``{name: array}`` (numeric arrays only).

    Returns
    -------
    dict
        ``{name: ndarray}``, equal bit for bit to ``compute()``.
    """
    path = cache_dir() / f"{name}-{design_key(fn, inputs)}.npz"
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError):
        pass  # absent, torn or corrupt: compute it
    out = compute()
    tmp: str | None = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # written aside, then renamed: a reader never sees half a file
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz.tmp")
        arrays: dict[str, Any] = dict(out)  # savez's own keywords are typed apart
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    except OSError:
        if tmp is not None:  # a full disk: no cache, same result
            Path(tmp).unlink(missing_ok=True)
    return out
