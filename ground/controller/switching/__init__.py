"""Stepwise safe switching of thesis ch. 6 (§6.4–§6.5): costs, settling time, controller bank,
target areas, planner and supervisor, one module each."""
