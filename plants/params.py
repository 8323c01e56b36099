"""Load a plant's parameter file.

Every physical parameter of a plant lives once, in ``plants/data/<plant>.toml``, with the
thesis section or equation it comes from. The file format is one table per parameter::

    [m1]
    value = 1.5
    unit = "kg"
    source = "§3.2.1, text below eq. 3.1"
    note = "optional: why a value differs from the printed one"

This module turns such a file into a mapping of floats (for the numerics) while keeping the
provenance (for documentation and tests).
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

__all__ = ["DATA_DIR", "Parameter", "ParameterSet", "load_params"]

DATA_DIR = Path(__file__).resolve().parent / "data"


@dataclass(frozen=True)
class Parameter:
    """One physical parameter with its provenance.

    Attributes
    ----------
    name : str
        Key in the parameter file.
    value : float
        Value in SI units (or the unit named in ``unit``).
    unit : str
        Unit, as text (``"kg"``, ``"N m/A"``, ``"1"`` for dimensionless).
    source : str
        Thesis section or equation the value comes from.
    note : str
        Why the value differs from the printed one, or other remarks; may be empty.
    """

    name: str
    value: float
    unit: str
    source: str
    note: str = ""


class ParameterSet(Mapping[str, float]):
    """Read-only mapping ``name -> value`` that keeps each value's :class:`Parameter` record.

    Parameters
    ----------
    plant : str
        Plant name (used in error messages).
    records : Mapping of str to Parameter
        The parameters by name (copied).

    Examples
    --------
    >>> ps = ParameterSet("demo", {"m": Parameter("m", 1.5, "kg", "§3.2.1")})
    >>> ps["m"], ps.record("m").unit
    (1.5, 'kg')
    >>> ps.replace(m=2.0)["m"], ps["m"]
    (2.0, 1.5)
    """

    def __init__(self, plant: str, records: Mapping[str, Parameter]) -> None:
        self.plant = plant
        self._records = dict(records)

    def __getitem__(self, key: str) -> float:
        try:
            return self._records[key].value
        except KeyError:
            raise KeyError(f"plant {self.plant!r} has no parameter {key!r}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._records)

    def __len__(self) -> int:
        return len(self._records)

    def record(self, key: str) -> Parameter:
        """Return the full record (value, unit, source, note) of parameter ``key``.

        Parameters
        ----------
        key : str
            Parameter name.

        Returns
        -------
        Parameter

        Raises
        ------
        KeyError
            If the plant has no parameter ``key``.
        """
        return self._records[key]

    def replace(self, **values: float) -> ParameterSet:
        """Return a copy with some values replaced (e.g. to study ψ_r = 0.031 instead of 0.9).

        Parameters
        ----------
        **values : float
            New values by parameter name, in the parameter's unit; unit and source are kept,
            the note becomes ``"set by caller"``.

        Returns
        -------
        ParameterSet
            A new set; this one is unchanged.

        Raises
        ------
        KeyError
            If a name is not a parameter of the plant (no parameter can be added).
        """
        records = dict(self._records)
        for key, value in values.items():
            old = self.record(key)
            records[key] = Parameter(key, float(value), old.unit, old.source, "set by caller")
        return ParameterSet(self.plant, records)


def load_params(plant: str, path: Path | None = None) -> ParameterSet:
    """Load ``data/<plant>.toml`` (or ``path``) into a :class:`ParameterSet`.

    Parameters
    ----------
    plant : str
        Plant name, also the file stem in :data:`DATA_DIR`.
    path : pathlib.Path, optional
        Explicit file to read instead of the packaged one.

    Returns
    -------
    ParameterSet

    Raises
    ------
    ValueError
        If an entry lacks ``value``, ``unit`` or ``source``.
    """
    path = path or DATA_DIR / f"{plant}.toml"
    with path.open("rb") as fh:
        raw = tomllib.load(fh)
    records: dict[str, Parameter] = {}
    for name, entry in raw.items():
        if not isinstance(entry, dict):
            raise ValueError(f"{path}: parameter {name!r} must be a table with value/unit/source")
        missing = {"value", "unit", "source"} - entry.keys()
        if missing:
            raise ValueError(f"{path}: parameter {name!r} lacks {sorted(missing)}")
        records[name] = Parameter(
            name=name,
            value=float(entry["value"]),
            unit=str(entry["unit"]),
            source=str(entry["source"]),
            note=str(entry.get("note", "")),
        )
    return ParameterSet(plant, records)
