"""Software emulation of the absent hardware: radio channel, plant-side node, co-simulation.

The plant models themselves are shared knowledge of the plants (:mod:`plants`); the ground
node is the ground station's (:mod:`ground.node`). See docs/architecture.md.
"""
