"""Name → plant factory. Imports are lazy (inside the factories) so that listing plants stays
cheap."""

from __future__ import annotations

from collections.abc import Callable

from plants.base import Plant

__all__ = ["PLANTS", "get_plant", "register_plant"]


def _pmsm() -> Plant:
    from plants.pmsm import PMSM

    return PMSM()


def _crane() -> Plant:
    from plants.crane import Crane

    return Crane()


def _robot() -> Plant:
    from plants.robot import PlanarRobot

    return PlanarRobot()


def _quadrotor() -> Plant:
    from plants.quadrotor import Quadrotor

    return Quadrotor()


# name: (factory with the packaged parameters, one-line description with the thesis chapter)
PLANTS: dict[str, tuple[Callable[[], Plant], str]] = {
    "pmsm": (_pmsm, "Permanent magnet synchronous motor (ch. 2, eq. 2.1)"),
    "crane": (_crane, "Tower crane with 3 local PIDs (ch. 3, eq. 3.1)"),
    "robot": (_robot, "Planar redundant Cartesian robot, 3 DOF (ch. 4, eq. 4.1-4.2)"),
    "quadrotor": (_quadrotor, "Quadrotor, longitudinal motion (ch. 5-6, eq. 6.1, trims §6.2)"),
}


def register_plant(name: str, factory: Callable[[], Plant], description: str) -> None:
    """Add a plant to the registry (the one registration a new plant needs).

    Parameters
    ----------
    name : str
        Registry key, e.g. ``"cart"``; must not be taken.
    factory : callable
        Returns the plant with its packaged parameters; called by :func:`get_plant`.
    description : str
        One line with the thesis chapter (``wnc plant list``).

    Raises
    ------
    ValueError
        If ``name`` is registered already.
    """
    if name in PLANTS:
        raise ValueError(f"plant {name!r} is registered already")
    PLANTS[name] = (factory, description)


def get_plant(name: str) -> Plant:
    """Instantiate the plant registered as ``name`` with its packaged parameters.

    Parameters
    ----------
    name : str
        Registry key (``"pmsm"``, ``"crane"``, ``"robot"``, ``"quadrotor"``, see :data:`PLANTS`).

    Returns
    -------
    Plant

    Raises
    ------
    KeyError
        If no plant of that name is registered (the message lists the known ones).
    """
    try:
        factory, _ = PLANTS[name]
    except KeyError:
        raise KeyError(f"unknown plant {name!r}; known: {', '.join(sorted(PLANTS))}") from None
    return factory()
