"""Obstacles: shapes and their distances (19)-(20), penalty (22), perturbation (21) (``shapes``),
the compiled pair kernel, and the robot's avoidance with its joint-limit guard (``avoidance``)."""
