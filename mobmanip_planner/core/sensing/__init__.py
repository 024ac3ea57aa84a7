"""Sensed obstacles: point clouds voxelised into shapes, obstacles tracked by key across updates."""
