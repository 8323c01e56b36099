"""Checks of command-line values, run before any work; each failure is one sentence, exit 2.

Every helper returns the checked (and converted) value or raises
:class:`ground.cli.errors.CliError` whose message names the option, the accepted range with its
unit and the value given, e.g. ``--tau must be a finite number >= 0 s, got nan``. Import them in
any command module::

    from ground.cli.validate import finite, finite_positive, output_file, pair

    tau = finite("--tau", tau, lo=0.0, unit="s")
    vx, vz = pair("--trim", trim, ("VX", "VZ"), unit="m/s")

Helpers
-------
finite(name, value, lo=None, hi=None, unit="", lo_open=False, hi_open=False)
    A finite float in a range (``None`` passes through as ``None``).
finite_positive(name, value, unit="")
    A finite float ``> 0``.
int_range(name, value, lo=None, hi=None)
    An integer in ``[lo, hi]``.
numbers(name, text, count=None, unit="")
    Comma-separated finite numbers (``"1,0"``), optionally exactly ``count`` of them.
pair(name, text, labels, unit="")
    Two comma-separated numbers named by ``labels`` (``--trim VX,VZ``).
key_values(name, items)
    ``KEY=NUMBER`` items (repeatable options such as ``--radio``), finite numbers only.
grid(name, text, unit="")
    ``MIN:MAX:N`` with finite ends, ``MIN <= MAX`` and ``1 <= N <= GRID_MAX_POINTS``.
choice(name, value, choices)
    One of a known set of names.
input_file(name, path)
    An existing, readable regular file.
output_file(name, path, force=True)
    A file path to write: not a folder, its parent created (or refused if it is a file).
output_dir(name, path, kind, force=False)
    A folder to write a run into; a folder holding another kind of run is refused without
    ``force`` (its marker file ``.wnc-run`` names the kind).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from ground.cli.errors import fail

__all__ = [
    "GRID_MAX_POINTS",
    "RUN_MARKER",
    "choice",
    "finite",
    "finite_positive",
    "grid",
    "input_file",
    "int_range",
    "key_values",
    "numbers",
    "output_dir",
    "output_file",
    "pair",
]

#: Largest N of a MIN:MAX:N grid (a typo such as 1e9 points is refused, not run for hours).
GRID_MAX_POINTS = 100_000
#: File a run folder carries to name the kind of run it holds (:func:`output_dir`).
RUN_MARKER = ".wnc-run"


def _range_text(lo: float | None, hi: float | None, unit: str, lo_open: bool, hi_open: bool) -> str:
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        left, right = ("(" if lo_open else "["), (")" if hi_open else "]")
        return f"a finite number in {left}{lo:g}, {hi:g}{right}{u}"
    if lo is not None:
        return f"a finite number {'>' if lo_open else '>='} {lo:g}{u}"
    if hi is not None:
        return f"a finite number {'<' if hi_open else '<='} {hi:g}{u}"
    return f"a finite number{(' in ' + unit) if unit else ''}"


def finite(
    name: str,
    value: float | None,
    lo: float | None = None,
    hi: float | None = None,
    unit: str = "",
    lo_open: bool = False,
    hi_open: bool = False,
) -> float | None:
    """A finite number in ``[lo, hi]`` (ends open on request); ``None`` stays ``None``.

    Parameters
    ----------
    name : str
        Option as the user typed it (``"--tau"``).
    value : float or None
    lo, hi : float, optional
        Accepted range.
    unit : str
        Unit shown in the message (``"s"``).
    lo_open, hi_open : bool
        Exclude the end.

    Returns
    -------
    float or None

    Examples
    --------
    >>> finite("--tau", 0.3, lo=0.0, unit="s")
    0.3
    >>> finite("--tau", float("nan"), lo=0.0, unit="s")
    Traceback (most recent call last):
    ...
    ground.cli.errors.CliError: --tau must be a finite number >= 0 s, got nan
    """
    if value is None:
        return None
    v = float(value)
    bad = not math.isfinite(v)
    if not bad and lo is not None:
        bad = v <= lo if lo_open else v < lo
    if not bad and hi is not None:
        bad = v >= hi if hi_open else v > hi
    if bad:
        raise fail(f"{name} must be {_range_text(lo, hi, unit, lo_open, hi_open)}, got {v:g}")
    return v


def finite_positive(name: str, value: float | None, unit: str = "") -> float | None:
    """A finite number ``> 0`` (``None`` stays ``None``); see :func:`finite`.

    Parameters
    ----------
    name : str
    value : float or None
    unit : str

    Returns
    -------
    float or None
    """
    return finite(name, value, lo=0.0, unit=unit, lo_open=True)


def int_range(
    name: str, value: int | None, lo: int | None = None, hi: int | None = None
) -> int | None:
    """An integer in ``[lo, hi]`` (``None`` stays ``None``).

    Parameters
    ----------
    name : str
    value : int or None
    lo, hi : int, optional

    Returns
    -------
    int or None
    """
    if value is None:
        return None
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        if lo is not None and hi is not None:
            rng = f"an integer in [{lo}, {hi}]"
        elif lo is not None:
            rng = f"an integer >= {lo}"
        else:
            rng = f"an integer <= {hi}"
        raise fail(f"{name} must be {rng}, got {value}")
    return int(value)


def numbers(name: str, text: str, count: int | None = None, unit: str = "") -> list[float]:
    """Comma-separated finite numbers.

    Parameters
    ----------
    name : str
    text : str
        E.g. ``"1,0"``.
    count : int, optional
        Required number of values.
    unit : str

    Returns
    -------
    list of float

    Examples
    --------
    >>> numbers("--check-plant", "0.01, 0.02")
    [0.01, 0.02]
    """
    u = f" in {unit}" if unit else ""
    if count == 1:
        what = f"needs a number (finite{', in ' + unit if unit else ''})"
    elif count:
        what = f"must be {count} comma-separated finite numbers{u}"
    else:
        what = f"must be comma-separated finite numbers{u}"
    try:
        values = [float(v) for v in str(text).split(",")]
    except ValueError:
        raise fail(f"{name} {what}, got {text!r}") from None
    if (count is not None and len(values) != count) or not all(math.isfinite(v) for v in values):
        raise fail(f"{name} {what}, got {text!r}")
    return values


def pair(name: str, text: str, labels: Sequence[str], unit: str = "") -> tuple[float, float]:
    """Two comma-separated finite numbers, e.g. ``--trim VX,VZ``.

    Parameters
    ----------
    name : str
    text : str
    labels : sequence of two str
        Names shown in the message (``("VX", "VZ")``).
    unit : str

    Returns
    -------
    (float, float)
    """
    u = f" in {unit}" if unit else ""
    try:
        a, b = (float(v) for v in str(text).split(","))
    except ValueError:
        raise fail(
            f"{name} must be {','.join(labels)} (two finite numbers{u}), got {text!r}"
        ) from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise fail(f"{name} must be {','.join(labels)} (two finite numbers{u}), got {text!r}")
    return a, b


def key_values(name: str, items: Iterable[str] | None) -> dict[str, float]:
    """``KEY=NUMBER`` items with finite numbers (a repeatable option).

    Parameters
    ----------
    name : str
    items : iterable of str or None

    Returns
    -------
    dict of str to float
    """
    out: dict[str, float] = {}
    for item in items or ():
        key, sep, value = str(item).partition("=")
        try:
            v = float(value)
        except ValueError:
            v = float("nan")
        if not sep or not key.strip() or not math.isfinite(v):
            raise fail(f"{name} must be KEY=NUMBER with a finite number, got {item!r}")
        out[key.strip()] = v
    return out


def grid(name: str, text: str, unit: str = "") -> tuple[float, float, int]:
    """``MIN:MAX:N`` with finite ``MIN <= MAX`` and ``1 <= N <= GRID_MAX_POINTS``.

    Parameters
    ----------
    name : str
    text : str
    unit : str

    Returns
    -------
    (float, float, int)
    """
    u = f" in {unit}" if unit else ""
    what = f"MIN:MAX:N (finite MIN <= MAX{u}, N in [1, {GRID_MAX_POINTS}])"
    try:
        lo_t, hi_t, n_t = str(text).split(":")
        lo, hi, n = float(lo_t), float(hi_t), int(n_t)
    except ValueError:
        raise fail(f"{name} must be {what}, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi and 1 <= n <= GRID_MAX_POINTS):
        raise fail(f"{name} must be {what}, got {text!r}")
    return lo, hi, n


def choice(name: str, value: str, choices: Iterable[str]) -> str:
    """``value`` if it is one of ``choices``.

    Parameters
    ----------
    name : str
    value : str
    choices : iterable of str

    Returns
    -------
    str
    """
    known = list(choices)
    if value not in known:
        raise fail(f"{name} must be one of {', '.join(known)}, got {value!r}")
    return value


def input_file(name: str, path: Path | str) -> Path:
    """An existing, readable regular file.

    Parameters
    ----------
    name : str
    path : path-like

    Returns
    -------
    pathlib.Path
    """
    p = Path(path)
    if not p.exists():
        raise fail(f"{name} {p}: no such file")
    if not p.is_file():
        raise fail(f"{name} {p}: is a folder, not a file")
    if not os.access(p, os.R_OK):
        raise fail(f"{name} {p}: not readable (permission denied)")
    return p


def _writable_parent(name: str, folder: Path) -> None:
    """Create ``folder`` (and parents) or refuse it with one sentence."""
    for part in (folder, *folder.parents):
        if part.exists() and not part.is_dir():
            raise fail(f"{name}: {part} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise fail(f"{name}: cannot create the folder {folder} ({exc.strerror or exc})") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise fail(f"{name}: the folder {folder} is not writable")


def output_file(name: str, path: Path | str, force: bool = True) -> Path:
    """A file to write: not a folder, parent folders created, writable.

    Parameters
    ----------
    name : str
    path : path-like
    force : bool
        Overwrite an existing file (else refused).

    Returns
    -------
    pathlib.Path
    """
    p = Path(path)
    if p.is_dir():
        raise fail(f"{name} {p}: is a folder; give a file name (e.g. {p / 'out.json'})")
    if p.exists() and not force:
        raise fail(f"{name} {p}: exists (--force overwrites it)")
    _writable_parent(name, p.parent if str(p.parent) else Path("."))
    if p.exists() and not os.access(p, os.W_OK):
        raise fail(f"{name} {p}: not writable (permission denied)")
    return p


def output_dir(name: str, path: Path | str, kind: str, force: bool = False) -> Path:
    """A folder to write a run of ``kind`` into, created; another kind's folder needs ``force``.

    The folder gets a marker file :data:`RUN_MARKER` with ``kind``; a folder whose marker names
    another kind is refused unless ``force`` (mixing the plots and traces of two scenarios in
    one folder makes both unreadable). A folder without a marker (written before markers, or by
    hand) is accepted: its kind is not known.

    Parameters
    ----------
    name : str
    path : path-like
    kind : str
        Kind of run (the scenario name).
    force : bool

    Returns
    -------
    pathlib.Path
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise fail(f"{name} {p}: is a file, not a folder")
    marker = p / RUN_MARKER
    if p.is_dir() and not force:
        held = marker.read_text().strip() if marker.is_file() else None
        if held is not None and held != kind:
            raise fail(f"{name} {p}: holds a {held!r} run, not {kind!r} (--force mixes them)")
    _writable_parent(name, p)
    try:
        marker.write_text(kind + "\n")
    except OSError as exc:
        raise fail(f"{name} {p}: not writable ({exc.strerror or exc})") from None
    return p
