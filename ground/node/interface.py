"""What the co-simulation timeline needs from a plant-side node, wherever its code runs.

Two implementations: :class:`emulator.node.emulated.EmulatedNode` (the firmware application's C
code compiled for the host) and :class:`hil.board_node.BoardNode` (the firmware image on a
simulated AVR). The timeline calls ``radio_in`` / ``sensors_in`` at the instant the bytes or
values arrive, then ``advance`` to move the node to a later instant and collect what it emitted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

__all__ = ["NodeOutput", "NodeStatus", "PlantSideNode"]


@dataclass(frozen=True)
class NodeStatus:
    """Safe state and the incomplete-cycle count of the command link, as the node reports them.

    Parameters
    ----------
    safe : bool
        The actuators hold the configured safe values (at start-up, and when the last complete
        command cycle is too old, ``firmware/app/wnc_app.h``).
    have_complete : bool
        A complete command cycle was released at least once since power-up.
    incomplete : int
        Released command cycles with a missing value slot (``wnc_rx`` counter, never decremented).
    """

    safe: bool
    have_complete: bool
    incomplete: int


@dataclass
class NodeOutput:
    """What a node emitted during one ``advance``; times in seconds of the timeline.

    Parameters
    ----------
    radio : list of (float, bytes)
        Frames handed to the radio module, with their send instants.
    actuators : list of (float, tuple of float)
        Actuator values applied at each node tick (the command order of the node config, SI).
    status : NodeStatus or None
        The node's status at the end of the ``advance``; ``None`` if it reported none.
    """

    radio: list[tuple[float, bytes]] = field(default_factory=list)
    actuators: list[tuple[float, tuple[float, ...]]] = field(default_factory=list)
    status: NodeStatus | None = None


class PlantSideNode(Protocol):
    """The plant-side node: measured signals up, commands down (firmware/app/wnc_app.h)."""

    @property
    def time_s(self) -> float:
        """The node's current instant on the timeline."""
        ...

    def radio_in(self, frame: bytes) -> None:
        """Bytes delivered by the radio module at the node's current instant.

        Parameters
        ----------
        frame : bytes
            Received bytes (one or more frames, or part of one; the node's decoder splits them).
        """
        ...

    def sensors_in(self, values: list[float] | tuple[float, ...]) -> None:
        """Sensor values (the plant's measured order, SI) at the node's current instant.

        Parameters
        ----------
        values : sequence of float
            One value per measured signal of the node config, in SI units.
        """
        ...

    def advance(self, t_s: float) -> NodeOutput:
        """Run the node up to ``t_s`` and return what it emitted meanwhile.

        Parameters
        ----------
        t_s : float
            Timeline instant to advance to, in s (not before :attr:`time_s`).

        Returns
        -------
        NodeOutput
        """
        ...
