"""Controller files: the JSON a design writes and the runtime, firmware and ground loop load.

Schema (``format = "wnc-controller"``, ``version = 1``); all quantities SI::

    plant            str        registry name ("crane", "robot", "quadrotor", …)
    trim             object     operating point (OperatingPoint.to_json) or {} for printed models
    tau1_s, tau2_s   float      the thesis's two delays (basis of every exponent tuple)
    actuation        str        "tau1" | "tau2": which one is the command→actuator delay
    rate_hz          float      controller tick rate (τ1·rate and τ2·rate must be integers)
    K                m×q        static feedback u = K ψ + …
    G                object     coefficient arrays per entry: {"basis_s", "entries": [[{"den",
                                "terms": [{"exponents": [k1, k2], "num": [...]}]}]]}
                                (polynomials highest power first), see DelayRationalMatrix.to_json
    realization      object     {"A", "B", "outputs": [{"exponents", "C", "D"}]}: the numerically
                                robust state-space form G = Σ z^k (C_k (sI−A)^{-1} B + D_k)
    linear_model     object     {"A", "B", "C", "L", "Q"} the design model
    design           object     design inputs (h shapes, completion rows, seed, sources of K …)
    achieved         object     {"J", "h_xi_inf_norms", "delay_margin_s", "decoupling_residual",
                                "coefficient_rel_error", …}; null where not computed

:func:`load` validates shapes and types and raises :class:`ControllerFileError` with the path and
the offending field.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "FORMAT",
    "VERSION",
    "ControllerFile",
    "ControllerFileError",
    "from_design",
    "load",
    "load_design_data",
    "save",
    "validate",
]

FORMAT = "wnc-controller"
VERSION = 1


class ControllerFileError(ValueError):
    """A controller file is malformed (message names the field)."""


@dataclass
class ControllerFile:
    """In-memory form of a controller file (see the module docstring for the schema).

    Attributes
    ----------
    plant : str
        Registry name.
    tau1_s, tau2_s : float
        The thesis's two delays.
    actuation : str
        ``"tau1"`` or ``"tau2"``: which is the command → actuator delay.
    rate_hz : float
        Controller tick rate.
    K : ndarray
        Static feedback.
    G : dict
        Coefficient arrays (``DelayRationalMatrix.to_json``).
    realization : dict
        State-space form of ``G`` used by the runtime.
    linear_model : dict
        Design model ``A, B, C, L, Q``.
    trim : dict
        Operating point.
    design : dict
        Design inputs.
    achieved : dict
        Achieved figures (J, delay margin, residuals).
    """

    plant: str
    tau1_s: float
    tau2_s: float
    actuation: str
    rate_hz: float
    K: NDArray[np.float64]
    G: dict[str, Any]
    realization: dict[str, Any]
    linear_model: dict[str, Any]
    trim: dict[str, Any] = field(default_factory=dict)
    design: dict[str, Any] = field(default_factory=dict)
    achieved: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON dictionary (validated on the way out)."""
        data = {
            "format": FORMAT,
            "version": VERSION,
            "plant": self.plant,
            "trim": self.trim,
            "tau1_s": float(self.tau1_s),
            "tau2_s": float(self.tau2_s),
            "actuation": self.actuation,
            "rate_hz": float(self.rate_hz),
            "K": np.asarray(self.K, dtype=float).tolist(),
            "G": self.G,
            "realization": self.realization,
            "linear_model": self.linear_model,
            "design": self.design,
            "achieved": self.achieved,
        }
        data = json.loads(json.dumps(data, default=_json_default))
        validate(data)
        return data

    @classmethod
    def from_json(cls, data: Mapping[str, Any], source: str = "<data>") -> ControllerFile:
        """Validate and build; raises :class:`ControllerFileError`."""
        validate(data, source)
        return cls(
            plant=data["plant"],
            tau1_s=float(data["tau1_s"]),
            tau2_s=float(data["tau2_s"]),
            actuation=data["actuation"],
            rate_hz=float(data["rate_hz"]),
            K=np.asarray(data["K"], dtype=float),
            G=dict(data["G"]),
            realization=dict(data["realization"]),
            linear_model=dict(data["linear_model"]),
            trim=dict(data.get("trim") or {}),
            design=dict(data.get("design") or {}),
            achieved=dict(data.get("achieved") or {}),
        )


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def _matrix(
    data: Mapping[str, Any], key: str, where: str, rows: int | None = None, cols: int | None = None
):
    try:
        M = np.asarray(data[key], dtype=float)
    except KeyError:
        raise ControllerFileError(f"{where}: missing field {key!r}") from None
    except (TypeError, ValueError) as exc:
        raise ControllerFileError(
            f"{where}: field {key!r} is not a numeric matrix ({exc})"
        ) from None
    if M.size == 0:
        M = M.reshape(rows or 0, cols or 0)
    if M.ndim != 2:
        raise ControllerFileError(f"{where}: field {key!r} must be a 2-D matrix, got {M.ndim}-D")
    if not np.all(np.isfinite(M)):
        raise ControllerFileError(f"{where}: field {key!r} has non-finite values")
    if rows is not None and M.shape[0] != rows:
        raise ControllerFileError(f"{where}: field {key!r} has {M.shape[0]} rows, expected {rows}")
    if cols is not None and M.shape[1] != cols:
        raise ControllerFileError(
            f"{where}: field {key!r} has {M.shape[1]} columns, expected {cols}"
        )
    return M


