"""Simulation: the dynamics (8) and controls (29) (``dynamics``), the simulated plant (``plant``)."""
