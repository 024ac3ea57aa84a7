"""The world model: the obstacles, once per update, and the views each consumer takes of them
(``world``)."""

from .world import World, WorldObstacle

__all__ = ["World", "WorldObstacle"]