def validate(data: Mapping[str, Any], source: str = "<data>") -> None:
    """Check a controller-file dictionary; raise :class:`ControllerFileError` on the first fault.

    Parameters
    ----------
    data : mapping
        Parsed JSON.
    source : str
        Name used in messages (the path).
    """
    if not isinstance(data, Mapping):
        raise ControllerFileError(f"{source}: top level must be a JSON object")
    if data.get("format") != FORMAT:
        raise ControllerFileError(
            f"{source}: field 'format' must be {FORMAT!r}, got {data.get('format')!r}"
        )
    if data.get("version") != VERSION:
        raise ControllerFileError(
            f"{source}: unsupported version {data.get('version')!r} (this reader: {VERSION})"
        )
    for key in ("plant", "actuation"):
        if not isinstance(data.get(key), str):
            raise ControllerFileError(f"{source}: field {key!r} must be a string")
    if data["actuation"] not in ("tau1", "tau2"):
        raise ControllerFileError(f"{source}: field 'actuation' must be 'tau1' or 'tau2'")
    for key in ("tau1_s", "tau2_s", "rate_hz"):
        v = data.get(key)
        if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v) or v < 0:
            raise ControllerFileError(
                f"{source}: field {key!r} must be a non-negative number, got {v!r}"
            )
    if data["rate_hz"] <= 0:
        raise ControllerFileError(f"{source}: field 'rate_hz' must be positive")
    K = _matrix(data, "K", source)
    m, q = K.shape
    lm = data.get("linear_model")
    if not isinstance(lm, Mapping):
        raise ControllerFileError(f"{source}: field 'linear_model' must be an object")
    A = _matrix(lm, "A", f"{source}: linear_model")
    n = A.shape[0]
    _matrix(lm, "A", f"{source}: linear_model", n, n)
    _matrix(lm, "B", f"{source}: linear_model", n, m)
    Cm = _matrix(lm, "C", f"{source}: linear_model", None, n)
    _matrix(lm, "L", f"{source}: linear_model", q, n)
    p = Cm.shape[0]
    r = data.get("realization")
    if not isinstance(r, Mapping):
        raise ControllerFileError(f"{source}: field 'realization' must be an object")
    Aw = _matrix(r, "A", f"{source}: realization")
    nw = Aw.shape[0]
    _matrix(r, "A", f"{source}: realization", nw, nw)
    _matrix(r, "B", f"{source}: realization", nw, p)
    outs = r.get("outputs")
    if not isinstance(outs, list) or not outs:
        raise ControllerFileError(f"{source}: realization.outputs must be a non-empty list")
    for i, o in enumerate(outs):
        where = f"{source}: realization.outputs[{i}]"
        k = o.get("exponents") if isinstance(o, Mapping) else None
        if not (isinstance(k, list) and len(k) == 2 and all(isinstance(v, int) for v in k)):
            raise ControllerFileError(f"{where}: 'exponents' must be a list of two integers")
        if k[0] * data["tau1_s"] + k[1] * data["tau2_s"] < -1e-12:
            raise ControllerFileError(f"{where}: exponents {k} ask for prediction (not realizable)")
        _matrix(o, "C", where, m, nw)
        _matrix(o, "D", where, m, p)
    G = data.get("G")
    if not isinstance(G, Mapping) or not isinstance(G.get("entries"), list):
        raise ControllerFileError(f"{source}: field 'G' must be an object with 'entries'")
    if len(G["entries"]) != m or any(
        not isinstance(row, list) or len(row) != p for row in G["entries"]
    ):
        raise ControllerFileError(f"{source}: G.entries must be {m}×{p}")
    for key in ("trim", "design", "achieved"):
        if key in data and data[key] is not None and not isinstance(data[key], Mapping):
            raise ControllerFileError(f"{source}: field {key!r} must be an object")


