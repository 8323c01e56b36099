"""Controller bank of the stepwise safe switching (thesis §6.5.2, Steps 1–6): nominal trims
``χ̄_j``, one controller ``C(χ̄_j)`` each, their target areas ``γ*_j``, in one JSON file.

Bank file (``format = "wnc-switching-bank"``, ``version = 1``)::

    plant        str     registry name ("quadrotor")
    settings     object  mu, eps_*, area_*, dt (design_data/switching.toml)
    points       list    {"name", "trim": {"vx_m_s", "vz_m_s"}, "chi": [u1, u2, y1, y2],
                          "controller": <controller file object>, "area": null | {"gamma_star",
                          "capped", "gamma_fail", "horizon_s", "n_dir", "radii", "checks"}}

:func:`load_bank` validates it and raises :class:`BankError` (one sentence naming the field).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground.controller.switching.transition import TrimController

__all__ = [
    "FORMAT",
    "VERSION",
    "Bank",
    "BankError",
    "BankPoint",
    "build_bank",
    "load_bank",
    "save_bank",
    "switching_settings",
]

Array = NDArray[np.float64]

FORMAT = "wnc-switching-bank"
VERSION = 1

_SETTING_KEYS = (
    "mu",
    "eps_tilde",
    "eps_1",
    "eps_o",
    "eps_T",
    "eps_s",
    "area_directions",
    "area_radii",
    "area_gamma_max",
    "area_gamma_tol",
    "dt",
)


class BankError(ValueError):
    """A bank file is malformed (the message names the field)."""


def switching_settings() -> dict[str, Any]:
    """The switching design inputs of ``design_data/switching.toml`` (thresholds, grid, trims).

    Returns
    -------
    dict
        ``{key: value}`` (each entry of the file carries its thesis source).
    """
    from ground.controller.controller_file import load_design_data

    return load_design_data("switching")


@dataclass
class BankPoint:
    """One nominal point of the bank.

    Parameters
    ----------
    controller : TrimController
        ``χ̄_j`` and ``C(χ̄_j)``.
    area : dict or None
        The target-area search result (``gamma_star`` …) or ``None`` before the search.
    """

    controller: TrimController
    area: dict[str, Any] | None = None

    @property
    def name(self) -> str:
        """Name of the point (``chi_1`` …)."""
        return str(self.controller.name)

    @property
    def gamma_star(self) -> float:
        """``γ*_j`` (eq. 6.27); ``BankError`` if the areas have not been computed."""
        if self.area is None:
            raise BankError(f"point {self.name}: no target area yet (run `wnc switching areas`)")
        return float(self.area["gamma_star"])


@dataclass
class Bank:
    """A controller bank (see the module docstring).

    Parameters
    ----------
    plant : str
        Registry name.
    settings : dict
        Thresholds and grid of the area search.
    points : list of BankPoint
    """

    plant: str
    settings: dict[str, Any]
    points: list[BankPoint] = field(default_factory=list)

    @property
    def centres(self) -> Array:
        """``[0 I] χ̄_j`` of every point, shape (μ, 2)."""
        return np.stack([p.controller.y_bar for p in self.points])

    def has_areas(self) -> bool:
        """Every point has its target area."""
        return all(p.area is not None for p in self.points)

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form (strict: no NaN)."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "plant": self.plant,
            "settings": self.settings,
            "points": [
                {
                    "name": p.name,
                    "trim": dict(p.controller.op.options),
                    "chi": p.controller.chi.tolist(),
                    "controller": p.controller.cf.to_json(),
                    "area": p.area,
                }
                for p in self.points
            ],
        }


def _controller(name: str, cf: Any) -> TrimController:
    from plants.registry import get_plant

    plant = get_plant(cf.plant)
    opts = cf.trim.get("options") if isinstance(cf.trim, Mapping) else None
    if not isinstance(opts, Mapping):
        raise BankError(f"point {name}: the controller file has no trim options")
    op = plant.trim(**{k: float(v) for k, v in opts.items()})
    return TrimController(name, op, plant.linearize(op), cf)


def build_bank(trims: Sequence[Sequence[float]] | None = None) -> Bank:
    """Steps 1–3: design ``C(χ̄_j)`` at every trim (printed K where the thesis gives one).

    Parameters
    ----------
    trims : sequence of (float, float), optional
        ``(v_x, v_z)`` of the nominal points (default ``design_data/switching.toml``: the
        ``χ̄_1``, ``χ̄_2`` of §6.5.3.1).

    Returns
    -------
    Bank
        Without target areas (:func:`ground.controller.switching.search.compute_areas`).
    """
    from ground.controller.design.quadrotor_decoupling import design

    s = switching_settings()
    pts = s["trims"] if trims is None else trims
    bank = Bank("quadrotor", {k: s[k] for k in _SETTING_KEYS})
    for j, (vx, vz) in enumerate(pts, start=1):
        cf, _ = design(trim={"vx_m_s": float(vx), "vz_m_s": float(vz)})
        bank.points.append(BankPoint(_controller(f"chi_{j}", cf)))
    return bank


def save_bank(bank: Bank, path: str | Path) -> Path:
    """Write ``bank`` as strict JSON.

    Parameters
    ----------
    bank : Bank
    path : str or pathlib.Path

    Returns
    -------
    pathlib.Path
    """
    p = Path(path)
    text = json.dumps(bank.to_json(), indent=1, allow_nan=False)
    p.write_text(text + "\n")
    return p


def load_bank(path: str | Path) -> Bank:
    """Read and validate a bank file.

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    Bank

    Raises
    ------
    BankError
        One sentence naming the file and the problem (unreadable, not JSON, wrong format,
        missing or malformed field).
    """
    from ground.controller.controller_file import ControllerFile, ControllerFileError

    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except OSError as exc:
        raise BankError(f"{p}: cannot read the bank file ({exc.strerror})") from None
    except (ValueError, UnicodeDecodeError):
        raise BankError(f"{p}: not a JSON file") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise BankError(f"{p}: not a switching bank (format must be {FORMAT!r})")
    if data.get("version") != VERSION:
        raise BankError(f"{p}: unsupported bank version {data.get('version')!r}")
    settings = data.get("settings")
    if not isinstance(settings, dict) or not set(_SETTING_KEYS) <= settings.keys():
        raise BankError(f"{p}: 'settings' must hold {', '.join(_SETTING_KEYS)}")
    points = data.get("points")
    if not isinstance(points, list) or not points:
        raise BankError(f"{p}: 'points' must be a non-empty list")
    bank = Bank(str(data.get("plant", "")), dict(settings))
    for i, pt in enumerate(points):
        if not isinstance(pt, dict) or not isinstance(pt.get("name"), str):
            raise BankError(f"{p}: points[{i}] needs a 'name'")
        try:
            cf = ControllerFile.from_json(pt.get("controller") or {}, f"{p}: points[{i}]")
        except (ControllerFileError, KeyError, TypeError, ValueError) as exc:
            raise BankError(f"{p}: points[{i}].controller: {exc}") from None
        area = pt.get("area")
        if area is not None:
            g = area.get("gamma_star") if isinstance(area, dict) else None
            if not isinstance(g, int | float) or not np.isfinite(g) or g < 0:
                raise BankError(f"{p}: points[{i}].area.gamma_star must be a number >= 0")
        bank.points.append(BankPoint(_controller(pt["name"], cf), area))
    return bank
