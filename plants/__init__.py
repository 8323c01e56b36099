"""The thesis plants (PMSM, tower crane, redundant robot, quadrotor) and the delay simulator.

Models, parameters (``data/<plant>.toml`` with their thesis sources), trims, linearization,
disturbance generators and the fixed-step delay simulator: what the design (:mod:`ground`), the
emulator and the board bridges know of a plant. Imports nothing else of the product
(docs/architecture.md).
"""
