"""The ground node: the ground station's end of one loop (C receiver + reconstruction of ψ,
controller runtime, C transmitter of u), the same in the co-simulation and with real boards.

* :mod:`ground.node.ground_node` — :class:`~ground.node.ground_node.GroundNode` and the link
  configurations of a node description;
* :mod:`ground.node.interface` — what a node of a loop does on the timeline (``radio_in``,
  ``advance``; :class:`~ground.node.interface.NodeOutput`), shared by the ground node, the
  emulated plant-side node and the board bridges.

Imports only :mod:`ground.protocol` and :mod:`ground.controller` (docs/architecture.md).
"""