def save(cf: ControllerFile, path: str | Path) -> Path:
    """Write ``cf`` as indented JSON; returns the path.

    Parameters
    ----------
    cf : ControllerFile
        The controller to write (:meth:`ControllerFile.to_json`).
    path : str or pathlib.Path
        Destination file (replaced atomically; its folder must exist).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    text = json.dumps(cf.to_json(), indent=1, allow_nan=False) + "\n"
    # Written beside and renamed: a reader (or an interrupted design) never sees half a file.
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path


def load(path: str | Path) -> ControllerFile:
    """Read and validate a controller file.

    Parameters
    ----------
    path : str or pathlib.Path
        JSON file written by :func:`save` (or by hand, same schema).

    Returns
    -------
    ControllerFile

    Raises
    ------
    ControllerFileError
        Unreadable JSON or any schema violation (message starts with the path).
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ControllerFileError(f"{path}: no such file") from None
    except json.JSONDecodeError as exc:
        raise ControllerFileError(f"{path}: not valid JSON ({exc})") from None
    return ControllerFile.from_json(data, str(path))


def from_design(
    design: Any,
    plant: str,
    rate_hz: float,
    trim: Mapping[str, Any] | None = None,
    design_inputs: Mapping[str, Any] | None = None,
    achieved: Mapping[str, Any] | None = None,
    omega_check_rad_s: NDArray[np.float64] | None = None,
) -> ControllerFile:
    """Controller file of a :class:`~ground.controller.decoupling.DecouplingDesign`.

    Parameters
    ----------
    design : DecouplingDesign
        The design.
    plant : str
        Registry name of the plant.
    rate_hz : float
        Controller tick rate.
    trim : mapping, optional
        Operating point (``OperatingPoint.to_json``).
    design_inputs : mapping, optional
        Extra design inputs to record.
    achieved : mapping, optional
        Achieved figures to record.
    omega_check_rad_s : ndarray, optional
        Grid for the coefficient accuracy check.

    The coefficient arrays of ``G`` are derived from the state-space realization; their worst
    relative deviation from it on ``omega_check_rad_s`` (default ``logspace(-2, 2, 60)``) is
    recorded as ``achieved["coefficient_rel_error"]`` so that a user of the coefficients knows
    how far to trust them (high orders lose digits).
    """
    pl = design.plant
    G = design.as_delay_rational()
    w = np.logspace(-2, 2, 60) if omega_check_rad_s is None else omega_check_rad_s
    ref = design.evaluate(w)
    err = float(np.max(np.abs(G.evaluate(w) - ref)) / max(np.max(np.abs(ref)), 1e-300))
    ach = {"coefficient_rel_error": err, **dict(achieved or {})}
    lm = {
        "A": pl.A,
        "B": pl.B,
        "C": pl.C,
        "L": pl.L,
        "Q": pl.Q if pl.Q is not None else np.zeros((pl.A.shape[0], 0)),
    }
    inputs = {
        "shapes": [h.to_json() for h in design.shapes],
        "completion": None if design.completion is None else design.completion.tolist(),
        "realizability": design.realizability(),
        **dict(design_inputs or {}),
    }
    real = {
        "A": design.A_w,
        "B": design.B_w,
        "outputs": [
            {"exponents": list(k), "C": c, "D": d} for k, (c, d) in sorted(design.outputs.items())
        ],
        "discretization": "zoh",
    }
    return ControllerFile(
        plant=plant,
        tau1_s=pl.tau1_s,
        tau2_s=pl.tau2_s,
        actuation=pl.actuation,
        rate_hz=float(rate_hz),
        K=np.asarray(design.K, dtype=float),
        G=G.to_json(),
        realization=json.loads(json.dumps(real, default=_json_default)),
        linear_model=json.loads(json.dumps(lm, default=_json_default)),
        trim=dict(trim or {}),
        design=json.loads(json.dumps(inputs, default=_json_default)),
        achieved=json.loads(json.dumps(ach, default=_json_default)),
    )


DESIGN_DATA_DIR = Path(__file__).resolve().parent / "design_data"


def load_design_data(name: str, path: Path | None = None) -> dict[str, Any]:
    """Design inputs ``design_data/<name>.toml`` as ``{key: value}`` (arrays allowed).

    Same layout as the plant files (one table per item with ``value``, ``unit``, ``source``);
    a table without ``source`` is rejected so that every number keeps its provenance.

    Parameters
    ----------
    name : str
        File stem in ``design_data/``.
    path : pathlib.Path, optional
        Explicit file instead.
    """
    import tomllib

    path = path or DESIGN_DATA_DIR / f"{name}.toml"
    with path.open("rb") as fh:
        raw = tomllib.load(fh)
    out: dict[str, Any] = {}
    for key, entry in raw.items():
        if not isinstance(entry, dict) or not {"value", "unit", "source"} <= entry.keys():
            raise ControllerFileError(f"{path}: {key!r} needs value, unit and source")
        out[key] = entry["value"]
    return out
