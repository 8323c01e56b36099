"""Closed-loop co-simulation (issue 5): plant, plant-side node, two radio networks, ground node.

The ground node itself is the ground station's (:mod:`ground.node`); this package only
puts it on the timeline.

Modules, one job each:

* :mod:`~emulator.cosim.engine` — the timeline (plant RK4, nodes, radios);
* :mod:`~emulator.cosim.baseline` — the transmission scheme switched off (periodic sends, ZOH);
* :mod:`~emulator.cosim.zoh_node` — plant side with the scheme but ZOH (§3.2.11 comparison);
* :mod:`~emulator.cosim.affine` — the linear approximant in absolute coordinates;
* :mod:`~emulator.cosim.loop` — assemble and run one loop, measure its delays;
* :mod:`~emulator.cosim.delays`, :mod:`~emulator.cosim.bounds` — measured delays, error bounds;
* :mod:`~emulator.cosim.plots`, :mod:`~emulator.cosim.output` — figures and files of a run.

The thesis's experiments that run on it are the :mod:`scenarios` package (``wnc sim``).
"""
